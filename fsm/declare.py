"""Building a pytransitions machine from a declaration, for running or for drawing."""
from __future__ import annotations

from transitions import Machine


def make_machine(model: object, states: list[str], transitions: list[dict], initial: str,
                 title: str, graph: bool = False) -> Machine:
    """A ``Machine`` on ``model`` from the declaration; ``graph=True``: a ``GraphMachine`` of the same.

    No automatic ``to_<state>`` triggers (every transition is declared) and
    invalid triggers are ignored (a tick in which no transition holds keeps
    the state). The graph variant draws conditions on the edges with the
    pygraphviz engine, which needs no system Graphviz.
    """
    kwargs = dict(model=model, states=states, transitions=transitions, initial=initial,
                  auto_transitions=False, ignore_invalid_triggers=True)
    if graph:
        from transitions.extensions import GraphMachine

        return GraphMachine(**kwargs, title=title, show_conditions=True, graph_engine="pygraphviz")
    return Machine(**kwargs)
