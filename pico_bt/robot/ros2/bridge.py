"""``Ros2Robot``: the robot interface (:class:`pico_bt.robot.io.RobotIO`) over ROS 2's DDS wire protocol.

It subscribes the robot's LaserScan and Odometry (and ``/clock``) and
publishes Twist commands and String speech, on the topics of ``[robot.ros2]``
(:mod:`pico_bt.robot.ros2.config`). The controller does not know it is not
the simulator: reads are non-blocking and return the newest message once,
as emc::IO's did.

Time. The interface's clock (:attr:`Ros2Robot.clock`) is ROS time less an
epoch taken at the start, in seconds: the robot's ``/clock`` when it is
honoured (``use_clock``: a simulator with ``use_sim_time``, which may run
faster than real time), else this computer's clock. Header stamps are moved
onto it the same way (``stamps = "header"``), or replaced by the arrival time
(``"arrival"``). The loop's :class:`~pico_bt.robot.io.Rate` sleeps on this clock, so
the controller ticks at its configured rate of the robot's time.

Safety, besides the controller's own watchdog: while the newest scan or
odometry arrived longer ago than ``stale_s``, a zero Twist goes out instead of
the command; after ``silence_wall_s`` of silence on either (or on ``/clock``
when it is followed), :meth:`ok` turns False (reason ``robot_silent``) and
the run ends. The first message sent is a zero Twist, and :meth:`close` sends
one last and waits for it to be acknowledged.

Threads: a receiving thread (:class:`~pico_bt.robot.ros2.dds.Link`) files
arrivals under a lock; everything else runs on the caller's thread.
:meth:`request_stop` only sets a field, so a signal handler may call it.
"""
from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field
from typing import Any

from pico_bt.robot.io import LaserData, OdometryData
from pico_bt.robot.loop import percentiles
from pico_bt.robot.ros2 import msgs
from pico_bt.robot.ros2.config import Ros2Config, domain_id
from pico_bt.robot.ros2.convert import (NS_PER_S, laser_from_msg, odometry_from_msg, time_to_ns, twist_msg)
from pico_bt.robot.ros2.dds import Link
from pico_bt.robot.ros2.names import resolve
from pico_bt.robot.ros2.qos import clock_qos, command_qos, sensor_qos

__all__ = ["Ros2Robot", "RobotSilent", "ROLE_TYPES"]

#: role -> (ROS 2 type name, message class)
ROLE_TYPES: dict[str, tuple[str, type]] = {
    "laser": ("sensor_msgs/msg/LaserScan", msgs.LaserScan),
    "odometry": ("nav_msgs/msg/Odometry", msgs.Odometry),
    "clock": ("rosgraph_msgs/msg/Clock", msgs.Clock),
    "cmd_vel": ("geometry_msgs/msg/Twist", msgs.Twist),
    "speak": ("std_msgs/msg/String", msgs.String),
}
#: how often the waits below look at a stop request [s] (a signal handler cannot notify a condition safely)
_POLL_S = 0.05
#: at most this many distinct frame ids are remembered per topic (for the report)
_MAX_FRAMES = 4


class RobotSilent(Exception):
    """The robot did not send what the run needs in time; the message is one line for the user."""


@dataclass
class _Inbox:
    """One subscribed topic: its newest message and what arrived (written on the receiving thread)."""

    msg: Any = None
    new: bool = False
    arrived_wall: float | None = None      # time.monotonic() of the newest
    arrived_clock_ns: int | None = None    # the robot's /clock then (None: none yet)
    count: int = 0
    count_at_start: int = 0
    after_start: int = 0                   # messages that arrived after the start, for the rate
    first_wall: float | None = None        # ... the first of them: time.monotonic() and /clock then
    first_clock_ns: int | None = None
    frames: list[str] = field(default_factory=list)
    child_frames: list[str] = field(default_factory=list)


class InterfaceClock:
    """The interface's :class:`pico_bt.robot.io.Clock`: ROS time since the start [s] (see the module's docstring)."""

    def __init__(self, robot: "Ros2Robot") -> None:
        self._robot = robot

    def now(self) -> float:
        return self._robot.now()

    def sleep(self, seconds: float) -> None:
        self._robot.sleep(seconds)


