"""Sensor faults as scenarios: missing scans, NaN beams, spikes and open space, from one tick to whole runs.

The rule: a sensor fault makes the robot slow down or stop safely, never
crash or drive blind; open space (beams that return nothing within range)
is information, not a fault.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scenes import laser_from, odom, room_with_exit, stamped

from pico_bt.common.params import apply_overrides
from pico_bt.config import ControllerConfig
from pico_bt.control.guard import stop_if_unknown_ahead
from pico_bt.controller import count_beams
from pico_bt.perception.pipeline import extract_features
from pico_bt.robot.io import Command, OdometryData
from pico_bt.worldmodel import WorldModel
from pico_cli.configs import load_configs
from pico_cli.run import RunRequest, run_task
from sim.generate import generate_escape_room
from trees.escape import build_controller

DT = 0.05
#: the faults of sim/presets/faults.toml
FAULTS = {"drop_scan_prob": 0.3, "nan_prob": 0.05, "spike_prob": 0.01, "self_hit_beams": 5}


def speed(cmd: Command) -> float:
    return math.hypot(cmd.vx, cmd.vy)


def drive_towards_exit(ctl, ticks: int, rng=None) -> tuple[float, Command]:
    """Tick ``ctl`` on good scans from the room's centre, facing its exit; returns (time, last command)."""
    scene = room_with_exit(width_m=1.0, exit_side="east")
    cmd = Command()
    for k in range(ticks):
        cmd = ctl.tick(stamped(laser_from(scene.segments, (0.0, 0.0, 0.0), rng), k * DT), odom(t=k * DT), k * DT)
    return ticks * DT, cmd


# --- counting beams: what is information ----------------------------------------------------------

def test_no_returns_are_information_and_nan_is_not():
    scan = laser_from(np.zeros((0, 4)), (0.0, 0.0, 0.0))          # open space: every beam reads 0.0
    assert count_beams(scan) == (0, 1000)
    scan.ranges[:] = np.nan
    assert count_beams(scan) == (0, 0)
    scan.ranges[:500] = np.inf                                      # REP 117: +inf is no return, -inf is not
    scan.ranges[500:] = -np.inf
    assert count_beams(scan) == (0, 500)


# --- one controller, tick by tick -----------------------------------------------------------------

@pytest.mark.slow
def test_an_all_nan_scan_is_a_fault_and_the_robot_stops():
    ctl = build_controller(ControllerConfig())
    t, moving = drive_towards_exit(ctl, 30)
    assert speed(moving) > 0.05                                      # it was driving to the exit
    bad = laser_from(room_with_exit().segments, (0.0, 0.0, 0.0))
    bad.ranges[:] = np.nan
    cmd = moving
    for k in range(20):
        t += DT
        cmd = ctl.tick(stamped(bad, t), odom(t=t), t)
    assert "informative" in ctl.world_model.sensor_fault
    assert (cmd.vx, cmd.vy, cmd.va) == (0.0, 0.0, 0.0)


@pytest.mark.slow
def test_missing_scans_are_no_data_first_a_slow_down_then_a_stop():
    cfg = ControllerConfig()
    ctl = build_controller(cfg)
    t, moving = drive_towards_exit(ctl, 30)
    assert speed(moving) > 0.05
    seen = []
    for k in range(20):
        t += DT
        cmd = ctl.tick(None, odom(t=t), t)
        seen.append((ctl.world_model.scan_age_s(), speed(cmd), abs(cmd.va)))
    assert ctl.world_model.sensor_fault == ""                      # a dropped scan is not a fault
    first = seen[0]
    assert first[0] <= cfg.watchdog.scan_slow_s and first[1] > 0.0   # one missing scan: keeps going
    # past scan_slow_s the speed only falls (slow-down, then braking at the base's decel limit) ...
    after = [s for age, s, va in seen if age > cfg.watchdog.scan_slow_s]
    assert after and all(b <= a + 1e-9 for a, b in zip(after, after[1:]))
    # ... to a full stop once stale and braked: stale + v / decel
    brake_s = cfg.watchdog.scan_stale_s + first[1] / cfg.motion.decel_m_s2 + DT
    assert all(s == 0.0 and va == 0.0 for age, s, va in seen if age > brake_s)
    assert seen[-1][0] > brake_s


def test_nan_odometry_is_ignored_and_never_reaches_the_pose():
    ctl = build_controller(ControllerConfig())
    t, moving = drive_towards_exit(ctl, 30)
    pose = ctl.world_model.pose.copy()
    scene = room_with_exit(width_m=1.0, exit_side="east")
    for k in range(5):
        t += DT
        cmd = ctl.tick(stamped(laser_from(scene.segments, (0.0, 0.0, 0.0)), t), OdometryData(np.nan, 0.0, np.inf, t), t)
    wm = ctl.world_model
    assert np.all(np.isfinite(wm.pose)) and np.allclose(wm.pose, pose, atol=1e-6)
    assert wm.faulty_odometry == 5
    assert np.all(np.isfinite([cmd.vx, cmd.vy, cmd.va]))


