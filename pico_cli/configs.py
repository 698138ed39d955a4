"""The two configurations, simulator and controller, and the TOML file that overrides them.

A config file has two optional tables::

    [sim.laser]
    noise_m = 0.02

    [controller.motion]
    max_speed_m_s = 0.4
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from pico_bt.config import ControllerConfig
from pico_bt.errors import ConfigError
from pico_bt.params import apply_overrides, load_toml
from sim.config import SimConfig


@dataclass
class Configs:
    sim: SimConfig
    controller: ControllerConfig


def load_configs(path: str | Path | None) -> Configs:
    """Defaults, overridden by the TOML file at ``path`` if given; ConfigError on anything wrong."""
    sim, ctrl = SimConfig(), ControllerConfig()
    if path is None:
        return Configs(sim, ctrl)
    data = load_toml(path)
    unknown = set(data) - {"sim", "controller"}
    if unknown:
        raise ConfigError(f"{path}: unknown table(s) {', '.join(sorted(unknown))} (expected [sim] and [controller])")
    try:
        if "sim" in data:
            sim = apply_overrides(sim, data["sim"], "sim")
        if "controller" in data:
            ctrl = apply_overrides(ctrl, data["controller"], "controller")
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    return Configs(sim, ctrl)
