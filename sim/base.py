"""The holonomic base: command clamping, finite acceleration, exact integration of a body twist.

Frames: a pose ``(x, y, a)`` is in the world (or odometry) frame [m, m, rad];
a twist ``(vx, vy, va)`` is in the robot frame: x forward, y left, va
counter-clockwise [m/s, m/s, rad/s]. These run once per physics step on a
handful of floats, so they use ``math`` rather than numpy.
"""
from __future__ import annotations

import math

from sim.config import BaseConfig

Pose3 = tuple[float, float, float]
Twist = tuple[float, float, float]

# Below this turn per step [rad] the arc formulas lose precision: use the straight-line limit.
_SMALL_TURN_RAD = 1e-9


def wrap_angle(a: float) -> float:
    """``a`` wrapped into [-pi, pi] [rad]."""
    return math.remainder(a, 2.0 * math.pi)


def clamp_command(vx: float, vy: float, va: float, cfg: BaseConfig) -> Twist:
    """The command the base obeys: each axis clamped, ``|vx|, |vy| <= max_v``, ``|va| <= max_va``.

    A non-finite component (NaN, inf) is treated as 0: the base does not run away on a bad number.
    """
    def clip(v: float, lim: float) -> float:
        if not math.isfinite(v):
            return 0.0
        return max(-lim, min(lim, v))
    return clip(vx, cfg.max_v_m_s), clip(vy, cfg.max_v_m_s), clip(va, cfg.max_va_rad_s)


def accelerate(v: Twist, target: Twist, cfg: BaseConfig, dt: float) -> Twist:
    """Velocity after ``dt`` moving towards ``target`` with per-axis acceleration limits (robot frame).

    ``v_i' = v_i + clip(target_i - v_i, -A_i dt, A_i dt)`` with ``A = (accel, accel, accel_a)``;
    stopping from speed ``v`` therefore takes ``v / A`` seconds and ``v^2 / (2 A)`` metres.
    """
    dl = cfg.accel_m_s2 * dt
    da = cfg.accel_a_rad_s2 * dt
    return (v[0] + max(-dl, min(dl, target[0] - v[0])),
            v[1] + max(-dl, min(dl, target[1] - v[1])),
            v[2] + max(-da, min(da, target[2] - v[2])))


def integrate_twist(pose: Pose3, twist: Twist, dt: float) -> Pose3:
    """The pose after moving with the constant body twist for ``dt`` (the SE(2) exponential).

    With ``th = va dt`` the displacement in the frame of the starting pose is::

        dx_b = (vx sin th - vy (1 - cos th)) / va
        dy_b = (vx (1 - cos th) + vy sin th) / va      (-> (vx dt, vy dt) as va -> 0)

    rotated into the world by the starting heading ``a``; the heading becomes ``wrap(a + th)``.
    """
    x, y, a = pose
    vx, vy, va = twist
    th = va * dt
    if abs(th) < _SMALL_TURN_RAD:
        dxb, dyb = vx * dt, vy * dt
    else:
        s, c1 = math.sin(th), 1.0 - math.cos(th)
        dxb = (vx * s - vy * c1) / va
        dyb = (vx * c1 + vy * s) / va
    ca, sa = math.cos(a), math.sin(a)
    return x + ca * dxb - sa * dyb, y + sa * dxb + ca * dyb, wrap_angle(a + th)


def relative_pose(origin: Pose3, pose: Pose3) -> Pose3:
    """``pose`` expressed in the frame of ``origin`` (``origin^-1 * pose``)."""
    dx, dy = pose[0] - origin[0], pose[1] - origin[1]
    c, s = math.cos(origin[2]), math.sin(origin[2])
    return c * dx + s * dy, -s * dx + c * dy, wrap_angle(pose[2] - origin[2])


def compose_pose(origin: Pose3, rel: Pose3) -> Pose3:
    """``rel`` (in the frame of ``origin``) expressed in the outer frame (``origin * rel``)."""
    c, s = math.cos(origin[2]), math.sin(origin[2])
    return (origin[0] + c * rel[0] - s * rel[1], origin[1] + s * rel[0] + c * rel[1],
            wrap_angle(origin[2] + rel[2]))
