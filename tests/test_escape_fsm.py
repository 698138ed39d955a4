"""The escape planning machine, state by state, on constructed world models."""
from __future__ import annotations

import numpy as np
import pytest

from fsm.escape import INITIAL, STATES, TRANSITIONS, EscapePlanner, build_machine, entry_point, far_point
from pico_bt.config import ControllerConfig
from pico_bt.worldmodel import DriveState, ExitCandidate, WorldModel, odom_to_robot
from test_worldmodel import EXIT_AHEAD_LEFT, features, scan

CFG = ControllerConfig()


def planner(wm: WorldModel | None = None) -> EscapePlanner:
    wm = wm or WorldModel(cfg=CFG.worldmodel)
    p = EscapePlanner(wm, CFG.escape, CFG.worldmodel)
    build_machine(p)
    p.on_enter_Scan()
    return p


def confirmed_exit(wm: WorldModel, a=(2.0, 0.5), b=(2.0, 1.5)) -> ExitCandidate:
    c = ExitCandidate(0, np.array(a, float), np.array(b, float), np.array([1.0, 0.0]),
                      hits=CFG.worldmodel.confirm_hits, confirmed=True)
    wm.candidates = [c]
    return c


def test_declaration_is_data_and_every_condition_is_a_method():
    assert INITIAL in STATES
    for t in TRANSITIONS:
        for name in t.get("conditions", []) + t.get("unless", []):
            assert callable(getattr(EscapePlanner, name)), name


def test_starts_scanning_by_rotating_in_place():
    p = planner()
    p.plan()
    assert p.state == "Scan" and p.wm.drive.state is DriveState.ROTATE and p.wm.drive.rotate_rad_s > 0


def test_exit_confirmed_ahead_left_goes_to_the_entry_point_in_front_of_the_gap():
    p = planner()
    for k in range(CFG.worldmodel.confirm_hits):
        scan(p.wm, features([EXIT_AHEAD_LEFT]), 0.05 * k)
        p.plan()
    assert p.state == "Go_To_Exit"
    assert p.wm.drive.state is DriveState.DRIVE
    assert np.allclose(p.wm.drive.target, [2.0 - CFG.escape.entry_offset_m, 1.0], atol=1e-6)


def test_gap_seen_once_does_not_start_the_drive():
    p = planner()
    scan(p.wm, features([EXIT_AHEAD_LEFT]), 0.0)
    p.plan()
    for k in range(3):
        scan(p.wm, features(), 0.05 * (k + 1))
        p.plan()
    assert p.state == "Scan"


def test_at_the_entry_point_traverses_to_far_down_the_corridor_axis():
    wm = WorldModel(cfg=CFG.worldmodel)
    c = confirmed_exit(wm)
    p = planner(wm)
    p.plan()
    assert p.state == "Go_To_Exit"
    wm.pose = np.array([*entry_point(c, CFG.escape), 0.0])
    p.plan()
    assert p.state == "Traverse_Corridor"
    assert wm.drive.centre and np.allclose(wm.drive.target, [2.0 + CFG.escape.traverse_distance_m, 1.0])


def test_no_gap_after_a_full_turn_follows_the_room_to_a_new_vantage_point():
    wm = WorldModel(cfg=CFG.worldmodel)
    p = planner(wm)
    room = np.array([[3.0, y] for y in np.linspace(-2, 2, 40)] + [[-1.0, y] for y in np.linspace(-2, 2, 40)])
    t, a = 0.0, 0.0
    while p.state == "Scan" and t < 10.0:
        wm.begin_tick(t)
        wm.update_odometry(0.0, 0.0, a)
        wm.update_scan(features(points=odom_to_robot(room, wm.pose)), 1000)
        p.plan()
        t, a = t + 0.05, a + 0.06
    assert p.state == "Follow_Wall"
    assert wm.heading_unwrapped >= CFG.escape.scan_turn_rad - 0.06
    assert wm.drive.state is DriveState.DRIVE
    assert np.allclose(wm.drive.target, [1.0, 0.0], atol=0.3)          # the middle of what it saw


def test_vantage_reached_scans_again():
    wm = WorldModel(cfg=CFG.worldmodel)
    p = EscapePlanner(wm, CFG.escape, CFG.worldmodel)
    build_machine(p).set_state("Follow_Wall", model=p)
    p.vantage = np.array([0.05, 0.0])
    p.plan()
    assert p.state == "Scan"


def test_dead_end_in_the_corridor_rejects_the_exit_and_scans_again():
    wm = WorldModel(cfg=CFG.worldmodel)
    c = confirmed_exit(wm)
    p = planner(wm)
    p.plan()
    wm.pose = np.array([2.5, 1.0, 0.0])                                   # inside, past the gap line
    wm.update_scan(features(points=[[0.3, y] for y in np.linspace(-0.5, 0.5, 20)]), 1000)
    p.plan()
    assert p.state == "Traverse_Corridor"
    p.plan()
    assert p.state == "Scan" and c.rejected and wm.exit() is None


def test_far_down_the_corridor_is_finished_and_stops():
    wm = WorldModel(cfg=CFG.worldmodel)
    c = confirmed_exit(wm)
    p = planner(wm)
    p.plan()
    wm.pose = np.array([*entry_point(c, CFG.escape), 0.0])
    p.plan()
    wm.pose = np.array([*far_point(c, CFG.escape), 0.0])
    p.plan()
    assert p.state == "Finished" and wm.drive.state is DriveState.STOP


def test_graph_machine_builds_from_the_same_declaration():
    pytest.importorskip("pygraphviz")
    m = build_machine(EscapePlanner(WorldModel(), CFG.escape, CFG.worldmodel), graph=True)
    assert set(m.states) == set(STATES)
