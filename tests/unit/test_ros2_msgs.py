"""The ROS 2 messages on the wire: each type's bytes are what ROS 2 writes, checked against rosbags' typestore
for Jazzy (an implementation that is not ours), both ways; names, stamps, yaw and the laser's mounting."""
from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("cyclonedds", reason="the ROS 2 bridge needs PyPI cyclonedds")
rosbags_typesys = pytest.importorskip("rosbags.typesys", reason="the cross-check needs PyPI rosbags")

from pico_bt.robot.io import LaserData, OdometryData  # noqa: E402
from pico_bt.robot.ros2 import msgs  # noqa: E402
from pico_bt.robot.ros2.convert import (command_from_twist, laser_from_msg, odometry_from_msg,  # noqa: E402
                                        odometry_msg, quaternion_from_yaw, scan_msg, time_from_ns, time_to_ns,
                                        twist_msg, yaw_from_quaternion)
from pico_bt.robot.ros2.names import (TopicNameError, check_name, dds_topic, dds_type, resolve,  # noqa: E402
                                      ros_topic, ros_type)

STORE = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_JAZZY)


def _samples() -> dict[str, object]:
    """One filled-in message of every type we put on the wire (odd values, so a swapped field shows)."""
    rng = np.random.default_rng(7)
    stamp = msgs.Time(sec=1_715_000_123, nanosec=456_789_012)
    header = msgs.Header(stamp=stamp, frame_id="pico/laser")
    ranges = rng.uniform(0.023, 60.0, 1081).astype(np.float32)
    ranges[[3, 500]] = [np.inf, np.nan]
    scan = msgs.LaserScan(header=header, angle_min=-2.356, angle_max=2.356, angle_increment=0.0043633,
                          time_increment=1e-5, scan_time=0.025, range_min=0.023, range_max=60.0,
                          ranges=ranges.tolist(), intensities=[1.5, 2.5])
    cov = rng.normal(size=36).tolist()
    odom = msgs.Odometry(header=msgs.Header(stamp=stamp, frame_id="odom"), child_frame_id="base_link",
                         pose=msgs.PoseWithCovariance(pose=msgs.Pose(position=msgs.Point(x=1.25, y=-0.5, z=0.01),
                                                                     orientation=quaternion_from_yaw(0.7)),
                                                      covariance=cov),
                         twist=msgs.TwistWithCovariance(twist=twist_msg(0.3, -0.1, 0.9), covariance=cov[::-1]))
    return {
        "builtin_interfaces/msg/Time": stamp,
        "std_msgs/msg/Header": header,
        "sensor_msgs/msg/LaserScan": scan,
        "geometry_msgs/msg/Point": msgs.Point(x=1.0, y=-2.0, z=3.5),
        "geometry_msgs/msg/Quaternion": quaternion_from_yaw(-2.0),
        "geometry_msgs/msg/Pose": odom.pose.pose,
        "geometry_msgs/msg/PoseWithCovariance": odom.pose,
        "geometry_msgs/msg/Vector3": msgs.Vector3(x=0.1, y=0.2, z=0.3),
        "geometry_msgs/msg/Twist": twist_msg(0.5, 0.25, -1.2),
        "geometry_msgs/msg/TwistWithCovariance": odom.twist,
        "nav_msgs/msg/Odometry": odom,
        "std_msgs/msg/String": msgs.String(data="I am parked!"),
        "rosgraph_msgs/msg/Clock": msgs.Clock(clock=stamp),
    }


def _to_rosbags(value):
    """Our message as the rosbags class of the same ROS type (recursively), for rosbags to serialise."""
    ros_type_name = next(k for k, v in msgs.ROS_TYPES.items() if isinstance(value, v))
    cls = STORE.types[ros_type_name]
    kwargs = {}
    for name, (kind, spec) in STORE.fielddefs[ros_type_name][1]:
        v = getattr(value, name)
        if isinstance(v, tuple(msgs.ROS_TYPES.values())):
            kwargs[name] = _to_rosbags(v)
        elif isinstance(v, list):
            kwargs[name] = np.asarray(v, dtype=np.float32 if "float32" in repr(spec) else np.float64)
        else:
            kwargs[name] = v
    return cls(**kwargs)


