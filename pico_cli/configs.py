"""The two configurations, simulator and controller, and the TOML file that overrides them.

A config file has two optional tables; every key is a setting ``pico config`` lists::

    [sim.laser]
    noise_m = 0.02

    [controller.motion]
    max_vx_m_s = 0.4

Besides each setting's own range, :func:`load_configs` checks the controller
against the simulated laser it will read: the edge beams it drops and the
informative beams it needs must fit in one scan.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from pico_bt.common.errors import ConfigError
from pico_bt.common.params import apply_overrides, load_toml
from pico_bt.config import ControllerConfig
from sim.config import SimConfig

#: The top-level tables of a config file.
TABLES = ("sim", "controller")


@dataclass
class Configs:
    sim: SimConfig
    controller: ControllerConfig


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


def load_configs(path: str | Path | None) -> Configs:
    """Defaults, overridden by the TOML file at ``path`` if given; ConfigError on anything wrong."""
    sim, ctrl = SimConfig(), ControllerConfig()
    if path is None:
        return Configs(sim, ctrl)
    data = load_toml(path)
    unknown = set(data) - set(TABLES)
    if unknown:
        raise ConfigError(f"{path}: unknown table(s) {', '.join(sorted(unknown))} (expected [sim] and [controller])")
    for name in TABLES:
        if name in data and not isinstance(data[name], dict):
            raise ConfigError(f"{path}: {name}: expected a table [{name}], got {type(data[name]).__name__}")
    try:
        if "sim" in data:
            sim = apply_overrides(sim, data["sim"], "sim")
        if "controller" in data:
            ctrl = apply_overrides(ctrl, data["controller"], "controller")
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    problem = check_fit(sim, ctrl)
    if problem:
        raise ConfigError(f"{path}: {problem}")
    return Configs(sim, ctrl)
