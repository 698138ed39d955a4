"""The escape planning machine, state by state, on constructed world models."""
from __future__ import annotations

import numpy as np
import pytest
from handmade import EXIT_AHEAD_LEFT, features, scan, wall_features

from fsm.escape import INITIAL, STATES, TRANSITIONS, EscapePlanning, build_machine, entry_point
from pico_bt.config import ControllerConfig
from pico_bt.control.request import DriveState
from pico_bt.worldmodel import ExitCandidate, WorldModel, odom_to_robot

CFG = ControllerConfig()


def planner(wm: WorldModel | None = None) -> EscapePlanning:
    wm = wm or WorldModel(cfg=CFG.worldmodel)
    p = EscapePlanning(wm, CFG.escape, CFG.worldmodel)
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
            assert callable(getattr(EscapePlanning, name)), name


def test_starts_scanning_by_rotating_in_place():
    p = planner()
    p.plan()
    assert p.state == "Scan" and p.out.drive.state is DriveState.ROTATE and p.out.drive.rotate_rad_s > 0


def test_exit_confirmed_ahead_left_goes_to_the_entry_point_in_front_of_the_gap():
    p = planner()
    for k in range(CFG.worldmodel.confirm_hits):
        scan(p.wm, features([EXIT_AHEAD_LEFT]), 0.05 * k)
        p.plan()
    assert p.state == "Go_To_Exit"
    assert p.out.drive.state is DriveState.DRIVE
    assert np.allclose(p.out.drive.target, [2.0 - CFG.escape.entry_offset_m, 1.0], atol=1e-6)


def test_gap_seen_once_does_not_start_the_drive():
    p = planner()
    scan(p.wm, features([EXIT_AHEAD_LEFT]), 0.0)
    p.plan()
    for k in range(3):
        scan(p.wm, features(), 0.05 * (k + 1))
        p.plan()
    assert p.state == "Scan"


def ahead(wm: WorldModel, direction) -> np.ndarray:
    """The point ``corridor_lookahead_m`` ahead of the robot along ``direction`` (odometry frame)."""
    return wm.pose[:2] + CFG.escape.corridor_lookahead_m * np.asarray(direction, float)


def test_at_the_entry_point_traverses_along_the_exits_axis_while_no_side_wall_is_seen():
    wm = WorldModel(cfg=CFG.worldmodel)
    c = confirmed_exit(wm)
    p = planner(wm)
    p.plan()
    assert p.state == "Go_To_Exit"
    wm.pose = np.array([*entry_point(c, CFG.escape), 0.0])
    p.plan()
    assert p.state == "Traverse_Corridor"
    assert p.out.drive.centre and np.allclose(p.out.drive.target, ahead(wm, c.inward))


def scan_the_room(p: EscapePlanning, room: np.ndarray, walls: list, xy=(0.0, 0.0), t0: float = 0.0) -> float:
    """Turn in place at ``xy`` (odometry frame) seeing ``room`` points and ``walls``, until Scan ends."""
    wm, t, a = p.wm, t0, wm_heading(p)
    while p.state == "Scan" and t < t0 + 10.0:
        wm.begin_tick(t)
        wm.update_odometry(xy[0], xy[1], a)
        f = wall_features(walls, wm.pose)
        f.points = features(points=odom_to_robot(room, wm.pose)).points
        wm.update_scan(f, 1000)
        p.plan()
        t, a = t + 0.05, a + 0.06
    return t


def wm_heading(p: EscapePlanning) -> float:
    return float(p.wm.pose[2])


ROOM = np.array([[3.0, y] for y in np.linspace(-2, 2, 40)] + [[-1.0, y] for y in np.linspace(-2, 2, 40)])


def test_no_gap_after_a_full_turn_goes_to_a_new_vantage_point():
    wm = WorldModel(cfg=CFG.worldmodel)
    p = planner(wm)
    scan_the_room(p, ROOM, [])
    assert p.state == "Go_To_Vantage_Point"
    assert wm.heading_unwrapped >= CFG.escape.scan_turn_rad - 0.06
    assert p.out.drive.state is DriveState.DRIVE
    assert np.allclose(p.out.drive.target, [1.0, 0.0], atol=0.3)          # the middle of what it saw


def test_vantage_reached_scans_again():
    wm = WorldModel(cfg=CFG.worldmodel)
    p = EscapePlanning(wm, CFG.escape, CFG.worldmodel)
    build_machine(p).set_state("Go_To_Vantage_Point", model=p)
    p.vantage = np.array([0.05, 0.0])
    p.plan()
    assert p.state == "Scan"


