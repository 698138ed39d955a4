"""The simulated base: clamping, acceleration, odometry drift, contact with walls, determinism."""
from __future__ import annotations

import math

import numpy as np
import pytest
from simulated import box, drive

from pico_bt.common.errors import WorldError
from pico_bt.robot.io import Clock, RobotIO
from sim.base import clamp_command, compose_pose, integrate_twist, relative_pose
from sim.config import BaseConfig, FootprintConfig, OdometryConfig, RulesConfig, SimConfig
from sim.contact import box_overlaps
from sim.geometry import distances_to_segments
from sim.odometry import WheelOdometry, wheel_jacobian
from sim.simulator import Simulator
from sim.world import Pose, World


def room(w: float = 20.0, h: float = 4.0, start: Pose = Pose(1.0, 2.0, 0.0)) -> World:
    return World(name="room", segments=box(w, h), n_walls=4, start=start)


def test_simulator_is_a_robot_io_with_a_clock():
    sim = Simulator(room(), SimConfig(), 0, "escape-room")
    assert isinstance(sim, RobotIO) and isinstance(sim.clock, Clock)
    sim.clock.sleep(0.5)
    assert sim.clock.now() == pytest.approx(0.5)


def test_commands_are_clamped_per_axis():
    cfg = BaseConfig()
    assert clamp_command(2.0, -3.0, 5.0, cfg) == (0.5, -0.5, 1.2)
    assert clamp_command(float("nan"), 0.1, -0.2, cfg) == (0.0, 0.1, -0.2)
    sim = Simulator(room(), SimConfig(), 0, "escape-room")
    drive(sim, (3.0, 3.0, 0.0), 2.0)
    assert sim.true_velocity[:2] == pytest.approx((0.5, 0.5))


def test_acceleration_takes_time_and_stopping_takes_v2_over_2a():
    sim = Simulator(room(), SimConfig(), 0, "escape-room")
    sim.send_base_reference(0.5, 0.0, 0.0)
    sim.clock.sleep(0.25)
    assert sim.true_velocity[0] == pytest.approx(0.25, abs=0.01)     # a = 1 m/s^2
    drive(sim, (0.5, 0.0, 0.0), 2.0)
    x0 = sim.true_pose.x
    drive(sim, (0.0, 0.0, 0.0), 1.0)
    assert sim.true_velocity == (0.0, 0.0, 0.0)
    assert sim.true_pose.x - x0 == pytest.approx(0.5 ** 2 / 2.0, abs=0.01)


def test_integrate_twist_drives_an_exact_circle():
    # v = 0.5 m/s, w = 0.5 rad/s: a circle of radius 1; a quarter turn ends at (1, 1).
    pose = (0.0, 0.0, 0.0)
    for _ in range(100):
        pose = integrate_twist(pose, (0.5, 0.0, 0.5), math.pi / 100)
    assert pose == pytest.approx((1.0, 1.0, math.pi / 2), abs=1e-9)
    p = (1.0, 2.0, 0.7)
    assert compose_pose(p, relative_pose(p, (3.0, -1.0, 2.0))) == pytest.approx((3.0, -1.0, 2.0))


def test_odometry_is_exact_without_gain_spread():
    cfg = SimConfig(odometry=OdometryConfig(gain_spread=0.0))
    sim = Simulator(room(start=Pose(2.0, 2.0, 0.4)), cfg, 3, "escape-room")
    drive(sim, (0.3, -0.1, 0.6), 3.0)
    truth = relative_pose(sim.start_pose, (sim.true_pose.x, sim.true_pose.y, sim.true_pose.a))
    odo = sim.odometry_pose
    assert (odo.x, odo.y, odo.a) == pytest.approx(truth, abs=1e-9)


def test_wheel_jacobian_and_drift_statistics_over_many_seeds():
    j = wheel_jacobian(0.1)
    np.testing.assert_allclose(j @ [0, 0, 1.0], [0.1, 0.1, 0.1])      # pure turn: every rim at R w
    cfg = OdometryConfig()
    errors, gains = [], []
    for seed in range(40):
        odo = WheelOdometry(cfg, np.random.default_rng(seed))
        gains.append(odo.gains)
        for _ in range(1200):                                        # 5 m straight at 0.5 m/s
            odo.step((0.5, 0.0, 0.0), 1 / 120)
        errors.append(math.hypot(odo.pose[0] - 5.0, odo.pose[1]))
    errors = np.array(errors)
    assert np.mean(gains) == pytest.approx(1.0, abs=5e-4)
    assert np.all(errors > 0) and errors.mean() < 0.15 and errors.max() < 0.3
    assert errors.std() > 0                                          # it differs run to run


def test_driving_into_a_wall_stops_at_the_wall_and_counts_one_bump():
    sim = Simulator(room(w=3.0), SimConfig(), 0, "escape-room")
    drive(sim, (0.5, 0.0, 0.0), 10.0)
    assert sim.outcome == "bumped" and sim.bumps == 1
    gap = 3.0 - sim.true_pose.x
    assert 0.2 - 1e-9 < gap < 0.2 + 1e-3                              # touching, never through
    assert sim.true_velocity == (0.0, 0.0, 0.0)


