"""Motion primitives: pure functions from a target to a velocity command.

The default law is the 2018 seed's *drive to point*, by regions of the
target's position in the robot frame (x forward, y left), bearing
``b = atan2(y, x)``, distance ``d = hypot(x, y)``:

=============  ===================================  ==============================
region         condition                            command
=============  ===================================  ==============================
reached        |x| < close and |y| < close          stop
behind        x < 0                                rotate in place, shortest way
side           |b| > safe_align                     rotate in place towards it
drive+rotate   align < |b| <= safe_align            drive at it and turn: va = k b
drive          |b| <= align                         drive straight at it
=============  ===================================  ==============================

PICO's base is holonomic, so "drive at it" translates along the bearing,
``(vx, vy) = v(d) (cos b, sin b)``: the path is a straight line even while the
heading is still being corrected. Speed ramps down near the target:
``v(d) = clip(v_max d / slow_down, v_min, v_max)``.
"""
from __future__ import annotations

import math
from enum import Enum

import numpy as np

from pico_bt.common.frames import clamp
from pico_bt.control.config import MotionConfig
from pico_bt.robot.io import Command


class Region(str, Enum):
    """The drive-to-point regions (the seed's)."""

    REACHED = "reached"
    BEHIND = "behind"
    SIDE = "side"
    DRIVE_ROTATE = "drive and rotate"
    DRIVE = "drive"


def region_of(x: float, y: float, cfg: MotionConfig) -> Region:
    """Which region the robot-frame target (x, y) [m] lies in (table above)."""
    if abs(x) < cfg.close_m and abs(y) < cfg.close_m:
        return Region.REACHED
    if x < 0:
        return Region.BEHIND
    b = abs(math.atan2(y, x))
    if b > cfg.safe_align_rad:
        return Region.SIDE
    if b > cfg.align_rad:
        return Region.DRIVE_ROTATE
    return Region.DRIVE


def approach_speed(d: float, cfg: MotionConfig, v_max: float | None = None, steady: bool = False) -> float:
    """v(d) = clip(v_max d / slow_down, v_min, v_max) [m/s] at distance ``d`` [m]; ``steady``: v_max all the way."""
    top = cfg.max_vx_m_s if v_max is None else min(v_max, cfg.max_vx_m_s)
    if steady:
        return top
    return clamp(top * d / cfg.slow_down_m, min(cfg.min_speed_m_s, top), top)


def turn_rate(angle: float, cfg: MotionConfig, floor: bool = True) -> float:
    """va = clip(k angle, +-va_max), at least ``min_rotate`` in magnitude if ``floor`` [rad/s]."""
    va = clamp(cfg.heading_gain_1_s * angle, -cfg.max_va_rad_s, cfg.max_va_rad_s)
    if floor and abs(va) < cfg.min_rotate_rad_s:
        va = math.copysign(cfg.min_rotate_rad_s, angle if angle != 0 else -1.0)
    return va


def translate_along(bearing: float, speed: float, cfg: MotionConfig) -> tuple[float, float]:
    """(vx, vy) = s (cos b, sin b), scaled as one vector so both axis caps hold (direction kept)."""
    vx, vy = speed * math.cos(bearing), speed * math.sin(bearing)
    k = min(1.0, cfg.max_vx_m_s / max(abs(vx), 1e-12), cfg.max_vy_m_s / max(abs(vy), 1e-12))
    return vx * k, vy * k


def drive_to_point(x: float, y: float, cfg: MotionConfig,
                   v_max: float | None = None, steady: bool = False) -> tuple[Command, Region]:
    """The seed's drive-to-point law for a robot-frame target (x, y) [m].

    The holonomic base translates straight at the target while the heading
    turns towards it. Returns the command and its region. ``steady``: no
    slowing down near the target (a limit rather than a goal: parking creeps
    at its set speed until it touches the wall).
    """
    region = region_of(x, y, cfg)
    b = math.atan2(y, x)
    if region is Region.REACHED:
        return Command(), region
    if region is Region.BEHIND:
        # shortest way round; exactly behind (y == 0): clockwise, as the seed did
        va = cfg.max_va_rad_s if y > 0 else -cfg.max_va_rad_s
        return Command(va=va), region
    if region is Region.SIDE:
        return Command(va=turn_rate(b, cfg)), region
    v = approach_speed(math.hypot(x, y), cfg, v_max, steady)
    vx, vy = translate_along(b, v, cfg)
    if region is Region.DRIVE_ROTATE:
        va = turn_rate(b, cfg, floor=False)
    else:
        va = 0.0
    return Command(vx=vx, vy=vy, va=va), region


def rotate(rate_rad_s: float, cfg: MotionConfig) -> Command:
    """Rotate in place at ``rate_rad_s`` (counter-clockwise positive), capped."""
    return Command(va=clamp(rate_rad_s, -cfg.max_va_rad_s, cfg.max_va_rad_s))


def centring_vy(left_m: float, right_m: float, cfg: MotionConfig) -> float:
    """Lateral speed that centres the robot between side walls at ``left_m``, ``right_m`` [m].

    Offset from the centre ``e = (left - right) / 2`` (positive: the centre is
    to the left); ``vy = clip(k e, +-max_centring)``. No wall on a side: no term.
    """
    if not (math.isfinite(left_m) and math.isfinite(right_m)):
        return 0.0
    e = 0.5 * (left_m - right_m)
    return clamp(cfg.centring_gain_1_s * e, -cfg.max_centring_m_s, cfg.max_centring_m_s)
