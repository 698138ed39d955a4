"""Follow_Wall: the escape machine's fallback, on fitted wall segments and in one closed-loop run.

Walls are given in the odometry frame and seen from a pose that is not the
origin, so every scenario also checks the frames.
"""
from __future__ import annotations

import numpy as np
import pytest
from handmade import wall_features
from runs import PlanningStates, observed_run

from fsm.escape import EscapePlanning, build_machine, entry_point
from pico_bt.common.geometry import segment_distances
from pico_bt.config import ControllerConfig
from pico_bt.control.request import DriveState
from pico_bt.tasks.escape.wallfollow import follow_wall_setpoint, ray_hits, wall_lines
from pico_bt.worldmodel import ExitCandidate, WorldModel, robot_to_odom

CFG = ControllerConfig()
ESC = CFG.escape
D, L = ESC.follow_distance_m, ESC.follow_lookahead_m
POSE = np.array([1.0, 2.0, 0.7])          # where the robot stands in the odometry frame


def along_robot(xy_robot) -> np.ndarray:
    """Robot-frame points (relative to POSE) in the odometry frame."""
    return robot_to_odom(np.asarray(xy_robot, float), POSE)


def follower(walls_odom: list, pose: np.ndarray = POSE, cfg: ControllerConfig = CFG) -> EscapePlanning:
    """A planner in Follow_Wall at ``pose`` with one scan of ``walls_odom``."""
    wm = WorldModel(cfg=cfg.worldmodel)
    wm.begin_tick(0.0)
    wm.update_odometry(*pose)
    wm.update_scan(wall_features(walls_odom, pose), 1000)
    p = EscapePlanning(wm, cfg.escape, cfg.worldmodel)
    build_machine(p).set_state("Follow_Wall", model=p)
    p.on_enter_Follow_Wall()
    return p


# --------------------------------------------------------------------------- geometry
def test_wall_lines_point_away_from_the_robot_and_give_the_distance():
    n, c = wall_lines(np.array([[2.0, 3.0], [-1.0, -2.0]]), np.array([[2.0, -3.0], [1.0, -2.0]]))
    assert np.allclose(n, [[1.0, 0.0], [0.0, -1.0]]) and np.allclose(c, [2.0, 2.0])
    assert np.allclose(segment_distances(np.array([[1.0, 1.0]]), np.array([[3.0, 1.0]])), [np.hypot(1, 1)])
    hits = ray_hits(np.array([1.0, 0.0]), np.array([[2.0, -1.0], [3.0, 1.0], [1.0, -1.0]]),
                    np.array([[2.0, 1.0], [3.0, 2.0], [5.0, -1.0]]))
    assert hits[0] == 2.0 and np.isinf(hits[1]) and np.isinf(hits[2])     # crossed, beside, parallel


# --------------------------------------------------------------------------- scenarios
def test_following_the_right_wall_the_set_point_is_ahead_at_the_set_distance():
    p = follower([along_robot([(-3.0, -0.8), (4.0, -0.8)])])           # a wall 0.8 m to the right
    p.plan()
    assert p.state == "Follow_Wall" and p.follow.case == "along" and p.out.drive.state is DriveState.DRIVE
    assert np.allclose(p.wm.to_robot(p.out.drive.target), [L, -0.8 + D], atol=1e-9)   # corrected sideways


def test_following_the_right_wall_with_a_wall_ahead_the_set_point_turns_left_along_the_next_wall():
    right = along_robot([(-3.0, -0.5), (1.0, -0.5)])
    ahead = along_robot([(1.0, -0.5), (1.0, 3.0)])                      # 1.0 m ahead: an inward corner
    p = follower([right, ahead])
    p.plan()
    target = p.wm.to_robot(p.out.drive.target)
    assert p.follow.case == "inward corner"
    assert np.allclose(target, [1.0 - D, L], atol=1e-9)                 # left, at the set distance from it
    assert np.allclose(p.follow.direction, [0.0, 1.0])


def test_a_wall_beyond_the_corner_distance_is_not_a_corner():
    """The seed's failure: a far wall seen ahead is not a corner until it is near on the path."""
    far = ESC.follow_corner_m + 1.0
    p = follower([along_robot([(-3.0, -0.5), (far, -0.5)]), along_robot([(far, -0.5), (far, 3.0)])])
    p.plan()
    assert p.follow.case == "along" and np.allclose(p.wm.to_robot(p.out.drive.target), [L, 0.0], atol=1e-9)


def test_past_the_end_of_the_right_wall_it_goes_around_the_end_at_the_set_distance():
    end = np.array([-0.3, -D])                                           # the wall ended just behind
    p = follower([along_robot([(-4.0, -D), tuple(end)])])
    p.plan()
    target = p.wm.to_robot(p.out.drive.target)
    assert p.follow.case == "outward corner"
    assert np.isclose(np.linalg.norm(target - end), D)                   # on the circle about the end
    assert target[1] < -0.05 and target[0] > end[0]                      # ahead and turning right, round it


