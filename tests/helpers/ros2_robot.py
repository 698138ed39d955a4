"""Shared pieces of the tests over real DDS: loopback only, a domain of the tests' own, a fake ROS 2 robot.

DDS here is cyclonedds on the loopback interface with unicast discovery
(``LOOPBACK_URI``; the loopback interface has no multicast): set in the
environment before any participant exists, so the processes a test starts
inherit it. Each test takes a fresh domain id from :func:`fresh_domain`,
derived from the process id, so parallel test runs (pytest-xdist workers,
two checkouts) do not hear each other.

:class:`FakeRobot` is a ROS 2 robot in the test process: PICO standing in a
square room (the scans of :mod:`tests.scenes`), with odometry and, if asked,
a ``/clock``; it records every Twist and String it receives.
"""
from __future__ import annotations

import itertools
import os
import threading
import time
from dataclasses import dataclass, field

import numpy as np
import pytest

pytest.importorskip("cyclonedds", reason="the ROS 2 tests need PyPI cyclonedds")

from pico_bt.robot.io import OdometryData  # noqa: E402
from pico_bt.robot.ros2 import msgs  # noqa: E402
from pico_bt.robot.ros2.config import Ros2Config  # noqa: E402
from pico_bt.robot.ros2.convert import command_from_twist, odometry_msg, scan_msg, time_from_ns  # noqa: E402
from pico_bt.robot.ros2.dds import Link  # noqa: E402
from pico_bt.robot.ros2.names import resolve  # noqa: E402
from pico_bt.robot.ros2.qos import clock_writer_qos, command_qos, sensor_qos, sensor_writer_qos  # noqa: E402
from scenes import laser_from, square_room  # noqa: E402

#: cyclonedds on loopback only, discovery by unicast to 127.0.0.1 (see the module's docstring)
LOOPBACK_URI = ("<CycloneDDS><Domain><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
                "<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
                "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery></Domain></CycloneDDS>")
os.environ["CYCLONEDDS_URI"] = os.environ.get("PICO_TEST_CYCLONEDDS_URI", LOOPBACK_URI)

_domains = itertools.count()
#: test domains are 100..229: clear of 0 (a ROS 2 installation's default) and within ROS 2's 0..232
_FIRST_DOMAIN, _N_DOMAINS = 100, 130


def fresh_domain() -> int:
    """A DDS domain id no other test process is likely to use at the same moment."""
    return _FIRST_DOMAIN + (os.getpid() * 7 + next(_domains)) % _N_DOMAINS


def dds_env(domain: int) -> dict[str, str]:
    """The environment for a ``pico`` process of a test: this checkout first, loopback DDS, the domain."""
    env = dict(os.environ)
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))   # the checkout
    env["PYTHONPATH"] = root + os.pathsep + env.get("PYTHONPATH", "")
    env["ROS_DOMAIN_ID"] = str(domain)
    env["MPLBACKEND"] = "Agg"
    return env


@dataclass
class Received:
    """What the fake robot heard: (time.monotonic(), command) and (time.monotonic(), text)."""

    twists: list[tuple[float, tuple[float, float, float]]] = field(default_factory=list)
    words: list[tuple[float, str]] = field(default_factory=list)


