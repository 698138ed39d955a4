"""The simulator's timing options: each one delays, stamps or phases what it says, and off they change nothing.

Scenarios in a closed 8 x 1 m corridor along x (robot at x = 1 facing +x). Time is the
simulator's own; nothing here is timed on the wall clock.
"""
from __future__ import annotations

import numpy as np
import pytest

from pico_bt.common.params import apply_overrides
from sim.config import SimConfig
from sim.simulator import Simulator
from sim.world import Pose, World

STEP = SimConfig().base.physics_step_s


def corridor_world() -> World:
    segs = np.array([[0, 0, 8, 0], [0, 1, 8, 1], [0, 0, 0, 1], [8, 0, 8, 1]], float)
    return World(name="corridor", segments=segs, n_walls=4, task="escape-room", start=Pose(1.0, 0.5, 0.0),
                 finish=np.array([[7.0, 0.0], [7.0, 1.0]]))


def sim_with(overrides: dict, seed: int = 0) -> Simulator:
    return Simulator(corridor_world(), apply_overrides(SimConfig(), overrides, "sim"), seed, "escape-room")


def record(sim: Simulator, seconds: float, cmd=(0.3, 0.0, 0.0)) -> tuple[list, list, list]:
    """Step by step for ``seconds``: (delivery time, scan), (delivery time, odometry), (time, true pose)."""
    scans, odoms, truth = [], [], [(sim.time_s, sim.true_pose)]
    for k in range(int(round(seconds / STEP)) + 1):
        if k:
            sim.send_base_reference(*cmd)
            sim.clock.sleep(STEP)
            truth.append((sim.time_s, sim.true_pose))
        scan, odom = sim.read_laser_data(), sim.read_odometry_data()
        if scan is not None:
            scans.append((sim.time_s, scan))
        if odom is not None:
            odoms.append((sim.time_s, odom))
    return scans, odoms, truth


def test_off_every_message_is_delivered_the_step_it_is_stamped():
    scans, odoms, _ = record(sim_with({}), 1.0)
    assert all(t == pytest.approx(m.timestamp, abs=1e-9) for t, m in scans + odoms)
    assert [round(m.timestamp, 6) for _, m in scans] == [round(m.timestamp, 6) for _, m in odoms]


def test_scan_latency_delivers_a_scan_cast_at_t_at_t_plus_latency_stamped_t():
    sim = sim_with({"timing": {"scan_latency_s": 0.1}})
    scans, odoms, truth = record(sim, 1.5)
    assert scans and all(t - m.timestamp == pytest.approx(0.1, abs=STEP + 1e-9) for t, m in scans)
    assert all(t == pytest.approx(m.timestamp, abs=1e-9) for t, m in odoms)     # odometry is not delayed
    # the ranges are those of the pose at the stamp: the wall behind at x = 0 is seen at x_true(stamp)
    pose_at = {round(t, 6): p for t, p in truth}
    t, scan = scans[-1]
    x_stamp = pose_at[round(scan.timestamp, 6)].x
    x_now = pose_at[round(t, 6)].x
    assert x_now - x_stamp == pytest.approx(0.03, abs=0.005)     # 0.3 m/s for 0.1 s: moved since the cast
    assert sim.scan_pose().x == pytest.approx(x_stamp, abs=1e-9)
    ahead = float(scan.ranges[int(np.argmin(np.abs(scan.angles())))])     # the beam along +x, to the wall at x = 8
    assert ahead == pytest.approx(8.0 - x_stamp, abs=0.011)               # noise is +-0.01 m
    assert abs(ahead - (8.0 - x_now)) > 0.015


def test_odometry_phase_puts_odometry_between_scans():
    phase = 2 * STEP                                               # 1/60 s: half a period at 30 Hz
    scans, odoms, _ = record(sim_with({"odometry": {"phase_s": phase}}), 1.0)
    stamps = np.array([m.timestamp for _, m in odoms])
    assert stamps[0] == pytest.approx(phase, abs=1e-9)
    assert np.allclose(np.diff(stamps), 1.0 / 30.0, atol=STEP)
    scan_stamps = np.array([m.timestamp for _, m in scans])
    gaps = np.abs(stamps[:, None] - scan_stamps[None, :]).min(axis=1)
    assert gaps.min() > STEP / 2                                    # no odometry coincides with a scan


def test_jitter_delays_each_message_by_a_uniform_draw_and_keeps_the_order():
    scans, odoms, _ = record(sim_with({"timing": {"jitter_max_s": 0.05}}), 3.0)
    for msgs in (scans, odoms):
        delay = np.array([t - m.timestamp for t, m in msgs])
        stamps = np.array([m.timestamp for _, m in msgs])
        assert delay.min() >= -1e-9 and delay.max() <= 0.05 + 2 * STEP
        assert delay.std() > 0.005                                   # really random, not one fixed delay
        assert np.all(np.diff(stamps) > 0)                           # delivered in order


def test_jitter_leaves_the_scan_noise_as_it_was():
    a, _, _ = record(sim_with({}), 0.5, cmd=(0.0, 0.0, 0.0))
    b, _, _ = record(sim_with({"timing": {"jitter_max_s": 0.02}}), 1.0, cmd=(0.0, 0.0, 0.0))
    by_stamp = {round(m.timestamp, 6): m.ranges for _, m in b}
    common = [(m.ranges, by_stamp[round(m.timestamp, 6)]) for _, m in a if round(m.timestamp, 6) in by_stamp]
    assert common and all(np.array_equal(x, y, equal_nan=True) for x, y in common)


def test_command_latency_makes_the_base_obey_a_command_only_after_the_delay():
    sim = sim_with({"timing": {"command_latency_s": 0.1}})
    sim.send_base_reference(0.3, 0.0, 0.0)
    sim.clock.sleep(0.1 - 2 * STEP)
    assert sim.true_velocity == (0.0, 0.0, 0.0)
    sim.clock.sleep(3 * STEP)
    assert sim.true_velocity[0] > 0.0
    sim.send_base_reference(0.0, 0.0, 0.0)                # the stop, too, arrives late
    sim.clock.sleep(0.05)
    assert sim.true_velocity[0] > 0.0
    sim.clock.sleep(0.5)
    assert sim.true_velocity == (0.0, 0.0, 0.0)


def test_no_command_latency_obeys_at_once():
    sim = sim_with({})
    sim.send_base_reference(0.3, 0.0, 0.0)
    sim.clock.sleep(STEP)
    assert sim.true_velocity[0] > 0.0
