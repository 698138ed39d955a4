"""ROS 2 messages <-> the robot interface's records: time, yaw, scans, odometry, commands.

Pure functions; the bridge and ``pico sim serve`` both use them, so what one
end writes the other reads back (``tests/test_ros2_msgs.py``).

Frames: the robot frame (ROS's ``base_link``, REP 103) has x forward, y left,
angles counter-clockwise; odometry poses are in the odometry frame (``odom``),
which starts where the robot starts. A LaserScan's angles are in the laser's
own frame; :func:`laser_from_msg` turns them into the robot frame with the
laser's mounting (its yaw, and whether it hangs upside down).
"""
from __future__ import annotations

import math

import numpy as np

from pico_bt.robot.io import LaserData, OdometryData
from pico_bt.robot.ros2 import msgs

__all__ = ["NS_PER_S", "time_to_ns", "time_from_ns", "yaw_from_quaternion", "quaternion_from_yaw",
           "laser_from_msg", "scan_msg", "odometry_from_msg", "odometry_msg", "twist_msg", "command_from_twist"]

NS_PER_S = 1_000_000_000


def time_to_ns(t: msgs.Time) -> int:
    """builtin_interfaces/Time as integer nanoseconds: ``sec * 1e9 + nanosec`` (exact, no float rounding)."""
    return int(t.sec) * NS_PER_S + int(t.nanosec)


def time_from_ns(ns: int) -> msgs.Time:
    """Integer nanoseconds as builtin_interfaces/Time: ``sec = floor(ns / 1e9)``, ``nanosec = ns - sec * 1e9``
    (so -1.7 s is sec -2, nanosec 3e8, as ROS 2 writes it)."""
    sec, nanosec = divmod(int(ns), NS_PER_S)
    return msgs.Time(sec=sec, nanosec=nanosec)


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """The heading [rad] of a rotation (x, y, z, w): its rotation about z, as ZYX Euler angles give it.

        yaw = atan2(2 (w z + x y), w^2 + x^2 - y^2 - z^2)

    The second argument is ``1 - 2 (y^2 + z^2)`` for a unit quaternion; written
    as above the result does not depend on the quaternion's norm. A zero
    quaternion (no rotation at all is given) is NaN, which the controller
    refuses as odometry.
    """
    if x == y == z == w == 0.0:
        return math.nan
    return math.atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)


def quaternion_from_yaw(a: float) -> msgs.Quaternion:
    """The rotation by ``a`` [rad] about z: ``(0, 0, sin(a / 2), cos(a / 2))``."""
    return msgs.Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * a), w=math.cos(0.5 * a))


def laser_from_msg(msg: msgs.LaserScan, timestamp_s: float, yaw_rad: float = 0.0,
                   upside_down: bool = False) -> LaserData:
    """A LaserScan as the interface's :class:`LaserData` in the robot frame, taken at ``timestamp_s``
    (the interface's clock).

    Upside down, the laser's counter-clockwise is the robot's clockwise: beam
    angle ``t`` is ``-t`` in the robot frame, so the ranges are reversed to keep
    the angles rising, ``angle_min' = -angle_max``, ``angle_max' = -angle_min``.
    Then the mounting yaw is added to both ends. Ranges pass unchanged
    (float32): NaN, inf and values outside ``[range_min, range_max]`` keep
    their meaning, no reading.
    """
    ranges = np.asarray(msg.ranges, dtype=np.float32)
    a_min, a_max = float(msg.angle_min), float(msg.angle_max)
    if upside_down:
        ranges = ranges[::-1].copy()
        a_min, a_max = -a_max, -a_min
    return LaserData(range_min=float(msg.range_min), range_max=float(msg.range_max),
                     angle_min=a_min + yaw_rad, angle_max=a_max + yaw_rad,
                     angle_increment=float(msg.angle_increment), timestamp=timestamp_s, ranges=ranges)


def scan_msg(laser: LaserData, stamp_ns: int, frame_id: str, scan_time_s: float) -> msgs.LaserScan:
    """:class:`LaserData` (robot frame, a laser at the centre looking forward) as a LaserScan stamped
    ``stamp_ns``; no intensities, ``time_increment`` 0 (every beam at the stamp)."""
    return msgs.LaserScan(header=msgs.Header(stamp=time_from_ns(stamp_ns), frame_id=frame_id),
                          angle_min=laser.angle_min, angle_max=laser.angle_max,
                          angle_increment=laser.angle_increment, time_increment=0.0, scan_time=scan_time_s,
                          range_min=laser.range_min, range_max=laser.range_max,
                          ranges=np.asarray(laser.ranges, dtype=np.float32).tolist(), intensities=[])


def odometry_from_msg(msg: msgs.Odometry, timestamp_s: float) -> OdometryData:
    """An Odometry's planar pose: x, y [m] in its frame, yaw [rad] from the quaternion, at ``timestamp_s``."""
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    return OdometryData(x=float(p.x), y=float(p.y), a=yaw_from_quaternion(q.x, q.y, q.z, q.w), timestamp=timestamp_s)


def odometry_msg(odom: OdometryData, stamp_ns: int, frame_id: str, child_frame_id: str,
                 twist: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> msgs.Odometry:
    """:class:`OdometryData` as an Odometry stamped ``stamp_ns``: the pose in ``frame_id``, ``twist``
    (vx, vy [m/s], va [rad/s]) in ``child_frame_id``; covariances left zero (unknown), as many drivers do."""
    pose = msgs.Pose(position=msgs.Point(x=odom.x, y=odom.y, z=0.0), orientation=quaternion_from_yaw(odom.a))
    vel = msgs.Twist(linear=msgs.Vector3(x=twist[0], y=twist[1], z=0.0), angular=msgs.Vector3(x=0.0, y=0.0, z=twist[2]))
    return msgs.Odometry(header=msgs.Header(stamp=time_from_ns(stamp_ns), frame_id=frame_id),
                         child_frame_id=child_frame_id, pose=msgs.PoseWithCovariance(pose=pose),
                         twist=msgs.TwistWithCovariance(twist=vel))


def twist_msg(vx: float, vy: float, va: float) -> msgs.Twist:
    """A velocity command in the robot frame [m/s, m/s, rad/s] as a Twist: linear x, y and angular z."""
    return msgs.Twist(linear=msgs.Vector3(x=float(vx), y=float(vy), z=0.0),
                      angular=msgs.Vector3(x=0.0, y=0.0, z=float(va)))


def command_from_twist(msg: msgs.Twist) -> tuple[float, float, float]:
    """A Twist as the planar command (vx, vy, va) it asks of a holonomic base; a component that is not finite
    is 0 (no command can ask for NaN speed)."""
    values = (msg.linear.x, msg.linear.y, msg.angular.z)
    return tuple(float(v) if math.isfinite(v) else 0.0 for v in values)
