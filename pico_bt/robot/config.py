"""``[robot]``: the robots the controller can meet besides the simulator, one section per bridge."""
from __future__ import annotations

from dataclasses import dataclass

from pico_bt.params import section
from pico_bt.robot.ros2.config import Ros2Config


@dataclass
class RobotConfig:
    """Every bridge's settings: ``[robot.ros2]`` for a ROS 2 robot over DDS."""

    ros2: Ros2Config = section(Ros2Config)
