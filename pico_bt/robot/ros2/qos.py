"""The QoS of each topic, chosen to match what ROS 2 drivers publish and ``cmd_vel`` users expect.

DDS matches a reader to a writer only when the writer offers at least what the
reader requests (a best-effort reader takes a reliable writer, not the other
way round; a volatile reader takes a transient-local writer). So:

=================  =====================================  ===========================================
topic              here                                   why
=================  =====================================  ===========================================
laser, odometry    read best effort, keep last N          ROS 2's sensor data QoS (``rclcpp::SensorDataQoS``:
                   (``robot.ros2.sensor_depth``), volatile  best effort, keep last 5): drivers publish so;
                                                          a reliable publisher (many odometry nodes) matches too
clock              read best effort, keep last N          ROS 2's ``ClockQoS`` (best effort, volatile; the
                   (``robot.ros2.sensor_depth``)          depth is the reader's own, not matched)
cmd_vel, speak     write reliable, keep last N            ROS 2's default QoS (reliable, volatile, keep last 10),
                   (``robot.ros2.command_depth``), volatile  what ``cmd_vel`` subscribers request; reliable
                                                          matches reliable and best-effort readers, and lets the
                                                          final zero Twist be acknowledged
=================  =====================================  ===========================================

``pico sim serve`` writes the sensors with the same sensor QoS (best effort),
``/clock`` with ``ClockQoS``, and reads commands and speech reliable. Writers
put XCDR1 on the wire (the representation rmw_cyclonedds_cpp uses); readers
accept what cyclonedds accepts by default.
"""
from __future__ import annotations

from cyclonedds.qos import Policy, Qos
from cyclonedds.util import duration

__all__ = ["sensor_qos", "clock_qos", "command_qos", "sensor_writer_qos", "clock_writer_qos"]

#: how long a reliable write may block when the history is full (ROS 2's default: 100 ms)
_MAX_BLOCKING = duration(milliseconds=100)
_XCDR1 = Policy.DataRepresentation(use_cdrv0_representation=True)


def sensor_qos(depth: int) -> Qos:
    """Readers of scans and odometry: best effort, keep last ``depth``, volatile."""
    return Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(depth), Policy.Durability.Volatile)


def sensor_writer_qos(depth: int) -> Qos:
    """Writers of scans and odometry (``pico sim serve``): as a ROS 2 driver publishes them."""
    return Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(depth), Policy.Durability.Volatile, _XCDR1)


def clock_qos(depth: int) -> Qos:
    """The ``/clock`` reader: best effort and volatile, as ROS 2's ClockQoS; it keeps the last ``depth``
    (history is not matched, only local: every message is counted, the newest used)."""
    return Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(depth), Policy.Durability.Volatile)


def clock_writer_qos() -> Qos:
    """The ``/clock`` writer (``pico sim serve``)."""
    return Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(1), Policy.Durability.Volatile, _XCDR1)


def command_qos(depth: int, writer: bool) -> Qos:
    """Twist and String: reliable, keep last ``depth``, volatile (ROS 2's default QoS)."""
    policies = [Policy.Reliability.Reliable(_MAX_BLOCKING), Policy.History.KeepLast(depth), Policy.Durability.Volatile]
    if writer:
        policies.append(_XCDR1)
    return Qos(*policies)
