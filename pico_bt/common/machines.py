"""Machines declared as data: a pytransitions ``Machine`` built from states and transitions, for running or drawing.

The planning machines (``fsm/``) and the skills' own phase machines
(``pico_bt/tasks/hospital/skills/``) are declared the same way: a list of
state names, a list of transition dicts (``trigger``, ``source``, ``dest``,
``conditions``, ``unless``, ``before``, ``after``, every condition and
callback a method of the model named by a string), and the initial state.
The diagrams (``pico diagrams``) are built from the same declaration, so they
cannot drift from what runs.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

from transitions import Machine


def make_machine(model: object, states: list[str], transitions: list[dict], initial: str,
                 title: str, graph: bool = False) -> Machine:
    """A ``Machine`` on ``model`` from the declaration; ``graph=True``: a ``GraphMachine`` of the same.

    No automatic ``to_<state>`` triggers (every transition is declared) and
    invalid triggers are ignored (a tick in which no transition holds keeps
    the state). The graph variant draws conditions on the edges with the
    pygraphviz engine, which needs no system Graphviz.
    """
    kwargs = {"model": model, "states": states, "transitions": transitions, "initial": initial,
              "auto_transitions": False, "ignore_invalid_triggers": True}
    if graph:
        from transitions.extensions import GraphMachine

        return GraphMachine(**kwargs, title=title, show_conditions=True, graph_engine="pygraphviz")
    return Machine(**kwargs)


@dataclass(frozen=True)
class Declaration:
    """One machine as data: its ``states``, ``transitions`` (pytransitions dicts) and ``initial`` state.

    ``outcomes`` names the final states and what each means to the caller
    (e.g. ``"success"``, ``"failure"``); a final state has no transition out.
    """

    title: str
    states: list[str]
    transitions: list[dict]
    initial: str
    outcomes: dict[str, str] = field(default_factory=dict)

    def build(self, model: object, graph: bool = False) -> Machine:
        """The machine on ``model`` (:func:`make_machine`); ``graph=True``: a GraphMachine of the same."""
        return make_machine(model, self.states, self.transitions, self.initial, self.title, graph)

    @cached_property
    def triggers_from(self) -> dict[str, frozenset[str]]:
        """Per state, the triggers that have a transition from it (a trigger not among them cannot fire
        there: no need to ask the machine, which would log that it cannot)."""
        found: dict[str, set[str]] = {s: set() for s in self.states}
        for t in self.transitions:
            sources = self.states if t["source"] == "*" else [t["source"]] if isinstance(t["source"], str) \
                else t["source"]
            for s in sources:
                found[s].add(t["trigger"])
        return {s: frozenset(ts) for s, ts in found.items()}
