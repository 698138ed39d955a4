"""Follow_Wall: the escape machine's fallback, on fitted wall segments and in one closed-loop run.

Walls are given in the odometry frame and seen from a pose that is not the
origin, so every scenario also checks the frames.
"""
from __future__ import annotations

import numpy as np

from fsm.escape import EscapePlanner, build_machine, entry_point
from pico_bt.config import ControllerConfig
from pico_bt.perception.types import Features, Gaps, Nodes, ScanPoints, Segments
from pico_bt.worldmodel import DriveState, ExitCandidate, WorldModel, odom_to_robot, robot_to_odom
from pico_bt.wallfollow import follow_wall_setpoint, ray_hits, segment_distances, wall_lines

CFG = ControllerConfig()
ESC = CFG.escape
D, L = ESC.follow_distance_m, ESC.follow_lookahead_m
POSE = np.array([1.0, 2.0, 0.7])          # where the robot stands in the odometry frame


def along_robot(xy_robot) -> np.ndarray:
    """Robot-frame points (relative to POSE) in the odometry frame."""
    return robot_to_odom(np.asarray(xy_robot, float), POSE)


def wall_features(walls_odom: list, pose: np.ndarray, spacing_m: float = 0.05) -> Features:
    """Features of a scan from ``pose`` seeing the walls ``((x0, y0), (x1, y1))`` (odometry frame):
    TLS segments exactly on the walls and points sampled along them, in the robot frame."""
    w = np.asarray(walls_odom, float).reshape(-1, 2, 2)
    p0, p1 = odom_to_robot(w[:, 0], pose), odom_to_robot(w[:, 1], pose)
    n, c = wall_lines(p0, p1)
    pts = np.vstack([np.zeros((0, 2))] + [np.linspace(a, b, max(2, int(np.linalg.norm(b - a) / spacing_m)))
                                          for a, b in zip(p0, p1)])
    sp = ScanPoints(ranges=np.hypot(pts[:, 0], pts[:, 1]), angles=np.arctan2(pts[:, 1], pts[:, 0]),
                    xy=pts, valid=np.ones(len(pts), bool))
    k = len(p0)
    seg = Segments(p0=p0, p1=p1, normal=n, offset=c, i0=np.zeros(k, int), i1=np.full(k, 10), rms=np.zeros(k))
    return Features(points=sp, segments=seg, nodes=Nodes.empty(), gaps=Gaps.empty())


def follower(walls_odom: list, pose: np.ndarray = POSE, cfg: ControllerConfig = CFG) -> EscapePlanner:
    """A planner in Follow_Wall at ``pose`` with one scan of ``walls_odom``."""
    wm = WorldModel(cfg=cfg.worldmodel)
    wm.begin_tick(0.0)
    wm.update_odometry(*pose)
    wm.update_scan(wall_features(walls_odom, pose), 1000)
    p = EscapePlanner(wm, cfg.escape, cfg.worldmodel)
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
    assert p.state == "Follow_Wall" and p.follow.case == "along" and p.wm.drive.state is DriveState.DRIVE
    assert np.allclose(p.wm.to_robot(p.wm.drive.target), [L, -0.8 + D], atol=1e-9)   # corrected sideways


def test_following_the_right_wall_with_a_wall_ahead_the_set_point_turns_left_along_the_next_wall():
    right = along_robot([(-3.0, -0.5), (1.0, -0.5)])
    ahead = along_robot([(1.0, -0.5), (1.0, 3.0)])                      # 1.0 m ahead: an inward corner
    p = follower([right, ahead])
    p.plan()
    target = p.wm.to_robot(p.wm.drive.target)
    assert p.follow.case == "inward corner"
    assert np.allclose(target, [1.0 - D, L], atol=1e-9)                 # left, at the set distance from it
    assert np.allclose(p.follow.direction, [0.0, 1.0])


def test_a_wall_beyond_the_corner_distance_is_not_a_corner():
    """The seed's failure: a far wall seen ahead is not a corner until it is near on the path."""
    far = ESC.follow_corner_m + 1.0
    p = follower([along_robot([(-3.0, -0.5), (far, -0.5)]), along_robot([(far, -0.5), (far, 3.0)])])
    p.plan()
    assert p.follow.case == "along" and np.allclose(p.wm.to_robot(p.wm.drive.target), [L, 0.0], atol=1e-9)


