"""The simulator as a ROS 2 robot: its scans, odometry and ``/clock`` out over DDS, Twist and speech in.

:class:`SimServer` drives a :class:`sim.simulator.Simulator` on the wall clock
(``speed`` simulated seconds per wall second) in whole physics steps. Before
each step it applies what arrived: the newest Twist (it holds until the next,
as on PICO) and then the words said, in order, so the hospital's rules judge
"I am parked!" and "I found the object!" as ``pico run`` does. After each step
it publishes what the simulator made due: the scan (cast then), the odometry,
and ``/clock`` at ``clock_rate_hz`` of simulated time. The simulator's own
timing (latencies, jitter, dropped scans, every fault of ``[sim.faults]``)
applies unchanged: it decides when a message is delivered, and delivered is
when it goes on the wire.

When the run has ended the robot stands for ``linger_wall_s`` more, still
publishing (its last scan and odometry, ``/clock`` running on), as a real
robot would after the referee's whistle: the controller sees the end and can
reach its own final state. Nothing it sends then is scored.

ROS time here is the wall clock at the start plus the simulated time: at
speed 1 the stamps look like a real robot's, at any speed ``/clock`` carries
them. A step that runs late is caught up (several steps at once, their
messages sent late with their own stamps), as a driver that stalls delivers
old scans; the largest lag is reported.

The run is scored by the simulator's rule book, as ``pico run`` scores it;
:meth:`SimServer.report_fields` is the serving side's part of report.json.
This module imports the robot interface's message types and conversions, never
the controller (``tests/test_architecture.py``).
"""
from __future__ import annotations

import math
import sys
import threading
import time
from typing import TextIO

from pico_bt.robot.io import OdometryData
from pico_bt.robot.ros2 import msgs
from pico_bt.robot.ros2.config import Ros2Config, domain_id
from pico_bt.robot.ros2.convert import NS_PER_S, command_from_twist, odometry_msg, scan_msg, time_from_ns
from pico_bt.robot.ros2.dds import Link
from pico_bt.robot.ros2.names import resolve
from pico_bt.robot.ros2.qos import clock_writer_qos, command_qos, sensor_writer_qos
from sim.config import ServeConfig
from sim.simulator import Simulator

__all__ = ["SimServer", "INTERRUPTED"]

INTERRUPTED = "interrupted"
#: how often waits look at a stop request [s]
_POLL_S = 0.05


