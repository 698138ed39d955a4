"""Furniture for generated hospitals: solid boxes standing in the rooms, drawn in the plan frame.

A piece is an axis-parallel box ``(x0, y0, x1, y1)`` [m] in the plan (the
generator warps it with the rest of the building), of one of four kinds:

* ``corner``: against the two walls of a convex corner of its room;
* ``wall``: against one wall;
* ``door``: against a door's wall, beside one of its posts (0 to
  ``furniture_door_side_m`` from it), clear of the door's strip;
* ``free``: standing alone;

and in the hallway ``hallway`` pieces, against one of its walls (never the
parking wall), leaving the hallway passable.

The rules (:class:`sim.generate.hospital.HospitalRules`, ``furniture_*``):

1. every piece keeps ``gap`` (``furniture_gap_m``; in the hallway
   ``hallway_passage_m``) from every wall it does not stand against, from
   every other piece and from the object's bounding box;
2. no piece enters a door's strip: the door's own width, ``furniture_door_clear_m``
   deep on both sides of it;
3. a piece stands against at most two walls, and against two only in a
   convex corner; hallway pieces stay ``furniture_parking_clear_m`` from the
   parking wall (the start and the parking manoeuvre).

Why the robot's disc (radius ``r``) still gets everywhere: its centre moves
in the room minus every obstacle grown by ``r``. Two obstacles more than
``2 r`` apart (rule 1: ``gap > 2 r``) stay apart when grown, so the grown
pieces are disjoint from one another and meet the room's grown boundary only
at the walls they stand against: at one side, or at one corner, never two
sides across the room (rule 1 again). A rectangle minus disjoint convex sets
each attached to its boundary along one side or one corner stays connected,
and so do the doors' strips (rule 2), through which the rooms join. The
generator's ``check_hospital`` proves it for each world on a grid, from the
walls and cabinets alone (the tests run it over hundreds of seeds).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

KINDS = ("corner", "wall", "door", "free")
HALLWAY_KIND = "hallway"
EXACT_M = 1e-9                  # plan coordinates this close are the same line (they are copied, not computed)

Rect = tuple[float, float, float, float]
Line = tuple[bool, float]       # (vertical, at): the plan line x = at (vertical) or y = at


@dataclass(frozen=True)
class FurnitureRules:
    """The ranges and gaps of :mod:`sim.generate.furniture` (lengths in metres; see the module docstring)."""

    side_m: tuple[float, float]
    per_room: tuple[int, int]
    in_hallway: tuple[int, int]
    kind_weights: tuple[float, float, float, float]     # corner, wall, door, free
    gap_m: float
    door_clear_m: float
    door_side_m: float
    hallway_passage_m: float
    parking_clear_m: float
    tries: int


@dataclass(frozen=True)
class Piece:
    """One piece of furniture: its plan box (x0, y0, x1, y1) [m], its kind and the room it stands in."""

    rect: Rect
    kind: str
    room: str

    def polygon(self) -> np.ndarray:
        """The box's corners (4, 2), counter-clockwise."""
        x0, y0, x1, y1 = self.rect
        return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=np.float64)


@dataclass(frozen=True)
class Space:
    """Where pieces may stand: a room's plan polygon (counter-clockwise, axis-parallel), the rectangles that
    cover it (a piece must lie in one), the doors on its edges as ``(vertical, at, lo, hi)``."""

    name: str
    polygon: np.ndarray
    cover: tuple[Rect, ...]
    doors: tuple[tuple[bool, float, float, float], ...]
    hallway: bool = False


def rect_distance(a: Rect, b: Rect) -> float:
    """Distance [m] between two axis-parallel boxes (a segment on a plan line is a flat box):
    ``hypot(max(0, a.x0 - b.x1, b.x0 - a.x1), max(0, a.y0 - b.y1, b.y0 - a.y1))``."""
    dx = max(0.0, a[0] - b[2], b[0] - a[2])
    dy = max(0.0, a[1] - b[3], b[1] - a[3])
    return math.hypot(dx, dy)


def overlaps(a: Rect, b: Rect) -> bool:
    """The insides of two boxes meet (touching along an edge or at a corner does not count)."""
    return a[0] < b[2] - EXACT_M and b[0] < a[2] - EXACT_M and a[1] < b[3] - EXACT_M and b[1] < a[3] - EXACT_M


