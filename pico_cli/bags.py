"""Robot recordings in ROS's own formats, through PyPI ``rosbags`` (no ROS installation needed).

Writing (:class:`BagWriter`, an observer of the control loop): a ROS 2 bag
folder (MCAP storage, CDR, the Jazzy message definitions), or a ROS 1 ``.bag``
file (Noetic definitions). Topics and types:

===================  =======================  ==================================================================
``/pico/laser``      sensor_msgs/LaserScan    every scan, stamped when it was taken, frame ``base_link``
``/pico/odom``       nav_msgs/Odometry        every odometry message, frame ``odom``, child ``base_link``
``/pico/cmd_vel``    geometry_msgs/Twist      the command of each tick (robot frame)
``/pico/speak``      std_msgs/String          what the controller said
``/pico/state``      std_msgs/String          the planning state, when it changes
``/tf``              tf2_msgs/TFMessage       each tick: ``odom -> base_link`` (the controller's pose belief),
                                              ``odom -> odometry`` (the raw odometry); in a simulated run also
                                              ``world -> odom`` (the true start) and ``world -> truth``
===================  =======================  ==================================================================

A message's record time is when the robot's interface received it (for a
scan: when it was delivered, its header stamp when it was taken; for the
rest: the tick's time), on the run's clock [ns]. A ROS 2 bag's
``custom_data`` names the task, the strategy and the controller's settings, so
:mod:`pico_cli.openloop` can build the same controller.

Which scans and odometry: what the tick read (:meth:`BagWriter.on_tick`), or,
fed by :class:`PublishedMessages`, every message the robot published, as
``ros2 bag record`` beside the robot would have them (the 2019 laser's 40 Hz
against the loop's 20 Hz).

Reading (:func:`read_bag`): ROS 1 ``.bag`` files, ROS 2 bag folders (MCAP
or sqlite3 storage), the LaserScan, Odometry and Twist topics, checked;
anything wrong is one :class:`~pico_bt.common.errors.UserError` line.
"""
from __future__ import annotations

import json
import math
import shutil
import struct
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np

from pico_bt.common.errors import UserError
from pico_bt.robot.io import Beliefs, Clock, LaserData, OdometryData, RobotIO
from pico_bt.robot.loop import RunEnd, TickRecord

LASER, ODOM, CMD, SPEAK, STATE, TF = "/pico/laser", "/pico/odom", "/pico/cmd_vel", "/pico/speak", "/pico/state", "/tf"
LASER_TYPE, ODOM_TYPE = "sensor_msgs/msg/LaserScan", "nav_msgs/msg/Odometry"
TWIST_TYPE, STRING_TYPE, TF_TYPE = "geometry_msgs/msg/Twist", "std_msgs/msg/String", "tf2_msgs/msg/TFMessage"
TOPICS = {LASER: LASER_TYPE, ODOM: ODOM_TYPE, CMD: TWIST_TYPE, SPEAK: STRING_TYPE, STATE: STRING_TYPE, TF: TF_TYPE}
#: frames, as in run.mcap (pico_cli.runlog)
WORLD, ODOM_FRAME, BASE, ODOMETRY, TRUTH = "world", "odom", "base_link", "odometry", "truth"
#: custom_data keys of a ROS 2 bag this project wrote
TASK_KEY, STRATEGY_KEY, CONFIG_KEY, HINT_KEY = "pico.task", "pico.strategy", "pico.controller_config", "pico.hint"
#: a LaserScan's ranges may differ by this many beams from what its angles say: PICO 2018 reports an
#: increment of 4/999 rad for 1000 beams 0.004 rad apart (3.996 rad / (4/999) + 1 = 999 beams)
BEAM_COUNT_SLACK = 1.5