class SimServer:
    """A simulator on DDS (see the module's docstring). ``domain`` overrides ``[robot.ros2] domain_id``."""

    def __init__(self, sim: Simulator, ros2: Ros2Config, serve: ServeConfig, domain: int | None = None,
                 stream: TextIO | None = None, on_publish=None) -> None:
        self.sim, self.ros2, self.serve = sim, ros2, serve
        #: called after each step that put a scan or odometry on the wire, with the simulated time [s], that
        #: scan and odometry (None: none this step), the command the robot holds and the words heard since
        #: (the served run's logs: pico sim serve --log, --live)
        self.on_publish = on_publish
        self._holding: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self._said: list[str] = []                    # words heard since the last on_publish
        self.stream = stream if stream is not None else sys.stdout
        self.domain = domain_id(ros2) if domain is None else domain
        self.topics = {role: resolve(name, ros2.namespace) for role, name in ros2.topics().items()}
        self._lock = threading.Lock()
        self._command: tuple[float, float, float] | None = None     # the newest Twist not applied yet
        self._speech: list[str] = []
        self._stop_reason: str | None = None
        self.received = {"cmd_vel": 0, "speak": 0}
        self.sent = {"laser": 0, "odometry": 0, "clock": 0}
        self.sent_after_end = {"laser": 0, "odometry": 0, "clock": 0}
        self.lag_max_s = 0.0
        self.waited_wall_s = 0.0
        self.wall_s = 0.0
        self._lag_warned = False
        self._epoch_ns = 0
        self._last_odom: OdometryData | None = None
        self._link = Link(self.domain, self._arrived)
        sensor = sensor_writer_qos(serve.sensor_depth)
        self._link.add_writer("laser", self.topics["laser"], msgs.LaserScan, sensor)
        self._link.add_writer("odometry", self.topics["odometry"], msgs.Odometry, sensor)
        self._link.add_writer("clock", self.topics["clock"], msgs.Clock, clock_writer_qos())
        reader = command_qos(ros2.command_depth, writer=False)
        self._link.add_reader("cmd_vel", self.topics["cmd_vel"], msgs.Twist, reader)
        self._link.add_reader("speak", self.topics["speak"], msgs.String, reader)
        self._link.start()

    def _arrived(self, role: str, samples: list, wall: float) -> None:
        """Receiving thread: keep the newest command and every word said."""
        with self._lock:
            self.received[role] += len(samples)
            if role == "cmd_vel":
                self._command = command_from_twist(samples[-1])
            else:
                self._speech.extend(str(s.data) for s in samples)

    def request_stop(self, reason: str) -> None:
        """End the run (the first reason stays); safe in a signal handler."""
        if self._stop_reason is None:
            self._stop_reason = reason

    @property
    def stop_reason(self) -> str | None:
        return self._stop_reason

    # ------------------------------------------------------------------ run
    def wait_for_reader(self) -> bool:
        """Block until a reader of the scan topic has matched (unless ``wait_for_reader`` is off); False if a
        stop came first."""
        t0 = time.monotonic()
        while self.serve.wait_for_reader and self._link.matched_readers("laser") == 0:
            if self._stop_reason is not None:
                break
            time.sleep(_POLL_S)
        self.waited_wall_s = time.monotonic() - t0
        return self._stop_reason is None

    def run(self) -> None:
        """Serve until the simulator's run ends or a stop is requested (then the outcome is ``interrupted``)."""
        sim, speed = self.sim, self.serve.speed
        dt = sim.config.base.physics_step_s
        clock_period = 1.0 / self.serve.clock_rate_hz
        self._epoch_ns = time.time_ns()
        wall0 = time.monotonic()
        next_clock = 0.0
        self._publish_due(next_clock_due=True)
        next_clock += clock_period
        while sim.ok():
            if self._stop_reason is not None:
                sim.end(INTERRUPTED)
                break
            target = speed * (time.monotonic() - wall0)
            self._note_lag(target - sim.time_s)
            while sim.ok() and sim.time_s + 0.5 * dt <= target:
                self._apply_inputs()
                sim.advance(dt)
                due = sim.time_s >= next_clock - 1e-9
                if due:                             # the next period boundary after now
                    next_clock = (math.floor(sim.time_s / clock_period + 1e-9) + 1) * clock_period
                self._publish_due(due)
            wait = wall0 + (sim.time_s + dt) / speed - time.monotonic()
            if wait > 0:
                time.sleep(min(wait, _POLL_S))
        self.wall_s = time.monotonic() - wall0        # what arrives after the end is not the run's (as in pico run)
        if self._stop_reason is None:
            self._linger(clock_period)

    def _linger(self, clock_period: float) -> None:
        """The run is over: the robot stands for ``linger_wall_s``, its last scan and odometry sent again at
        their rates with the time running on (ROS time past the end), commands and words dropped."""
        sim, speed = self.sim, self.serve.speed
        end_s, wall0 = sim.time_s, time.monotonic()
        scan, odom = sim.newest_scan(), sim.odometry_pose
        scan_period, odom_period = 1.0 / sim.config.laser.rate_hz, 1.0 / sim.config.odometry.rate_hz
        w = self._link.writers
        next_clock = next_scan = next_odom = 0.0
        while self._stop_reason is None and (wall := time.monotonic() - wall0) < self.serve.linger_wall_s:
            t = speed * wall                            # simulated time since the end
            stamp = self._stamp_ns(end_s + t)
            if t >= next_clock:
                w["clock"].write(msgs.Clock(clock=time_from_ns(stamp)))
                next_clock += clock_period
                self.sent_after_end["clock"] += 1
            if scan is not None and t >= next_scan:
                w["laser"].write(scan_msg(scan, stamp, self.ros2.laser_frame, scan_period))
                next_scan += scan_period
                self.sent_after_end["laser"] += 1
            if t >= next_odom:
                w["odometry"].write(odometry_msg(OdometryData(odom.x, odom.y, odom.a, end_s + t), stamp,
                                                 self.ros2.odometry_frame, self.ros2.base_frame))
                next_odom += odom_period
                self.sent_after_end["odometry"] += 1
            time.sleep(min(clock_period, scan_period) / speed / 2)
        with self._lock:                                # what came in after the end is not the run's
            self._command, self._speech = None, []

    def _apply_inputs(self) -> None:
        """The newest command, then the words said since the last step, in order."""
        with self._lock:
            command, self._command = self._command, None
            speech, self._speech = self._speech, []
        if command is not None:
            self.sim.send_base_reference(*command)
            self._holding = tuple(command)
        for text in speech:
            print(f"  said at {self.sim.time_s:.1f} s: {text}", file=self.stream, flush=True)
            self._said.append(text)
            self.sim.speak(text)

    def _stamp_ns(self, t_s: float) -> int:
        """ROS time of simulated time ``t_s``: the wall clock at the start plus ``t_s``."""
        return self._epoch_ns + round(t_s * NS_PER_S)

    def _publish_due(self, next_clock_due: bool) -> None:
        """Put on the wire what the simulator delivered in the last step, and /clock when due."""
        sim, w = self.sim, self._link.writers
        if next_clock_due:
            w["clock"].write(msgs.Clock(clock=time_from_ns(self._stamp_ns(sim.time_s))))
            self.sent["clock"] += 1
        laser = sim.read_laser_data()
        if laser is not None:
            w["laser"].write(scan_msg(laser, self._stamp_ns(laser.timestamp), self.ros2.laser_frame,
                                      1.0 / sim.config.laser.rate_hz))
            self.sent["laser"] += 1
        odom = sim.read_odometry_data()
        if odom is not None:
            w["odometry"].write(odometry_msg(odom, self._stamp_ns(odom.timestamp), self.ros2.odometry_frame,
                                             self.ros2.base_frame, self._odometry_twist(odom)))
            self.sent["odometry"] += 1
        if self.on_publish is not None and (laser is not None or odom is not None):
            said, self._said = self._said, []
            self.on_publish(sim.time_s, laser, odom, self._holding, said)

    def _odometry_twist(self, odom: OdometryData) -> tuple[float, float, float]:
        """The twist the odometry measured since its last message, in the robot frame [m/s, m/s, rad/s]:
        the pose difference turned by -a, over the time between them (zero for the first)."""
        last, self._last_odom = self._last_odom, odom
        if last is None or not odom.timestamp > last.timestamp:
            return (0.0, 0.0, 0.0)
        dt = odom.timestamp - last.timestamp
        dx, dy = odom.x - last.x, odom.y - last.y
        c, s = math.cos(odom.a), math.sin(odom.a)
        return ((c * dx + s * dy) / dt, (-s * dx + c * dy) / dt, math.remainder(odom.a - last.a, 2 * math.pi) / dt)

    def _note_lag(self, lag_s: float) -> None:
        self.lag_max_s = max(self.lag_max_s, lag_s)
        if lag_s > self.serve.lag_warn_s and not self._lag_warned:
            self._lag_warned = True
            print(f"pico sim serve: the simulation is {lag_s:.2f} s behind the wall clock at speed "
                  f"{self.serve.speed:g} (this machine cannot keep up; the lag is in report.json)", file=sys.stderr)

    def close(self) -> None:
        """Leave the domain."""
        self._link.close()

    def report_fields(self) -> dict:
        """The serving side's part of report.json: where it served, what went over the wire, how it kept time."""
        sim_time = self.sim.time_s
        return {
            "robot": "sim serve (ROS 2)",
            "domain_id": self.domain,
            "speed": self.serve.speed,
            "topics": dict(self.topics),
            "messages": {**{role: {"sent": self.sent[role], "sent_after_end": self.sent_after_end[role]}
                            for role in ("laser", "odometry", "clock")},
                         "cmd_vel": {"received": self.received["cmd_vel"]},
                         "speak": {"received": self.received["speak"]}},
            "waited_for_reader_wall_s": round(self.waited_wall_s, 3),
            "wall_time_s": round(self.wall_s, 3),
            "realtime_factor": round(sim_time / self.wall_s, 2) if self.wall_s > 0 else None,
            "lag_max_s": round(self.lag_max_s, 3),
        }