def test_two_scans_from_two_vantage_points_found_nothing_follows_the_nearest_wall_at_the_set_distance():
    """No exit seen from the start nor from the vantage point: Follow_Wall, set-point along the nearest wall."""
    assert CFG.escape.follow_after_scans == 2
    corners = np.array([[-1.0, -1.5], [5.0, -1.5], [5.0, 2.5], [-1.0, 2.5]])     # no opening anywhere
    walls = [(tuple(corners[k]), tuple(corners[(k + 1) % 4])) for k in range(4)]
    room = np.vstack([np.linspace(corners[k], corners[(k + 1) % 4], 60) for k in range(4)])
    wm = WorldModel(cfg=CFG.worldmodel)
    p = planner(wm)
    t = scan_the_room(p, room, walls)
    assert p.state == "Go_To_Vantage_Point"                           # one place looked from: not yet
    vantage = p.vantage.copy()
    assert np.allclose(vantage, [2.0, 0.5], atol=0.1)
    t += float(np.linalg.norm(vantage - wm.pose[:2])) / 0.5               # the drive there, at PICO's 0.5 m/s
    wm.begin_tick(t)
    wm.update_odometry(*vantage, wm.pose[2])
    p.plan()
    assert p.state == "Scan"
    scan_the_room(p, room, walls, xy=vantage, t0=t)
    assert p.state == "Follow_Wall" and p.out.drive.state is DriveState.DRIVE
    # nearest wall y = -1.5 (2 m away); kept on the right, the robot follows it along +x
    d, look = CFG.escape.follow_distance_m, CFG.escape.follow_lookahead_m
    assert np.allclose(p.out.drive.target, [vantage[0] + look, -1.5 + d], atol=1e-6)


def in_corridor(wm: WorldModel, walls_odom: list, t: float) -> None:
    """One tick at (2.5, 1.0), heading down the corridor, with a scan of ``walls_odom``."""
    pose = np.array([2.5, 1.0, 0.0])                                      # inside, past the gap line
    wm.begin_tick(t)
    wm.update_odometry(*pose)
    wm.update_scan(wall_features(walls_odom, pose), 1000)


def test_a_wall_across_the_corridor_held_for_a_while_is_a_dead_end_and_the_exit_is_rejected():
    wm = WorldModel(cfg=CFG.worldmodel)
    c = confirmed_exit(wm)
    p = planner(wm)
    p.plan()
    across = [((2.8, 0.5), (2.8, 1.5))]                                   # 0.3 m ahead, wall to wall
    in_corridor(wm, across, 0.0)
    p.plan()
    assert p.state == "Traverse_Corridor"
    in_corridor(wm, across, 0.05)
    p.plan()
    assert p.state == "Traverse_Corridor" and not c.rejected              # one glimpse decides nothing
    in_corridor(wm, across, CFG.escape.dead_end_hold_s + 0.1)
    p.plan()
    assert p.state == "Scan" and c.rejected and wm.exit() is None


def test_a_close_point_ahead_that_is_no_wall_is_not_a_dead_end():
    """A spike or a self-hit 0.2 m ahead fooled the first dead-end check (front clearance alone)."""
    wm = WorldModel(cfg=CFG.worldmodel)
    c = confirmed_exit(wm)
    p = planner(wm)
    p.plan()
    side_walls = [((2.0, 0.5), (6.0, 0.5)), ((2.0, 1.5), (6.0, 1.5))]
    for k in range(20):
        in_corridor(wm, side_walls, 0.1 * k)
        wm.points_odom = np.vstack([wm.points_odom, [[2.72, 1.0]]])      # one stray reading 0.22 m ahead
        p.plan()
    assert p.state == "Traverse_Corridor" and not c.rejected


def test_in_the_corridor_the_set_point_follows_the_side_walls_seen_now():
    """Drift turned the frame since the exit was seen: the walls now run 0.25 rad off its remembered axis."""
    wm = WorldModel(cfg=CFG.worldmodel)
    confirmed_exit(wm)                                                    # remembered axis: +x
    p = planner(wm)
    p.plan()
    t = np.array([np.cos(0.25), np.sin(0.25)])
    nrm = np.array([-t[1], t[0]])
    start = np.array([2.5, 1.0])
    walls = [tuple(map(tuple, (start + side * 0.4 * nrm, start + side * 0.4 * nrm + 4.0 * t))) for side in (1, -1)]
    in_corridor(wm, walls, 0.0)
    p.plan()
    assert p.state == "Traverse_Corridor"
    aim = p.out.drive.target - wm.pose[:2]
    assert np.allclose(aim / np.linalg.norm(aim), t, atol=0.02)
    in_corridor(wm, [], 0.05)                                   # no walls in view: the axis they showed last
    p.plan()
    assert np.allclose(p.out.drive.target, ahead(wm, t), atol=1e-6)