def _time(t_ns: int, time_type):
    return time_type(sec=int(t_ns // 1_000_000_000), nanosec=int(t_ns % 1_000_000_000))


def to_ns(t_s: float) -> int:
    """Seconds to whole nanoseconds (rounded; a stamp that is not finite or below 0 becomes 0)."""
    return int(round(t_s * 1e9)) if math.isfinite(t_s) and t_s > 0 else 0


def quaternion_z(a: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by ``a`` [rad] about z."""
    return 0.0, 0.0, math.sin(a / 2), math.cos(a / 2)


def yaw(x: float, y: float, z: float, w: float) -> float:
    """The rotation about z [rad] of a unit quaternion: ``atan2(2 (w z + x y), 1 - 2 (y^2 + z^2))``."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


class _Truth(Protocol):
    start: object

    def pose(self): ...


class BagWriter:
    """Writes a run as a ROS bag (see the module): a ROS 2 folder (named as you like: ``run.bag``), or with
    ``ros1`` a ROS 1 ``.bag`` file; a ROS 2 bag's ``storage`` is ``mcap`` (the default) or ``sqlite3``.

    A loop observer: :meth:`on_tick` writes the command, speech, state changes and frames of each tick and,
    with ``record_reads`` (the default), the scan and odometry the tick read; :meth:`write_laser` and
    :meth:`write_odometry` take messages from elsewhere (:class:`PublishedMessages`). ``truth`` (a
    :class:`pico_cli.runlog.GroundTruth`) adds the world frames; ``custom`` is the ROS 2 bag's custom_data.
    """

    def __init__(self, path: str | Path, record_reads: bool = True, truth: _Truth | None = None,
                 scan_time_s: float = 0.0, custom: dict[str, str] | None = None, ros1: bool = False,
                 storage: str = "mcap") -> None:
        from rosbags.typesys import Stores, get_typestore

        self.path = Path(path)
        self.ros1 = ros1
        self.record_reads, self.truth, self.scan_time_s = record_reads, truth, float(scan_time_s)
        if self.path.exists():
            _remove_bag(self.path)
        if self.ros1:
            from rosbags.rosbag1 import Writer as Writer1
            from rosbags.typesys import get_types_from_msg
            self._store = get_typestore(Stores.ROS1_NOETIC)
            # Noetic's store in rosbags has no tf2_msgs; its one message, as tf2_msgs/msg/TFMessage.msg defines it
            self._store.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", TF_TYPE))
            self._writer = Writer1(self.path)
            self._serialize = self._store.serialize_ros1
        else:
            from rosbags.rosbag2 import StoragePlugin, Writer as Writer2
            self._store = get_typestore(Stores.ROS2_JAZZY)
            plugin = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}[storage]
            self._writer = Writer2(self.path, version=Writer2.VERSION_LATEST, storage_plugin=plugin)
            self._serialize = self._store.serialize_cdr
            for key, value in (custom or {}).items():
                self._writer.set_custom_data(key, value)
        self._writer.open()
        self._types = self._store.types
        self._conns = {topic: self._writer.add_connection(topic, msgtype, typestore=self._store)
                       for topic, msgtype in TOPICS.items()}
        self._state: str | None = None
        self._odometry: OdometryData | None = None
        self._seq = 0
        self.counts = {topic: 0 for topic in TOPICS}
        self.closed = False

    # -- messages -----------------------------------------------------------------------------------------------
    def _header(self, t_ns: int, frame: str):
        Header, Time = self._types["std_msgs/msg/Header"], self._types["builtin_interfaces/msg/Time"]
        if self.ros1:
            self._seq += 1
            return Header(seq=self._seq, stamp=_time(t_ns, Time), frame_id=frame)
        return Header(stamp=_time(t_ns, Time), frame_id=frame)

    def _write(self, topic: str, t_ns: int, msg) -> None:
        self._writer.write(self._conns[topic], t_ns, self._serialize(msg, TOPICS[topic]))
        self.counts[topic] += 1

    def write_laser(self, laser: LaserData, t_s: float) -> None:
        """A scan the robot's interface received at ``t_s`` [s], stamped ``laser.timestamp`` (float32 fields,
        as a LaserScan has them)."""
        msg = self._types[LASER_TYPE](
            header=self._header(to_ns(laser.timestamp), BASE), angle_min=float(laser.angle_min),
            angle_max=float(laser.angle_max), angle_increment=float(laser.angle_increment), time_increment=0.0,
            scan_time=self.scan_time_s, range_min=float(laser.range_min), range_max=float(laser.range_max),
            ranges=np.asarray(laser.ranges, np.float32), intensities=np.zeros(0, np.float32))
        self._write(LASER, to_ns(t_s), msg)

    def write_odometry(self, odom: OdometryData, t_s: float) -> None:
        """Odometry received at ``t_s`` [s], stamped ``odom.timestamp``: the pose in ``odom``, no twist."""
        T = self._types
        qx, qy, qz, qw = quaternion_z(float(odom.a))
        pose = T["geometry_msgs/msg/PoseWithCovariance"](
            pose=T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=float(odom.x), y=float(odom.y), z=0.0),
                                             orientation=T["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw)),
            covariance=np.zeros(36))
        twist = T["geometry_msgs/msg/TwistWithCovariance"](twist=self._twist(0.0, 0.0, 0.0), covariance=np.zeros(36))
        msg = T[ODOM_TYPE](header=self._header(to_ns(odom.timestamp), ODOM_FRAME), child_frame_id=BASE,
                           pose=pose, twist=twist)
        self._odometry = odom
        self._write(ODOM, to_ns(t_s), msg)

    def _twist(self, vx: float, vy: float, va: float):
        V = self._types["geometry_msgs/msg/Vector3"]
        return self._types[TWIST_TYPE](linear=V(x=float(vx), y=float(vy), z=0.0), angular=V(x=0.0, y=0.0, z=float(va)))

    def _string(self, topic: str, t_ns: int, text: str) -> None:
        self._write(topic, t_ns, self._types[STRING_TYPE](data=str(text)))

    def _transforms(self, t_ns: int, beliefs: Beliefs) -> None:
        T = self._types

        def tf(parent: str, child: str, x: float, y: float, a: float):
            qx, qy, qz, qw = quaternion_z(float(a))
            return T["geometry_msgs/msg/TransformStamped"](
                header=self._header(t_ns, parent), child_frame_id=child,
                transform=T["geometry_msgs/msg/Transform"](
                    translation=T["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=0.0),
                    rotation=T["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw)))

        tfs = [tf(ODOM_FRAME, BASE, *_finite(beliefs.pose))]
        odo = beliefs.odometry_pose
        if odo is None and self._odometry is not None:
            odo = (self._odometry.x, self._odometry.y, self._odometry.a)
        if odo is not None:
            tfs.append(tf(ODOM_FRAME, ODOMETRY, *_finite(odo)))
        if self.truth is not None:
            s, p = self.truth.start, self.truth.pose()
            tfs += [tf(WORLD, ODOM_FRAME, s.x, s.y, s.a), tf(WORLD, TRUTH, p.x, p.y, p.a)]
        self._write(TF, t_ns, T[TF_TYPE](transforms=tfs))

    # -- the loop's observer ------------------------------------------------------------------------------------
    def on_tick(self, r: TickRecord) -> None:
        t_ns = to_ns(r.t_s)
        if self.record_reads:
            if r.laser is not None:
                self.write_laser(r.laser, r.t_s)
            if r.odom is not None:
                self.write_odometry(r.odom, r.t_s)
        self._write(CMD, t_ns, self._twist(r.command.vx, r.command.vy, r.command.va))
        for text in r.command.say:
            self._string(SPEAK, t_ns, text)
        if r.beliefs.state != self._state:
            self._state = r.beliefs.state
            self._string(STATE, t_ns, r.beliefs.state)
        self._transforms(t_ns, r.beliefs)

    def on_end(self, end: RunEnd) -> None:
        if end.beliefs is not None and not self.closed:
            self._transforms(to_ns(end.t_s), end.beliefs)
        self.close()

    def close(self) -> None:
        """Finish the bag (ROS 2: metadata.yaml); idempotent."""
        if not self.closed:
            self.closed = True
            self._writer.close()


class _FolderPath(type(Path())):
    """A ROS 2 bag folder's path, to rosbags' AnyReader: it tells ROS 1 from ROS 2 by the suffix ``.bag``,
    which a ROS 2 folder may have too (``run.bag/``); a folder is ROS 2 whatever its name."""

    @property
    def suffix(self) -> str:
        return ""


def _remove_bag(path: Path) -> None:
    """Remove a bag this project would overwrite: a ``.bag`` file, or a folder holding a ROS 2 bag (its
    metadata.yaml, or nothing). Anything else in the way is the user's: UserError."""
    if path.is_dir():
        if (path / "metadata.yaml").exists() or not any(path.iterdir()):
            shutil.rmtree(path)
            return
        raise UserError(f"{path} is a folder but not a ROS 2 bag: the run will not overwrite it")
    if path.suffix == ".bag" and path.is_file():
        path.unlink()
        return
    raise UserError(f"{path} exists and is not a bag: the run will not overwrite it")


def _finite(p) -> tuple[float, float, float]:
    return tuple(float(v) if math.isfinite(float(v)) else 0.0 for v in p)


def custom_data(task: str, strategy: str, controller_config, hint=None) -> dict[str, str]:
    """The custom_data of a run's bag: enough to build the same controller (:func:`controller_from_bag`)."""
    data = {TASK_KEY: task, STRATEGY_KEY: strategy, CONFIG_KEY: json.dumps(asdict(controller_config))}
    if hint is not None:
        data[HINT_KEY] = json.dumps(hint)
    return data


# --- every message the robot published ---------------------------------------------------------------------------

class MessageSink(Protocol):
    def write_laser(self, laser: LaserData, t_s: float) -> None: ...

    def write_odometry(self, odom: OdometryData, t_s: float) -> None: ...


class _SteppingClock:
    """The robot's clock, let pass ``step_s`` at a time so every message is seen when it arrives."""

    def __init__(self, owner: "PublishedMessages", step_s: float) -> None:
        self._owner, self._step_s = owner, step_s

    def now(self) -> float:
        return self._owner.io.clock.now()

    def sleep(self, seconds: float) -> None:
        io = self._owner.io
        target = io.clock.now() + seconds - 1e-9
        while io.clock.now() < target and io.ok():
            io.clock.sleep(self._step_s)
            if io.ok():          # what comes in the step the run ends in, no tick will read: not recorded
                self._owner.poll()


class PublishedMessages:
    """A :class:`pico_bt.robot.io.RobotIO` between a robot and the loop that sees every message the robot publishes.

    A recorder subscribed to the robot's topics gets every scan and odometry
    message; the loop, through emc::IO, only the newest since its last read.
    This keeps both: after every ``step_s`` of the robot's clock (the
    simulator's physics step) it takes what arrived, hands it to each sink with
    its arrival time, and keeps the newest for the loop's next read. The loop
    reads exactly what it would read from the robot itself. Messages of the
    step in which the run ends are not taken: no tick reads them.
    """

    def __init__(self, io: RobotIO, step_s: float, sinks: list[MessageSink]) -> None:
        self.io, self.sinks = io, sinks
        self.clock: Clock = _SteppingClock(self, step_s)
        self._laser: LaserData | None = None
        self._odom: OdometryData | None = None

    def poll(self) -> None:
        """Take what arrived since the last poll; every sink gets it at the robot's time now."""
        laser, odom = self.io.read_laser_data(), self.io.read_odometry_data()
        t = self.io.clock.now()
        if laser is not None:
            self._laser = laser
            for sink in self.sinks:
                sink.write_laser(laser, t)
        if odom is not None:
            self._odom = odom
            for sink in self.sinks:
                sink.write_odometry(odom, t)

    def read_laser_data(self) -> LaserData | None:
        self.poll()
        laser, self._laser = self._laser, None
        return laser

    def read_odometry_data(self) -> OdometryData | None:
        self.poll()
        odom, self._odom = self._odom, None
        return odom

    def send_base_reference(self, vx: float, vy: float, va: float) -> None:
        self.io.send_base_reference(vx, vy, va)

    def speak(self, text: str) -> None:
        self.io.speak(text)

    def ok(self) -> bool:
        return self.io.ok()


# --- reading -----------------------------------------------------------------------------------------------------

@dataclass
class Recording:
    """What :mod:`pico_cli.openloop` needs of a bag, on the bag's clock from its first message [ns].

    ``lasers`` and ``odoms`` are (record time, message) in record-time order; a message's own ``timestamp`` is
    its header stamp on the same clock [s]. ``commands`` are the Twist messages of ``cmd_topic`` (what the
    robot was sent), ``(record time, (vx, vy, va))``; ``speech`` the strings on ``/pico/speak``.
    """

    path: Path
    kind: str
    start_ns: int
    end_ns: int
    topics: dict[str, str]
    laser_topic: str
    odom_topic: str | None
    cmd_topic: str | None
    lasers: list[tuple[int, LaserData]] = field(default_factory=list)
    odoms: list[tuple[int, OdometryData]] = field(default_factory=list)
    commands: list[tuple[int, tuple[float, float, float]]] = field(default_factory=list)
    speech: list[tuple[int, str]] = field(default_factory=list)
    custom: dict[str, str] = field(default_factory=dict)


def bag_path(path: Path) -> Path | None:
    """The bag ``path`` names, or None: not a bag. A ROS 1 ``.bag``; a ROS 2 folder; a storage file inside one
    (its folder); a ROS 2 storage file on its own (``.db3``, or ``.mcap`` of ROS 2 messages: profile ``ros2``
    or CDR channels, not a run log's Foxglove ones)."""
    if path.is_dir():
        return path
    if path.suffix == ".bag":
        return path
    if path.suffix in (".mcap", ".db3") and (path.parent / "metadata.yaml").exists():
        return path.parent
    if path.suffix == ".db3":
        return path
    if path.suffix == ".mcap" and _ros2_mcap(path):
        return path
    return None


def _ros2_mcap(path: Path) -> bool:
    """Is the MCAP file at ``path`` a ROS 2 recording (profile ``ros2``, or a channel in CDR)?"""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader
    try:
        with open(path, "rb") as f:
            reader = make_reader(f)
            if reader.get_header().profile == "ros2":
                return True
            summary = reader.get_summary()
            return summary is not None and any(c.message_encoding == "cdr" for c in summary.channels.values())
    except (OSError, McapError, ValueError, EOFError, struct.error):
        return False


def _pick(path: Path, topics: dict[str, str], wanted: str | None, msgtype: str, what: str, flag: str,
          required: bool) -> str | None:
    """The topic of ``msgtype`` to read: ``wanted`` if given (it must exist and be of that type), else the
    only one; None if there is none and it is not ``required``."""
    if wanted is not None:
        if wanted not in topics:
            raise UserError(f"{path}: {flag} {wanted}: no such topic in the bag (its topics: "
                            f"{', '.join(sorted(topics)) or 'none'})")
        if topics[wanted] != msgtype:
            raise UserError(f"{path}: {flag} {wanted} is a {topics[wanted]}, not a {msgtype}")
        return wanted
    found = sorted(t for t, m in topics.items() if m == msgtype)
    if len(found) > 1:
        raise UserError(f"{path}: {len(found)} {what} topics ({', '.join(found)}): name one with {flag}")
    if not found:
        if required:
            raise UserError(f"{path}: no {what} topic ({msgtype}) in the bag (its topics: "
                            f"{', '.join(f'{t} ({m})' for t, m in sorted(topics.items())) or 'none'})")
        return None
    return found[0]


def _stamp_ns(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def laser_from_msg(msg, start_ns: int) -> LaserData:
    """A LaserScan as :class:`LaserData`, its stamp on the bag's clock [s] from ``start_ns``."""
    return LaserData(range_min=float(msg.range_min), range_max=float(msg.range_max),
                     angle_min=float(msg.angle_min), angle_max=float(msg.angle_max),
                     angle_increment=float(msg.angle_increment),
                     timestamp=(_stamp_ns(msg.header.stamp) - start_ns) * 1e-9,
                     ranges=np.asarray(msg.ranges, np.float32).copy())


def odometry_from_msg(msg, start_ns: int) -> OdometryData:
    """An Odometry message as :class:`OdometryData`: position x, y and the yaw of its orientation."""
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    return OdometryData(float(p.x), float(p.y), yaw(float(q.x), float(q.y), float(q.z), float(q.w)),
                        (_stamp_ns(msg.header.stamp) - start_ns) * 1e-9)


def beam_count_problem(msg) -> str | None:
    """Why a LaserScan's ranges do not fit its angles, or None: ``(angle_max - angle_min) / angle_increment + 1``
    beams, within :data:`BEAM_COUNT_SLACK`."""
    a0, a1, inc, n = float(msg.angle_min), float(msg.angle_max), float(msg.angle_increment), len(msg.ranges)
    if not all(math.isfinite(v) for v in (a0, a1, inc)) or inc == 0.0:
        return f"its angles cannot be placed (angle_min {a0}, angle_max {a1}, angle_increment {inc})"
    expected = (a1 - a0) / inc + 1.0
    if abs(n - expected) > BEAM_COUNT_SLACK:
        return (f"{n} ranges, but its angles say {expected:.0f} beams (from {a0:.4f} to {a1:.4f} rad "
                f"every {inc:.6f} rad)")
    return None


def read_bag(path: str | Path, laser_topic: str | None = None, odom_topic: str | None = None,
             cmd_topic: str | None = None) -> Recording:
    """The scans, odometry and commands of the bag at ``path`` (see :class:`Recording`); UserError (one line)
    for a path that is no readable bag, a bag without the topics, or a LaserScan that does not fit its angles."""
    from rosbags.highlevel import AnyReader, AnyReaderError
    from rosbags.rosbag1 import ReaderError as Reader1Error
    from rosbags.rosbag2 import ReaderError as Reader2Error
    from rosbags.serde import SerdeError
    from rosbags.typesys import Stores, TypesysError, get_typestore

    given = Path(path)
    if not given.exists():
        raise UserError(f"{given}: no such file or folder")
    bag = bag_path(given)
    if bag is None:
        raise UserError(f"{given}: not a bag (a ROS 1 .bag file or a ROS 2 bag folder)")
    if bag.is_dir() and not (bag / "metadata.yaml").exists():
        raise UserError(f"{bag}: a folder without metadata.yaml is not a ROS 2 bag")
    # what rosbags and the storage libraries under it raise on a file that is cut short or not what it says
    errors = (AnyReaderError, Reader1Error, Reader2Error, SerdeError, TypesysError, OSError, ValueError,
              KeyError, IndexError, TypeError, EOFError, AssertionError, UnicodeDecodeError, struct.error)
    try:
        with AnyReader([_FolderPath(bag) if bag.is_dir() else bag],
                       default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
            topics = {name: info.msgtype for name, info in reader.topics.items()}
            laser = _pick(bag, topics, laser_topic, LASER_TYPE, "LaserScan", "--laser", True)
            odom = _pick(bag, topics, odom_topic, ODOM_TYPE, "Odometry", "--odom", False)
            cmd = _pick(bag, topics, cmd_topic, TWIST_TYPE, "Twist", "--cmd", False)
            start = reader.start_time
            kind = "ROS 1 bag" if not reader.is2 else (f"ROS 2 bag, {_storage(bag)} storage" if bag.is_dir()
                                                        else f"ROS 2 {bag.suffix[1:]} file")
            meta = getattr(getattr(reader.readers[0], "storage", None), "metadata", None) if reader.is2 else None
            custom = dict(getattr(meta, "custom", None) or {})
            rec = Recording(bag, kind, start, reader.end_time, topics, laser, odom, cmd, custom=custom)
            wanted = [c for c in reader.connections if c.topic in {laser, odom, cmd, SPEAK}]
            for conn, t_ns, raw in reader.messages(connections=wanted):
                msg = reader.deserialize(raw, conn.msgtype)
                t = t_ns - start
                if conn.topic == laser:
                    problem = beam_count_problem(msg)
                    if problem:
                        raise UserError(f"{bag}: {laser}: the LaserScan recorded at {t * 1e-9:.3f} s has {problem}")
                    rec.lasers.append((t, laser_from_msg(msg, start)))
                elif conn.topic == odom:
                    rec.odoms.append((t, odometry_from_msg(msg, start)))
                elif conn.topic == cmd:
                    rec.commands.append((t, (float(msg.linear.x), float(msg.linear.y), float(msg.angular.z))))
                elif conn.topic == SPEAK and conn.msgtype == STRING_TYPE:
                    rec.speech.append((t, str(msg.data)))
    except UserError:
        raise
    except errors as exc:
        text = " ".join(str(exc).split()) or type(exc).__name__
        raise UserError(f"{bag}: not a readable bag ({type(exc).__name__}: {text[:200]})") from None
    if not rec.lasers:
        raise UserError(f"{bag}: {rec.laser_topic} has no messages")
    return rec


def _storage(bag: Path) -> str:
    """The storage a ROS 2 bag's metadata.yaml names (mcap, sqlite3)."""
    from ruamel.yaml import YAML
    try:
        meta = YAML(typ="safe").load((bag / "metadata.yaml").read_text())
        return str(meta["rosbag2_bagfile_information"]["storage_identifier"])
    except Exception:  # the reader opened it already: only this label could be missing
        return "unknown storage"
