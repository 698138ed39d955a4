"""The robot interface: the Python face of the course's emc::IO.

The controller talks to a robot only through :class:`RobotIO`. The simulator
implements it; a bridge to the real PICO would implement it too. Nothing in
``pico_bt/``, ``trees/`` or ``fsm/`` knows which one it is driving.

Frames: the robot frame has x forward, y left; angles counter-clockwise.
Odometry is in the odometry frame, which starts at (0, 0, 0) at the start pose.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np


@dataclass
class LaserData:
    """One laser scan, as emc::LaserData.

    Beam ``i`` points at ``angle_min + i * angle_increment`` (robot frame).
    Ranges outside ``[range_min, range_max]`` (including 0.0 and NaN) mean
    "no reading" and must be treated as such. ``timestamp`` is when the scan
    was taken [s], on the time base of :attr:`RobotIO.clock` (a bridge
    converts the driver's stamps); it may be older than its delivery.
    """

    range_min: float
    range_max: float
    angle_min: float
    angle_max: float
    angle_increment: float
    timestamp: float
    ranges: np.ndarray = field(repr=False)  # float32, shape (n_beams,)

    def angles(self) -> np.ndarray:
        """Beam angles [rad] in the robot frame, as the message reports them."""
        return self.angle_min + self.angle_increment * np.arange(len(self.ranges))


@dataclass
class OdometryData:
    """Odometry, as emc::OdometryData: pose [m, m, rad] in the odometry frame, measured at ``timestamp``
    [s] (the time base of :attr:`RobotIO.clock`, as for :class:`LaserData`)."""

    x: float
    y: float
    a: float
    timestamp: float


@runtime_checkable
class Clock(Protocol):
    """Time source for the control loop: wall clock on the robot, sim clock in sim."""

    def now(self) -> float:
        """Seconds since an arbitrary epoch."""
        ...

    def sleep(self, seconds: float) -> None:
        """Let ``seconds`` pass."""
        ...


class WallClock:
    """The real clock: ``time.monotonic`` and ``time.sleep``."""

    def now(self) -> float:
        return time.monotonic()

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            time.sleep(seconds)


@runtime_checkable
class RobotIO(Protocol):
    """emc::IO: non-blocking reads of the newest message, one velocity command."""

    clock: Clock

    def read_laser_data(self) -> LaserData | None:
        """The newest scan, or None when nothing arrived since the last call."""
        ...

    def read_odometry_data(self) -> OdometryData | None:
        """The newest odometry, or None when nothing arrived since the last call."""
        ...

    def send_base_reference(self, vx: float, vy: float, va: float) -> None:
        """Velocity command in the robot frame [m/s, m/s, rad/s]; holds until the next."""
        ...

    def speak(self, text: str) -> None:
        """Say ``text`` aloud."""
        ...

    def ok(self) -> bool:
        """False once the robot (or the run) has ended."""
        ...


class Rate:
    """emc::Rate: ``sleep()`` waits out the rest of the period since the last call.

    If the loop overran its period, ``sleep()`` returns at once and the next
    period starts now (no catching up with a burst of ticks).
    """

    def __init__(self, frequency_hz: float, clock: Clock | None = None) -> None:
        if not frequency_hz > 0:
            raise ValueError(f"Rate frequency must be positive, got {frequency_hz}")
        self.period_s = 1.0 / frequency_hz
        self.clock = clock if clock is not None else WallClock()
        self._next = self.clock.now() + self.period_s

    def sleep(self) -> None:
        now = self.clock.now()
        remaining = self._next - now
        if remaining > 0:
            self.clock.sleep(remaining)
            self._next += self.period_s
        else:
            self._next = now + self.period_s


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
    map_walls: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))  # (W, 4) the walls mapped so far
    doors: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))      # (D, 4) door posts a, b
    door_points: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))  # (D, 4) entry, exit points
    rooms: list = field(default_factory=list)                                # (name, (x, y) seed, explored)
    frontiers: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # (F, 2) unexplored edges of the room
    object_xy: tuple[float, float] | None = None                             # the object, once found