def test_between_two_walls_it_keeps_to_the_followed_wall_and_never_turns_back():
    """In a corridor the left wall is nearer, but taking it would reverse the direction."""
    walls = np.array([[(-3.0, -0.65), (3.0, -0.65)], [(3.0, 0.35), (-3.0, 0.35)]])
    onward = follow_wall_setpoint(walls[:, 0], walls[:, 1], ESC, previous_direction=np.array([1.0, 0.0]))
    assert np.allclose(onward.direction, [1.0, 0.0]) and np.allclose(onward.target, [L, -0.65 + D])
    fresh = follow_wall_setpoint(walls[:, 0], walls[:, 1], ESC)
    assert np.allclose(fresh.direction, [-1.0, 0.0])                    # the nearest wall, unguided


def test_a_wall_ahead_that_stops_short_of_the_followed_one_leaves_a_passage_kept_to_its_middle():
    """An exit flush with the corner ahead: the wall across stops 0.6 m short of the followed one, so
    there is no corner: the follower runs on along its wall, halfway across the passage (0.3 m off)."""
    walls = np.array([[(-3.0, -0.5), (6.0, -0.5)], [(1.0, 0.1), (1.0, 3.0)]])   # the gap: y in (-0.5, 0.1)
    plan = follow_wall_setpoint(walls[:, 0], walls[:, 1], ESC, previous_direction=np.array([1.0, 0.0]))
    assert plan.case == "along" and np.allclose(plan.direction, [1.0, 0.0])
    assert plan.distance_m == pytest.approx(0.3) and np.allclose(plan.target, [L, -0.5 + 0.3])


def test_a_wall_ahead_that_meets_the_followed_one_is_a_corner_even_if_its_fit_stops_short():
    walls = np.array([[(-3.0, -0.5), (0.9, -0.5)], [(1.0, -0.3), (1.0, 3.0)]])   # 0.2 m short: no way through
    plan = follow_wall_setpoint(walls[:, 0], walls[:, 1], ESC, previous_direction=np.array([1.0, 0.0]))
    assert plan.case == "inward corner" and np.allclose(plan.direction, [0.0, 1.0])


def test_between_corridor_walls_closer_than_twice_the_set_distance_it_keeps_to_the_middle():
    walls = np.array([[(-3.0, -0.3), (5.0, -0.3)], [(5.0, 0.4), (-3.0, 0.4)]])   # 0.7 m apart
    plan = follow_wall_setpoint(walls[:, 0], walls[:, 1], ESC, previous_direction=np.array([1.0, 0.0]))
    assert plan.case == "along" and plan.distance_m == pytest.approx(0.35)
    assert np.allclose(plan.target, [L, 0.05])


def test_past_the_end_of_the_wall_a_narrow_exit_beyond_it_is_entered_through_its_middle():
    """The followed wall ends at the exit's post (0, -0.3); the wall across the exit, 0.6 m further on
    along the followed wall's line, is the exit's far side, not a corner: round the post 0.3 m off it."""
    end = np.array([0.0, -0.3])
    walls = np.array([[(-4.0, -0.3), tuple(end)], [(0.0, -0.3), (0.0, -4.0)],      # the wall, the corridor's
                      [(-3.0, 0.3), (0.6, 0.3)], [(0.6, 0.3), (0.6, -4.0)]])      # ... and the far side
    plan = follow_wall_setpoint(walls[:, 0], walls[:, 1], ESC, previous_direction=np.array([1.0, 0.0]))
    assert plan.case == "outward corner" and plan.distance_m == pytest.approx(0.3, abs=1e-6)
    assert np.isclose(np.linalg.norm(plan.target - end), 0.3)


def test_a_wall_across_the_line_beyond_the_end_of_the_followed_one_is_no_corner():
    """An exit flush with the corner behind the followed wall's end: the room's far wall crosses the
    followed wall's line 1 m past its end; the follower goes round the end into the exit."""
    walls = np.array([[(-3.0, -0.5), (0.3, -0.5)], [(1.3, -3.0), (1.3, 3.0)]])
    plan = follow_wall_setpoint(walls[:, 0], walls[:, 1], ESC, previous_direction=np.array([1.0, 0.0]))
    assert plan.case == "outward corner" and plan.distance_m == pytest.approx(D)


def test_left_side_follows_with_the_wall_on_the_left():
    cfg = ControllerConfig()
    cfg.escape.follow_side = "left"
    out = follow_wall_setpoint(np.array([[-3.0, 0.8]]), np.array([[3.0, 0.8]]), cfg.escape)
    assert np.allclose(out.direction, [1.0, 0.0]) and np.allclose(out.target, [L, 0.8 - D])


