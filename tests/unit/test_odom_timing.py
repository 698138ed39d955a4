"""The controller's side of timing: scans placed at the odometry pose of their own timestamp.

The odometry history interpolates (and, a little, extrapolates) poses; the
world model carries the pose back to a scan's time; with scan latency in the
simulator the controller places each scan where the odometry was when it was
taken, and escapes without a bump.
"""
from __future__ import annotations

import math

import numpy as np
import py_trees
import pytest
from handmade import wall_features
from py_trees.common import Status

from pico_bt.common.params import apply_overrides
from pico_bt.config import ControllerConfig
from pico_bt.control.request import MotionOrder
from pico_bt.controller import TreeController
from pico_bt.localisation.ekf import CornerLocaliser, motion_model
from pico_bt.robot.io import Command
from pico_bt.worldmodel import WorldModel
from pico_bt.worldmodel.config import WorldModelConfig
from pico_bt.worldmodel.odomhistory import OdometryHistory, PoseLog, pose_before
from pico_cli.configs import Configs, load_configs
from pico_cli.run import RunRequest, run_task
from sim.config import SimConfig
from sim.simulator import Simulator
from sim.world import Pose, World


def test_history_interpolates_between_samples_and_through_the_heading_wrap():
    h = OdometryHistory(keep_s=1.0, max_extrapolation_s=0.1)
    for k in range(4):                      # 0.3 m/s along x, turning 1 rad/s, heading unwrapped past pi
        t = k / 30.0
        h.add(t, 0.3 * t, 0.0, 3.1 + 1.0 * t)
    p = h.at(0.05)
    assert p[0] == pytest.approx(0.015) and p[1] == 0.0
    assert p[2] == pytest.approx(3.15 - 2 * math.pi)        # wrapped
    assert h.at(1.0 / 30.0)[0] == pytest.approx(0.01)        # on a sample: the sample


def test_history_extrapolates_a_little_past_the_newest_then_holds_and_holds_before_the_oldest():
    h = OdometryHistory(keep_s=1.0, max_extrapolation_s=0.1)
    h.add(1.0, 1.0, 0.0, 0.0)
    h.add(1.1, 1.05, 0.0, 0.0)                               # 0.5 m/s
    assert h.at(1.15)[0] == pytest.approx(1.075)             # extrapolated
    assert h.at(5.0)[0] == pytest.approx(1.1)                # at most 0.1 s beyond: then it holds
    assert h.at(0.0)[0] == pytest.approx(1.0)                # before the oldest: the oldest


def test_the_pose_log_keeps_the_newest_samples_in_order_across_its_wraps_and_forgets_by_time():
    log = PoseLog(max_len=3)
    for k in range(10):                                      # several moves of the live part to the front
        log.append(float(k), 10.0 * k, 0.0, 0.0)
        want = [float(j) for j in range(max(0, k - 2), k + 1)]
        assert log.array()[:, 0].tolist() == want
    log.forget_before(8.5)
    assert log.array()[:, 1].tolist() == [90.0]
    log.forget_before(100.0)
    assert len(log) == 0 and log.array().shape == (0, 4)
    log.append(11.0, 1.0, 2.0, 3.0)
    assert log.array().tolist() == [[11.0, 1.0, 2.0, 3.0]]


def test_history_ignores_a_stamp_out_of_order_and_forgets_what_is_older_than_it_keeps():
    h = OdometryHistory(keep_s=0.2, max_extrapolation_s=0.0)
    for k in range(20):
        h.add(0.05 * k, float(k), 0.0, 0.0)
    h.add(0.0, 99.0, 0.0, 0.0)                               # late and out of order: ignored
    assert h.newest_s == pytest.approx(0.95) and h.at(h.newest_s)[0] == 19.0
    assert len(h) <= 6                                       # about keep_s worth


def test_pose_before_undoes_the_increment():
    x = np.array([1.0, -2.0, 3.0])
    u = np.array([0.05, -0.02, 0.4])
    assert np.allclose(motion_model(pose_before(x, u), u), x)


def test_a_late_scan_is_placed_where_the_odometry_was_when_it_was_taken():
    """Robot driving along x at 0.5 m/s; a scan stamped 0.1 s before the newest odometry sees a wall 1 m ahead:
    the wall is placed 1 m ahead of where the robot was then, not of where it is now."""
    wm = WorldModel(cfg=WorldModelConfig())
    for k in range(7):
        t = k / 30.0
        wm.begin_tick(t)
        wm.update_odometry(0.5 * t, 0.0, 0.0, stamp_s=t)
    now = 6 / 30.0
    stamp = now - 0.1
    x_then = 0.5 * stamp
    wall = [((x_then + 1.0, -1.0), (x_then + 1.0, 1.0))]    # 1 m ahead of the robot at the scan's time
    wm.update_scan(wall_features(wall, np.array([x_then, 0.0, 0.0])), 1000, stamp_s=stamp)
    assert wm.scan_pose[0] == pytest.approx(0.5 * stamp)
    assert wm.pose[0] == pytest.approx(0.5 * now)
    assert np.median(wm.points_odom[:, 0]) == pytest.approx(1.0 + 0.5 * stamp, abs=1e-6)
    wm.begin_tick(now + 0.05)
    assert wm.scan_age_s() == pytest.approx(0.15)           # by the scan's own timestamp


