"""Seeded hospitals for the 2018 challenge, and the check that a hospital keeps the rules.

Every random draw comes from the ``numpy.random.Generator`` made from the seed
and passed down (no global state), so ``generate_hospital(seed)`` is a pure
function of the seed. The rule ranges live in :class:`HospitalRules`.

Frame: world metres and radians; the hallway is ``[0, L] x [0, W]`` with the
parking wall at ``x = 0`` and its rooms below ``y = 0`` and above ``y = W``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.generate.checks import CheckConfig, Grid
from sim.geometry import clearance, points_in_polygon
from sim.laser import cast_rays
from sim.world import Door, Pose, Room, World


@dataclass(frozen=True)
class HospitalRules:
    """The 2018 Hospital rules as generator ranges (lo, hi).

    The 2018 doors were 0.5-1.5 m; the generator keeps to 0.7-1.2 m so a
    0.4 m wide robot always fits with margin.
    """

    n_rooms: tuple[int, int] = (3, 6)
    hallway_width_m: tuple[float, float] = (1.2, 2.0)
    hallway_length_m: tuple[float, float] = (8.0, 11.0)
    room_width_m: tuple[float, float] = (2.5, 4.0)       # along the hallway
    room_depth_m: tuple[float, float] = (2.5, 4.0)       # away from the hallway
    door_width_m: tuple[float, float] = (0.7, 1.2)
    door_jamb_m: float = 0.3                             # wall kept between a door and a corner
    inner_room_probability: float = 0.4                  # a room reached only through its neighbour
    start_from_parking_m: tuple[float, float] = (0.4, 0.9)
    start_offset_max_m: float = 0.15                     # start off the hallway's centre line
    start_heading_max_rad: float = 0.1
    object_side_m: float = 0.3
    object_wall_margin_m: float = 0.6
    max_draws: int = 50                                  # redraws of the door tree for a unique target



@dataclass(frozen=True)
class RectRoom:
    """An axis-aligned room [x0, x1] x [y0, y1] [m]."""

    name: str
    x0: float
    y0: float
    x1: float
    y1: float

    def polygon(self) -> np.ndarray:
        return np.array([[self.x0, self.y0], [self.x1, self.y0], [self.x1, self.y1], [self.x0, self.y1]])


@dataclass(frozen=True)
class DoorSpec:
    """An opening in an axis-aligned wall: on ``x = at`` (vertical) or ``y = at``, from ``lo`` to ``hi``."""

    rooms: tuple[str, str]
    vertical: bool
    at: float
    lo: float
    hi: float

    def segment(self) -> np.ndarray:
        if self.vertical:
            return np.array([[self.at, self.lo], [self.at, self.hi]])
        return np.array([[self.lo, self.at], [self.hi, self.at]])


def build_hospital(rooms: list[RectRoom], doors: list[DoorSpec], start: Pose, parking_wall: np.ndarray,
                   object_polygon: np.ndarray, name: str = "hospital", description: str = "") -> World:
    """A hospital from axis-aligned rooms (the first is the hallway) and the doors between them.

    Walls are the union of the rooms' edges, line by line (collinear edges on
    the same line merge), minus the door openings.
    """
    lines: dict[tuple[bool, float], list[tuple[float, float]]] = {}
    for r in rooms:
        lines.setdefault((False, r.y0), []).append((r.x0, r.x1))
        lines.setdefault((False, r.y1), []).append((r.x0, r.x1))
        lines.setdefault((True, r.x0), []).append((r.y0, r.y1))
        lines.setdefault((True, r.x1), []).append((r.y0, r.y1))
    gaps: dict[tuple[bool, float], list[tuple[float, float]]] = {}
    for d in doors:
        gaps.setdefault((d.vertical, d.at), []).append((d.lo, d.hi))
    rows = []
    for (vertical, at), spans in sorted(lines.items()):
        for lo, hi in _subtract(_union(spans), sorted(gaps.get((vertical, at), []))):
            rows.append([at, lo, at, hi] if vertical else [lo, at, hi, at])
    return World(name=name, segments=np.array(rows, dtype=np.float64), n_walls=len(rows), task="hospital",
                 start=start, rooms=[Room(r.name, r.polygon()) for r in rooms],
                 doors=[Door(d.rooms, d.segment()) for d in doors],
                 parking_wall=np.asarray(parking_wall, dtype=np.float64),
                 object_polygon=np.asarray(object_polygon, dtype=np.float64),
                 hint={"rule": "most-doors-from-hallway"}, description=description)


def _union(spans: list[tuple[float, float]]) -> list[tuple[float, float]]:
    out: list[list[float]] = []
    for lo, hi in sorted(spans):
        if out and lo <= out[-1][1]:
            out[-1][1] = max(out[-1][1], hi)
        else:
            out.append([lo, hi])
    return [(lo, hi) for lo, hi in out]


def _subtract(spans: list[tuple[float, float]], gaps: list[tuple[float, float]]) -> list[tuple[float, float]]:
    out = []
    for lo, hi in spans:
        cur = lo
        for glo, ghi in gaps:
            if ghi <= cur or glo >= hi:
                continue
            if glo > cur:
                out.append((cur, glo))
            cur = max(cur, ghi)
        if cur < hi:
            out.append((cur, hi))
    return out


def generate_hospital(seed: int, rules: HospitalRules = HospitalRules()) -> World:
    """A random 2018 hospital (see :class:`HospitalRules`), a pure function of ``seed``.

    Rooms sit side by side along both walls of the hallway; each room has one
    door to its parent (the hallway, or the neighbour on the way to the nearest
    room with a hallway door), so the doors form a tree: no loops. The object
    goes in the unique room that takes the most doors to reach.
    """
    rng = np.random.default_rng(seed)
    n = int(rng.integers(rules.n_rooms[0], rules.n_rooms[1] + 1))
    n_below = int(rng.integers(max(1, n - 3), min(3, n - 1) + 1))
    length = float(rng.uniform(*rules.hallway_length_m))
    width = float(rng.uniform(*rules.hallway_width_m))
    hallway = RectRoom("hallway", 0.0, 0.0, length, width)
    sides = []
    for k, below in ((n_below, True), (n - n_below, False)):
        widths = _room_widths(rng, rules, k, length)
        x = float(rng.uniform(0.0, max(0.0, length - widths.sum())))
        side = []
        for wd in widths:
            depth = float(rng.uniform(*rules.room_depth_m))
            y0, y1 = (-depth, 0.0) if below else (width, width + depth)
            side.append((x, x + float(wd), y0, y1))
            x += float(wd)
        sides.append(side)
    names = iter(f"room {i + 1}" for i in range(n))
    rects = [[RectRoom(next(names), x0, y0, x1, y1) for x0, x1, y0, y1 in side] for side in sides]
    parents = _door_tree(rng, rules, [len(s) for s in rects])
    doors = []
    for s, side in enumerate(rects):
        for i, r in enumerate(side):
            p = parents[s][i]
            if p is None:
                at = 0.0 if s == 0 else width
                lo, hi = _door_span(rng, rules, r.x0, r.x1)
                doors.append(DoorSpec(("hallway", r.name), False, at, lo, hi))
            else:
                q = side[p]
                at = r.x0 if p < i else r.x1
                ylo, yhi = max(r.y0, q.y0), min(r.y1, q.y1)
                lo, hi = _door_span(rng, rules, ylo, yhi)
                doors.append(DoorSpec((q.name, r.name), True, at, lo, hi))
    depth = _door_depths(parents)
    flat = [r for side in rects for r in side]
    target = flat[int(np.argmax([d for side in depth for d in side]))]
    h = rules.object_side_m / 2.0
    m = rules.object_wall_margin_m + h
    cx, cy = rng.uniform([target.x0 + m, target.y0 + m], [target.x1 - m, target.y1 - m])
    obj = np.array([[cx - h, cy - h], [cx + h, cy - h], [cx + h, cy + h], [cx - h, cy + h]])
    start = Pose(float(rng.uniform(*rules.start_from_parking_m)),
                 float(width / 2.0 + rng.uniform(-rules.start_offset_max_m, rules.start_offset_max_m)),
                 float(rng.uniform(-rules.start_heading_max_rad, rules.start_heading_max_rad)))
    return build_hospital([hallway] + flat, doors, start, np.array([[0.0, 0.0], [0.0, width]]), obj,
                          name=f"hospital-seed{seed}", description=f"generated hospital (seed {seed})")


def _room_widths(rng: np.random.Generator, rules: HospitalRules, k: int, length_m: float) -> np.ndarray:
    """k widths in range summing to at most ``length_m``: scaled towards the minimum when too long."""
    lo, _ = rules.room_width_m
    w = rng.uniform(*rules.room_width_m, size=k)
    if w.sum() > length_m:
        w = lo + (w - lo) * (length_m - k * lo) / (w.sum() - k * lo)
    return w


def _door_span(rng: np.random.Generator, rules: HospitalRules, lo_m: float, hi_m: float) -> tuple[float, float]:
    """A door opening inside [lo_m, hi_m], keeping ``door_jamb_m`` of wall at both ends."""
    room = hi_m - lo_m - 2.0 * rules.door_jamb_m
    w = float(rng.uniform(rules.door_width_m[0], min(rules.door_width_m[1], room)))
    a = float(rng.uniform(lo_m + rules.door_jamb_m, hi_m - rules.door_jamb_m - w))
    return a, a + w


def _door_tree(rng: np.random.Generator, rules: HospitalRules, counts: list[int]) -> list[list[int | None]]:
    """Per side, each room's parent: None for a hallway door, else the index of the neighbour.

    Drawn until some room is reached only through another and one room alone
    needs the most doors; after ``max_draws`` the first room of the longest
    side becomes the only inner room.
    """
    for _ in range(rules.max_draws):
        flags = [list(rng.random(k) < rules.inner_room_probability) for k in counts]
        for f in flags:
            if all(f):
                f[int(rng.integers(len(f)))] = False
        parents = [_parents(f, rng) for f in flags]
        depth = [d for side in _door_depths(parents) for d in side]
        if max(depth) > 1 and depth.count(max(depth)) == 1:
            return parents
    longest = int(np.argmax(counts))
    flags = [[False] * k for k in counts]
    flags[longest][0] = True
    return [_parents(f, rng) for f in flags]


def _parents(inner: list[bool], rng: np.random.Generator) -> list[int | None]:
    """Inner rooms point to the neighbour towards the nearest room with a hallway door (ties drawn)."""
    doors = [i for i, f in enumerate(inner) if not f]
    out: list[int | None] = []
    for i, f in enumerate(inner):
        if not f:
            out.append(None)
            continue
        best = min(abs(i - j) for j in doors)
        towards = [j for j in doors if abs(i - j) == best]
        j = towards[int(rng.integers(len(towards)))]
        out.append(i + 1 if j > i else i - 1)
    return out


def _door_depths(parents: list[list[int | None]]) -> list[list[int]]:
    """Doors from the hallway to each room: 1 for a hallway door, else 1 + its parent's."""
    out = []
    for side in parents:
        depth = [0] * len(side)
        for i in range(len(side)):
            j, d = i, 1
            while side[j] is not None:
                j, d = side[j], d + 1
            depth[i] = d
        out.append(depth)
    return out


