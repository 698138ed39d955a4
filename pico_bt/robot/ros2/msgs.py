"""The ROS 2 messages PICO's topics carry, as cyclonedds ``IdlStruct`` types.

Each class mirrors its ROS 2 (Jazzy) ``.msg`` field for field, in order, with
the IDL type rosidl gives it (``float32`` is IDL ``float``, ``float64[36]`` a
fixed array, ``float32[]`` a sequence), and carries the DDS type name rosidl
generates, ``pkg::msg::dds_::Name_`` (written with dots: cyclonedds turns them
into ``::``). Every struct is ``final`` with sequential member ids, as rosidl's
IDL is, so cyclonedds writes plain XCDR1 ("CDR", encapsulation 0x0001 little
endian): the bytes a ROS 2 node writes and reads. ``tests/test_ros2_msgs.py``
checks each type against an implementation that is not this one (the rosbags
typestore for Jazzy), both ways.

No ``from __future__ import annotations`` here: cyclonedds reads these
annotations at run time, and as strings ``types.float32`` would resolve to the
standard library's ``types`` module.
"""
from dataclasses import dataclass, field

import cyclonedds.idl as idl
import cyclonedds.idl.annotations as annotate
import cyclonedds.idl.types as types

__all__ = ["Time", "Header", "LaserScan", "Point", "Quaternion", "Pose", "PoseWithCovariance", "Vector3", "Twist",
           "TwistWithCovariance", "Odometry", "String", "Clock", "ROS_TYPES"]


def _zeros36() -> list[float]:
    return [0.0] * 36


@dataclass
@annotate.final
@annotate.autoid("sequential")
class Time(idl.IdlStruct, typename="builtin_interfaces.msg.dds_.Time_"):
    """builtin_interfaces/msg/Time: ROS time, ``sec + nanosec * 1e-9`` seconds (nanosec in [0, 1e9))."""

    sec: types.int32 = 0
    nanosec: types.uint32 = 0


@dataclass
@annotate.final
@annotate.autoid("sequential")
class Header(idl.IdlStruct, typename="std_msgs.msg.dds_.Header_"):
    """std_msgs/msg/Header: when the data was measured and in which frame."""

    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
@annotate.final
@annotate.autoid("sequential")
class LaserScan(idl.IdlStruct, typename="sensor_msgs.msg.dds_.LaserScan_"):
    """sensor_msgs/msg/LaserScan: beam ``i`` at ``angle_min + i * angle_increment`` [rad] in ``header.frame_id``
    (counter-clockwise, x forward); ranges [m] outside ``[range_min, range_max]`` are no reading."""

    header: Header = field(default_factory=Header)
    angle_min: types.float32 = 0.0
    angle_max: types.float32 = 0.0
    angle_increment: types.float32 = 0.0
    time_increment: types.float32 = 0.0
    scan_time: types.float32 = 0.0
    range_min: types.float32 = 0.0
    range_max: types.float32 = 0.0
    ranges: types.sequence[types.float32] = field(default_factory=list)
    intensities: types.sequence[types.float32] = field(default_factory=list)


@dataclass
@annotate.final
@annotate.autoid("sequential")
class Point(idl.IdlStruct, typename="geometry_msgs.msg.dds_.Point_"):
    """geometry_msgs/msg/Point [m]."""

    x: types.float64 = 0.0
    y: types.float64 = 0.0
    z: types.float64 = 0.0


@dataclass
@annotate.final
@annotate.autoid("sequential")
class Quaternion(idl.IdlStruct, typename="geometry_msgs.msg.dds_.Quaternion_"):
    """geometry_msgs/msg/Quaternion (x, y, z, w); the default is the identity, as in ROS 2."""

    x: types.float64 = 0.0
    y: types.float64 = 0.0
    z: types.float64 = 0.0
    w: types.float64 = 1.0


@dataclass
@annotate.final
@annotate.autoid("sequential")
class Pose(idl.IdlStruct, typename="geometry_msgs.msg.dds_.Pose_"):
    """geometry_msgs/msg/Pose: position [m] and orientation."""

    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
@annotate.final
@annotate.autoid("sequential")
class PoseWithCovariance(idl.IdlStruct, typename="geometry_msgs.msg.dds_.PoseWithCovariance_"):
    """geometry_msgs/msg/PoseWithCovariance: row-major 6x6 covariance of (x, y, z, rot x, rot y, rot z)."""

    pose: Pose = field(default_factory=Pose)
    covariance: types.array[types.float64, 36] = field(default_factory=_zeros36)


@dataclass
@annotate.final
@annotate.autoid("sequential")
class Vector3(idl.IdlStruct, typename="geometry_msgs.msg.dds_.Vector3_"):
    """geometry_msgs/msg/Vector3."""

    x: types.float64 = 0.0
    y: types.float64 = 0.0
    z: types.float64 = 0.0


@dataclass
@annotate.final
@annotate.autoid("sequential")
class Twist(idl.IdlStruct, typename="geometry_msgs.msg.dds_.Twist_"):
    """geometry_msgs/msg/Twist: linear [m/s] and angular [rad/s] velocity (on ``cmd_vel``: the robot frame)."""

    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass
@annotate.final
@annotate.autoid("sequential")
class TwistWithCovariance(idl.IdlStruct, typename="geometry_msgs.msg.dds_.TwistWithCovariance_"):
    """geometry_msgs/msg/TwistWithCovariance: row-major 6x6 covariance of (vx, vy, vz, wx, wy, wz)."""

    twist: Twist = field(default_factory=Twist)
    covariance: types.array[types.float64, 36] = field(default_factory=_zeros36)


@dataclass
@annotate.final
@annotate.autoid("sequential")
class Odometry(idl.IdlStruct, typename="nav_msgs.msg.dds_.Odometry_"):
    """nav_msgs/msg/Odometry: the pose in ``header.frame_id`` (the odometry frame), the twist in
    ``child_frame_id`` (the robot's base)."""

    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = field(default_factory=PoseWithCovariance)
    twist: TwistWithCovariance = field(default_factory=TwistWithCovariance)


@dataclass
@annotate.final
@annotate.autoid("sequential")
class String(idl.IdlStruct, typename="std_msgs.msg.dds_.String_"):
    """std_msgs/msg/String (the speak topic)."""

    data: str = ""


@dataclass
@annotate.final
@annotate.autoid("sequential")
class Clock(idl.IdlStruct, typename="rosgraph_msgs.msg.dds_.Clock_"):
    """rosgraph_msgs/msg/Clock: a simulator's time, which nodes with ``use_sim_time`` take as ROS time."""

    clock: Time = field(default_factory=Time)


#: ROS 2 type name -> the class that carries it on DDS
ROS_TYPES: dict[str, type] = {
    "builtin_interfaces/msg/Time": Time,
    "std_msgs/msg/Header": Header,
    "sensor_msgs/msg/LaserScan": LaserScan,
    "geometry_msgs/msg/Point": Point,
    "geometry_msgs/msg/Quaternion": Quaternion,
    "geometry_msgs/msg/Pose": Pose,
    "geometry_msgs/msg/PoseWithCovariance": PoseWithCovariance,
    "geometry_msgs/msg/Vector3": Vector3,
    "geometry_msgs/msg/Twist": Twist,
    "geometry_msgs/msg/TwistWithCovariance": TwistWithCovariance,
    "nav_msgs/msg/Odometry": Odometry,
    "std_msgs/msg/String": String,
    "rosgraph_msgs/msg/Clock": Clock,
}
