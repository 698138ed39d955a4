"""Motion primitives and the safety guard: regions, caps, acceleration, swept-footprint checks."""
from __future__ import annotations

import math

import numpy as np
import pytest

from pico_bt.control import drive, guard, limiter
from pico_bt.control.config import MotionConfig, SafetyConfig
from pico_bt.robot.io import Command

M = MotionConfig()
S = SafetyConfig()


def at_bearing(b: float, d: float = 2.0) -> tuple[float, float]:
    return d * math.cos(b), d * math.sin(b)


# ------------------------------------------------------------------ drive-to-point regions
def test_target_behind_rotates_in_place_the_shortest_way():
    cmd, region = drive.drive_to_point(-1.0, 0.3, M)          # behind, to the left
    assert region is drive.Region.BEHIND
    assert cmd.vx == cmd.vy == 0.0 and cmd.va == pytest.approx(M.max_va_rad_s)
    cmd, _ = drive.drive_to_point(-1.0, -0.3, M)               # behind, to the right
    assert cmd.va == pytest.approx(-M.max_va_rad_s)


@pytest.mark.parametrize("eps, expected", [(+1e-3, drive.Region.SIDE), (-1e-3, drive.Region.DRIVE_ROTATE)])
def test_safe_align_boundary_separates_rotating_from_driving(eps, expected):
    x, y = at_bearing(M.safe_align_rad + eps)
    cmd, region = drive.drive_to_point(x, y, M)
    assert region is expected
    if expected is drive.Region.SIDE:
        assert cmd.vx == cmd.vy == 0.0 and cmd.va > 0
    else:
        assert cmd.vx > 0 and cmd.vy > 0 and cmd.va > 0            # translate at it while turning left


@pytest.mark.parametrize("eps, expected", [(+1e-3, drive.Region.DRIVE_ROTATE), (-1e-3, drive.Region.DRIVE)])
def test_align_boundary_separates_correcting_from_straight_driving(eps, expected):
    x, y = at_bearing(-(M.align_rad + eps))                          # slightly to the right
    cmd, region = drive.drive_to_point(x, y, M)
    assert region is expected
    assert cmd.vx == pytest.approx(M.max_vx_m_s * math.cos(M.align_rad + eps), rel=1e-3)
    assert (cmd.va < 0) if expected is drive.Region.DRIVE_ROTATE else (cmd.va == 0.0)


def test_close_target_is_reached_and_stops():
    inside = M.close_m * 0.9
    cmd, region = drive.drive_to_point(inside, -inside, M)
    assert region is drive.Region.REACHED and (cmd.vx, cmd.vy, cmd.va) == (0.0, 0.0, 0.0)
    _, region = drive.drive_to_point(M.close_m * 1.1, 0.0, M)
    assert region is drive.Region.DRIVE


def test_speed_ramps_down_near_the_target():
    far, _ = drive.drive_to_point(3.0, 0.0, M)
    near, _ = drive.drive_to_point(M.slow_down_m / 3, 0.0, M)
    assert far.vx == pytest.approx(M.max_vx_m_s)
    assert near.vx == pytest.approx(M.max_vx_m_s / 3)


def test_a_steady_drive_keeps_its_speed_to_the_target_as_parking_does():
    park_speed = 0.1
    for d in (0.3, 0.1, 2 * M.close_m):
        ramped, _ = drive.drive_to_point(d, 0.0, M, v_max=park_speed)
        steady, region = drive.drive_to_point(d, 0.0, M, v_max=park_speed, steady=True)
        assert ramped.vx < park_speed and steady.vx == pytest.approx(park_speed)
    assert drive.drive_to_point(0.5 * M.close_m, 0.0, M, v_max=park_speed, steady=True)[1] is drive.Region.REACHED


def test_the_park_drive_reverses_at_the_parking_speed_right_up_to_its_target():
    from pico_bt.config import ControllerConfig
    from pico_bt.control.pipeline import drive_command
    from pico_bt.control.request import DriveRequest, DriveState, MotionOrder
    from pico_bt.worldmodel import WorldModel
    cfg = ControllerConfig()
    wm = WorldModel(cfg=cfg.worldmodel, watchdog=cfg.watchdog)
    wm.update_odometry(0.0, 0.0, 0.0)
    order = MotionOrder()
    order.follow_plan()
    for behind_m in (0.5, 0.15):          # the park target is a limit: no slowing down before it
        req = DriveRequest(DriveState.PARK, target=np.array([-behind_m, 0.0]), max_speed_m_s=0.1)
        cmd = drive_command(order, req, wm, cfg.motion)
        assert cmd.vx == pytest.approx(-0.1) and abs(cmd.vy) < 1e-9


def test_translation_keeps_its_direction_under_the_axis_caps():
    vx, vy = drive.translate_along(math.radians(60), 0.9, M)
    assert max(abs(vx), abs(vy)) <= M.max_vx_m_s + 1e-12
    assert math.atan2(vy, vx) == pytest.approx(math.radians(60))


