"""The control loop: read sensors, tick the controller, send the command, sleep.

The loop knows only :class:`pico_bt.io.RobotIO` and the :class:`Controller`
protocol below; it works the same on the simulator and on a real robot.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Protocol

import numpy as np

from pico_bt.io import LaserData, OdometryData, Rate, RobotIO


@dataclass
class Command:
    """What one controller tick asks of the robot: a velocity [m/s, m/s, rad/s] and speech."""

    vx: float = 0.0
    vy: float = 0.0
    va: float = 0.0
    say: list[str] = field(default_factory=list)


@dataclass
class Beliefs:
    """What the controller believes, for pictures. All in the odometry frame [m].

    ``pose`` is the controller's estimate of its own pose (x, y, a).
    """

    pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    segments: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))   # (M, 4)
    nodes: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))      # (K, 2)
    node_kinds: np.ndarray = field(default_factory=lambda: np.zeros(0, int))  # (K,)
    gaps: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))       # (G, 4): a, b
    target: tuple[float, float] | None = None
    state: str = ""                                                          # planning state
    landmarks: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # (L, 2) confirmed, for localisation
    odometry_pose: tuple[float, float, float] | None = None                  # raw odometry, beside ``pose``


class Controller(Protocol):
    """A task controller: one call per loop period."""

    def tick(self, laser: LaserData | None, odom: OdometryData | None, now: float) -> Command:
        """Decide the next command from the newest sensor data (None: nothing new)."""
        ...

    def beliefs(self) -> Beliefs:
        """What it believes now, for drawing."""
        ...


@dataclass
class LoopStats:
    """Wall-clock compute time of each tick [ms]."""

    tick_ms: list[float] = field(default_factory=list)

    def summary(self) -> dict[str, float]:
        if not self.tick_ms:
            return {"p50": 0.0, "p99": 0.0, "max": 0.0}
        t = np.asarray(self.tick_ms)
        return {"p50": round(float(np.percentile(t, 50)), 3),
                "p99": round(float(np.percentile(t, 99)), 3),
                "max": round(float(t.max()), 3)}


def run_loop(io: RobotIO, controller: Controller, rate_hz: float,
             after_tick: Callable[[Command], None] | None = None) -> LoopStats:
    """Run ``controller`` at ``rate_hz`` until ``io.ok()`` is False.

    ``after_tick`` (optional) sees each command after it is sent, e.g. to draw a frame.
    """
    stats = LoopStats()
    rate = Rate(rate_hz, io.clock)
    while io.ok():
        laser = io.read_laser_data()
        odom = io.read_odometry_data()
        t0 = time.perf_counter()
        cmd = controller.tick(laser, odom, io.clock.now())
        stats.tick_ms.append((time.perf_counter() - t0) * 1e3)
        io.send_base_reference(cmd.vx, cmd.vy, cmd.va)
        for text in cmd.say:
            io.speak(text)
        if after_tick is not None:
            after_tick(cmd)
        rate.sleep()
    io.send_base_reference(0.0, 0.0, 0.0)
    return stats
