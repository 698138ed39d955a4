"""Task trees: py_trees trees that decide which task runs and guard it.

Each strategy module exposes::

    build_tree(config: ControllerConfig, world_model) -> py_trees.behaviour.Behaviour
    build_controller(config: ControllerConfig) -> pico_bt.robot.loop.Controller

and the registry below names them, so the command line, the benchmark and
the diagram writer all build the very objects that run.
"""
from __future__ import annotations

import importlib
from types import ModuleType

from pico_bt.common.errors import UserError

#: (task, strategy) -> module in this package
STRATEGIES: dict[tuple[str, str], str] = {
    ("escape-room", "default"): "trees.escape",
    ("escape-room", "seed"): "trees.seed",
    ("hospital", "default"): "trees.hospital",
}

TASKS = ("escape-room", "hospital")


def strategy_module(task: str, strategy: str = "default") -> ModuleType:
    """The module that builds ``strategy`` for ``task``; UserError if there is none."""
    key = (task, strategy)
    if task not in {t for t, _ in STRATEGIES}:
        raise UserError(f"task {task!r} has no controller yet (controllers exist for: "
                        f"{', '.join(sorted({t for t, _ in STRATEGIES}))})")
    if key not in STRATEGIES:
        known = ", ".join(f"{t}/{s}" for t, s in STRATEGIES)
        raise UserError(f"no strategy {strategy!r} for task {task!r} (known: {known})")
    return importlib.import_module(STRATEGIES[key])


def build_controller(task: str, strategy: str, config, **options):
    """The controller for ``task`` with ``strategy``, configured by ``config``; ``options`` are the task's own
    (the hospital's ``map_dir``, ...)."""
    return strategy_module(task, strategy).build_controller(config, **options)