def test_no_wall_in_view_rotates_in_place_to_look():
    p = follower([along_robot([(2.0, 2.0), (2.1, 2.0)])])               # too short to be a wall
    p.plan()
    assert p.follow.case == "no wall" and p.out.drive.state is DriveState.ROTATE
    assert p.out.drive.rotate_rad_s != 0.0


def test_following_an_exit_is_confirmed_goes_to_the_exit():
    p = follower([along_robot([(-3.0, -0.5), (4.0, -0.5)])])
    p.plan()
    assert p.state == "Follow_Wall"
    c = ExitCandidate(3, along_robot((2.0, -0.5)), along_robot((3.0, -0.5)), along_robot((0.0, -1.0)) - POSE[:2],
                      hits=CFG.worldmodel.confirm_hits, confirmed=True)
    p.wm.candidates = [c]
    p.plan()
    assert p.state == "Go_To_Exit" and np.allclose(p.out.drive.target, entry_point(c, ESC))


def test_following_past_its_budget_scans_again_then_follows_on():
    p = follower([along_robot([(-3.0, -0.5), (4.0, -0.5)])])
    p.empty_scans = ESC.follow_after_scans
    p.plan()
    p.wm.begin_tick(ESC.follow_budget_s + 0.1)
    p.plan()
    assert p.state == "Scan" and p.out.drive.state is DriveState.ROTATE
    t = p.wm.now_s                                                      # turning at PICO's 1.2 rad/s
    p.wm.update_odometry(POSE[0], POSE[1], POSE[2] + 2.0, t + 2.0 / 1.2)
    p.wm.update_odometry(POSE[0], POSE[1], POSE[2] + 4.0 + 0.1, t + 4.1 / 1.2)   # a full scan, nothing found
    p.plan()
    assert p.state == "Follow_Wall"


def test_driving_the_distance_budget_scans_again():
    p = follower([along_robot([(-3.0, -0.5), (40.0, -0.5)])])
    p.plan()
    for k in range(1, 5):                                               # 4/3 of the budget
        d = k * ESC.follow_budget_m / 3
        p.wm.update_odometry(*(POSE + [d, 0.0, 0.0]), d / 0.5)          # driving at PICO's 0.5 m/s
        p.plan()
    assert p.state == "Scan"


# --------------------------------------------------------------------------- closed loop
@pytest.mark.slow
def test_in_a_large_room_the_exit_out_of_range_is_found_by_following_the_wall(configs):
    """16 m x 12 m, the exit near a far corner: out of laser range (10 m) from the start and from
    the first vantage point, so only Follow_Wall finds it. Noise and drift on, as by default."""
    from sim.generate import build_escape_room
    from sim.world import Pose

    corners = np.array([[0.0, 0.0], [16.0, 0.0], [16.0, 12.0], [0.0, 12.0]])
    world = build_escape_room(corners, exit_wall=1, exit_centre_m=10.5, width_m=1.0, skew_rad=(0.0, 0.0),
                              finish_depth_m=3.5, corridor_length_m=5.0, start=Pose(2.0, 2.0, 0.0),
                              name="large-room")
    seen = PlanningStates()
    report = observed_run("escape-room", world, configs, seed=1, observers=[seen])
    states = seen.states
    assert report["outcome"] == "finished" and report["bumps"] == 0, report
    assert states[:4] == ["Scan", "Go_To_Vantage_Point", "Scan", "Follow_Wall"], states
    assert states[-2:] == ["Go_To_Exit", "Traverse_Corridor"], states     # the run ends at the finish line


@pytest.mark.slow
@pytest.mark.parametrize("exit_centre_m, width", [(2.0, 0.8), (0.25, 0.5), (4.0 - 0.75, 1.5)],
                         ids=["mid-wall", "flush with the first corner", "flush with the second corner"])
def test_with_the_exit_never_confirmed_following_the_perimeter_turns_into_the_exit_and_escapes(exit_centre_m, width,
                                                                                             configs):
    """The claim of fsm/escape.py's docstring, proven: gaps can never be confirmed here (confirm_hits is out
    of reach), so only Follow_Wall can find the way out. It follows the room's walls round inward corners,
    round the exit's post or past the wall that stops short of it, into the corridor and out."""
    from sim.generate import build_escape_room
    from sim.world import Pose

    corners = np.array([[0.0, 0.0], [5.0, 0.0], [5.0, 4.0], [0.0, 4.0]])
    world = build_escape_room(corners, exit_wall=1, exit_centre_m=exit_centre_m, width_m=width,
                              skew_rad=(0.0, 0.0), finish_depth_m=3.5, corridor_length_m=5.0,
                              start=Pose(2.0, 2.0, 2.5), name="never-confirmed")
    configs.controller.worldmodel.confirm_hits = 10 ** 6
    seen = PlanningStates()
    report = observed_run("escape-room", world, configs, seed=2, observers=[seen])
    states = seen.states
    assert report["outcome"] == "finished" and report["bumps"] == 0, (report, states)
    assert "Follow_Wall" in states and "Go_To_Exit" not in states, states