def door_strip(vertical: bool, at: float, lo: float, hi: float, depth_m: float) -> Rect:
    """The box kept free in front of a door: its width along the wall, ``depth_m`` on both sides of it."""
    if vertical:
        return at - depth_m, lo, at + depth_m, hi
    return lo, at - depth_m, hi, at + depth_m


def _segment_box(seg: np.ndarray) -> Rect:
    x1, y1, x2, y2 = (float(v) for v in seg)
    return min(x1, x2), min(y1, y2), max(x1, x2), max(y1, y2)


def _on_line(seg: np.ndarray, line: Line) -> bool:
    vertical, at = line
    c = (0, 2) if vertical else (1, 3)
    return abs(seg[c[0]] - at) <= EXACT_M and abs(seg[c[1]] - at) <= EXACT_M


def _edges(polygon: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    return [(polygon[k], polygon[(k + 1) % len(polygon)]) for k in range(len(polygon))]


def _edge_line(p: np.ndarray, q: np.ndarray) -> Line:
    return (True, float(p[0])) if p[0] == q[0] else (False, float(p[1]))


def _inward(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The inward unit normal of edge p -> q of a counter-clockwise polygon: the edge's direction turned left."""
    e = (q - p) / np.linalg.norm(q - p)
    return np.array([-e[1], e[0]])


def _box(p: np.ndarray, q: np.ndarray) -> Rect:
    return float(min(p[0], q[0])), float(min(p[1], q[1])), float(max(p[0], q[0])), float(max(p[1], q[1]))


class _Placer:
    """Draws pieces one at a time and keeps those that fit (the rules of the module docstring)."""

    def __init__(self, rng: np.random.Generator, rules: FurnitureRules, walls: np.ndarray, keep_free: list[Rect],
                 object_box: Rect | None, parking: np.ndarray):
        self.rng, self.rules = rng, rules
        self.walls = np.asarray(walls, dtype=np.float64).reshape(-1, 4)
        self.wall_boxes = [_segment_box(w) for w in self.walls]
        self.keep_free = keep_free
        self.object_box = object_box
        self.parking_box = _segment_box(np.asarray(parking, dtype=np.float64).reshape(4))
        self.pieces: list[Piece] = []

    def fits(self, rect: Rect, touched: list[Line], space: Space) -> bool:
        gap = self.rules.hallway_passage_m if space.hallway else self.rules.gap_m
        if not any(c[0] - EXACT_M <= rect[0] and c[1] - EXACT_M <= rect[1] and rect[2] <= c[2] + EXACT_M
                   and rect[3] <= c[3] + EXACT_M for c in space.cover):
            return False
        if any(overlaps(rect, k) for k in self.keep_free):
            return False
        for seg, box in zip(self.walls, self.wall_boxes):
            if not any(_on_line(seg, line) for line in touched) and rect_distance(rect, box) < gap:
                return False
        if any(rect_distance(rect, p.rect) < gap for p in self.pieces):
            return False
        if self.object_box is not None and rect_distance(rect, self.object_box) < gap:
            return False
        if space.hallway and rect_distance(rect, self.parking_box) < self.rules.parking_clear_m:
            return False
        return True

    def place(self, space: Space, count: int) -> None:
        """Up to ``count`` pieces in ``space``, each given ``tries`` spots (a spot that does not fit is redrawn)."""
        for _ in range(count):
            for _ in range(self.rules.tries):
                kind = HALLWAY_KIND if space.hallway else KINDS[int(self.rng.choice(len(KINDS),
                                                                                    p=self._weights()))]
                drawn = self._draw(kind, space)
                if drawn is not None and self.fits(drawn[0], drawn[1], space):
                    self.pieces.append(Piece(drawn[0], kind, space.name))
                    break

    def _weights(self) -> np.ndarray:
        w = np.asarray(self.rules.kind_weights, dtype=np.float64)
        return w / w.sum()

    def _draw(self, kind: str, space: Space) -> tuple[Rect, list[Line]] | None:
        """A box of ``kind`` in ``space`` and the wall lines it stands against (it may not fit)."""
        a, b = (float(v) for v in self.rng.uniform(*self.rules.side_m, size=2))   # along its wall, into the room
        edges = _edges(space.polygon)
        if kind == "corner":
            # convex corners of a counter-clockwise polygon: the turn from the edge in to the edge out is left
            corners = [k for k in range(len(edges)) if _turn(edges[k - 1], edges[k]) > 0.0]
            k = corners[int(self.rng.integers(len(corners)))]
            (p_in, v), (_, q_out) = edges[k - 1], edges[k]
            back = (p_in - v) / np.linalg.norm(p_in - v)
            out = (q_out - v) / np.linalg.norm(q_out - v)
            return _box(v, v + a * back + b * out), [_edge_line(p_in, v), _edge_line(v, q_out)]
        if kind in ("wall", HALLWAY_KIND):
            lengths = np.array([np.linalg.norm(q - p) for p, q in edges])
            if kind == HALLWAY_KIND:      # never against the parking wall (the edge from (0, W) to (0, 0))
                lengths = np.where([p[0] == 0.0 and q[0] == 0.0 for p, q in edges], 0.0, lengths)
            k = int(self.rng.choice(len(edges), p=lengths / lengths.sum()))
            p, q = edges[k]
            e = (q - p) / lengths[k]
            gap = self.rules.hallway_passage_m if space.hallway else self.rules.gap_m
            room = lengths[k] - 2.0 * gap - a
            if room <= 0.0:
                return None
            u = gap + float(self.rng.uniform(0.0, room))
            return _box(p + u * e, p + (u + a) * e + b * _inward(p, q)), [_edge_line(p, q)]
        if kind == "door":
            vertical, at, lo, hi = space.doors[int(self.rng.integers(len(space.doors)))]
            g = float(self.rng.uniform(0.0, self.rules.door_side_m))
            t0, t1 = (hi + g, hi + g + a) if self.rng.random() < 0.5 else (lo - g - a, lo - g)
            into = _into(space, vertical, at, (lo + hi) / 2.0)
            across = (at, at + into * b) if into > 0 else (at + into * b, at)
            rect = (across[0], t0, across[1], t1) if vertical else (t0, across[0], t1, across[1])
            return (min(rect[0], rect[2]), min(rect[1], rect[3]), max(rect[0], rect[2]), max(rect[1], rect[3])), \
                [(vertical, at)]
        x0, y0 = space.polygon.min(axis=0)
        x1, y1 = space.polygon.max(axis=0)
        if x1 - x0 <= a or y1 - y0 <= b:
            return None
        x, y = float(self.rng.uniform(x0, x1 - a)), float(self.rng.uniform(y0, y1 - b))
        return (x, y, x + a, y + b), []


def _turn(e1: tuple[np.ndarray, np.ndarray], e2: tuple[np.ndarray, np.ndarray]) -> float:
    """cross(e1, e2): > 0 where the polygon turns left (a convex corner of a counter-clockwise polygon)."""
    d1, d2 = e1[1] - e1[0], e2[1] - e2[0]
    return float(d1[0] * d2[1] - d1[1] * d2[0])


def _into(space: Space, vertical: bool, at: float, middle: float) -> int:
    """+1 or -1: the side of the door line ``(vertical, at)`` that ``space`` lies on at the door's middle."""
    for p, q in _edges(space.polygon):
        if _edge_line(p, q) == (vertical, at):
            lo, hi = sorted((float(p[1]), float(q[1])) if vertical else (float(p[0]), float(q[0])))
            if lo - EXACT_M <= middle <= hi + EXACT_M:
                n = _inward(p, q)
                return 1 if (n[0] if vertical else n[1]) > 0 else -1
    raise ValueError(f"{space.name}: no edge holds the door at {(vertical, at, middle)}")


def furnish(rng: np.random.Generator, rules: FurnitureRules, spaces: list[Space], walls: np.ndarray,
            doors: list[tuple[bool, float, float, float]], object_polygon: np.ndarray | None,
            parking: np.ndarray) -> list[Piece]:
    """Pieces for every space (the hallway first), plan frame; ``walls`` (W, 4), ``parking`` (2, 2) and the
    object's polygon (K, 2) in the plan too. Counts per space are drawn from ``per_room`` (``in_hallway``);
    a piece that finds no spot in ``tries`` draws is left out."""
    keep_free = [door_strip(*d, rules.door_clear_m) for d in doors]
    box = None if object_polygon is None else _box(object_polygon.min(axis=0), object_polygon.max(axis=0))
    placer = _Placer(rng, rules, walls, keep_free, box, parking)
    for space in sorted(spaces, key=lambda s: not s.hallway):
        lo, hi = rules.in_hallway if space.hallway else rules.per_room
        placer.place(space, int(rng.integers(lo, hi + 1)))
    return placer.pieces