def test_with_a_localiser_the_scan_is_placed_at_the_estimate_carried_back_and_the_pose_comes_forward_again():
    cfg = ControllerConfig()
    wm = WorldModel(cfg=cfg.worldmodel, localiser=CornerLocaliser(cfg.estimation))
    for k in range(7):
        t = k / 30.0
        wm.begin_tick(t)
        wm.update_odometry(0.5 * t, 0.0, 0.2 * t, stamp_s=t)
    before = wm.pose.copy()
    stamp = 3 / 30.0
    wm.update_scan(wall_features([((3.0, -1.0), (3.0, 1.0))], np.array([0.05, 0.0, 0.02])), 1000, stamp_s=stamp)
    assert np.allclose(wm.scan_pose, [0.05, 0.0, 0.02], atol=1e-9)   # no landmark yet: odometry at the stamp
    assert np.allclose(wm.pose, before, atol=1e-12)                    # and the estimate back where it was


def test_a_scan_stamped_with_the_newest_odometry_is_placed_exactly_as_without_stamps():
    cfg = ControllerConfig()
    a = WorldModel(cfg=cfg.worldmodel, localiser=CornerLocaliser(cfg.estimation))
    b = WorldModel(cfg=cfg.worldmodel, localiser=CornerLocaliser(cfg.estimation))
    walls = [((2.0, -1.0), (2.0, 1.0)), ((2.0, 1.0), (-1.0, 1.0))]
    for k in range(5):
        t = k / 30.0
        pose = np.array([0.3 * t, 0.01 * k, 0.1 * t])
        for wm, stamp in ((a, None), (b, t)):
            wm.begin_tick(t + 0.01)
            wm.update_odometry(*pose, stamp_s=stamp)
            wm.update_scan(wall_features(walls, pose), 1000, stamp_s=stamp)
    assert np.array_equal(a.scan_pose, b.scan_pose) and np.array_equal(a.pose, b.pose)


def corridor() -> World:
    segs = np.array([[0, 0, 8, 0], [0, 1.2, 8, 1.2], [0, 0, 0, 1.2], [8, 0, 8, 1.2]], float)
    return World(name="corridor", segments=segs, n_walls=4, task="escape-room", start=Pose(1.0, 0.6, 0.0))


class DriveAlong(py_trees.behaviour.Behaviour):
    """Always 0.3 m/s forward, turning 0.3 rad/s (no planner): the robot moves between scans."""

    def __init__(self, order: MotionOrder) -> None:
        super().__init__("Drive along")
        self.order = order

    def update(self) -> Status:
        self.order.move(Command(vx=0.3, va=0.3))
        return Status.RUNNING


def test_with_scan_latency_the_controller_places_each_scan_at_the_odometry_of_its_timestamp():
    """The controller in the simulator with 100 ms of scan latency and odometry at its own phase, raw
    odometry (no EKF): after every tick with a new scan, the scan's pose is the simulator's odometry at the
    scan's timestamp (within a millimetre), although the robot has moved centimetres since."""
    sim_cfg = apply_overrides(SimConfig(), {"timing": {"scan_latency_s": 0.1}, "odometry": {"phase_s": 0.0125}},
                              "sim")
    ctrl_cfg = apply_overrides(ControllerConfig(), {"estimation": {"enabled": False}}, "controller")
    sim = Simulator(corridor(), sim_cfg, 0, "escape-room")
    ctl = TreeController(ctrl_cfg, lambda _cfg, _wm, _plan, order: DriveAlong(order))
    odom_at: dict[float, tuple] = {}
    errors, moved = [], []
    try:
        for _ in range(40):                                  # 2 s at 20 Hz
            for _ in range(6):                               # one tick = 6 physics steps; note odometry each
                odom_at[round(sim.time_s, 6)] = tuple(sim.odometry.pose)
                sim.clock.sleep(sim_cfg.base.physics_step_s)
            odom_at[round(sim.time_s, 6)] = tuple(sim.odometry.pose)
            laser, odom = sim.read_laser_data(), sim.read_odometry_data()
            cmd = ctl.tick(laser, odom, sim.clock.now())
            sim.send_base_reference(cmd.vx, cmd.vy, cmd.va)
            wm = ctl.world_model
            if laser is not None and wm.last_good_scan_s == laser.timestamp:
                truth = np.array(odom_at[round(laser.timestamp, 6)])
                errors.append(float(np.hypot(*(wm.scan_pose[:2] - truth[:2]))))
                moved.append(float(np.hypot(*(wm.odom_pose[:2] - truth[:2]))))
    finally:
        ctl.close()
    assert len(errors) > 30 and max(moved) > 0.02           # it drove, and the scans were old
    assert max(errors) < 1e-3


@pytest.mark.slow
def test_scan_latency_of_100_ms_does_not_make_the_controller_bump():
    base = load_configs(None)
    configs = Configs(apply_overrides(base.sim, {"timing": {"scan_latency_s": 0.1}}, "sim"), base.controller)
    report = run_task(RunRequest(task="escape-room", configs=configs, world=None, seed=3, out_dir=None,
                                 pictures=False))
    assert report["outcome"] == "finished" and report["bumps"] == 0, report


def test_a_scan_stamped_ahead_of_the_clock_still_grows_old():
    """A laser whose stamps run on another, later time base must not look fresh for ever to the watchdog."""
    wm = WorldModel(cfg=WorldModelConfig())
    wm.begin_tick(1.0)
    wm.update_odometry(0.0, 0.0, 0.0, stamp_s=1.0)
    wm.update_scan(wall_features([((1.0, -1.0), (1.0, 1.0))], np.zeros(3)), 1000, stamp_s=1e9)
    wm.begin_tick(1.5)
    assert wm.scan_age_s() == pytest.approx(0.5)
