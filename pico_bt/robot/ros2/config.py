"""``[robot.ros2]``: how the controller meets a ROS 2 robot (and ``pico sim serve`` serves as one).

Topic names, the DDS domain, frame conventions, the time base and the
timeouts of the bridge; every one listed with its unit and meaning by
``pico config``. The defaults are PICO's 2018 topics; the presets in
``presets/`` (``--preset NAME``) set the course's ROS 2 names or a generic
robot's. Both ends of a link read the same section, so a config file given
to ``pico run --robot ros2`` and to ``pico sim serve`` makes them agree.

Times: ``*_wall_s`` settings are wall-clock seconds (they must hold even when
a robot's ``/clock`` has stopped); the others are on the interface's clock
(ROS time: the robot's ``/clock`` when it is honoured, else the wall clock).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

from pico_bt.common.errors import ConfigError
from pico_bt.common.params import param
from pico_bt.robot.ros2.names import check_name, check_namespace, resolve

#: the shipped presets: name -> TOML file with a [robot.ros2] table
PRESET_DIR = Path(__file__).parent / "presets"

#: DDS domain ids ROS 2 accepts with the default port mapping (0..232 on Linux)
MAX_DOMAIN_ID = 232


@dataclass
class Ros2Config:
    """The ROS 2 robot interface: topics, domain, frames, time and timeouts."""

    domain_id: int = param(-1, "-", "DDS domain (ROS_DOMAIN_ID) the robot is on; -1: the environment's "
                           "ROS_DOMAIN_ID, 0 when it is unset", lo=-1, hi=MAX_DOMAIN_ID)
    namespace: str = param("/", "-", "namespace relative topic names resolve in ('scan' in '/' is '/scan')")
    laser_topic: str = param("/pico/laser", "-", "sensor_msgs/msg/LaserScan the controller reads")
    odometry_topic: str = param("/pico/odom", "-", "nav_msgs/msg/Odometry the controller reads")
    cmd_vel_topic: str = param("/pico/cmd_vel", "-", "geometry_msgs/msg/Twist the controller sends (robot frame: "
                               "linear.x forward, linear.y left, angular.z counter-clockwise)")
    speak_topic: str = param("/pico/speak", "-", "std_msgs/msg/String the controller says things on")
    clock_topic: str = param("/clock", "-", "rosgraph_msgs/msg/Clock of a simulator running with use_sim_time")
    use_clock: str = param("auto", "-", "the interface's time: 'auto' follows the clock topic when the robot "
                           "publishes it (else the wall clock), 'always' waits for it, 'never' keeps the wall clock",
                           choices=("auto", "always", "never"))
    clock_grace_wall_s: float = param(1.0, "s", "use_clock 'auto': a writer on the clock topic is matched but has "
                                      "said nothing this long after the first scan and odometry: the wall clock "
                                      "is used", lo=0.0, hi=60.0)
    stamps: str = param("header", "-", "a message's time: its header stamp ('header'), or when it arrived "
                        "('arrival': for a robot whose clock is not synchronised with this computer's)",
                        choices=("header", "arrival"))
    laser_frame: str = param("pico/laser", "-", "frame_id of the scans pico sim serve publishes (the 2019 PICO "
                             "laser's); a robot's own frame is reported, not checked")
    odometry_frame: str = param("odom", "-", "frame_id of the odometry pose pico sim serve publishes (REP 105)")
    base_frame: str = param("base_link", "-", "child_frame_id of that odometry: the robot's base (REP 105)")
    laser_yaw_rad: float = param(0.0, "rad", "heading of the laser in the robot's base frame, added to every beam "
                                 "(0: looking forward, as on PICO)", lo=-math.pi, hi=math.pi)
    laser_upside_down: bool = param(False, "-", "the laser is mounted upside down: its angles run clockwise in the "
                                    "base frame (the bridge mirrors the scan)")
    first_message_wall_s: float = param(10.0, "s", "wall-clock time within which the robot's first scan and "
                                        "odometry must arrive (else one line, outcome no_messages, exit 1)",
                                        lo=0.1, hi=3600.0)
    silence_wall_s: float = param(3.0, "s", "wall-clock time without a scan or odometry after which the run ends "
                                  "(outcome robot_silent; the robot was stopped long before, by stale_s)",
                                  lo=0.1, hi=3600.0)
    stale_s: float = param(0.5, "s", "the bridge sends a zero Twist instead of the controller's command while the "
                           "newest scan or odometry arrived longer ago than this (interface clock; the controller's "
                           "own watchdog stops on scan age at watchdog.scan_stale_s)", lo=0.01, hi=60.0)
    end_ack_wall_s: float = param(1.0, "s", "at the end, wall-clock time to wait for the robot to acknowledge the "
                                  "final zero Twist (reliable)", lo=0.0, hi=60.0)
    sensor_depth: int = param(5, "-", "history depth of the scan and odometry readers (ROS 2's sensor data QoS: "
                              "5); only the newest is used", lo=1, hi=1000)
    command_depth: int = param(10, "-", "history depth of the Twist and String writers (ROS 2's default QoS: 10)",
                               lo=1, hi=1000)

    def topics(self) -> dict[str, str]:
        """Role -> topic name as configured: laser, odometry, cmd_vel, speak, clock."""
        return {"laser": self.laser_topic, "odometry": self.odometry_topic, "cmd_vel": self.cmd_vel_topic,
                "speak": self.speak_topic, "clock": self.clock_topic}

    def validate(self) -> str | None:
        problem = check_namespace(self.namespace)
        if problem:
            return f"namespace: {problem}"
        for role, name in self.topics().items():
            problem = check_name(name)
            if problem:
                key = "laser_topic" if role == "laser" else f"{role}_topic"
                return f"{key}: {problem}"
        resolved = [resolve(n, self.namespace) for n in self.topics().values()]
        if len(set(resolved)) != len(resolved):
            return f"two roles share one topic ({', '.join(resolved)}): each needs its own"
        return None


def domain_id(cfg: Ros2Config, environ: dict[str, str] | None = None) -> int:
    """The DDS domain to join: ``cfg.domain_id``, or ROS_DOMAIN_ID (0 when unset) for -1.

    A ROS_DOMAIN_ID that is not a whole number in 0..232 is a :class:`ConfigError` (one line).
    """
    if cfg.domain_id >= 0:
        return cfg.domain_id
    env = os.environ if environ is None else environ
    text = env.get("ROS_DOMAIN_ID", "").strip()
    if not text:
        return 0
    try:
        value = int(text)
    except ValueError:
        raise ConfigError(f"ROS_DOMAIN_ID={text!r}: expected a whole number 0..{MAX_DOMAIN_ID}") from None
    if not 0 <= value <= MAX_DOMAIN_ID:
        raise ConfigError(f"ROS_DOMAIN_ID={value}: expected 0..{MAX_DOMAIN_ID}")
    return value


def preset_names() -> list[str]:
    """The shipped presets, by name (file names without .toml)."""
    return sorted(p.stem for p in PRESET_DIR.glob("*.toml"))


def preset_path(name: str) -> Path:
    """The TOML file of preset ``name``; ConfigError naming the known ones if there is none."""
    path = PRESET_DIR / f"{name}.toml"
    if not path.is_file():
        raise ConfigError(f"--preset: no preset {name!r} (known: {', '.join(preset_names())})")
    return path