def _same(ours, theirs) -> None:
    """Every field of our message equals rosbags' (NaN equals NaN)."""
    for name in ours.__dataclass_fields__:
        a, b = getattr(ours, name), getattr(theirs, name)
        if hasattr(a, "__dataclass_fields__"):
            _same(a, b)
        elif isinstance(a, list):
            np.testing.assert_array_equal(np.asarray(a, dtype=np.asarray(b).dtype), np.asarray(b), err_msg=name)
        else:
            assert a == b, name


def test_every_type_we_put_on_the_wire_is_checked():
    assert set(_samples()) == set(msgs.ROS_TYPES)


@pytest.mark.parametrize("ros_type_name", sorted(msgs.ROS_TYPES))
def test_our_bytes_are_the_bytes_rosbags_writes_for_the_jazzy_type(ros_type_name):
    ours = _samples()[ros_type_name]
    theirs = bytes(STORE.serialize_cdr(_to_rosbags(ours), ros_type_name))
    assert ours.serialize() == theirs
    assert theirs[:4] == b"\x00\x01\x00\x00"          # CDR, little endian: the encapsulation ROS 2 writes


@pytest.mark.parametrize("ros_type_name", sorted(msgs.ROS_TYPES))
def test_rosbags_reads_what_we_write_and_we_read_what_it_writes(ros_type_name):
    # float32 fields hold the float32 nearest the sample's value on both sides: compare decoded with decoded
    sent = _samples()[ros_type_name]
    ours = type(sent).deserialize(sent.serialize())
    _same(ours, STORE.deserialize_cdr(sent.serialize(), ros_type_name))
    theirs = bytes(STORE.serialize_cdr(_to_rosbags(sent), ros_type_name))
    _same(type(sent).deserialize(theirs), STORE.deserialize_cdr(theirs, ros_type_name))
    _same(type(sent).deserialize(theirs), ours)


@pytest.mark.parametrize("ros_type_name", sorted(msgs.ROS_TYPES))
def test_dds_type_names_are_the_ones_rosidl_generates(ros_type_name):
    cls = msgs.ROS_TYPES[ros_type_name]
    cls.__idl__.populate()
    assert cls.__idl__.idl_transformed_typename == dds_type(ros_type_name)
    assert ros_type(dds_type(ros_type_name)) == ros_type_name


def test_ros_topics_go_on_dds_under_rt_and_relative_names_resolve_in_the_namespace():
    assert dds_topic("/pico/laser") == "rt/pico/laser"
    assert dds_topic("odometry/filtered") == "rt/odometry/filtered"
    assert resolve("scan", "/pico") == "/pico/scan"
    assert ros_topic("rt/pico/cmd_vel") == "/pico/cmd_vel"
    assert ros_topic("rq/some_serviceRequest") is None


@pytest.mark.parametrize("bad", ["", "/", "pico//laser", "/pico/laser/", "/2d/scan", "~/scan", "/scan{x}", "/sc an",
                                 "/scän"])
def test_names_ros2_would_refuse_are_refused(bad):
    assert check_name(bad) is not None
    with pytest.raises(TopicNameError):
        resolve(bad)


def test_stamps_are_integer_nanoseconds_both_ways_negative_times_as_ros2_writes_them():
    assert time_to_ns(msgs.Time(sec=1_715_000_123, nanosec=456_789_012)) == 1_715_000_123_456_789_012
    assert time_from_ns(-1_700_000_000) == msgs.Time(sec=-2, nanosec=300_000_000)
    for ns in (0, 1, 999_999_999, 1_000_000_000, 1_715_000_123_456_789_012, -1):
        assert time_to_ns(time_from_ns(ns)) == ns


