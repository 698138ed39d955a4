"""The escape-room task tree (``--strategy default``).

::

    Escape Room (Selector: the first branch that holds the robot wins)
    +-- Sensor Watchdog         stale or sparse scan -> stop
    +-- Recover From Standstill (Sequence, memory)
    |   +-- Is Standing Still?  no sensible motion for standstill_window_s
    |   +-- BackUp              move away from the nearest wall
    |   +-- Spin                rotate in place
    +-- Escape (Sequence)
        +-- Plan Escape         step the planning machine (fsm.escape)
        +-- Drive               drive the planning's request

The tree decides; control runs after it on what it chose (the controller's
:class:`~pico_bt.control.pipeline.ControlPipeline`: drive law -> safety guard
-> limiter), so the guard has the last word on every command by construction.
"""
from __future__ import annotations

import itertools

import py_trees

from pico_bt.config import ControllerConfig
from pico_bt.control.request import MotionOrder, PlanOutput
from pico_bt.controller import TreeController
from pico_bt.worldmodel import WorldModel
from trees.behaviours import (
    ORDER_KEY,
    PLAN_KEY,
    WORLD_MODEL_KEY,
    BackUp,
    Drive,
    IsStandingStill,
    PlanEscape,
    SensorWatchdog,
    Spin,
    put_on_blackboard,
)

_instances = itertools.count()


def build_tree(config: ControllerConfig, world_model: WorldModel, plan: PlanOutput,
               order: MotionOrder) -> py_trees.behaviour.Behaviour:
    """The escape-room tree over ``world_model``, ``plan`` and ``order`` (on the blackboard in a namespace of its
    own)."""
    ns = f"/escape_{next(_instances)}"
    writer = put_on_blackboard("Escape Room", ns, **{WORLD_MODEL_KEY: world_model, PLAN_KEY: plan, ORDER_KEY: order})
    recover = py_trees.composites.Sequence("Recover From Standstill", memory=True, children=[
        IsStandingStill("Is Standing Still?", ns, config, done_states=("Finished",)),
        BackUp("BackUp", ns, config),
        Spin("Spin", ns, config),
    ])
    escape = py_trees.composites.Sequence("Escape", memory=False, children=[
        PlanEscape("Plan Escape", ns, config),
        Drive("Drive", ns, config),
    ])
    root = py_trees.composites.Selector("Escape Room", memory=False, children=[
        SensorWatchdog("Sensor Watchdog", ns, config),
        recover,
        escape,
    ])
    root.blackboard_writer = writer  # keep the client (and so the keys' ownership) alive
    root.blackboard_keys = [f"{ns}/{k}" for k in (WORLD_MODEL_KEY, PLAN_KEY, ORDER_KEY)]  # what close() removes
    return root


def build_controller(config: ControllerConfig) -> TreeController:
    """The escape-room controller: this tree in the generic tree controller."""
    return TreeController(config, build_tree)