def test_past_the_end_of_the_right_wall_it_goes_around_the_end_at_the_set_distance():
    end = np.array([-0.3, -D])                                           # the wall ended just behind
    p = follower([along_robot([(-4.0, -D), tuple(end)])])
    p.plan()
    target = p.wm.to_robot(p.wm.drive.target)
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


def test_left_side_follows_with_the_wall_on_the_left():
    cfg = ControllerConfig()
    cfg.escape.follow_side = "left"
    out = follow_wall_setpoint(np.array([[-3.0, 0.8]]), np.array([[3.0, 0.8]]), cfg.escape)
    assert np.allclose(out.direction, [1.0, 0.0]) and np.allclose(out.target, [L, 0.8 - D])


def test_no_wall_in_view_rotates_in_place_to_look():
    p = follower([along_robot([(2.0, 2.0), (2.1, 2.0)])])               # too short to be a wall
    p.plan()
    assert p.follow.case == "no wall" and p.wm.drive.state is DriveState.ROTATE
    assert p.wm.drive.rotate_rad_s != 0.0


def test_following_an_exit_is_confirmed_goes_to_the_exit():
    p = follower([along_robot([(-3.0, -0.5), (4.0, -0.5)])])
    p.plan()
    assert p.state == "Follow_Wall"
    c = ExitCandidate(3, along_robot((2.0, -0.5)), along_robot((3.0, -0.5)), along_robot((0.0, -1.0)) - POSE[:2],
                      hits=CFG.worldmodel.confirm_hits, confirmed=True)
    p.wm.candidates = [c]
    p.plan()
    assert p.state == "Go_To_Exit" and np.allclose(p.wm.drive.target, entry_point(c, ESC))


def test_following_past_its_budget_scans_again_then_follows_on():
    p = follower([along_robot([(-3.0, -0.5), (4.0, -0.5)])])
    p.empty_scans = ESC.follow_after_scans
    p.plan()
    p.wm.begin_tick(ESC.follow_budget_s + 0.1)
    p.plan()
    assert p.state == "Scan" and p.wm.drive.state is DriveState.ROTATE
    p.wm.update_odometry(POSE[0], POSE[1], POSE[2] + 2.0)
    p.wm.update_odometry(POSE[0], POSE[1], POSE[2] + 4.0 + 0.1)          # a full scan, nothing found
    p.plan()
    assert p.state == "Follow_Wall"


def test_driving_the_distance_budget_scans_again():
    p = follower([along_robot([(-3.0, -0.5), (40.0, -0.5)])])
    p.plan()
    for k in range(1, 5):                                               # 4/3 of the budget
        p.wm.update_odometry(*(POSE + [k * ESC.follow_budget_m / 3, 0.0, 0.0]))
        p.plan()
    assert p.state == "Scan"


# --------------------------------------------------------------------------- closed loop
def test_in_a_large_room_the_exit_out_of_range_is_found_by_following_the_wall(monkeypatch):
    """16 m x 12 m, the exit near a far corner: out of laser range (10 m) from the start and from
    the first vantage point, so only Follow_Wall finds it. Noise and drift on, as by default."""
    from pico_cli import run as run_module
    from pico_cli.configs import load_configs
    from sim.generate import build_escape_room
    from sim.world import Pose

    states: list[str] = []
    build = run_module.trees.build_controller

    def recording(*args, **kwargs):
        ctl = build(*args, **kwargs)
        tick = ctl.tick

        def tick_and_record(*a, **k):
            cmd = tick(*a, **k)
            if not states or states[-1] != ctl.world_model.planning_state:
                states.append(ctl.world_model.planning_state)
            return cmd
        ctl.tick = tick_and_record
        return ctl

    monkeypatch.setattr(run_module.trees, "build_controller", recording)
    corners = np.array([[0.0, 0.0], [16.0, 0.0], [16.0, 12.0], [0.0, 12.0]])
    world = build_escape_room(corners, exit_wall=1, exit_centre_m=10.5, width_m=1.0, skew_rad=(0.0, 0.0),
                              finish_depth_m=3.5, corridor_length_m=5.0, start=Pose(2.0, 2.0, 0.0),
                              name="large-room")
    report = run_module.run_task(run_module.RunRequest(task="escape-room", configs=load_configs(None), world=world,
                                                       seed=1, out_dir=None))
    assert report["outcome"] == "finished" and report["bumps"] == 0, report
    assert states[:4] == ["Scan", "Go_To_Vantage_Point", "Scan", "Follow_Wall"], states
    assert states[-2:] == ["Go_To_Exit", "Traverse_Corridor"], states     # the run ends at the finish line