def check_hospital(world: World, rules: HospitalRules = HospitalRules(),
                   config: CheckConfig = CheckConfig()) -> list[str]:
    """What breaks the hospital rules in ``world`` (empty when it is valid).

    Checked: a "hallway" and ``n_rooms`` rooms that do not overlap; doors in
    range, open (no wall across them) and forming a tree over the rooms (no
    loops, all connected) with some room off the hallway; one room alone
    needing the most doors, holding the object; the start within 1 m of the
    parking wall with the wall behind it; the building closed; every room
    reachable by the robot's disc with margin.
    """
    problems: list[str] = []
    if world.task != "hospital" or world.start is None or world.parking_wall is None:
        return ["task, start and parking_wall are required"]
    rooms = {r.name: np.asarray(r.polygon, dtype=float) for r in world.rooms}
    if "hallway" not in rooms:
        return ["no ground-truth 'hallway'"]
    n = len(rooms) - 1
    if not rules.n_rooms[0] <= n <= rules.n_rooms[1]:
        problems.append(f"{n} rooms, not {rules.n_rooms}")
    grid = Grid(world, config)
    inside = np.column_stack([points_in_polygon(grid.points, p) for p in rooms.values()])
    if np.any(inside.sum(axis=1) > 1):
        problems.append("rooms overlap")
    adj: dict[str, list[str]] = {name: [] for name in rooms}
    for d in world.doors:
        w = float(np.linalg.norm(d.segment[1] - d.segment[0]))
        if not rules.door_width_m[0] - 1e-9 <= w <= rules.door_width_m[1] + 1e-9:
            problems.append(f"door {d.rooms} {w:.2f} m wide")
        if world.clearance(d.segment.mean(axis=0)) < w / 2.0 - 1e-6:
            problems.append(f"door {d.rooms} is blocked by a wall")
        if any(r not in rooms for r in d.rooms):
            problems.append(f"door {d.rooms} names an unknown room")
            continue
        adj[d.rooms[0]].append(d.rooms[1])
        adj[d.rooms[1]].append(d.rooms[0])
    depth = {"hallway": 0}
    queue = ["hallway"]
    while queue:
        r = queue.pop(0)
        for q in adj[r]:
            if q not in depth:
                depth[q] = depth[r] + 1
                queue.append(q)
    if len(world.doors) != n or len(depth) != len(rooms):
        problems.append("the doors do not form a tree over the rooms (a loop or an unreachable room)")
    elif max(depth.values()) < 2:
        problems.append("no room is reached only through another room")
    else:
        deepest = [r for r, d in depth.items() if d == max(depth.values())]
        if len(deepest) != 1:
            problems.append(f"several rooms need the most doors: {deepest}")
        elif world.object_polygon is None or not np.all(points_in_polygon(world.object_polygon, rooms[deepest[0]])):
            problems.append(f"the object is not in {deepest[0]}, the room the hint points to")
    s = np.array([world.start.x, world.start.y])
    pw = np.asarray(world.parking_wall, dtype=float)
    if clearance(s, pw.reshape(1, 4))[0] > 1.0:
        problems.append("start more than 1 m from the parking wall")
    back = cast_rays(world.segments, (s[0], s[1]), np.array([world.start.a + math.pi]))[0]
    hit = s + back * np.array([math.cos(world.start.a + math.pi), math.sin(world.start.a + math.pi)])
    if not np.isfinite(back) or clearance(hit, pw.reshape(1, 4))[0] > 1e-6:
        problems.append("the parking wall is not behind the start")
    if grid.reaches_frame(s, config.leak_clearance_m):
        problems.append("the building is not closed")
    for k, name in enumerate(rooms):
        cells = inside[:, k]
        deep = grid.points[cells][np.argmax(grid.clear[cells])]
        if not grid.connected(s, deep, config.robot_radius_m + config.passage_margin_m):
            problems.append(f"{name} cannot be reached by the robot")
    return problems