@pytest.mark.parametrize("yaw", [0.0, 0.3, -1.2, 2.9, -3.1, math.pi])
def test_yaw_comes_back_from_the_quaternion_whatever_its_norm(yaw):
    q = quaternion_from_yaw(yaw)
    for scale in (1.0, 3.0, 0.01):
        got = yaw_from_quaternion(q.x * scale, q.y * scale, q.z * scale, q.w * scale)
        assert abs(math.remainder(got - yaw, 2 * math.pi)) < 1e-12


def test_a_rotation_tilted_out_of_the_plane_keeps_its_heading():
    # yaw 0.8, then roll 0.1 about the new x: ZYX Euler's yaw is still 0.8
    cy, sy, cr, sr = math.cos(0.4), math.sin(0.4), math.cos(0.05), math.sin(0.05)
    x, y, z, w = cy * sr, sy * sr, sy * cr, cy * cr
    assert yaw_from_quaternion(x, y, z, w) == pytest.approx(0.8, abs=1e-12)


def test_a_zero_quaternion_is_no_heading():
    assert math.isnan(yaw_from_quaternion(0.0, 0.0, 0.0, 0.0))


def test_a_scan_goes_out_and_comes_back_as_the_same_laser_data():
    ranges = np.linspace(0.5, 3.0, 1000).astype(np.float32)
    ranges[10] = 0.0                                   # the 2018 simulator's no-return: kept as it is
    laser = LaserData(0.01, 10.0, -2.0, 1.996, 4.0 / 999.0, 12.5, ranges)
    msg = msgs.LaserScan.deserialize(scan_msg(laser, 42 * 10**9, "pico/laser", 1 / 30).serialize())
    back = laser_from_msg(msg, 12.5)
    assert msg.header.frame_id == "pico/laser" and time_to_ns(msg.header.stamp) == 42 * 10**9
    np.testing.assert_array_equal(back.ranges, ranges)
    assert back.ranges.dtype == np.float32
    for name in ("range_min", "range_max", "angle_min", "angle_max", "angle_increment"):
        assert getattr(back, name) == pytest.approx(getattr(laser, name), rel=1e-6)   # float32 on the wire


def test_a_laser_upside_down_is_mirrored_into_the_robot_frame_and_its_yaw_added():
    ranges = np.array([1.0, 2.0, 3.0, 4.0], np.float32)       # beams at -0.3, -0.1, 0.1, 0.3 (laser frame)
    msg = msgs.LaserScan(angle_min=-0.3, angle_max=0.3, angle_increment=0.2, range_min=0.01, range_max=10.0,
                         ranges=ranges.tolist())
    flipped = laser_from_msg(msg, 0.0, yaw_rad=0.5, upside_down=True)
    # the beam the laser calls -0.3 (range 1) looks at +0.3 in the robot frame, then the yaw turns it to 0.8
    angles = flipped.angles()
    assert angles[-1] == pytest.approx(0.8, abs=1e-6) and flipped.ranges[-1] == 1.0
    assert angles[0] == pytest.approx(0.2, abs=1e-6) and flipped.ranges[0] == 4.0


def test_odometry_goes_out_and_comes_back_as_the_same_pose():
    odom = OdometryData(x=1.5, y=-0.25, a=2.5, timestamp=3.0)
    msg = msgs.Odometry.deserialize(odometry_msg(odom, 7, "odom", "base_link", (0.1, 0.0, 0.2)).serialize())
    back = odometry_from_msg(msg, 3.0)
    assert (back.x, back.y, back.timestamp) == (1.5, -0.25, 3.0)
    assert back.a == pytest.approx(2.5, abs=1e-12)
    assert (msg.header.frame_id, msg.child_frame_id) == ("odom", "base_link")


def test_a_twist_is_the_planar_command_and_not_a_number_is_no_speed():
    assert command_from_twist(twist_msg(0.4, -0.2, 1.1)) == (0.4, -0.2, 1.1)
    assert command_from_twist(twist_msg(math.nan, math.inf, 0.5)) == (0.0, 0.0, 0.5)
