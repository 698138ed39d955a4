"""The limiter: what the base is sent, within its caps and its acceleration limits.

Per axis the command is first clipped to its cap, then rate-limited against
the previous command: speeding up by at most ``accel dt``, slowing down (or
reversing) by at most ``decel dt``. The guard's braking bound assumes that
same ``decel_m_s2``, so a stop it orders is reached within the free distance
it measured.
"""
from __future__ import annotations

from pico_bt.common.frames import clamp
from pico_bt.control.config import MotionConfig
from pico_bt.robot.io import Command


def cap_velocity(cmd: Command, cfg: MotionConfig) -> Command:
    """Clip each axis to its cap: |vx| <= max_vx, |vy| <= max_vy, |va| <= max_va."""
    return Command(vx=clamp(cmd.vx, -cfg.max_vx_m_s, cfg.max_vx_m_s),
                   vy=clamp(cmd.vy, -cfg.max_vy_m_s, cfg.max_vy_m_s),
                   va=clamp(cmd.va, -cfg.max_va_rad_s, cfg.max_va_rad_s), say=list(cmd.say))


def _ramp(new: float, prev: float, up: float, down: float) -> float:
    """Step from ``prev`` towards ``new`` by at most ``up`` when speeding up, ``down`` when slowing."""
    slowing = new * prev < 0 or abs(new) < abs(prev)
    step = down if slowing else up
    return prev + clamp(new - prev, -step, step)


def limit_acceleration(cmd: Command, prev: Command, dt: float, cfg: MotionConfig) -> Command:
    """Rate-limit ``cmd`` against the previous command over ``dt`` [s].

    Per axis ``v <- v_prev + clip(v - v_prev, -a dt, a dt)``, with ``a`` the
    acceleration limit when |v| grows and the (larger) braking limit when it
    shrinks or changes sign, so a stop is never delayed more than braking needs.
    """
    dt = max(dt, 0.0)
    return Command(vx=_ramp(cmd.vx, prev.vx, cfg.accel_m_s2 * dt, cfg.decel_m_s2 * dt),
                   vy=_ramp(cmd.vy, prev.vy, cfg.accel_m_s2 * dt, cfg.decel_m_s2 * dt),
                   va=_ramp(cmd.va, prev.va, cfg.accel_rad_s2 * dt, cfg.accel_rad_s2 * dt), say=list(cmd.say))


def limit(cmd: Command, prev: Command, dt: float, cfg: MotionConfig) -> Command:
    """Caps, then the acceleration limiter: what is sent to the base."""
    return limit_acceleration(cap_velocity(cmd, cfg), prev, dt, cfg)
