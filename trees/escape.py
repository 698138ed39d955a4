"""The escape-room task tree (``--strategy default``).

::

    Escape Room (Parallel: every child every tick, in order)
    +-- Decide (Selector: the first branch that holds the robot wins)
    |   +-- Sensor Watchdog         stale or sparse scan -> stop
    |   +-- Recover From Standstill (Sequence, memory)
    |   |   +-- Is Standing Still?  no sensible motion for standstill_window_s
    |   |   +-- BackUp              move away from the nearest wall
    |   |   +-- Spin                rotate in place
    |   +-- Escape (Sequence)
    |       +-- Plan Escape         step the planning machine (fsm.escape)
    |       +-- Drive               drive request -> command (pico_bt.control.drive)
    +-- Safety Guard                filters whatever command was chosen

The safety guard is last, so it always has the final word on the command.
"""
from __future__ import annotations

import itertools

import py_trees
from py_trees.common import Access

from pico_bt.config import ControllerConfig
from pico_bt.controller import TreeController
from pico_bt.worldmodel import WorldModel
from trees.behaviours import (
    WORLD_MODEL_KEY,
    BackUp,
    Drive,
    IsStandingStill,
    PlanEscape,
    SafetyGuard,
    SensorWatchdog,
    Spin,
)

_instances = itertools.count()


def build_tree(config: ControllerConfig, world_model: WorldModel) -> py_trees.behaviour.Behaviour:
    """The escape-room tree over ``world_model`` (put on the blackboard in a namespace of its own)."""
    ns = f"/escape_{next(_instances)}"
    writer = py_trees.blackboard.Client(name="Escape Room", namespace=ns)
    writer.register_key(key=WORLD_MODEL_KEY, access=Access.WRITE)
    writer.world_model = world_model
    recover = py_trees.composites.Sequence("Recover From Standstill", memory=True, children=[
        IsStandingStill("Is Standing Still?", ns, config, done_states=("Finished",)),
        BackUp("BackUp", ns, config),
        Spin("Spin", ns, config),
    ])
    escape = py_trees.composites.Sequence("Escape", memory=False, children=[
        PlanEscape("Plan Escape", ns, config),
        Drive("Drive", ns, config),
    ])
    decide = py_trees.composites.Selector("Decide", memory=False, children=[
        SensorWatchdog("Sensor Watchdog", ns, config),
        recover,
        escape,
    ])
    root = py_trees.composites.Parallel(
        "Escape Room", policy=py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=False),
        children=[decide, SafetyGuard("Safety Guard", ns, config)])
    root.blackboard_writer = writer  # keep the client (and so the key's ownership) alive
    root.blackboard_keys = [f"{ns}/{WORLD_MODEL_KEY}"]  # what TreeController.close() removes
    return root


def build_controller(config: ControllerConfig) -> TreeController:
    """The escape-room controller: this tree in the generic tree controller."""
    return TreeController(config, build_tree)