@pytest.mark.slow
def test_pushing_on_against_a_wall_is_one_contact_when_bumps_do_not_end_the_run():
    cfg = SimConfig(rules=RulesConfig(end_on_bump=False))
    sim = Simulator(room(w=3.0), cfg, 0, "escape-room")
    drive(sim, (0.5, 0.0, 0.0), 8.0)
    assert sim.ok() and sim.bumps == 1 and sim.true_pose.x < 2.8
    drive(sim, (-0.3, 0.0, 0.0), 1.0)                                # back off...
    drive(sim, (0.5, 0.0, 0.0), 3.0)                                 # ...and hit again
    assert sim.bumps == 2


def test_box_footprint_turning_next_to_a_wall_hits_it_where_a_circle_would_not_matter():
    fp = FootprintConfig(shape="box")
    wall = np.array([[0.0, -1.0, 0.0, 1.0]])
    assert not box_overlaps(wall, (0.1, 0.0, 0.0), 0.08, 0.18)[0]    # long side along y, 0.02 m clear
    assert box_overlaps(wall, (0.1, 0.0, math.pi / 2), 0.08, 0.18)[0]
    # Robot 0.15 m from the left wall, facing +x: turning a quarter swings the long side into it.
    world = room(w=4.0, start=Pose(0.15, 2.0, 0.0))
    sim = Simulator(world, SimConfig(footprint=fp), 0, "escape-room")
    drive(sim, (0.0, 0.0, 1.0), 3.0)
    assert sim.outcome == "bumped" and sim.bumps == 1
    assert distances_to_segments(box(4, 4)[3:], sim.true_pose.x, sim.true_pose.y)[0] == pytest.approx(0.15)


def test_start_inside_a_wall_or_missing_is_refused():
    with pytest.raises(WorldError):
        Simulator(room(start=Pose(0.1, 2.0, 0.0)), SimConfig(), 0, "escape-room")
    with pytest.raises(WorldError):
        Simulator(World(name="x", segments=box(2, 2), n_walls=4), SimConfig(), 0, "escape-room")


def test_scans_and_odometry_arrive_at_30_hz_and_only_once():
    sim = Simulator(room(), SimConfig(), 0, "escape-room")
    assert sim.read_laser_data() is not None and sim.read_laser_data() is None
    assert sim.read_odometry_data() is not None and sim.read_odometry_data() is None
    n_scans = n_odom = 0
    for _ in range(120):
        sim.clock.sleep(1 / 120)
        n_scans += sim.read_laser_data() is not None
        n_odom += sim.read_odometry_data() is not None
    assert n_scans == 30 and n_odom == 30


def run_trace(seed: int, read_every: int = 1) -> tuple[list, list]:
    sim = Simulator(room(start=Pose(3.0, 2.0, 0.2)), SimConfig(), seed, "escape-room")
    scans, odoms = [], []
    for k in range(60):
        sim.send_base_reference(0.3, 0.1 * math.sin(k / 5), 0.4)
        sim.clock.sleep(1 / 30)
        if k % read_every == 0:
            scans.append((k, sim.read_laser_data().ranges.copy()))
        odoms.append(sim.read_odometry_data())
    return scans, odoms


def test_same_seed_same_commands_give_identical_runs_and_lazy_reads_change_nothing():
    s1, o1 = run_trace(7)
    s2, o2 = run_trace(7, read_every=3)
    assert o1 == o2
    by_k = dict(s1)
    for k, r in s2:
        assert np.array_equal(r, by_k[k])
    s3, o3 = run_trace(8)
    assert not np.array_equal(s1[10][1], s3[10][1]) and o1 != o3


def test_every_sim_setting_is_documented_and_overrides_are_validated():
    from pico_bt.common.errors import ConfigError
    from pico_bt.common.params import apply_overrides, check_all_documented
    assert check_all_documented(SimConfig()) == []
    cfg = apply_overrides(SimConfig(), {"footprint": {"shape": "box"}, "laser": {"noise_m": 0.02}})
    assert cfg.footprint.shape == "box" and cfg.laser.noise_m == 0.02
    with pytest.raises(ConfigError):
        apply_overrides(SimConfig(), {"footprint": {"shape": "triangle"}})
    with pytest.raises(ConfigError):
        apply_overrides(SimConfig(), {"faults": {"self_hit_min_m": 0.3, "self_hit_max_m": 0.1}})


@pytest.mark.slow
def test_realtime_mode_paces_sim_time_to_the_wall_clock():
    import time
    sim = Simulator(room(), SimConfig(), 0, "escape-room", realtime=True)
    t0 = time.monotonic()
    for _ in range(4):
        sim.clock.sleep(0.05)
    assert time.monotonic() - t0 >= 0.19
