"""The robot: the interface the controller drives it through (the Python face of emc::IO, :mod:`pico_bt.robot.io`),
the control loop (:mod:`pico_bt.robot.loop`), and beside them the bridges that implement the interface on a real
robot: :mod:`pico_bt.robot.ros2`, over ROS 2's DDS wire protocol."""
