"""The robot side of the controller: the robot interface and the bridges that implement it.

Today the interface itself (``RobotIO``, ``LaserData``, ``OdometryData``, ``Clock``,
``Rate``, ``Command``) is :mod:`pico_bt.io`; it moves here with issue 22. Beside
it, :mod:`pico_bt.robot.ros2` implements it over ROS 2's DDS wire protocol.
"""