class FakeRobot:
    """A ROS 2 robot in the test process: PICO in a 4 m square room, standing at its centre.

    ``clock=True``: it also publishes ``/clock``; its ROS time is then
    ``CLOCK_EPOCH_NS + t`` for the ``t`` given to :meth:`publish` (else this
    computer's clock). ``topics``: the [robot.ros2] settings it serves.
    """

    CLOCK_EPOCH_NS = 1_000 * 10**9

    def __init__(self, domain: int, cfg: Ros2Config | None = None, clock: bool = False) -> None:
        self.cfg = cfg or Ros2Config()
        self.clock = clock
        self.received = Received()
        self._lock = threading.Lock()
        topics = {role: resolve(name, self.cfg.namespace) for role, name in self.cfg.topics().items()}
        self.link = Link(domain, self._arrived)
        self.link.add_writer("laser", topics["laser"], msgs.LaserScan, sensor_writer_qos(5))
        self.link.add_writer("odometry", topics["odometry"], msgs.Odometry, sensor_writer_qos(5))
        if clock:
            self.link.add_writer("clock", topics["clock"], msgs.Clock, clock_writer_qos())
        self.link.add_reader("cmd_vel", topics["cmd_vel"], msgs.Twist, command_qos(10, writer=False))
        self.link.add_reader("speak", topics["speak"], msgs.String, command_qos(10, writer=False))
        self.link.start()
        self.scan = laser_from(square_room(4.0).segments, (0.0, 0.0, 0.3), rng=np.random.default_rng(0))
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self.stopped_at: float | None = None          # time.monotonic() of the last message published

    def _arrived(self, role: str, samples: list, wall: float) -> None:
        with self._lock:
            if role == "cmd_vel":
                self.received.twists += [(wall, command_from_twist(s)) for s in samples]
            else:
                self.received.words += [(wall, s.data) for s in samples]

    def twists(self) -> list[tuple[float, float, float]]:
        with self._lock:
            return [c for _w, c in self.received.twists]

    def stamp_ns(self, t_s: float) -> int:
        """ROS time of robot time ``t_s``: on /clock when it has one, else this computer's clock now."""
        return self.CLOCK_EPOCH_NS + round(t_s * 1e9) if self.clock else time.time_ns()

    def publish(self, t_s: float = 0.0, laser: bool = True, odometry: bool = True, stamp_age_s: float = 0.0,
                odometry_age_s: float = 0.0) -> None:
        """One round of messages at robot time ``t_s``: /clock (if any), then the scan and the odometry,
        stamped ``stamp_age_s`` (``odometry_age_s``) before ``t_s``."""
        w = self.link.writers
        if self.clock:
            w["clock"].write(msgs.Clock(clock=time_from_ns(self.stamp_ns(t_s))))
        if laser:
            w["laser"].write(scan_msg(self.scan, self.stamp_ns(t_s) - round(stamp_age_s * 1e9), "pico/laser", 1 / 30))
        if odometry:
            w["odometry"].write(odometry_msg(OdometryData(0.0, 0.0, 0.0, 0.0),
                                             self.stamp_ns(t_s) - round(odometry_age_s * 1e9), "odom", "base_link"))

    def start(self, rate_hz: float = 30.0, speed: float = 1.0, laser: bool = True, odometry: bool = True,
              for_s: float | None = None) -> None:
        """Publish on a thread at ``rate_hz`` of robot time, ``speed`` robot seconds per wall second, for
        ``for_s`` wall seconds (None: until :meth:`stop`)."""
        def loop() -> None:
            t0, k = time.monotonic(), 0
            while not self._stop.is_set():
                if for_s is not None and time.monotonic() - t0 > for_s:
                    break
                self.publish(k / rate_hz, laser=laser, odometry=odometry)
                self.stopped_at = time.monotonic()
                k += 1
                self._stop.wait(max(0.0, t0 + k / rate_hz / speed - time.monotonic()))
        self._stop.clear()
        self._thread = threading.Thread(target=loop, daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Stop publishing (the robot goes silent)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()

    def wait_matched(self, timeout_s: float = 10.0) -> None:
        """Wait until a bridge's readers and writers have matched this robot's (discovery done)."""
        end = time.monotonic() + timeout_s
        roles = ("laser", "odometry", "clock") if self.clock else ("laser", "odometry")
        while time.monotonic() < end:
            if all(self.link.matched_readers(r) for r in roles) and self.link.matched_writers("cmd_vel"):
                return
            time.sleep(0.02)
        raise AssertionError("the bridge and the fake robot did not discover each other")

    def wait_for_twists(self, n: int, timeout_s: float = 20.0) -> bool:
        """Wait until ``n`` Twists have arrived."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if len(self.twists()) >= n:
                return True
            time.sleep(0.02)
        return False

    def close(self) -> None:
        self.stop()
        self.link.close()


class FakeController:
    """The controller's side of a link in the test process: it reads scans and odometry, may send Twists and
    words, and records what it read (odometry as (x, y, a, stamp ns))."""

    def __init__(self, domain: int, cfg: Ros2Config | None = None) -> None:
        self.cfg = cfg or Ros2Config()
        topics = {role: resolve(name, self.cfg.namespace) for role, name in self.cfg.topics().items()}
        self._lock = threading.Lock()
        self.scans = 0
        self.odometry: list[tuple[float, float, float, int]] = []
        self.link = Link(domain, self._arrived)
        self.link.add_reader("laser", topics["laser"], msgs.LaserScan, sensor_qos(5))
        self.link.add_reader("odometry", topics["odometry"], msgs.Odometry, sensor_qos(5))
        self.link.add_writer("cmd_vel", topics["cmd_vel"], msgs.Twist, command_qos(10, writer=True))
        self.link.add_writer("speak", topics["speak"], msgs.String, command_qos(10, writer=True))
        self.link.start()

    def _arrived(self, role: str, samples: list, wall: float) -> None:
        from pico_bt.robot.ros2.convert import time_to_ns, yaw_from_quaternion
        with self._lock:
            if role == "laser":
                self.scans += len(samples)
            else:
                for s in samples:
                    p, q = s.pose.pose.position, s.pose.pose.orientation
                    self.odometry.append((p.x, p.y, yaw_from_quaternion(q.x, q.y, q.z, q.w),
                                          time_to_ns(s.header.stamp)))

    def send(self, vx: float, vy: float, va: float) -> None:
        from pico_bt.robot.ros2.convert import twist_msg
        self.link.writers["cmd_vel"].write(twist_msg(vx, vy, va))

    def say(self, text: str) -> None:
        self.link.writers["speak"].write(msgs.String(data=text))

    def wait_for_scans(self, n: int, timeout_s: float = 20.0) -> bool:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            with self._lock:
                if self.scans >= n:
                    return True
            time.sleep(0.02)
        return False

    def close(self) -> None:
        self.link.close()


class CommandListener:
    """A third party on the link (as ``ros2 topic echo /pico/cmd_vel`` would be): every Twist it hears."""

    def __init__(self, domain: int, cfg: Ros2Config | None = None) -> None:
        cfg = cfg or Ros2Config()
        self._lock = threading.Lock()
        self.twists: list[tuple[float, float, float]] = []
        self.link = Link(domain, self._arrived)
        self.link.add_reader("cmd_vel", resolve(cfg.cmd_vel_topic, cfg.namespace), msgs.Twist,
                             command_qos(100, writer=False))
        self.link.start()

    def _arrived(self, role: str, samples: list, wall: float) -> None:
        with self._lock:
            self.twists += [command_from_twist(s) for s in samples]

    def close(self) -> None:
        self.link.close()