def test_a_corridor_that_turns_is_followed_as_it_turns():
    """The side walls ahead run 0.5 rad (29 deg) off the way the robot came in: the set-point follows them."""
    wm = WorldModel(cfg=CFG.worldmodel)
    confirmed_exit(wm)
    p = planner(wm)
    p.plan()
    t = np.array([np.cos(0.5), np.sin(0.5)])
    nrm = np.array([-t[1], t[0]])
    bend = np.array([2.7, 1.0])                                   # the centre line turns 0.2 m ahead
    walls = [tuple(map(tuple, (bend + side * 0.4 * nrm, bend + side * 0.4 * nrm + 4.0 * t))) for side in (1, -1)]
    for k in range(3):
        in_corridor(wm, walls, 0.05 * k)
        p.plan()
    assert p.state == "Traverse_Corridor"
    assert np.allclose(p.corridor_axis, t, atol=0.02)
    assert abs(float(np.dot(p.out.drive.target - bend, nrm))) < 0.05          # on the centre line after the bend


def in_the_open(wm: WorldModel, walls_odom: list, t: float, pose=(8.0, 1.0, 0.0)) -> None:
    """One tick at ``pose`` with a scan that sees ``walls_odom`` and nothing else (no return elsewhere)."""
    pose = np.array(pose, float)
    wm.begin_tick(t)
    wm.update_odometry(*pose)
    f = wall_features(walls_odom, pose)
    ang = np.linspace(-2.0, 2.0, 1000)
    f.points.no_return = np.zeros(len(f.points), bool)
    if not len(f.points):                                        # nothing seen at all: every beam a no-return
        f.points.ranges, f.points.angles = np.zeros(1000), ang
        f.points.xy, f.points.valid = np.full((1000, 2), np.nan), np.zeros(1000, bool)
        f.points.no_return = np.ones(1000, bool)
    wm.update_scan(f, 1000)


def test_out_of_the_corridor_by_what_it_sees_is_finished_and_stops():
    """No distance decides: walls on both sides first, then nothing beside or ahead for out_hold_s."""
    wm = WorldModel(cfg=CFG.worldmodel)
    confirmed_exit(wm)
    p = planner(wm)
    p.plan()
    side_walls = [((2.0, 0.5), (7.5, 0.5)), ((2.0, 1.5), (7.5, 1.5))]
    t = 0.0
    for x in np.arange(2.5, 7.6, 0.25):                            # down the corridor, walls on both sides
        in_the_open(wm, side_walls, t, (x, 1.0, 0.0))
        p.plan()
        t += 0.05
        assert p.state == "Traverse_Corridor"
    in_the_open(wm, [((2.0, 0.5), (7.5, 0.5)), ((2.0, 1.5), (7.5, 1.5))], t, (7.9, 1.0, 0.0))
    p.plan()
    assert p.state == "Traverse_Corridor"                          # the walls' ends still beside it
    t0 = t
    while t < t0 + CFG.escape.out_hold_s + 0.2:
        t += 0.05
        in_the_open(wm, [], t, (8.5, 1.0, 0.0))
        p.plan()
        if p.state == "Finished":
            break
    assert p.state == "Finished" and p.out.drive.state is DriveState.STOP
    assert t >= t0 + CFG.escape.out_hold_s


def test_open_space_before_any_corridor_wall_was_seen_is_not_the_end():
    """From a wide room the robot crossed a 'gap' into open space without ever having walls on both sides:
    that was no corridor, and open space alone ends nothing."""
    wm = WorldModel(cfg=CFG.worldmodel)
    confirmed_exit(wm)
    p = planner(wm)
    p.plan()
    wm.pose = np.array([2.0, 1.0, 0.0])
    for k in range(40):
        in_the_open(wm, [], 0.05 * k, (2.5 + 0.05 * k, 1.0, 0.0))
        p.plan()
    assert p.state == "Traverse_Corridor" and p.out.drive.state is DriveState.DRIVE


def test_graph_machine_builds_from_the_same_declaration():
    pytest.importorskip("pygraphviz")
    m = build_machine(EscapePlanning(WorldModel(), CFG.escape, CFG.worldmodel), graph=True)
    assert set(m.states) == set(STATES)


def drive_tick(p: EscapePlanning, xy, t: float, f=None) -> None:
    """One tick at ``xy`` heading +x (odometry frame) with the scan ``f`` (default: no gap seen), then plan."""
    p.wm.pose = np.array([xy[0], xy[1], 0.0])
    scan(p.wm, features() if f is None else f, t)
    p.plan()