class Ros2Robot:
    """A ROS 2 robot over DDS, as a :class:`pico_bt.robot.io.RobotIO` (see the module's docstring).

    ``domain`` overrides the configured domain (tests pick one of their own).
    Call :meth:`wait_for_robot` before the loop and :meth:`close` after it.
    """

    def __init__(self, cfg: Ros2Config, domain: int | None = None) -> None:
        self.cfg = cfg
        self.domain = domain_id(cfg) if domain is None else domain
        self.topics = {role: resolve(name, cfg.namespace) for role, name in cfg.topics().items()}
        self._cond = threading.Condition()
        self._inbox = {role: _Inbox() for role in ("laser", "odometry", "clock")}
        self._stop_reason: str | None = None
        self.silent_topic: str | None = None
        self._started = False
        self._sim_time = False
        self._wall0 = time.monotonic()
        self._epoch_ns = time.time_ns()     # ROS time at our zero: this computer's clock, or the robot's /clock
        self._start_now = 0.0
        self._end_now: float | None = None
        # (stamp, arrival wall) of the scan the next command answers
        self._scan_read: tuple[float, float] | None = None
        self.scan_to_command_ms: list[float] = []
        self.arrival_to_command_ms: list[float] = []
        self.scan_delivery_ms: list[float] = []
        self.clock_backwards = 0
        self.commands_sent = 0
        self.commands_zeroed = 0
        self.spoken: list[tuple[float, str]] = []
        self.clock = InterfaceClock(self)
        self._link = Link(self.domain, self._arrived)
        sensor, cmd = sensor_qos(cfg.sensor_depth), command_qos(cfg.command_depth, writer=True)
        if cfg.use_clock != "never":    # first: a batch's clock is filed before the scans that came with it
            self._link.add_reader("clock", self.topics["clock"], msgs.Clock, clock_qos(cfg.sensor_depth))
        self._link.add_reader("laser", self.topics["laser"], msgs.LaserScan, sensor)
        self._link.add_reader("odometry", self.topics["odometry"], msgs.Odometry, sensor)
        self._cmd = self._link.add_writer("cmd_vel", self.topics["cmd_vel"], msgs.Twist, cmd)
        self._speak = self._link.add_writer("speak", self.topics["speak"], msgs.String, cmd)
        self._closed = False
        self._write_twist(0.0, 0.0, 0.0)         # the robot stands until the controller decides
        self._link.start()

    # ------------------------------------------------------------- receiving
    def _arrived(self, role: str, samples: list, wall: float) -> None:
        """Receiving thread: file the newest of ``samples`` and count them all."""
        newest = samples[-1]
        with self._cond:
            box = self._inbox[role]
            box.msg, box.new, box.arrived_wall = newest, True, wall
            box.count += len(samples)
            if role == "clock":
                ns = time_to_ns(newest.clock)
                if box.arrived_clock_ns is not None and ns < box.arrived_clock_ns:
                    self.clock_backwards += 1
                box.arrived_clock_ns = ns
            else:
                box.arrived_clock_ns = self._inbox["clock"].arrived_clock_ns
                _remember(box.frames, newest.header.frame_id)
                if role == "odometry":
                    _remember(box.child_frames, newest.child_frame_id)
            if self._started:
                if box.first_wall is None:
                    box.first_wall, box.first_clock_ns = wall, self._inbox["clock"].arrived_clock_ns
                box.after_start += len(samples)
            self._cond.notify_all()

    # ------------------------------------------------------------------ time
    def now(self) -> float:
        """The interface's clock [s]: ROS time less the epoch."""
        if self._sim_time:
            ns = self._inbox["clock"].arrived_clock_ns
            return (ns - self._epoch_ns) / NS_PER_S
        return time.monotonic() - self._wall0

    def sleep(self, seconds: float) -> None:
        """Let ``seconds`` of the interface's clock pass, or less if the run is stopped or the clock went silent
        for ``silence_wall_s`` (then :meth:`ok` says why)."""
        if not seconds > 0:
            return
        if not self._sim_time:
            end = time.monotonic() + seconds
            while self._stop_reason is None and (left := end - time.monotonic()) > 0:
                time.sleep(min(left, _POLL_S))
            return
        target = self.now() + seconds
        give_up = time.monotonic() + self.cfg.silence_wall_s
        with self._cond:
            while self._stop_reason is None and self.now() < target and time.monotonic() < give_up:
                self._cond.wait(_POLL_S)

    def _iface_time(self, wall: float, clock_ns: int | None) -> float:
        """An arrival on the interface's clock: the robot's /clock then, or the wall clock."""
        if self._sim_time:         # before the robot's first /clock: at the start
            return (clock_ns - self._epoch_ns) / NS_PER_S if clock_ns is not None else 0.0
        return wall - self._wall0

    def _stamp(self, header: msgs.Header, wall: float, clock_ns: int | None) -> float:
        """A message's time on the interface's clock: its header stamp, or its arrival."""
        if self.cfg.stamps == "arrival":
            return self._iface_time(wall, clock_ns)
        return (time_to_ns(header.stamp) - self._epoch_ns) / NS_PER_S

    # ----------------------------------------------------------- the start
    def wait_for_robot(self) -> None:
        """Block until the first scan and odometry (and ``/clock``, when it is needed) have arrived, then start
        the interface's clock; return early if a stop is requested.

        ``/clock`` is needed with ``use_clock = "always"``, and with ``"auto"``
        when a writer on it is matched (a simulator is there: wait for its time,
        up to ``clock_grace_wall_s`` after the sensors).
        Raises :class:`RobotSilent` when ``first_message_wall_s`` passes first.
        """
        deadline = time.monotonic() + self.cfg.first_message_wall_s
        sensors_at: float | None = None            # when the first scan and odometry were both in
        with self._cond:
            while missing := self._missing(sensors_at):
                if self._stop_reason is not None:
                    return
                if time.monotonic() >= deadline:
                    raise RobotSilent(self._silence_message(missing))
                if sensors_at is None and missing == ["clock"]:
                    sensors_at = time.monotonic()
                self._cond.wait(_POLL_S)
            clock = self._inbox["clock"]
            self._sim_time = self.cfg.use_clock != "never" and clock.arrived_clock_ns is not None
            if self._sim_time:
                self._epoch_ns = clock.arrived_clock_ns
            else:                              # re-zero both clocks together
                self._wall0, self._epoch_ns = time.monotonic(), time.time_ns()
            for box in self._inbox.values():
                box.count_at_start = box.count - (1 if box.new else 0)    # the newest is still to be read
            self._started = True
            self._start_now = self.now()

    def _missing(self, sensors_at: float | None) -> list[str]:
        """Roles whose first message is still awaited (caller holds the lock). With ``use_clock = "auto"``
        the clock is awaited while a writer on it is matched, for at most ``clock_grace_wall_s`` after the
        sensors (``sensors_at``) were in: a matched /clock that says nothing is no clock."""
        missing = [r for r in ("laser", "odometry") if self._inbox[r].msg is None]
        if self._inbox["clock"].msg is None:
            use = self.cfg.use_clock
            in_grace = sensors_at is None or time.monotonic() - sensors_at < self.cfg.clock_grace_wall_s
            if use == "always" or (use == "auto" and in_grace and self._link.matched_writers("clock") > 0):
                missing.append("clock")
        return missing

    def _silence_message(self, missing: list[str]) -> str:
        """One line: what did not arrive, where, and what the robot does publish."""
        wanted = ", ".join(f"{self.topics[r]} ({ROLE_TYPES[r][0]})" for r in missing)
        seen = [f"{t} ({ty})" for t, ty in self._link.published_topics()]
        has = f"; on this domain are published: {', '.join(seen)}" if seen else "; nothing is published on this domain"
        return (f"no messages from the robot within {self.cfg.first_message_wall_s:g} s on DDS domain {self.domain}: "
                f"nothing on {wanted}{has} (topics: [robot.ros2] or --preset)")

    # -------------------------------------------------------------- RobotIO
    def read_laser_data(self) -> LaserData | None:
        """The newest scan (robot frame, on the interface's clock), or None when none arrived since the last call."""
        with self._cond:
            box = self._inbox["laser"]
            if not box.new:
                return None
            box.new = False
            msg, wall, clock_ns = box.msg, box.arrived_wall, box.arrived_clock_ns
        stamp = self._stamp(msg.header, wall, clock_ns)
        self.scan_delivery_ms.append(1e3 * (self._iface_time(wall, clock_ns) - stamp))
        self._scan_read = (stamp, wall)
        return laser_from_msg(msg, stamp, self.cfg.laser_yaw_rad, self.cfg.laser_upside_down)

    def read_odometry_data(self) -> OdometryData | None:
        """The newest odometry (odometry frame, on the interface's clock), or None when none arrived since."""
        with self._cond:
            box = self._inbox["odometry"]
            if not box.new:
                return None
            box.new = False
            msg, wall, clock_ns = box.msg, box.arrived_wall, box.arrived_clock_ns
        return odometry_from_msg(msg, self._stamp(msg.header, wall, clock_ns))

    def send_base_reference(self, vx: float, vy: float, va: float) -> None:
        """Publish the command (robot frame [m/s, m/s, rad/s]); a zero Twist instead while the sensors are stale."""
        if (vx, vy, va) != (0.0, 0.0, 0.0) and self._stale():
            self.commands_zeroed += 1
            vx = vy = va = 0.0
        self._write_twist(vx, vy, va)
        if self._scan_read is not None:
            stamp, wall = self._scan_read
            self.scan_to_command_ms.append(1e3 * (self.now() - stamp))
            self.arrival_to_command_ms.append(1e3 * (time.monotonic() - wall))
            self._scan_read = None

    def speak(self, text: str) -> None:
        """Publish ``text`` on the speak topic (std_msgs/String)."""
        self.spoken.append((self.now(), str(text)))
        self._speak.write(msgs.String(data=str(text)))

    def ok(self) -> bool:
        """False once a stop was requested or the robot went silent for ``silence_wall_s``."""
        if self._stop_reason is not None:
            return False
        if self._started:
            wall = time.monotonic()
            roles = ("laser", "odometry", "clock") if self._sim_time else ("laser", "odometry")
            for role in roles:
                last = self._inbox[role].arrived_wall
                if last is None or wall - last > self.cfg.silence_wall_s:
                    self.silent_topic = self.topics[role]
                    self.request_stop("robot_silent")
                    return False
        return True

    # -------------------------------------------------------------- control
    def request_stop(self, reason: str) -> None:
        """End the run for ``reason`` (the first reason stays); safe in a signal handler."""
        if self._stop_reason is None:
            self._stop_reason = reason
            self._end_now = self.now()

    @property
    def stop_reason(self) -> str | None:
        return self._stop_reason

    def _rates(self, box: _Inbox) -> dict[str, float | None]:
        """A topic's message rate from its first to its last arrival after the start: on the interface's clock
        (``rate_hz``: simulated seconds when the robot's /clock is followed) and on the wall clock."""
        if box.first_wall is None:
            return {"rate_hz": None, "rate_wall_hz": None}
        span_now = self._iface_time(box.arrived_wall, box.arrived_clock_ns) - \
            self._iface_time(box.first_wall, box.first_clock_ns)
        return {"rate_hz": _rate(box.after_start, span_now),
                "rate_wall_hz": _rate(box.after_start, box.arrived_wall - box.first_wall)}

    def _stale(self) -> bool:
        """Is the newest scan or odometry older than ``stale_s`` by its arrival (interface clock)?"""
        if not self._started:
            return True
        now = self.now()
        for role in ("laser", "odometry"):
            box = self._inbox[role]
            if box.arrived_wall is None:
                return True
            if now - self._iface_time(box.arrived_wall, box.arrived_clock_ns) > self.cfg.stale_s:
                return True
        return False

    def _write_twist(self, vx: float, vy: float, va: float) -> None:
        self._cmd.write(twist_msg(vx, vy, va))
        self.commands_sent += 1

    def close(self) -> None:
        """Send a last zero Twist, wait up to ``end_ack_wall_s`` for it to be acknowledged, leave the domain."""
        if self._closed:
            return
        self._closed = True
        self.request_stop("closed")
        self._write_twist(0.0, 0.0, 0.0)
        self._link.close(self.cfg.end_ack_wall_s)

    # --------------------------------------------------------------- report
    def report_fields(self) -> dict:
        """What the interface saw: time base, topics, message counts and rates, frames, latencies."""
        end_now = self._end_now if self._end_now is not None else self.now()
        span_now = max(end_now - self._start_now, 0.0) if self._started else 0.0
        messages = {}
        for role in ("laser", "odometry", "clock"):
            if role == "clock" and self.cfg.use_clock == "never":
                continue
            box = self._inbox[role]
            n = box.count - box.count_at_start if self._started else 0
            messages[role] = {"topic": self.topics[role], "type": ROLE_TYPES[role][0], "received": n,
                              "received_before_start": box.count_at_start if self._started else box.count,
                              **self._rates(box)}
        messages["cmd_vel"] = {"topic": self.topics["cmd_vel"], "type": ROLE_TYPES["cmd_vel"][0],
                               "sent": self.commands_sent, "zeroed_while_stale": self.commands_zeroed}
        messages["speak"] = {"topic": self.topics["speak"], "type": ROLE_TYPES["speak"][0], "sent": len(self.spoken)}
        return {
            "domain_id": self.domain,
            "clock": f"robot {self.topics['clock']}" if self._sim_time else "wall",
            "stamps": self.cfg.stamps,
            "robot_time_s": round(span_now, 3),
            "messages": messages,
            "frames": {"laser": list(self._inbox["laser"].frames), "odometry": list(self._inbox["odometry"].frames),
                       "odometry_child": list(self._inbox["odometry"].child_frames)},
            "scan_to_command_ms": _percentiles(self.scan_to_command_ms),
            "arrival_to_command_ms": _percentiles(self.arrival_to_command_ms),
            "scan_delivery_ms": _percentiles(self.scan_delivery_ms),
            "clock_went_back": self.clock_backwards,
        }


def _rate(n: int, span_s: float) -> float | None:
    """``n`` arrivals over ``span_s`` from the first to the last: ``(n - 1) / span`` [Hz], None if unknown."""
    return round((n - 1) / span_s, 2) if n > 1 and span_s > 0 else None


def _percentiles(values_ms: list[float]) -> dict[str, float] | None:
    """p50, p99, max [ms], or None when nothing was measured (never zeros standing for no value)."""
    return percentiles(values_ms) if values_ms else None


def _remember(frames: list[str], frame: str) -> None:
    if frame not in frames and len(frames) < _MAX_FRAMES:
        frames.append(frame)
