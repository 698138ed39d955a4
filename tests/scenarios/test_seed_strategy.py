"""Scenarios for the 2018 seed's wall follower (``--strategy seed``), as its text describes it."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scenes import laser_from

import trees
from fsm import seed as seed_fsm
from pico_bt.config import ControllerConfig
from pico_bt.robot.io import LaserData
from trees import seed as seed_tree


def scan(segments: list[tuple[float, float, float, float]], pose=(0.0, 0.0, 0.0)) -> LaserData:
    """The PICO scan of ``segments`` (world frame) from ``pose``, noise-free; misses read 0.0 as in 2018."""
    return laser_from(np.asarray(segments, float).reshape(-1, 4), pose)


RIGHT_WALL = (-2.0, -0.23, 2.0, -0.23)   # 0.23 m to the right: inside MIN_DISTANCE_WALL (0.25)
FRONT_WALL = (0.23, -2.0, 0.23, 2.0)     # 0.23 m ahead
LEFT_WALL = (-2.0, 0.23, 2.0, 0.23)
FAR_RIGHT_WALL = (-2.0, -0.6, 2.0, -0.6)  # seen, but outside MIN_DISTANCE_WALL


def controller():
    return seed_tree.build_controller(ControllerConfig())


def tick(ctrl, segments, pose=(0.0, 0.0, 0.0)):
    return ctrl.tick(scan(segments, pose), None, 0.0)


def test_wall_on_the_right_only_drives_forward():
    ctrl = controller()
    cmd = tick(ctrl, [RIGHT_WALL])
    assert ctrl.world_model.state == "Follow_Wall"
    assert cmd.vx == pytest.approx(ControllerConfig().seed.forward_speed_m_s) and cmd.va == 0.0


def test_wall_right_and_front_rotates_counter_clockwise():
    # a fresh robot facing a corner: an obstacle, so it aligns (counter-clockwise)
    ctrl = controller()
    cmd = tick(ctrl, [RIGHT_WALL, FRONT_WALL])
    assert (ctrl.world_model.left, ctrl.world_model.front, ctrl.world_model.right) == (False, True, True)
    assert ctrl.world_model.state == "Align_To_Wall"
    assert cmd.va == pytest.approx(ControllerConfig().seed.rotate_speed_rad_s) and cmd.vx == 0.0
    # a robot that was following the wall: a corner, also counter-clockwise
    ctrl = controller()
    tick(ctrl, [RIGHT_WALL])
    cmd = tick(ctrl, [RIGHT_WALL, FRONT_WALL])
    assert ctrl.world_model.state == "Turn_At_Corner"
    assert cmd.va > 0.0 and cmd.vx == 0.0


def test_nothing_drives_forward_at_first_and_clockwise_once_a_wall_was_followed():
    ctrl = controller()
    cmd = tick(ctrl, [FAR_RIGHT_WALL])
    assert ctrl.world_model.state == "Find_Wall" and cmd.vx > 0.0 and cmd.va == 0.0
    tick(ctrl, [RIGHT_WALL])
    cmd = tick(ctrl, [FAR_RIGHT_WALL])  # the wall is lost (a door on the right)
    assert ctrl.world_model.state == "Find_Lost_Wall"
    assert cmd.va == pytest.approx(-ControllerConfig().seed.rotate_speed_rad_s) and cmd.vx == 0.0
    cmd = tick(ctrl, [RIGHT_WALL])      # found again: follow it
    assert ctrl.world_model.state == "Follow_Wall" and cmd.vx > 0.0


def test_self_hits_under_robot_size_are_ignored():
    msg = scan([FAR_RIGHT_WALL])
    angles = msg.angles()
    msg.ranges[(angles < -1.5) | (angles > 1.5)] = 0.12   # PICO seeing its own body at the sides
    msg.ranges[np.abs(angles) < 0.05] = 0.19
    ctrl = controller()
    cmd = ctrl.tick(msg, None, 0.0)
    assert (ctrl.world_model.left, ctrl.world_model.front, ctrl.world_model.right) == (False, False, False)
    assert cmd.vx > 0.0
    # a wall just outside ROBOT_SIZE behind the self-hits is still seen
    msg = scan([RIGHT_WALL])
    msg.ranges[msg.angles() < -1.5] = 0.12
    ctrl = controller()
    ctrl.tick(msg, None, 0.0)
    assert ctrl.world_model.right and ctrl.world_model.state == "Follow_Wall"


def test_ranges_outside_the_sensor_limits_are_no_reading():
    msg = scan([RIGHT_WALL])
    right = msg.angles() < -math.pi / 6
    msg.ranges[right] = np.where(np.arange(right.sum()) % 2 == 0, 0.0, np.nan)  # no returns, faults
    msg.ranges[~right] = 11.0                                                 # beyond range_max
    flags = seed_tree.sector_flags(msg.ranges, msg.angles(), msg.range_min, msg.range_max, ControllerConfig().seed)
    assert flags == (False, False, False)
    msg.range_min = 0.3  # a reading under range_min is no reading either, even if it is a wall
    assert seed_tree.sector_flags(scan([RIGHT_WALL]).ranges, msg.angles(), msg.range_min, msg.range_max,
                                  ControllerConfig().seed)[2] is False


def test_beam_angles_come_from_the_message():
    # three beams at -1.5, 0, +1.5 rad: a near reading on the first is on the right
    msg = LaserData(range_min=0.01, range_max=10.0, angle_min=-1.5, angle_max=1.5, angle_increment=1.5,
                    timestamp=0.0, ranges=np.array([0.22, 3.0, 3.0], np.float32))
    cfg = ControllerConfig().seed
    assert seed_tree.sector_flags(msg.ranges, msg.angles(), msg.range_min, msg.range_max, cfg) == (False, False, True)
    msg.angle_min, msg.angle_increment = 1.1, 0.1   # same ranges, now all on the left
    assert seed_tree.sector_flags(msg.ranges, msg.angles(), msg.range_min, msg.range_max, cfg) == (True, False, False)


def test_a_beam_on_a_sector_bound_belongs_to_the_front_only():
    cfg = ControllerConfig().seed
    bounds = np.array([cfg.right_sector_rad[1], cfg.left_sector_rad[0]])
    masks = seed_tree.sector_masks(bounds, cfg)
    assert masks.tolist() == [[False, False], [True, True], [False, False]]


def test_corridor_with_both_walls_keeps_following():
    ctrl = controller()
    tick(ctrl, [RIGHT_WALL])
    cmd = tick(ctrl, [RIGHT_WALL, LEFT_WALL])   # a Wall (right, no front): keep driving
    assert ctrl.world_model.state == "Follow_Wall" and cmd.vx > 0.0


def test_obstacle_ahead_without_a_right_wall_realigns_counter_clockwise():
    ctrl = controller()
    tick(ctrl, [RIGHT_WALL])
    cmd = tick(ctrl, [FRONT_WALL, (-2.0, 0.6, 2.0, 0.6)])
    assert ctrl.world_model.state == "Align_To_Wall" and cmd.va > 0.0


def test_no_new_scan_repeats_the_last_drive_state():
    ctrl = controller()
    tick(ctrl, [RIGHT_WALL])
    tick(ctrl, [RIGHT_WALL, FRONT_WALL])
    cmd = ctrl.tick(None, None, 0.05)
    assert ctrl.world_model.state == "Turn_At_Corner" and cmd.va > 0.0


@pytest.mark.slow
def test_following_a_wall_into_a_corner_turns_onto_the_next_wall():
    """Closed loop with ideal kinematics: right wall along y = -0.22, end wall at x = 1.5.

    The robot follows the first wall, turns counter-clockwise at the corner
    and ends up following the end wall northwards (heading about +pi/2).
    """
    walls = [(-1.0, -0.22, 1.5, -0.22), (1.5, -0.22, 1.5, 5.0)]
    cfg = ControllerConfig()
    ctrl = seed_tree.build_controller(cfg)
    dt = 1.0 / cfg.seed.rate_hz
    x, y, a = 0.0, 0.0, 0.0
    visited = []
    for _ in range(800):                         # 40 s at FREQ: FORWARD_SPEED is slow
        cmd = ctrl.tick(scan(walls, (x, y, a)), None, 0.0)
        x += cmd.vx * math.cos(a) * dt
        y += cmd.vx * math.sin(a) * dt
        a += cmd.va * dt
        visited.append(ctrl.world_model.state)
    assert "Turn_At_Corner" in visited
    assert visited[-1] == "Follow_Wall"
    assert y > 1.0 and x < 1.5 - 0.1            # moved up along the end wall, on its near side
    assert abs(math.remainder(a - math.pi / 2, 2 * math.pi)) < 0.5


def test_machine_declaration_is_consistent():
    assert seed_fsm.INITIAL in seed_fsm.STATES
    assert set(seed_fsm.DRIVE) == set(seed_fsm.STATES)
    model = seed_fsm.WallFlags()
    for t in seed_fsm.TRANSITIONS:
        assert t["source"] in seed_fsm.STATES and t["dest"] in seed_fsm.STATES
        for cond in t.get("conditions", []) + t.get("unless", []):
            assert callable(getattr(model, cond))


@pytest.mark.parametrize("flags, meaning", [
    ((False, False, False), {"is_nothing"}),
    ((True, False, False), {"is_obstacle"}),
    ((False, False, True), {"is_obstacle", "is_wall", "is_only_wall"}),
    ((True, False, True), {"is_obstacle", "is_wall"}),
    ((False, True, True), {"is_obstacle", "is_corner"}),
])
def test_monitoring_meanings(flags, meaning):
    model = seed_fsm.WallFlags(*flags)
    names = {"is_nothing", "is_obstacle", "is_wall", "is_corner", "is_only_wall"}
    assert {n for n in names if getattr(model, n)()} == meaning


def test_the_registry_builds_the_seed_and_its_config_applies():
    cfg = ControllerConfig()
    cfg = replace(cfg, seed=replace(cfg.seed, forward_speed_m_s=0.1))
    ctrl = trees.build_controller("escape-room", "seed", cfg)
    assert ctrl.tick(scan([RIGHT_WALL]), None, 0.0).vx == pytest.approx(0.1)
    assert ctrl.beliefs().state == "Follow_Wall"


def hallway_room(width_m: float):
    """The built-in 2018-like room (a crooked 4 x 5 m room) with its hallway ``width_m`` wide."""
    from sim.generate import build_escape_room
    from sim.world import Pose
    corners = np.array([[0.0, 0.0], [4.02, 0.07], [3.95, 5.06], [-0.06, 4.98]])
    return build_escape_room(corners, 2, 1.2, width_m, (0.0, 0.0), 3.5, 5.8, Pose(1.3, 1.5, -2.5),
                             name=f"2018 room, {width_m} m hallway")


def run_seed(world, seed: int):
    """The seed strategy in the simulator; the report and how deep the robot got into the hallway, and where it
    ended (metres past the hallway's mouth along its axis, ground truth)."""
    from pico_bt.robot.loop import LoopStats, run_loop
    from pico_cli.configs import load_configs
    from sim.simulator import Simulator
    configs = load_configs(None)
    ctl = trees.build_controller("escape-room", "seed", configs.controller)
    sim = Simulator(world, configs.sim, seed=seed, task="escape-room", start=world.start)
    run_loop(sim, ctl, ctl.rate_hz, None, LoopStats())
    a, a2, b2, b = {r.name: np.asarray(r.polygon) for r in world.rooms}["corridor"]
    axis = (a2 + b2 - a - b) / np.linalg.norm(a2 + b2 - a - b)
    depth = (sim.path[:, :2] - (a + b) / 2) @ axis
    return sim.report_fields(), float(depth.max()), float(depth[-1])


@pytest.mark.slow
def test_the_seed_reaches_a_wide_hallway_without_touching_a_wall_and_follows_it_to_the_finish():
    """As in the group's simulator and test hallway: slowly, but there."""
    report, deepest, _ = run_seed(hallway_room(1.0), seed=0)
    assert report["outcome"] == "finished" and report["bumps"] == 0, report
    assert report["sim_time_s"] > 100.0                               # slowly: FORWARD_SPEED is 0.1 m/s


@pytest.mark.slow
def test_in_a_half_metre_hallway_the_seed_takes_the_far_wall_for_a_corner_and_follows_it_back_into_the_room():
    """The 2018 failure: in a hallway as narrow as the rules allow (the width MIN_DISTANCE_WALL was chosen
    for) the far wall lies within MIN_DISTANCE_WALL; losing its own wall there, the robot aligns to the far
    one and follows it back out of the hallway. (This is the run of docs/seed-escape-run.png; with most other
    noise seeds this robot does not get into so narrow a hallway at all, but pirouettes at its mouth.)"""
    report, deepest, last = run_seed(hallway_room(0.5), seed=1)
    assert report["bumps"] == 0 and report["outcome"] != "finished", report
    assert deepest > 0.5 and last < -0.5, (deepest, last)             # into the hallway, then back in the room