def odometry_drive(wm: WorldModel, twist: tuple[float, float, float], steps: int, jump_at: int | None = None,
                   jump: tuple[float, float, float] = (0.0, 0.0, 0.0), dt: float = DT) -> np.ndarray:
    """Feed ``wm`` the odometry of a robot holding ``twist`` (robot frame) for ``steps`` messages ``dt`` apart,
    every message from ``jump_at`` on moved by ``jump`` (a rigid transform, ``jump (+) pose``, as odometry
    that leapt and then integrated on from there); the true final pose."""
    from pico_bt.localisation.ekf import motion_model
    true = np.zeros(3)
    wm.update_odometry(0.0, 0.0, 0.0, 0.0)
    for k in range(1, steps + 1):
        true = motion_model(true, np.asarray(twist) * dt)
        seen = motion_model(jump, true) if jump_at is not None and k >= jump_at else true
        wm.update_odometry(*seen, k * dt)
    return true


@pytest.mark.parametrize("twist", [(0.3, 0.0, 0.0), (0.2, -0.2, 0.5), (0.0, 0.0, 1.2)])
def test_an_odometry_jump_faster_than_the_base_is_dropped_and_later_odometry_carried_past_it(twist):
    wm = WorldModel()
    true = odometry_drive(wm, twist, 100, jump_at=40, jump=(0.2, -0.1, 0.0))
    assert wm.odom_jumps == 1 and wm.faulty_odometry == 1
    # the step is filled in at the last speed: the pose ends where the robot is, not 0.22 m off
    assert np.linalg.norm(wm.pose[:2] - true[:2]) < 1e-6
    assert abs(math.remainder(wm.pose[2] - true[2], 2 * math.pi)) < 1e-6
    assert abs(wm.heading_unwrapped - twist[2] * 100 * DT) < 1e-6


def test_a_heading_jump_is_dropped_too():
    wm = WorldModel()
    true = odometry_drive(wm, (0.2, 0.0, 0.0), 60, jump_at=30, jump=(0.0, 0.0, 0.5))
    assert wm.odom_jumps == 1 and np.allclose(wm.pose, true, atol=1e-6)


@pytest.mark.parametrize("dt", [0.01, 0.05, 0.2])
def test_odometry_at_the_base_s_caps_is_never_taken_for_a_jump(dt):
    """Full speed diagonally and full turn rate, at any odometry rate: every step is used as it is."""
    wm = WorldModel()
    true = odometry_drive(wm, (0.5, 0.5, 1.2), int(5.0 / dt), dt=dt)
    assert wm.odom_jumps == 0 and np.allclose(wm.pose, true, atol=1e-9)


def test_the_guard_stops_when_what_it_checks_is_not_finite():
    from pico_bt.control.guard import guard
    cfg = ControllerConfig()
    points = np.array([[2.0, 0.0], [np.nan, np.nan]])
    safe, verdict = guard(Command(vx=0.4), points, cfg.safety, cfg.motion.decel_m_s2)
    assert (safe.vx, safe.vy) == (0.0, 0.0) and verdict.action == "stopped"


def _reverse_in_ticks(period_s: float, pattern) -> tuple[float, float]:
    """Guard ``pattern(k)`` commands, ticks ``period_s`` apart, the space behind taken as recently looked at
    and nothing near: only the blind-travel rule can stop a reverse. The net distance reversed [m] (each
    command held until the next tick) and the safety config's blind distance."""
    from pico_bt.control.pipeline import guard_command
    from pico_bt.control.request import DriveRequest
    cfg = ControllerConfig()
    ctl = build_controller(cfg)
    t, _ = drive_towards_exit(ctl, 5)
    wm, state = ctl.world_model, ctl.control.guard_state
    wm.points_odom = np.zeros((0, 2))
    wm.looked_towards = lambda *_: True
    net_back = 0.0
    for k in range(200):
        t += period_s
        wm.begin_tick(t)
        state.charge(t)
        safe = guard_command(pattern(k), DriveRequest(), wm, cfg.safety, cfg.motion.decel_m_s2, state)
        net_back -= safe.vx * period_s
    return net_back, cfg.safety.blind_distance_m


def test_blind_travel_is_net_so_alternating_commands_cannot_add_up():
    """Backing up blind, a tick forward, backing up again: the blind budget is not reset by the tick forward."""
    net_back, limit = _reverse_in_ticks(DT, lambda k: Command(vx=-0.2) if k % 5 else Command(vx=0.2))
    assert 0.5 * limit < net_back <= limit + 0.2 * DT


