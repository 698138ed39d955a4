"""Planning machines: pytransitions state machines, one per task, declared as data.

Each machine module exposes ``STATES`` (list of state names), ``TRANSITIONS``
(list of transitions dicts: trigger, source, dest, conditions), ``INITIAL``
and ``build_machine(model, graph: bool = False)``, which returns a
``transitions.Machine`` (or, with ``graph=True``, a
``transitions.extensions.GraphMachine`` from the same declaration).
"""
from __future__ import annotations

#: machine name -> module in this package
MACHINES: dict[str, str] = {
    "escape": "fsm.escape",
    "hospital": "fsm.hospital",
    "seed_wall_follower": "fsm.seed",
}
