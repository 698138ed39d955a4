"""The controller's configuration: every tunable, with its unit (the seed's config.h).

Each stage owns its section (``pico_bt/<stage>/config.py``, a task's in
``pico_bt/tasks/<task>/config.py``); :class:`ControllerConfig` assembles them
and nothing else. Each field is declared with
:func:`pico_bt.common.params.param`; a TOML file overrides any of them through
:func:`load_controller_config`, which validates ranges.

Frames: robot frame x forward, y left; angles counter-clockwise [rad].
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from pico_bt.common.params import apply_overrides, section
from pico_bt.control.config import MotionConfig, SafetyConfig
from pico_bt.localisation.config import EstimationConfig
from pico_bt.mapping.config import MappingConfig
from pico_bt.navigation.config import NavigationConfig
from pico_bt.perception.config import PerceptionConfig
from pico_bt.robot.config import LoopConfig
from pico_bt.tasks.escape.config import EscapeConfig, SeedConfig
from pico_bt.tasks.hospital.config import HospitalConfig, SearchConfig
from pico_bt.worldmodel.config import WatchdogConfig, WorldModelConfig


@dataclass
class ControllerConfig:
    """Every tunable of the controller, one section per part."""

    loop: LoopConfig = section(LoopConfig)
    perception: PerceptionConfig = section(PerceptionConfig)
    worldmodel: WorldModelConfig = section(WorldModelConfig)
    motion: MotionConfig = section(MotionConfig)
    safety: SafetyConfig = section(SafetyConfig)
    watchdog: WatchdogConfig = section(WatchdogConfig)
    escape: EscapeConfig = section(EscapeConfig)
    seed: SeedConfig = section(SeedConfig)
    estimation: EstimationConfig = section(EstimationConfig)
    mapping: MappingConfig = section(MappingConfig)
    navigation: NavigationConfig = section(NavigationConfig)
    hospital: HospitalConfig = section(HospitalConfig)
    search: SearchConfig = section(SearchConfig)


def load_controller_config(overrides: dict[str, Any] | None = None) -> ControllerConfig:
    """The default configuration with ``overrides`` (nested dicts, e.g. from TOML) applied.

    Raises :class:`pico_bt.common.errors.ConfigError` (one line) on unknown keys or bad values.
    """
    return apply_overrides(ControllerConfig(), overrides or {})


def load_controller_config(overrides: dict[str, Any] | None = None) -> ControllerConfig:
    """The default configuration with ``overrides`` (nested dicts, e.g. from TOML) applied.

    Raises :class:`pico_bt.common.errors.ConfigError` (one line) on unknown keys or bad values.
    """
    return apply_overrides(ControllerConfig(), overrides or {})
