"""The configurations, simulator, controller and robot, and the TOML files that override them.

A config file has three optional tables; every key is a setting ``pico config`` lists::

    [sim.laser]
    noise_m = 0.02

    [controller.motion]
    max_vx_m_s = 0.4

    [robot.ros2]
    stale_s = 0.4

A preset (``--preset NAME``, one of ``pico_bt/robot/ros2/presets/``) is such a
file too, applied before the user's: the user's settings win.

Besides each setting's own range, :func:`load_configs` checks the controller
against the simulated laser it will read: the edge beams it drops and the
informative beams it needs must fit in one scan.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from pico_bt.common.errors import ConfigError
from pico_bt.common.params import apply_overrides, load_toml
from pico_bt.config import ControllerConfig
from pico_bt.robot.config import RobotConfig
from sim.config import SimConfig

#: The top-level tables of a config file.
TABLES = ("sim", "controller", "robot")


@dataclass
class Configs:
    sim: SimConfig
    controller: ControllerConfig
    robot: RobotConfig = field(default_factory=RobotConfig)


def check_fit(sim: SimConfig, ctrl: ControllerConfig) -> str | None:
    """What in ``ctrl`` cannot work with the laser of ``sim``, or None.

    The perception drops ``edge_beams`` at each end: at least half of the
    ``n_beams`` must remain (2 edge_beams <= n_beams / 2). The watchdog refuses
    a scan with fewer than ``min_informative_beams``: it must not exceed n_beams.
    """
    n = sim.laser.n_beams
    edge = ctrl.perception.edge_beams
    if 4 * edge > n:
        return (f"controller.perception.edge_beams: {edge} at each end leaves fewer than half "
                f"of sim.laser.n_beams = {n} (at most {n // 4})")
    need = ctrl.watchdog.min_informative_beams
    if need > n:
        return (f"controller.watchdog.min_informative_beams: {need} exceeds sim.laser.n_beams = {n} "
                "(every scan would be a sensor fault)")
    return None


def load_configs(path: str | Path | None, preset: str | None = None) -> Configs:
    """Defaults, overridden by preset ``preset`` (a name) and then by the TOML file at ``path``;
    ConfigError on anything wrong."""
    configs = Configs(SimConfig(), ControllerConfig(), RobotConfig())
    if preset is not None:
        from pico_bt.robot.ros2.config import preset_path
        configs = _apply_file(configs, preset_path(preset))
    if path is not None:
        configs = _apply_file(configs, path)
    return configs


def _apply_file(configs: Configs, path: str | Path) -> Configs:
    """``configs`` with the tables of the TOML file at ``path`` applied and checked."""
    sim, ctrl, robot = configs.sim, configs.controller, configs.robot
    data = load_toml(path)
    unknown = set(data) - set(TABLES)
    if unknown:
        raise ConfigError(f"{path}: unknown table(s) {', '.join(sorted(unknown))} "
                          f"(expected [sim], [controller] and [robot])")
    for name in TABLES:
        if name in data and not isinstance(data[name], dict):
            raise ConfigError(f"{path}: {name}: expected a table [{name}], got {type(data[name]).__name__}")
    try:
        if "sim" in data:
            sim = apply_overrides(sim, data["sim"], "sim")
        if "controller" in data:
            ctrl = apply_overrides(ctrl, data["controller"], "controller")
        if "robot" in data:
            robot = apply_overrides(robot, data["robot"], "robot")
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    problem = check_fit(sim, ctrl)
    if problem:
        raise ConfigError(f"{path}: {problem}")
    return Configs(sim, ctrl, robot)
