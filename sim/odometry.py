"""Odometry from three omni-wheels with slightly wrong gains, so it drifts as PICO's does.

Wheel ``k`` sits at ``R (cos b_k, sin b_k)`` in the robot frame, ``b_k = 2 pi k / 3``
(``R`` = ``wheel_radius_m``, distance from the centre), and rolls along the
tangent ``(-sin b_k, cos b_k)``. Its rim speed for the body twist
``v = (vx, vy, va)`` is ``w = J v`` with the wheel Jacobian::

        [ -sin b_0   cos b_0   R ]   [  0      1     R ]
    J = [ -sin b_1   cos b_1   R ] = [ -√3/2  -1/2   R ]
        [ -sin b_2   cos b_2   R ]   [  √3/2  -1/2   R ]

Each wheel's encoder reads its speed times a gain ``g_k = 1 + U(-s, s)``
(``s`` = ``gain_spread``, drawn once per run), optionally with slip
``w_k (1 + slip_noise n)``, ``n ~ N(0, 1)`` per physics step. Odometry
reconstructs the twist with the pseudo-inverse ``J+ = (J^T J)^-1 J^T`` (here
``J`` is square and invertible, so ``J+ = J^-1``)::

    v_odo = J+ G J v,   G = diag(g_0, g_1, g_2)

and integrates it exactly like the true base (:func:`sim.base.integrate_twist`),
from ``(0, 0, 0)`` at the start pose. With ``s = 0`` and no slip it is exact.
"""
from __future__ import annotations

import numpy as np

from sim.base import Pose3, Twist, integrate_twist
from sim.config import OdometryConfig


def wheel_jacobian(wheel_radius_m: float) -> np.ndarray:
    """``J`` (3, 3): rim speeds [m/s] of the three wheels from the body twist (vx, vy, va)."""
    b = 2.0 * np.pi * np.arange(3) / 3.0
    return np.column_stack([-np.sin(b), np.cos(b), np.full(3, wheel_radius_m)])


def draw_gains(rng: np.random.Generator, spread: float) -> np.ndarray:
    """The three wheel gains ``1 + U(-spread, spread)`` [-]."""
    return 1.0 + rng.uniform(-spread, spread, 3)


class WheelOdometry:
    """The odometry pose [m, m, rad] in the odometry frame, integrated from measured wheel speeds."""

    def __init__(self, cfg: OdometryConfig, rng: np.random.Generator) -> None:
        self.cfg = cfg
        self.rng = rng
        self.jacobian = wheel_jacobian(cfg.wheel_radius_m)
        self.pinv = np.linalg.pinv(self.jacobian)
        self.gains = draw_gains(rng, cfg.gain_spread)
        if np.all(self.gains == 1.0):
            self.measured_map = np.eye(3)     # J+ J = I exactly, without rounding
        else:
            self.measured_map = self.pinv @ np.diag(self.gains) @ self.jacobian   # J+ G J
        self._m = [[float(v) for v in row] for row in self.measured_map]
        self.pose: Pose3 = (0.0, 0.0, 0.0)

    def measured_twist(self, twist: Twist) -> Twist:
        """The body twist odometry believes in, for the true body twist ``twist``."""
        if self.cfg.slip_noise > 0.0:
            w = self.gains * (self.jacobian @ np.asarray(twist))
            w = w * (1.0 + self.cfg.slip_noise * self.rng.standard_normal(3))
            v = self.pinv @ w
            return float(v[0]), float(v[1]), float(v[2])
        m = self._m
        vx, vy, va = twist
        return (m[0][0] * vx + m[0][1] * vy + m[0][2] * va,
                m[1][0] * vx + m[1][1] * vy + m[1][2] * va,
                m[2][0] * vx + m[2][1] * vy + m[2][2] * va)

    def step(self, twist: Twist, dt: float) -> Pose3:
        """Integrate the measured version of the true twist over ``dt``; returns the new pose."""
        self.pose = integrate_twist(self.pose, self.measured_twist(twist), dt)
        return self.pose