@pytest.mark.parametrize("other_exit", [False, True], ids=["no exit left", "another exit confirmed"])
def test_in_the_corridor_the_exits_track_is_dropped_the_robot_keeps_driving_down_the_corridor(other_exit):
    """At the mouth the posts are still in view but show no gap: the world model drops the exit after its
    misses. The robot keeps driving down the corridor of the exit it chose (this was an error: no exit),
    and, with no distance to stop at, never stops inside it."""
    wm = WorldModel(cfg=CFG.worldmodel)
    c = confirmed_exit(wm)
    c.hits += 1
    if other_exit:                                   # behind the robot: never in view, never dropped
        wm.candidates.append(ExitCandidate(7, np.array([-3.0, 2.5]), np.array([-3.0, 3.5]), np.array([-1.0, 0.0]),
                                           hits=CFG.worldmodel.confirm_hits, confirmed=True))
    p = planner(wm)
    p.plan()
    assert p.state == "Go_To_Exit"
    mouth = (c.midpoint[0] - 0.15, c.midpoint[1])     # past the entry point, the posts beside it at +-1.3 rad
    t = 0.0
    for _ in range(CFG.worldmodel.drop_misses):
        drive_tick(p, mouth, t)
        t += 0.05
        assert p.state == "Traverse_Corridor"
    assert all(k.ident != c.ident for k in wm.candidates)                  # the world model dropped it
    assert (wm.exit() is None) != other_exit
    for x in np.linspace(mouth[0], mouth[0] + 12.0, 40):
        drive_tick(p, (x, mouth[1]), t)
        t += 0.05
        assert p.state == "Traverse_Corridor" and p.out.drive.centre
        assert np.allclose(p.out.drive.target, ahead(wm, c.inward))


def two_exits(wm: WorldModel) -> tuple[ExitCandidate, ExitCandidate]:
    """A (ahead, 1 m gap at x = 2, chosen first: more sightings) and B (in the wall y = -2, 3 m away)."""
    h = CFG.worldmodel.confirm_hits
    a = ExitCandidate(0, np.array([2.0, 0.5]), np.array([2.0, 1.5]), np.array([1.0, 0.0]), hits=h + 1, confirmed=True)
    b = ExitCandidate(1, np.array([-0.5, -2.0]), np.array([-1.5, -2.0]), np.array([0.0, -1.0]), hits=h,
                      confirmed=True)
    wm.candidates = [a, b]
    return a, b


def test_two_exits_the_second_gains_more_sightings_the_target_and_the_corridor_stay_the_first():
    """B overtook A in sightings while the robot drove to A: reaching B's entry point started the corridor
    aimed at A, 3.5 m away. Now every condition about the exit being driven to uses the chosen one (A)."""
    wm = WorldModel(cfg=CFG.worldmodel)
    a, b = two_exits(wm)
    p = planner(wm)
    p.plan()
    assert p.state == "Go_To_Exit" and np.allclose(p.out.drive.target, entry_point(a, CFG.escape))
    b.hits += 10
    assert wm.exit() is b
    wm.pose = np.array([*entry_point(b, CFG.escape), 0.0])               # at B's entry point
    p.plan()
    assert np.linalg.norm(entry_point(a, CFG.escape) - wm.pose[:2]) > 3.0
    assert p.state == "Go_To_Exit" and np.allclose(p.out.drive.target, entry_point(a, CFG.escape))
    wm.pose = np.array([*entry_point(a, CFG.escape), 0.0])
    p.plan()
    assert p.state == "Traverse_Corridor" and np.allclose(p.out.drive.target, ahead(wm, a.inward))


def test_the_chosen_exit_is_dropped_while_still_in_the_room_back_to_scan():
    """In the room the chosen gap is in view; the world model dropping it means it was not there: Scan, even
    though another exit is confirmed meanwhile (it used to drive on to that one without choosing it)."""
    exit_b = ((2.0, -1.5), (2.0, -0.5))
    wm = WorldModel(cfg=CFG.worldmodel)
    p = planner(wm)
    t = 0.0
    drive_tick(p, (0.0, 0.0), t, features([EXIT_AHEAD_LEFT]))            # A first seen one scan before B
    for _ in range(CFG.worldmodel.confirm_hits - 1):
        t += 0.05
        drive_tick(p, (0.0, 0.0), t, features([EXIT_AHEAD_LEFT, exit_b]))
    assert p.state == "Go_To_Exit"
    a = next(c for c in wm.candidates if c.ident == p.exit_id)
    assert np.allclose(a.midpoint, [2.0, 1.0])
    states = []
    for _ in range(CFG.worldmodel.drop_misses):                           # A in view, no longer seen; B seen
        t += 0.05
        drive_tick(p, (0.0, 0.0), t, features([exit_b]))
        states.append(p.state)
    assert wm.exit() is not None and np.allclose(wm.exit().midpoint, [2.0, -1.0])
    assert all(c.ident != a.ident for c in wm.candidates)
    assert states[:-1] == ["Go_To_Exit"] * (CFG.worldmodel.drop_misses - 1) and states[-1] == "Scan"