def test_blind_travel_counts_the_time_that_passed_when_ticks_run_late():
    """Ticks three periods apart (a controller running late): each command holds three times as long, and
    the reverse still ends after ``blind_distance_m`` of travel, not three times that."""
    late = 3 * DT
    net_back, limit = _reverse_in_ticks(late, lambda k: Command(vx=-0.2))
    assert 0.5 * limit < net_back <= limit + 0.2 * late


def test_open_space_is_no_fault_and_the_robot_keeps_looking_around():
    ctl = build_controller(ControllerConfig())
    open_space = laser_from(np.zeros((0, 4)), (0.0, 0.0, 0.0))
    cmd = Command()
    for k in range(20):
        cmd = ctl.tick(stamped(open_space, k * DT), odom(t=k * DT), k * DT)
    wm = ctl.world_model
    assert wm.sensor_fault == "" and wm.scan_age_s() == 0.0 and ctl.order.speed_scale == 1.0
    assert abs(cmd.va) > 0.3                                        # Scan: rotating, not held by the watchdog


def test_no_translation_towards_a_sector_the_last_scan_knows_nothing_about():
    cfg = ControllerConfig()
    wm = WorldModel(cfg=cfg.worldmodel, watchdog=cfg.watchdog)
    scan = laser_from(room_with_exit().segments, (0.0, 0.0, 0.0))
    scan.ranges[400:600] = np.nan                                   # -0.4 .. +0.4 rad: nothing known
    wm.update_scan(extract_features(scan, cfg.perception), 800)
    ahead = stop_if_unknown_ahead(Command(vx=0.3, va=0.2), wm.known_fraction, cfg.safety)
    assert (ahead.vx, ahead.vy, ahead.va) == (0.0, 0.0, 0.2)        # translation cut, rotation kept
    aside = stop_if_unknown_ahead(Command(vx=0.2, vy=0.2), wm.known_fraction, cfg.safety)   # 45 deg left: known
    assert (aside.vx, aside.vy) == (0.2, 0.2)
    # having turned 1 rad left since the scan, "ahead" is the known part of the scan
    wm.update_odometry(0.0, 0.0, 1.0)
    assert stop_if_unknown_ahead(Command(vx=0.3), wm.known_fraction, cfg.safety).vx == 0.3
    # open space ahead (no return) is known: free to drive
    scan.ranges[400:600] = 0.0
    wm.update_odometry(0.0, 0.0, 0.0)
    wm.update_scan(extract_features(scan, cfg.perception), 800)
    assert stop_if_unknown_ahead(Command(vx=0.3), wm.known_fraction, cfg.safety).vx == 0.3


@pytest.mark.slow
def test_nan_and_spikes_in_every_scan_do_not_stop_the_drive_to_the_exit():
    ctl = build_controller(ControllerConfig())
    scene = room_with_exit(width_m=1.0, exit_side="east")
    rng = np.random.default_rng(4)
    cmd = Command()
    for k in range(40):
        scan = laser_from(scene.segments, (0.0, 0.0, 0.0), rng)
        r = scan.ranges
        spikes = rng.random(len(r)) < 0.01
        r[spikes] = rng.uniform(0.01, 10.0, int(spikes.sum()))
        r[rng.random(len(r)) < 0.05] = np.nan
        cmd = ctl.tick(stamped(scan, k * DT), odom(t=k * DT), k * DT)
    wm = ctl.world_model
    assert wm.sensor_fault == "" and wm.exit() is not None
    assert ctl.plan.state == "Go_To_Exit" and cmd.vx > 0.05


# --- whole runs with the faults preset ------------------------------------------------------------

@pytest.mark.slow
def test_an_odometry_jump_in_a_run_never_reaches_the_pose():
    """A whole escape run with a 0.3 m odometry jump early on: the controller's pose stays on the truth."""
    configs = load_configs(None)
    configs.sim = apply_overrides(configs.sim, {"faults": {"odom_jump_m": 0.3, "once_earliest_s": 2.0,
                                                           "once_latest_s": 4.0}})
    report = run_task(RunRequest(task="escape-room", configs=configs, world=generate_escape_room(0), pictures=False))
    assert report["outcome"] == "finished" and report["bumps"] == 0
    assert report["odometry_error_m"] > 0.25 and report["pose_error_m"] < 0.05, report
    assert report["sensor_faults"]["odometry_jumps"] == 1       # the one jump, and no other message


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 4, 9])
def test_generated_escape_rooms_are_escaped_with_sensor_faults_on(seed):
    configs = load_configs(None)
    configs.sim = apply_overrides(configs.sim, {"faults": FAULTS})
    report = run_task(RunRequest(task="escape-room", configs=configs, world=generate_escape_room(seed),
                                 seed=seed, pictures=False))
    assert report["outcome"] == "finished", report
    assert report["bumps"] == 0
    assert report["sensor_faults"]["odometry_jumps"] == 0       # driving as the base does is never a jump
