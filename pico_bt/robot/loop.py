"""The control loop: read sensors, tick the controller, send the command, sleep.

``Command`` and ``Beliefs`` live in :mod:`pico_bt.robot.io` and are re-exported here.

The loop knows only :class:`pico_bt.robot.io.RobotIO` and the :class:`Controller`
protocol below; it works the same on the simulator and on a real robot.

Observers (:class:`TickObserver`: run logs, bags, a live view) see each tick
as a :class:`TickRecord`, what the tick read, sent and believed, after the
command is sent; the one who runs the loop tells them once that the run ended
(:class:`RunEnd`). They cannot change what the robot is sent.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Protocol, Sequence

import numpy as np

from pico_bt.robot.io import Beliefs, Command, LaserData, OdometryData, Rate, RobotIO

__all__ = ["Beliefs", "Command", "Controller", "LoopStats", "RunEnd", "TickObserver", "TickRecord", "run_loop"]


class Controller(Protocol):
    """A task controller: one call per loop period."""

    def tick(self, laser: LaserData | None, odom: OdometryData | None, now: float) -> Command:
        """Decide the next command from the newest sensor data (None: nothing new)."""
        ...

    def beliefs(self) -> Beliefs:
        """What it believes now, for drawing."""
        ...


@dataclass
class TickRecord:
    """One tick as an observer sees it: the loop's time [s] on ``io.clock``, the messages the tick read (None:
    nothing new), the command it sent (robot frame), what the controller believed after it (odometry frame),
    and the tick's compute time [ms]."""

    t_s: float
    laser: LaserData | None
    odom: OdometryData | None
    command: Command
    beliefs: Beliefs
    tick_ms: float


@dataclass
class RunEnd:
    """The end of a run: its time [s], the last beliefs (None: the controller could not give them) and the
    report (None where there is none)."""

    t_s: float
    beliefs: Beliefs | None
    report: dict | None = None


class TickObserver(Protocol):
    """Something that watches a run: called once per tick and once at the end."""

    def on_tick(self, record: TickRecord) -> None:
        ...

    def on_end(self, end: RunEnd) -> None:
        ...


def percentiles(times_ms: list[float]) -> dict[str, float]:
    """p50, p99 and max of a list of times [ms] (zeros if it is empty)."""
    if not times_ms:
        return {"p50": 0.0, "p99": 0.0, "max": 0.0}
    t = np.asarray(times_ms)
    return {"p50": round(float(np.percentile(t, 50)), 3),
            "p99": round(float(np.percentile(t, 99)), 3),
            "max": round(float(t.max()), 3)}


@dataclass
class LoopStats:
    """The compute time of each tick [ms]: wall clock, and the CPU time of the loop's thread.

    The wall time is what the 50 ms budget is about; it also counts the time the
    operating system gave to other processes during the tick (a second benchmark
    worker, the simulator's own thread). The thread's CPU time is the work the
    controller itself did; other processes change it far less (through the
    caches they share: measured 10.4 ms idle against 12.8 ms p50 beside three
    benchmark workers on two cores).
    """

    tick_ms: list[float] = field(default_factory=list)
    tick_cpu_ms: list[float] = field(default_factory=list)

    def summary(self) -> dict[str, float]:
        return percentiles(self.tick_ms)

    def cpu_summary(self) -> dict[str, float]:
        return percentiles(self.tick_cpu_ms)


def run_loop(io: RobotIO, controller: Controller, rate_hz: float,
             after_tick: Callable[[Command], None] | None = None, stats: LoopStats | None = None,
             observers: Sequence[TickObserver] = ()) -> LoopStats:
    """Run ``controller`` at ``rate_hz`` until ``io.ok()`` is False; the tick times in ``stats``.

    ``after_tick`` (optional) sees each command after it is sent, e.g. to draw a frame; each of
    ``observers`` gets the tick's :class:`TickRecord` (the beliefs asked of the controller once for all).
    However the loop ends, even by an exception in the controller, the last
    command sent is a stop: on PICO a command holds until the next one.
    """
    stats = stats if stats is not None else LoopStats()
    rate = Rate(rate_hz, io.clock)
    try:
        while io.ok():
            laser = io.read_laser_data()
            odom = io.read_odometry_data()
            t0, c0 = time.perf_counter(), time.thread_time()
            now = io.clock.now()
            cmd = controller.tick(laser, odom, now)
            stats.tick_ms.append((time.perf_counter() - t0) * 1e3)
            stats.tick_cpu_ms.append((time.thread_time() - c0) * 1e3)
            io.send_base_reference(cmd.vx, cmd.vy, cmd.va)
            for text in cmd.say:
                io.speak(text)
            if observers:
                record = TickRecord(now, laser, odom, cmd, controller.beliefs(), stats.tick_ms[-1])
                for observer in observers:
                    observer.on_tick(record)
            if after_tick is not None:
                after_tick(cmd)
            rate.sleep()
    finally:
        io.send_base_reference(0.0, 0.0, 0.0)
    return stats