def test_centring_moves_towards_the_wider_side_and_ignores_one_sided_walls():
    assert drive.centring_vy(0.5, 0.3, M) > 0          # more room on the left: move left
    assert drive.centring_vy(0.3, 0.5, M) < 0
    assert drive.centring_vy(0.4, np.inf, M) == 0.0


# ------------------------------------------------------------------ caps and acceleration
def test_caps_clip_each_axis():
    c = limiter.cap_velocity(Command(2.0, -2.0, 5.0), M)
    assert (c.vx, c.vy, c.va) == (M.max_vx_m_s, -M.max_vy_m_s, M.max_va_rad_s)


def test_acceleration_limiter_ramps_up_and_brakes_at_their_own_rates():
    dt = 0.05
    up = limiter.limit_acceleration(Command(0.5, 0.0, 1.2), Command(), dt, M)
    assert up.vx == pytest.approx(M.accel_m_s2 * dt) and up.va == pytest.approx(M.accel_rad_s2 * dt)
    cfg = MotionConfig(accel_m_s2=0.5, decel_m_s2=2.0)
    down = limiter.limit_acceleration(Command(0.0), Command(0.5), dt, cfg)
    assert down.vx == pytest.approx(0.5 - 2.0 * dt)
    flip = limiter.limit_acceleration(Command(-0.5), Command(0.05), dt, cfg)   # reversing: brake first
    assert flip.vx == pytest.approx(0.05 - 2.0 * dt)


# ------------------------------------------------------------------ safety guard
def wall(x: float | None = None, y: float | None = None, n: int = 200) -> np.ndarray:
    """Points of a straight wall x = const (across the robot's path) or y = const (beside it)."""
    t = np.linspace(-3.0, 3.0, n)
    return np.column_stack([np.full(n, x), t]) if x is not None else np.column_stack([t, np.full(n, y)])


def test_wall_ahead_at_0_3_m_stops_a_forward_command():
    safe, verdict = guard.guard(Command(vx=0.5), wall(x=0.3)[np.abs(wall(x=0.3)[:, 1]) < 1.5], S, M.decel_m_s2)
    assert verdict.action in ("stopped", "slowed") and safe.vx < 0.06
    assert verdict.free_m == pytest.approx(0.3 - S.footprint_radius_m - S.side_margin_m, abs=1e-3)


def test_wall_very_close_ahead_stops_completely():
    safe, verdict = guard.guard(Command(vx=0.5), wall(x=0.25), S, M.decel_m_s2)
    assert verdict.action == "stopped" and safe.vx == 0.0


def test_wall_ahead_sideways_command_is_allowed():
    safe, verdict = guard.guard(Command(vy=0.4), wall(x=0.3), S, M.decel_m_s2)
    assert verdict.action == "clear" and safe.vy == pytest.approx(0.4)


def test_far_wall_slows_smoothly_and_open_space_is_clear():
    fast, _ = guard.guard(Command(vx=0.5), wall(x=0.6), S, M.decel_m_s2)
    slower, _ = guard.guard(Command(vx=0.5), wall(x=0.45), S, M.decel_m_s2)
    assert 0 < slower.vx < fast.vx <= 0.5
    clear, verdict = guard.guard(Command(vx=0.5), wall(x=4.0), S, M.decel_m_s2)
    assert verdict.action == "clear" and clear.vx == 0.5


def test_corridor_walls_beside_the_path_do_not_slow_driving_along_them():
    pts = np.vstack([wall(y=0.25), wall(y=-0.25)])            # a 0.5 m corridor, robot centred
    safe, verdict = guard.guard(Command(vx=0.5), pts, S, M.decel_m_s2)
    assert verdict.action == "clear" and safe.vx == 0.5


def test_point_inside_the_stop_margin_makes_the_robot_back_off():
    safe, verdict = guard.guard(Command(vx=0.3), np.array([[0.205, 0.0]]), S, M.decel_m_s2)
    assert verdict.action == "back off" and safe.vx < 0 and abs(safe.vy) < 1e-9


def test_rotation_in_place_is_never_blocked():
    safe, _ = guard.guard(Command(va=1.0), wall(x=0.22), S, M.decel_m_s2)
    assert safe.va == 1.0


def test_reversing_blind_is_slow_and_bounded():
    safe, verdict = guard.guard(Command(vx=-0.4), np.zeros((0, 2)), S, M.decel_m_s2, blind_travel_m=0.0)
    assert verdict.action == "blind" and safe.vx == pytest.approx(-S.blind_speed_m_s)
    safe, _ = guard.guard(Command(vx=-0.4), np.zeros((0, 2)), S, M.decel_m_s2,
                           blind_travel_m=S.blind_distance_m)
    assert safe.vx == 0.0
