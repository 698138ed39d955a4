"""PICO on ROS 2: a :class:`pico_bt.robot.io.RobotIO` that meets a robot over DDS, without a ROS installation.

The modules, lowest first; only :mod:`~pico_bt.robot.ros2.bridge` opens DDS
entities, and nothing outside this package and the command line imports it:

* :mod:`~pico_bt.robot.ros2.config`  the ``[robot.ros2]`` settings (topics, domain, frames, time, timeouts)
* :mod:`~pico_bt.robot.ros2.names`   ROS 2 names on the wire: ``/a/b`` -> ``rt/a/b``, and their rules
* :mod:`~pico_bt.robot.ros2.msgs`    the ROS 2 message types as cyclonedds ``IdlStruct`` (DDS type names
  ``pkg::msg::dds_::Name_``, CDR as ROS 2 writes it)
* :mod:`~pico_bt.robot.ros2.convert` messages <-> :class:`~pico_bt.robot.io.LaserData`, :class:`~pico_bt.robot.io.OdometryData`
  and velocity commands: stamps, yaw from the quaternion, the laser's mounting
* :mod:`~pico_bt.robot.ros2.qos`     the QoS each topic needs to match ROS 2 drivers and ``cmd_vel`` users
* :mod:`~pico_bt.robot.ros2.bridge`  :class:`~pico_bt.robot.ros2.bridge.Ros2Robot`, the ``RobotIO``

Importing this package does not import cyclonedds; ``msgs``, ``qos`` and ``bridge`` do.
"""
