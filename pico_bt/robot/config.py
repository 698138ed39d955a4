"""The robot's own limits, the control loop's rate, and ``[robot]``: the robots the controller can meet besides the
simulator, one section per bridge."""
from __future__ import annotations

from dataclasses import dataclass

from pico_bt.common.params import param, section
from pico_bt.robot.ros2.config import Ros2Config

#: PICO's hardware velocity caps (emc.md): |vx|, |vy| [m/s] and |va| [rad/s].
PICO_MAX_TRANSLATION_M_S = 0.5
PICO_MAX_ROTATION_RAD_S = 1.2


@dataclass
class LoopConfig:
    """The control loop."""

    rate_hz: float = param(20.0, "Hz", "controller tick rate (the seed's FREQ)", lo=1.0, hi=100.0)


@dataclass
class RobotConfig:
    """Every bridge's settings: ``[robot.ros2]`` for a ROS 2 robot over DDS."""

    ros2: Ros2Config = section(Ros2Config)
