"""The fault campaign's classes: named faults at stated severities, read from one table.

The table is ``sim/presets/fault_classes.toml``: one TOML table per class,
with ``what`` (the fault and its severity, in words) and ``sim`` (the
simulator settings it changes). A class is applied on top of the
configuration the campaign starts from (the defaults, or ``--config``);
every setting is validated as in any config file.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import sim
from pico_bt.common.errors import ConfigError
from pico_bt.common.params import apply_overrides, load_toml
from pico_cli.configs import Configs

#: the campaign's table of fault classes
FAULT_CLASSES = Path(sim.__file__).parent / "presets" / "fault_classes.toml"


@dataclass(frozen=True)
class FaultClass:
    """One named fault: what it is, and the ``[sim]`` settings (nested tables) that make it."""

    name: str
    what: str
    sim: dict = field(default_factory=dict)


def load_fault_classes(path: Path = FAULT_CLASSES) -> list[FaultClass]:
    """The classes of the table at ``path``, in its order; ConfigError on anything malformed."""
    data = load_toml(path)
    classes = []
    for name, table in data.items():
        if not isinstance(table, dict) or not isinstance(table.get("what"), str):
            raise ConfigError(f"{path}: {name}: expected a table with a string 'what'")
        extra = set(table) - {"what", "sim"}
        if extra:
            raise ConfigError(f"{path}: {name}: unknown key(s) {', '.join(sorted(extra))} (expected what, sim)")
        overrides = table.get("sim", {})
        if not isinstance(overrides, dict):
            raise ConfigError(f"{path}: {name}.sim: expected a table of [sim] settings")
        classes.append(FaultClass(name, table["what"], overrides))
    if not classes:
        raise ConfigError(f"{path}: no fault classes")
    return classes


def configs_for(base: Configs, fault: FaultClass) -> Configs:
    """``base`` with the fault's simulator settings applied (validated; the controller is untouched)."""
    try:
        return Configs(apply_overrides(base.sim, fault.sim, "sim"), base.controller, base.robot)
    except ConfigError as exc:
        raise ConfigError(f"{FAULT_CLASSES.name}: {fault.name}: {exc}") from None
