"""Which rooms the object search visits, in which order, and why (planning, on the saved map's door tree).

The hint (what the robot is told, never read from the world's ground truth):

* ``most-doors-from-hallway`` (the seed's): the room that takes the most
  doors to reach from the hallway; rooms tied for it are all taken first;
* ``room:NAME``: that room of the saved map;
* nothing: no room first.

The hinted rooms go first, nearest first; then every other room (the
hallway is searched on the way), each time the one nearest to where the
robot will be, so the order drives little (a nearest-neighbour tour on the
door tree; the distance between two rooms is the length of the route between
their centres through the doors' midpoints); last, with
``search_hallway_end``, the hallway's far end (its mapped free point
farthest from the start: round an L's bend, or past an opening that was
never a door, such as a door flush with a corner of the hallway, where a
room's space is mapped as the hallway's). Every pick says its rule.
"""
from __future__ import annotations

import numpy as np

from pico_bt.common.frames import norms
from pico_bt.tasks.hospital.model import HALLWAY, HospitalModel

MOST_DOORS = "most-doors-from-hallway"


def parse_hint(hint: str | dict | None) -> tuple[str, str | None]:
    """(kind, room name): kind is ``"rule"``, ``"room"`` or ``"none"``; ValueError for a hint not understood.

    Accepts the option's text (``most-doors-from-hallway``, ``room:NAME``, a bare
    room name, ``""``) or a world file's dict (``{"rule": ...}``, ``{"room": NAME}``).
    """
    if hint is None or hint == "" or hint == {}:
        return "none", None
    if isinstance(hint, dict):
        if set(hint) == {"rule"} and hint["rule"] == MOST_DOORS:
            return "rule", None
        if set(hint) == {"room"} and isinstance(hint["room"], str) and hint["room"]:
            return "room", hint["room"]
        raise ValueError(f"hint {hint!r}: expected {{\"rule\": \"{MOST_DOORS}\"}} or {{\"room\": NAME}}")
    text = str(hint).strip()
    if text == MOST_DOORS:
        return "rule", None
    name = text[5:].strip() if text.startswith("room:") else text
    if not name:
        raise ValueError(f"hint {hint!r}: no room name")
    return "room", name


def room_centre(hm: HospitalModel, room: int) -> np.ndarray:
    """Where a room is, for distances: its seed (a point known to lie inside it) [m]."""
    return hm.room(room).seed


def route_length(hm: HospitalModel, src: int, dst: int) -> float:
    """Length [m] of the route from room ``src``'s centre to ``dst``'s, through the midpoints of its doors."""
    pts = [room_centre(hm, src)] + [hm.door(d).midpoint for d, _room in hm.route(src, dst)] + [room_centre(hm, dst)]
    return float(norms(np.diff(np.asarray(pts), axis=0)).sum())


def search_order(hm: HospitalModel, hint: str | dict | None, here: int,
                 hallway_end: bool = False) -> list[tuple[int, str]]:
    """The rooms to search, in order, each with the rule that picked it: the hallway (searched at its far end)
    only last and only with ``hallway_end`` and a far end mapped."""
    kind, name = parse_hint(hint)
    rooms = [r.ident for r in hm.live_rooms() if r.ident != HALLWAY]
    first: list[int] = []
    why_first = ""
    if kind == "rule" and rooms:
        deepest = max(hm.room(r).depth for r in rooms)
        first = [r for r in rooms if hm.room(r).depth == deepest]
        why_first = f"hint {MOST_DOORS}: {deepest} doors from the hallway"
    elif kind == "room":
        first = [r for r in rooms if hm.room(r).name == name]
        why_first = f"hint: room {name!r}"
    order: list[tuple[int, str]] = []
    at = here
    for group, why in ((first, why_first), ([r for r in rooms if r not in first], "")):
        left = list(group)
        while left:
            nxt = min(left, key=lambda r: route_length(hm, at, r))
            rule = why if why else f"nearest room not yet searched ({route_length(hm, at, nxt):.1f} m)"
            if why and len(group) > 1:
                rule += f"; nearest of {len(group)} tied ({route_length(hm, at, nxt):.1f} m)"
            order.append((nxt, rule))
            left.remove(nxt)
            at = nxt
    if hallway_end and hm.hallway_end is not None:
        order.append((HALLWAY, "last: the hallway's far end, where its mapped space reaches farthest from the start"))
    return order
