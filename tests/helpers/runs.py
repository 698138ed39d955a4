"""Closed-loop runs watched from outside: observers of the control loop, and wrappers a run is handed.

A test that wants to know what happened inside a run (the planning states it went
through, a controller that breaks or believes nonsense) uses the loop's own hooks
(:class:`pico_bt.robot.loop.TickObserver`) or ``RunRequest.wrap_controller``,
never a patch of the run's internals.
"""
from __future__ import annotations

from typing import Any, Sequence

import trees
from pico_bt.robot.loop import RunEnd, TickObserver, TickRecord, run_loop
from pico_cli.configs import Configs
from sim.simulator import Simulator
from sim.world import World


class PlanningStates:
    """A :class:`~pico_bt.robot.loop.TickObserver`: the planning states a run went through, in order, each stay
    once (what the controller believed after each tick)."""

    def __init__(self) -> None:
        self.states: list[str] = []

    def on_tick(self, record: TickRecord) -> None:
        if not self.states or self.states[-1] != record.beliefs.state:
            self.states.append(record.beliefs.state)

    def on_end(self, end: RunEnd) -> None:
        pass


def observed_run(task: str, world: World, configs: Configs, seed: int,
                 observers: Sequence[TickObserver], strategy: str = "default") -> dict:
    """``task`` in ``world`` as ``pico run`` runs it without writing anything (the controller the command line
    builds, the simulator with ``seed``, the loop at the controller's rate), each tick shown to ``observers``;
    the simulator's part of the report (outcome, bumps, times: ``Simulator.report_fields``)."""
    controller = trees.build_controller(task, strategy, configs.controller)
    sim = Simulator(world, configs.sim, seed=seed, task=task)
    try:
        run_loop(sim, controller, getattr(controller, "rate_hz", configs.controller.loop.rate_hz),
                 observers=observers)
    finally:
        if callable(getattr(controller, "close", None)):
            controller.close()
    for observer in observers:
        observer.on_end(RunEnd(sim.time_s, controller.beliefs()))
    return sim.report_fields()


class Wrapped:
    """A controller as a run sees it, passed through: a subclass changes one method (``RunRequest.wrap_controller``
    hands the run one of these around the controller it built)."""

    def __init__(self, controller: Any) -> None:
        self.controller = controller

    def __getattr__(self, name: str) -> Any:
        return getattr(self.controller, name)
