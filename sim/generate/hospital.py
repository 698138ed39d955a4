"""Seeded hospitals for the 2018 challenge, and the check that a hospital keeps the rules.

Every random draw comes from the ``numpy.random.Generator`` made from the seed
and passed down (no global state), so ``generate_hospital(seed)`` is a pure
function of the seed. The rule ranges live in :class:`HospitalRules`.

Two frames, both in metres and radians:

* the **plan**, where everything is axis-parallel. The hallway's first leg is
  ``[0, L1] x [0, W]`` with the parking wall on ``x = 0``; an L hallway's second
  leg turns left, ``[L1 - W, L1] x [W, W + L2]``. Rooms are rectangles off the
  hallway's long walls, side by side, or behind another room. Half the plans
  are mirrored in the hallway's centre line ``y = W / 2`` (an L then turns right).
* the **world**: the plan under a small projective warp (:class:`Warp`, a
  homography that fixes the origin). A homography maps lines to lines, so every
  wall stays straight, a wall two rooms share stays shared and a door stays a
  straight opening in its wall, while the corners go a degree or two off 90
  degrees, by amounts that vary across the building. Door widths and jambs,
  the start and the object are drawn in the world frame, where they are measured.

Two styles: the empty one (the default), and ``furnished=True``, which puts
rooms at the hallway's corners with their doors there and adds furniture
(:mod:`sim.generate.furniture`, the ranges in :class:`HospitalRules`). The
empty style draws exactly what it drew before the furnished one existed.

:func:`check_hospital` knows nothing of the plan: it proves a world legal from
its walls, cabinets and ground truth alone (exact line and segment geometry,
plus a grid whose claims hold at any resolution; see its docstring), so it
also checks the built-in and hand-written hospitals.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.generate.checks import CheckConfig, Grid, linked, uncovered_lengths
from sim.generate.furniture import HALLWAY_KIND, KINDS as FURNITURE_KINDS, FurnitureRules, Piece, Space, furnish
from sim.geometry import clearance, point_segment_distance, points_in_polygon, polygon_edges, segment_segment_distance
from sim.laser import cast_rays
from sim.world import Door, Pose, Room, World

HALLWAY = "hallway"
HINT_RULE = "most-doors-from-hallway"
PLAN_EPS_M = 1e-9               # plan coordinates this close are the same (they are copied, not recomputed)
OBJECT_BATCH = 64               # object centres drawn at a time
DOOR_INSET_M = 1e-3             # a door's opening is checked this far inside its posts


@dataclass(frozen=True)
class HospitalRules:
    """The 2018 Hospital rules as generator ranges (lo, hi), and the bounds :func:`check_hospital` holds.

    Lengths in metres, angles in degrees or radians as named, probabilities
    as shares of the seeds. Doors span the rules' whole 0.5-1.5 m: a 0.5 m
    door leaves the robot's 0.2 m radius disc 5 cm each side.
    """

    n_rooms: tuple[int, int] = (3, 6)
    hallway_width_m: tuple[float, float] = (1.2, 2.0)
    hallway_length_m: tuple[float, float] = (8.0, 11.0)      # along its centre line, both legs of an L
    l_hallway_probability: float = 0.5
    leg_length_min_m: float = 3.5                            # each leg of an L, along its centre line
    mirror_probability: float = 0.5                          # the plan mirrored: sides swap, an L turns right
    room_side_m: tuple[float, float] = (2.5, 4.5)            # each side of a room, in the plan
    back_rooms_max: int = 3                                  # rooms placed behind another room
    door_width_m: tuple[float, float] = (0.5, 1.5)
    door_jamb_m: float = 0.3                                 # wall between a door post and any corner
    deepest_doors: tuple[int, int] = (2, 3)                  # doors from the hallway to the object's room
    axis_turn_max_deg: float = 0.75                          # the warp turns each plan axis by up to this
    perspective_max_per_m: float = 3e-4                      # the warp's projective terms [1/m]
    corner_crooked_max_deg: float = 2.5                      # |corner angle - 90 deg| the check allows
    start_from_parking_m: tuple[float, float] = (0.3, 1.0)   # start centre to the parking wall
    start_clearance_m: float = 0.3                           # start centre to every wall
    start_offset_max_m: float = 0.15                         # start off the parking wall's middle, along it
    start_heading_max_rad: float = 0.2                       # start heading off the parking wall's normal
    laser_half_fov_rad: float = 2.0                          # the laser sees +-this from the heading
    blind_margin_rad: float = 0.05                           # the parking wall stays this far outside the laser's view
    object_side_m: tuple[float, float] = (0.2, 0.5)          # each side of the object box
    object_wall_margin_m: float = 0.6                        # object to its room's walls: the robot passes by
    object_door_keepout_m: float = 1.0                       # object to its room's door: not in front of it
    object_reach_m: float = 0.8                              # the robot gets this close (object_found_distance_m)
    tree_draws: int = 25                                     # door trees tried per layout and target depth
    max_draws: int = 200                                     # layouts (and object spots) tried before giving up: a bug
    # Doors at the hallway's corners (the furnished style; the check accepts them in any hospital). A door post
    # is either door_jamb_m or more from every corner, or this close to one (0: flush, the wall runs on).
    corner_door_offset_m: tuple[float, float] = (0.0, 0.1)
    corner_door_flush_probability: float = 0.5               # a corner door flush with its corner (offset 0)
    corner_row_probability: float = 0.6                      # per hallway corner: a row of rooms starts at it
    corner_door_probability: float = 0.8                     # a corner room's hallway door goes to that corner
    # Furniture (the furnished style): solid boxes, in the plan axis-parallel, standing in a room.
    furniture_side_m: tuple[float, float] = (0.3, 1.2)       # each side of a piece
    furniture_per_room: tuple[int, int] = (0, 4)             # pieces in each room
    furniture_in_hallway: tuple[int, int] = (1, 2)           # pieces against the hallway's long walls
    furniture_kinds: tuple[float, float, float, float] = (0.3, 0.3, 0.2, 0.2)   # corner, wall, door side, free
    furniture_gap_m: float = 0.7                             # a piece to every wall it does not stand against,
                                                             # to other pieces and to the object: the disc passes
    furniture_door_clear_m: float = 1.0                      # kept free in front of each door, both sides
    furniture_door_side_m: float = 0.2                       # a piece beside a door: this far from its post at most
    hallway_passage_m: float = 0.8                           # left free beside a hallway piece (and its gaps)
    furniture_parking_clear_m: float = 2.0                   # hallway pieces this far from the parking wall
    furniture_tries: int = 40                                # spots tried per piece before it is left out


# --------------------------------------------------------------------------- the plan


@dataclass(frozen=True)
class RectRoom:
    """An axis-aligned room [x0, x1] x [y0, y1] [m], in the plan."""

    name: str
    x0: float
    y0: float
    x1: float
    y1: float

    def polygon(self) -> np.ndarray:
        return np.array([[self.x0, self.y0], [self.x1, self.y0], [self.x1, self.y1], [self.x0, self.y1]])


@dataclass(frozen=True)
class PlanPolygon:
    """A room whose edges are parallel to the plan axes (an L hallway): vertices counter-clockwise [m]."""

    name: str
    vertices: tuple[tuple[float, float], ...]

    def polygon(self) -> np.ndarray:
        return np.array(self.vertices, dtype=np.float64)


@dataclass(frozen=True)
class DoorSpec:
    """An opening in an axis-aligned plan wall: on ``x = at`` (vertical) or ``y = at``, from ``lo`` to ``hi``."""

    rooms: tuple[str, str]
    vertical: bool
    at: float
    lo: float
    hi: float

    def segment(self) -> np.ndarray:
        if self.vertical:
            return np.array([[self.at, self.lo], [self.at, self.hi]])
        return np.array([[self.lo, self.at], [self.hi, self.at]])


@dataclass(frozen=True)
class Warp:
    """A homography from the plan to the world that fixes the origin::

        H = [[cos tx, -sin ty, 0],
             [sin tx,  cos ty, 0],
             [gx,      gy,     1]],     (u, v, w) = H (x, y, 1),     p' = (u, v) / w

    Near the origin the plan's x axis turns by ``tx = turn_x_rad`` and its y
    axis by ``ty = turn_y_rad``, so a corner goes ``ty - tx`` off 90 degrees;
    the perspective terms ``gx, gy`` [1/m] make that vary by about
    ``|g| |p|`` across the building. Lines map to lines.
    """

    turn_x_rad: float = 0.0
    turn_y_rad: float = 0.0
    gx_per_m: float = 0.0
    gy_per_m: float = 0.0

    def matrix(self) -> np.ndarray:
        tx, ty = self.turn_x_rad, self.turn_y_rad
        return np.array([[math.cos(tx), -math.sin(ty), 0.0],
                         [math.sin(tx), math.cos(ty), 0.0],
                         [self.gx_per_m, self.gy_per_m, 1.0]])

    def apply(self, points: np.ndarray) -> np.ndarray:
        """Plan points (..., 2) to the world."""
        return _homography(self.matrix(), points)

    def invert(self, points: np.ndarray) -> np.ndarray:
        """World points (..., 2) back to the plan."""
        return _homography(np.linalg.inv(self.matrix()), points)


def _homography(h: np.ndarray, points: np.ndarray) -> np.ndarray:
    p = np.asarray(points, dtype=np.float64)
    uvw = p @ h[:, :2].T + h[:, 2]
    return uvw[..., :2] / uvw[..., 2:]


def _plan_lines(polygon: np.ndarray) -> list[tuple[bool, float, float, float]]:
    """The edges of an axis-parallel polygon as ``(vertical, at, lo, hi)``: on ``x = at`` or ``y = at``."""
    out = []
    for (x1, y1), (x2, y2) in zip(polygon, np.roll(polygon, -1, axis=0)):
        if x1 == x2:
            out.append((True, float(x1), float(min(y1, y2)), float(max(y1, y2))))
        else:
            out.append((False, float(y1), float(min(x1, x2)), float(max(x1, x2))))
    return out


def build_hospital(rooms: list[RectRoom | PlanPolygon], doors: list[DoorSpec], start: Pose, parking_wall: np.ndarray,
                   object_polygon: np.ndarray, name: str = "hospital", description: str = "",
                   warp: Warp = Warp(), cabinets: list[np.ndarray] = ()) -> World:
    """A hospital from its plan: axis-parallel rooms (the first is the hallway) and the doors between them.

    Walls are the union of the rooms' edges, line by line (collinear edges on
    the same line merge), minus the door openings, in the plan
    (:func:`plan_walls`); every point of the walls, rooms, doors,
    ``parking_wall`` and ``cabinets`` (plan polygons (K, 2), furniture) then
    goes through ``warp``. ``start`` and ``object_polygon`` are in the world frame.
    """
    rows = plan_walls(rooms, doors)
    segments = warp.apply(rows.reshape(-1, 2, 2)).reshape(-1, 4)
    furniture = [warp.apply(np.asarray(c, dtype=np.float64)) for c in cabinets]
    edges = [polygon_edges(c) for c in furniture]
    return World(name=name, segments=np.vstack([segments, *edges]), n_walls=len(rows), task="hospital",
                 start=start, rooms=[Room(r.name, warp.apply(r.polygon())) for r in rooms],
                 doors=[Door(d.rooms, warp.apply(d.segment())) for d in doors],
                 parking_wall=warp.apply(np.asarray(parking_wall, dtype=np.float64)),
                 object_polygon=np.asarray(object_polygon, dtype=np.float64),
                 hint={"rule": HINT_RULE}, description=description, cabinets=furniture)


def plan_walls(rooms: list[RectRoom | PlanPolygon], doors: list[DoorSpec]) -> np.ndarray:
    """The walls (W, 4) of a plan: per plan line the union of the rooms' edges on it minus the doors on it."""
    lines: dict[tuple[bool, float], list[tuple[float, float]]] = {}
    for r in rooms:
        for vertical, at, lo, hi in _plan_lines(r.polygon()):
            lines.setdefault((vertical, at), []).append((lo, hi))
    gaps: dict[tuple[bool, float], list[tuple[float, float]]] = {}
    for d in doors:
        gaps.setdefault((d.vertical, d.at), []).append((d.lo, d.hi))
    rows = []
    for (vertical, at), spans in sorted(lines.items()):
        for lo, hi in _subtract(_union(spans), sorted(gaps.get((vertical, at), []))):
            rows.append([at, lo, at, hi] if vertical else [lo, at, hi, at])
    return np.array(rows, dtype=np.float64).reshape(-1, 4)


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


# --------------------------------------------------------------------------- generating


@dataclass(frozen=True)
class _Side:
    """A long wall of the hallway, in the plan: ``origin`` + t e_axis for t in [0, length]; rooms on the
    ``outward`` side (+1 / -1 along the other axis)."""

    origin: tuple[float, float]
    axis: int                   # 0: the wall runs along x, 1: along y
    outward: int
    length: float
    hand: str                   # "left" / "right", walking away from the parking wall
    leg: int
    ends: tuple[str, str] = ("", "")   # the hallway corner at t = 0 and at t = length: "parking", "inner", "far"


@dataclass(frozen=True)
class _Hallway:
    """The hallway's plan polygon, the walls rooms open off, its width and its shape ("straight" / "L")."""

    polygon: tuple[tuple[float, float], ...]
    legs: tuple[tuple[float, float, float, float], ...]    # (x0, y0, x1, y1) of each leg; leg k runs along axis k
    sides: tuple[_Side, ...]
    width: float
    shape: str


@dataclass(frozen=True)
class _Placed:
    """A room's rectangle (x0, y0, x1, y1) in the plan and the way it faces: along ``axis``, away on ``outward``."""

    rect: tuple[float, float, float, float]
    axis: int
    outward: int
    corner: tuple[str, tuple[float, float]] | None = None    # furnished: (kind, plan point) of the hallway corner
                                                             # the room's edge meets


def generate_hospital(seed: int, rules: HospitalRules = HospitalRules(), furnished: bool = False) -> World:
    """A random 2018 hospital (see :class:`HospitalRules`), a pure function of ``seed`` (and ``furnished``).

    The hallway is straight or an L; rooms sit side by side along its long
    walls on both sides (and off both legs of an L), some behind another room.
    The doors form a tree: a chain of ``deepest_doors`` doors from the hallway
    to the deepest room, every other room fewer doors deep, so one room alone
    takes the most doors to reach; the object goes there. Layouts that admit
    no such tree are drawn again.

    ``furnished`` (the furnished style; the default draws exactly the worlds
    it always drew, seed for seed): a row of rooms may start at a corner of
    the hallway (``corner_row_probability`` per corner: the parking wall's,
    the L's inner one, the far end's), and the hallway door of the room there
    then goes to that corner (``corner_door_probability``), flush with it or
    up to ``corner_door_offset_m[1]`` from it; and after the start, furniture
    (:mod:`sim.generate.furniture`): ``furniture_per_room`` pieces in each
    room, ``furniture_in_hallway`` against the hallway's walls, every side
    ``furniture_side_m``. A furnished seed is its own building (the corner
    draws come in between), not the empty seed's with furniture added.
    """
    rng = np.random.default_rng(seed)
    n = int(rng.integers(rules.n_rooms[0], rules.n_rooms[1] + 1))
    for _ in range(rules.max_draws):
        hallway = _draw_hallway(rng, rules)
        placed = _draw_layout(rng, rules, hallway, n, corner_rows=furnished)
        if placed is None:
            continue
        mirrored = bool(rng.random() < rules.mirror_probability)
        plan, legs, corners = _plan(hallway, placed, mirrored)
        warp = _draw_warp(rng, rules)
        walls = _door_walls(plan, warp, rules)
        tree = _draw_door_tree(rng, rules, walls, n)
        if tree is None:
            continue
        doors, corner_doors = _draw_doors(rng, rules, plan, tree, walls, warp, corners)
        if _doors_off_every_leg(doors, legs):
            break
    else:
        raise RuntimeError(f"hospital seed {seed}: no layout with a valid door tree in {rules.max_draws} draws")
    depth = _tree_depths(tree)
    target = max(depth, key=depth.get)
    room = warp.apply(plan[target].polygon())
    room_doors = [warp.apply(d.segment()) for d in doors if plan[target].name in d.rooms]
    obj = _draw_object(rng, rules, room, room_doors)
    parking = np.array([[0.0, 0.0], [0.0, hallway.width]])
    start = _draw_start(rng, rules, warp.apply(parking))
    text = (f"generated hospital (seed {seed}): {hallway.shape} hallway, {n} rooms, "
            f"object in {plan[target].name}, {depth[target]} doors deep")
    pieces: list[Piece] = []
    if furnished:
        pieces = furnish(rng, furniture_rules(rules), _spaces(plan, legs, doors), plan_walls(plan, doors),
                         [(d.vertical, d.at, d.lo, d.hi) for d in doors], warp.invert(obj), parking)
        kinds = [p.kind for p in pieces]
        text += (f"; furnished: {len(pieces)} pieces ("
                 + ", ".join(f"{kinds.count(k)} {k}" for k in (*FURNITURE_KINDS, HALLWAY_KIND)) + ")"
                 + "; corner doors: " + (", ".join(corner_doors) if corner_doors else "none"))
    name = f"hospital-furnished-seed{seed}" if furnished else f"hospital-seed{seed}"
    return build_hospital(plan, doors, start, parking, obj, name=name, description=text, warp=warp,
                          cabinets=[p.polygon() for p in pieces])


def furniture_rules(rules: HospitalRules) -> FurnitureRules:
    """The furniture part of the hospital rules, for :func:`sim.generate.furniture.furnish`."""
    return FurnitureRules(side_m=rules.furniture_side_m, per_room=rules.furniture_per_room,
                          in_hallway=rules.furniture_in_hallway, kind_weights=rules.furniture_kinds,
                          gap_m=rules.furniture_gap_m, door_clear_m=rules.furniture_door_clear_m,
                          door_side_m=rules.furniture_door_side_m, hallway_passage_m=rules.hallway_passage_m,
                          parking_clear_m=rules.furniture_parking_clear_m, tries=rules.furniture_tries)


def _spaces(plan: list[RectRoom | PlanPolygon], legs: list[tuple[float, float, float, float]],
            doors: list[DoorSpec]) -> list[Space]:
    """Where furniture may stand (plan frame): each room with its doors; the hallway covered by its legs."""
    out = []
    for k, room in enumerate(plan):
        cover = tuple(legs) if k == 0 else ((room.x0, room.y0, room.x1, room.y1),)
        own = tuple((d.vertical, d.at, d.lo, d.hi) for d in doors if room.name in d.rooms)
        out.append(Space(room.name, room.polygon(), cover, own, hallway=k == 0))
    return out


def _draw_doors(rng: np.random.Generator, rules: HospitalRules, plan: list[RectRoom | PlanPolygon],
                tree: dict[int, int], walls: dict[tuple[int, int], list], warp: Warp,
                corners: dict[int, tuple[str, tuple[float, float]]]) -> tuple[list[DoorSpec], list[str]]:
    """The tree's doors, child by child, and the kinds of the corners that got one (furnished: a room at a
    hallway corner opens onto the hallway there with ``corner_door_probability``; no corner rooms, no draw)."""
    doors, at_corners = [], []
    for c, p in sorted(tree.items()):
        names, shared = (plan[p].name, plan[c].name), walls[min(p, c), max(p, c)]
        door = None
        if p == 0 and c in corners and rng.random() < rules.corner_door_probability:
            door = _draw_corner_door(rng, rules, names, shared, corners[c][1], warp)
            if door is not None:
                at_corners.append(corners[c][0])
        doors.append(door if door is not None else _draw_door(rng, rules, names, shared, warp))
    return doors, at_corners


def _draw_corner_door(rng: np.random.Generator, rules: HospitalRules, rooms: tuple[str, str],
                      walls: list[tuple[bool, float, float, float]], corner: tuple[float, float],
                      warp: Warp) -> DoorSpec | None:
    """A door in a shared wall that ends at the hallway ``corner`` (plan), its near post ``o`` from the corner
    (world frame: 0 with ``corner_door_flush_probability``, else uniform in ``corner_door_offset_m``); None when
    no shared wall ends there.

    On the wall's world image ``C + s e`` (``C`` the corner) the door is ``s`` in
    ``[o, o + w]``, ``w`` up to the wall's length less ``o`` and a jamb.
    """
    ends = [wall for wall in walls
            if any(np.all(np.abs(end - np.asarray(corner)) <= PLAN_EPS_M) for end in _line_points(wall))]
    if not ends:
        return None
    wall = ends[int(rng.integers(len(ends)))]
    a, b = warp.apply(_line_points(wall))
    if not np.all(np.abs(_line_points(wall)[0] - np.asarray(corner)) <= PLAN_EPS_M):
        a, b = b, a
    length = float(np.linalg.norm(b - a))
    e = (b - a) / length
    flush = bool(rng.random() < rules.corner_door_flush_probability)
    o = 0.0 if flush else float(rng.uniform(*rules.corner_door_offset_m))
    w = float(rng.uniform(rules.door_width_m[0], min(rules.door_width_m[1], length - o - rules.door_jamb_m)))
    posts = warp.invert(np.vstack([a + o * e, a + (o + w) * e]))
    vertical, at = wall[0], wall[1]
    along = posts[:, 1] if vertical else posts[:, 0]
    if flush:                 # the post on the corner itself, not a rounding error beside it
        along[0] = corner[1] if vertical else corner[0]
    return DoorSpec(rooms, vertical, at, float(along.min()), float(along.max()))


def _draw_hallway(rng: np.random.Generator, rules: HospitalRules) -> _Hallway:
    """A straight hallway ``[0, L] x [0, W]``, or an L turning left after its first leg (see the module)."""
    w = float(rng.uniform(*rules.hallway_width_m))
    total = float(rng.uniform(*rules.hallway_length_m))
    if rng.random() >= rules.l_hallway_probability:
        return _Hallway(((0.0, 0.0), (total, 0.0), (total, w), (0.0, w)), ((0.0, 0.0, total, w),),
                        (_Side((0.0, 0.0), 0, -1, total, "right", 0, ("parking", "far")),
                         _Side((0.0, w), 0, +1, total, "left", 0, ("parking", "far"))),
                        w, "straight")
    # Centre line: leg 1 is L1 - W/2 long, leg 2 is L2 + W/2, together L1 + L2 = total.
    l1 = float(rng.uniform(rules.leg_length_min_m + w / 2.0, total - rules.leg_length_min_m + w / 2.0))
    l2 = total - l1
    inner = [_Side((0.0, w), 0, +1, l1 - w, "left", 0, ("parking", "inner")),
             _Side((l1 - w, w), 1, -1, l2, "left", 1, ("inner", "far"))]
    inner = [s for s in inner if _capacity(s, rules) > 0]
    sides = (_Side((0.0, 0.0), 0, -1, l1, "right", 0, ("parking", "")),
             _Side((l1, 0.0), 1, +1, w + l2, "right", 1, ("", "far")),
             inner[int(rng.integers(len(inner)))])
    polygon = ((0.0, 0.0), (l1, 0.0), (l1, w + l2), (l1 - w, w + l2), (l1 - w, w), (0.0, w))
    return _Hallway(polygon, ((0.0, 0.0, l1, w), (l1 - w, w, l1, w + l2)), sides, w, "L")


def _capacity(side: _Side, rules: HospitalRules) -> int:
    """How many rooms of the smallest size fit along ``side``."""
    return int(math.floor(side.length / rules.room_side_m[0] + PLAN_EPS_M))


def _draw_layout(rng: np.random.Generator, rules: HospitalRules, hallway: _Hallway, n: int,
                 corner_rows: bool = False) -> list[_Placed] | None:
    """``n`` rooms that do not overlap: rows along the hallway's sides, then rooms behind rooms.

    None when the draw misses a side that must have a room (both hands, both
    legs of an L) or a room behind finds no place. ``corner_rows`` (furnished):
    a row may start at one of its side's hallway corners (:func:`_draw_align`).
    """
    room_for = sum(_capacity(s, rules) for s in hallway.sides)
    n_back = int(rng.integers(max(0, n - room_for), min(rules.back_rooms_max, n - 2) + 1))
    counts = [0] * len(hallway.sides)
    for _ in range(n - n_back):
        open_sides = [i for i, s in enumerate(hallway.sides) if counts[i] < _capacity(s, rules)]
        if not open_sides:
            return None
        counts[open_sides[int(rng.integers(len(open_sides)))]] += 1
    used = [s for s, k in zip(hallway.sides, counts) if k]
    if {s.hand for s in used} != {"left", "right"} or {s.leg for s in used} != {s.leg for s in hallway.sides}:
        return None
    placed: list[_Placed] = []
    for side, k in zip(hallway.sides, counts):
        if k:
            placed += _row(rng, rules, side, k, _draw_align(rng, rules, side) if corner_rows else None)
    for _ in range(n_back):
        back = _back_room(rng, rules, placed, hallway)
        if back is None:
            return None
        placed.append(back)
    return placed


def _rect(axis: int, outward: int, along: tuple[float, float], base: float, depth: float
          ) -> tuple[float, float, float, float]:
    """The rectangle spanning ``along`` on ``axis`` and ``depth`` away from the line ``base`` on the other axis."""
    across = (base, base + depth) if outward > 0 else (base - depth, base)
    if axis == 0:
        return along[0], across[0], along[1], across[1]
    return across[0], along[0], across[1], along[1]


def _row(rng: np.random.Generator, rules: HospitalRules, side: _Side, k: int, align: int | None = None
         ) -> list[_Placed]:
    """``k`` rooms side by side along ``side``, of random widths and depths, at a random offset; or, with
    ``align`` 0 (1), the first (last) room's edge on the side's corner at ``t = 0`` (``t = length``), exactly."""
    widths = _room_widths(rng, rules, k, side.length)
    base = side.origin[1 - side.axis]
    if align is None:
        t = side.origin[side.axis] + float(rng.uniform(0.0, max(0.0, side.length - widths.sum())))
        out = []
        for w in widths:
            depth = float(rng.uniform(*rules.room_side_m))
            out.append(_Placed(_rect(side.axis, side.outward, (t, t + float(w)), base, depth), side.axis,
                               side.outward))
            t += float(w)
        return out
    widths = widths * min(1.0, (side.length - PLAN_EPS_M) / float(widths.sum()))   # stays within the side
    ends = (side.origin[side.axis], side.origin[side.axis] + side.length)
    point = tuple(ends[align] if i == side.axis else base for i in (0, 1))
    out, t = [], ends[align]
    for i, w in enumerate(widths):
        depth = float(rng.uniform(*rules.room_side_m))
        span = (t, t + float(w)) if align == 0 else (t - float(w), t)
        corner = (side.ends[align], point) if i == 0 else None
        out.append(_Placed(_rect(side.axis, side.outward, span, base, depth), side.axis, side.outward, corner))
        t = span[1] if align == 0 else span[0]
    return out


def _draw_align(rng: np.random.Generator, rules: HospitalRules, side: _Side) -> int | None:
    """Which end of ``side`` its row starts at (0: t = 0, 1: t = length), with ``corner_row_probability`` when
    a corner of interest is there (the parking wall's, the L's inner one, the far end's); else None."""
    ends = [i for i, kind in enumerate(side.ends) if kind]
    if not ends or rng.random() >= rules.corner_row_probability:
        return None
    return ends[int(rng.integers(len(ends)))]


def _room_widths(rng: np.random.Generator, rules: HospitalRules, k: int, length_m: float) -> np.ndarray:
    """k widths in range summing to at most ``length_m``: scaled towards the minimum when too long."""
    lo, _ = rules.room_side_m
    w = rng.uniform(*rules.room_side_m, size=k)
    if w.sum() > length_m:
        w = lo + (w - lo) * (length_m - k * lo) / (w.sum() - k * lo)
    return w


def _back_room(rng: np.random.Generator, rules: HospitalRules, placed: list[_Placed],
               hallway: _Hallway) -> _Placed | None:
    """A room behind a placed room, sharing enough of its back wall for the widest door; None if none fits."""
    need = rules.door_width_m[1] + 2.0 * rules.door_jamb_m
    for _ in range(rules.max_draws):
        front = placed[int(rng.integers(len(placed)))]
        a0, a1 = front.rect[front.axis], front.rect[front.axis + 2]
        w, depth = rng.uniform(*rules.room_side_m, size=2)
        t = float(rng.uniform(a0 - w + need, a1 - need))
        across = 1 - front.axis
        base = front.rect[across + 2] if front.outward > 0 else front.rect[across]
        room = _Placed(_rect(front.axis, front.outward, (t, t + float(w)), base, float(depth)),
                       front.axis, front.outward)
        if not _overlaps(room.rect, [p.rect for p in placed] + list(hallway.legs)):
            return room
    return None


def _overlaps(r: tuple[float, float, float, float], others: list[tuple[float, float, float, float]]) -> bool:
    """True when the rectangle's inside meets another's (touching along an edge is fine)."""
    eps = PLAN_EPS_M
    return any(r[0] < o[2] - eps and o[0] < r[2] - eps and r[1] < o[3] - eps and o[1] < r[3] - eps for o in others)


def _plan(hallway: _Hallway, placed: list[_Placed], mirrored: bool
          ) -> tuple[list[RectRoom | PlanPolygon], list[tuple[float, float, float, float]],
                     dict[int, tuple[str, tuple[float, float]]]]:
    """The hallway, then "room 1", "room 2", ... by the distance of their centres from the parking wall's
    middle; the hallway's legs; and the rooms at a hallway corner (plan index: the corner's kind and point).
    Mirrored in ``y = W / 2`` if asked."""
    w = hallway.width
    rects, legs, corners = [p.rect for p in placed], list(hallway.legs), hallway.polygon
    at = [p.corner for p in placed]
    if mirrored:
        rects, legs = [_mirror(r, w) for r in rects], [_mirror(r, w) for r in legs]
        corners = tuple((x, w - y) for x, y in reversed(corners))      # reversed: still counter-clockwise
        at = [None if c is None else (c[0], (c[1][0], w - c[1][1])) for c in at]
    order = sorted(range(len(rects)), key=lambda i: math.hypot((rects[i][0] + rects[i][2]) / 2.0,
                                                               (rects[i][1] + rects[i][3]) / 2.0 - w / 2.0))
    rooms = [RectRoom(f"room {k + 1}", *rects[i]) for k, i in enumerate(order)]
    return [PlanPolygon(HALLWAY, corners)] + rooms, legs, {k + 1: at[i] for k, i in enumerate(order) if at[i]}


def _mirror(r: tuple[float, float, float, float], w: float) -> tuple[float, float, float, float]:
    """The rectangle (x0, y0, x1, y1) mirrored in ``y = w / 2``."""
    return r[0], w - r[3], r[2], w - r[1]


def _doors_off_every_leg(doors: list[DoorSpec], legs: list[tuple[float, float, float, float]]) -> bool:
    """True when a door opens off a side wall of every leg of the hallway (plan frame; leg k runs along
    axis k, so its side walls are its rectangle's edges across the other axis)."""
    eps = PLAN_EPS_M
    touched = set()
    for d in doors:
        if HALLWAY not in d.rooms:
            continue
        mid = d.segment().mean(axis=0)
        for k, rect in enumerate(legs):
            along, across = mid[k], mid[1 - k]
            within = rect[k] - eps <= along <= rect[k + 2] + eps
            if within and min(abs(across - rect[1 - k]), abs(across - rect[3 - k])) <= eps:
                touched.add(k)
    return len(touched) == len(legs)


def _draw_warp(rng: np.random.Generator, rules: HospitalRules) -> Warp:
    """Axis turns up to ``axis_turn_max_deg`` and perspective terms up to ``perspective_max_per_m``, uniform.

    Over a building within 20 m of the origin a corner then stays within
    ``2 axis_turn_max + 2 atan(sqrt 2 perspective_max 20 m)``, about 2.5 deg,
    of square (``corner_crooked_max_deg``); 1.6 deg is the most seen over 2000 seeds.
    """
    tx, ty = np.radians(rng.uniform(-rules.axis_turn_max_deg, rules.axis_turn_max_deg, size=2))
    gx, gy = rng.uniform(-rules.perspective_max_per_m, rules.perspective_max_per_m, size=2)
    return Warp(float(tx), float(ty), float(gx), float(gy))


def _door_walls(plan: list[RectRoom | PlanPolygon], warp: Warp, rules: HospitalRules
                ) -> dict[tuple[int, int], list[tuple[bool, float, float, float]]]:
    """For each pair of rooms (i < j, 0 the hallway), the plan walls they share that a door fits in.

    A shared wall ``(vertical, at, lo, hi)`` fits a door when, in the world,
    it is at least the narrowest door plus a jamb at both ends long. Rooms that
    share a line hold the same float for it, so ``==`` finds them.
    """
    need = rules.door_width_m[0] + 2.0 * rules.door_jamb_m
    lines = [_plan_lines(r.polygon()) for r in plan]
    out: dict[tuple[int, int], list[tuple[bool, float, float, float]]] = {}
    for i in range(len(plan)):
        for j in range(i + 1, len(plan)):
            shared = [(v, a, max(lo, lo2), min(hi, hi2)) for v, a, lo, hi in lines[i] for v2, a2, lo2, hi2 in lines[j]
                      if v == v2 and a == a2 and min(hi, hi2) > max(lo, lo2)]
            shared = [s for s in shared if _world_length(s, warp) >= need]
            if shared:
                out[i, j] = shared
    return out


def _line_points(wall: tuple[bool, float, float, float]) -> np.ndarray:
    """The plan end points (2, 2) of ``(vertical, at, lo, hi)``."""
    vertical, at, lo, hi = wall
    return np.array([[at, lo], [at, hi]]) if vertical else np.array([[lo, at], [hi, at]])


def _world_length(wall: tuple[bool, float, float, float], warp: Warp) -> float:
    a, b = warp.apply(_line_points(wall))
    return float(np.linalg.norm(b - a))


def _draw_door_tree(rng: np.random.Generator, rules: HospitalRules,
                    walls: dict[tuple[int, int], list], n: int) -> dict[int, int] | None:
    """Each room's parent (0 = the hallway), or None when the layout admits no tree tried.

    For a target depth D (from ``deepest_doors``, the others tried next): a
    chain hallway -> r1 -> ... -> rD through shared walls, then every other
    room hung off a room at most D - 2 doors deep, so rD alone is D deep.
    """
    nbrs: dict[int, list[int]] = {i: [] for i in range(n + 1)}
    for i, j in walls:
        nbrs[i].append(j)
        nbrs[j].append(i)
    depths = list(range(rules.deepest_doors[0], rules.deepest_doors[1] + 1))
    first = int(rng.integers(len(depths)))
    for d in depths[first:] + depths[:first]:
        for _ in range(rules.tree_draws):
            tree = _chain_and_rest(rng, nbrs, d, n)
            if tree is not None:
                return tree
    return None


def _chain_and_rest(rng: np.random.Generator, nbrs: dict[int, list[int]], d: int, n: int) -> dict[int, int] | None:
    """One try: a random chain of ``d`` doors from the hallway, then the other rooms hung off rooms at most
    ``d - 2`` deep, one at a time; None when the chain or a room finds no neighbour to go on from."""
    parent: dict[int, int] = {}
    depth = {0: 0}
    at = 0
    for k in range(1, d + 1):
        nxt = [r for r in sorted(nbrs[at]) if r not in depth]
        if not nxt:
            return None
        r = nxt[int(rng.integers(len(nxt)))]
        parent[r], depth[r], at = at, k, r
    while len(depth) < n + 1:
        hooks = [(r, p) for r in range(1, n + 1) if r not in depth for p in sorted(nbrs[r])
                 if p in depth and depth[p] <= d - 2]
        if not hooks:
            return None
        r, p = hooks[int(rng.integers(len(hooks)))]
        parent[r], depth[r] = p, depth[p] + 1
    return parent


def _tree_depths(parent: dict[int, int]) -> dict[int, int]:
    """Doors from the hallway (0) to each room: 1 + its parent's."""
    depth = {0: 0}

    def of(r: int) -> int:
        if r not in depth:
            depth[r] = of(parent[r]) + 1
        return depth[r]

    return {r: of(r) for r in parent}


def _draw_door(rng: np.random.Generator, rules: HospitalRules, rooms: tuple[str, str],
               walls: list[tuple[bool, float, float, float]], warp: Warp) -> DoorSpec:
    """A door in one of the shared ``walls``, its width and jambs drawn in the world, returned in the plan.

    On the wall's world image ``A + s e`` (``s`` in [0, |B - A|]) the door is
    ``s`` in [t, t + w]; its posts go back through the inverse warp, which keeps
    them on the plan line.
    """
    wall = walls[int(rng.integers(len(walls)))]
    a, b = warp.apply(_line_points(wall))
    length = float(np.linalg.norm(b - a))
    e = (b - a) / length
    w = float(rng.uniform(rules.door_width_m[0], min(rules.door_width_m[1], length - 2.0 * rules.door_jamb_m)))
    t = float(rng.uniform(rules.door_jamb_m, length - rules.door_jamb_m - w))
    posts = warp.invert(np.vstack([a + t * e, a + (t + w) * e]))
    vertical, at = wall[0], wall[1]
    along = posts[:, 1] if vertical else posts[:, 0]
    return DoorSpec(rooms, vertical, at, float(along.min()), float(along.max()))


def _draw_start(rng: np.random.Generator, rules: HospitalRules, parking_wall: np.ndarray) -> Pose:
    """The start in front of the parking wall (world frame), which the laser does not see.

    With ``u`` along the wall, ``n`` its normal into the hallway, the start is
    ``mid + o u + d n`` facing ``n`` turned by ``theta``. Each wall end is
    ``atan((L/2 + |o|) / d) + |theta|`` at most from straight behind; it stays
    ``blind_margin_rad`` outside the laser's view when that is at most
    ``pi - fov - margin``, i.e. ``d >= (L/2 + |o|) / tan(pi - fov - margin - |theta|)``.
    """
    p0, p1 = parking_wall
    length = float(np.linalg.norm(p1 - p0))
    u = (p1 - p0) / length
    n = np.array([u[1], -u[0]])
    theta = float(rng.uniform(-rules.start_heading_max_rad, rules.start_heading_max_rad))
    o = float(rng.uniform(-rules.start_offset_max_m, rules.start_offset_max_m))
    blind = math.pi - rules.laser_half_fov_rad - rules.blind_margin_rad - abs(theta)
    d_lo = max(rules.start_from_parking_m[0], rules.start_clearance_m, (length / 2.0 + abs(o)) / math.tan(blind))
    if d_lo > rules.start_from_parking_m[1]:
        raise ValueError(f"no start: the parking wall stays in view closer than {d_lo:.2f} m")
    d = float(rng.uniform(d_lo, rules.start_from_parking_m[1]))
    s = (p0 + p1) / 2.0 + o * u + d * n
    return Pose(float(s[0]), float(s[1]), float(math.atan2(n[1], n[0]) + theta))


def _draw_object(rng: np.random.Generator, rules: HospitalRules, room: np.ndarray,
                 doors: list[np.ndarray]) -> np.ndarray:
    """A box (world frame) in ``room``, ``object_wall_margin_m`` from its walls, ``object_door_keepout_m`` from
    its doors; centres are drawn in batches until one fits (the half diagonal bounds any turn of the box)."""
    sides = rng.uniform(*rules.object_side_m, size=2)
    turn = float(rng.uniform(-math.pi / 2.0, math.pi / 2.0))
    half_diag = float(np.hypot(*sides)) / 2.0
    edges = polygon_edges(room)
    door_segs = np.array([d.reshape(4) for d in doors])
    lo, hi = room.min(axis=0), room.max(axis=0)
    for _ in range(rules.max_draws):
        c = rng.uniform(lo, hi, size=(OBJECT_BATCH, 2))
        ok = (points_in_polygon(c, room) & (clearance(c, edges) >= rules.object_wall_margin_m + half_diag)
              & (clearance(c, door_segs) >= rules.object_door_keepout_m + half_diag))
        if ok.any():
            centre = c[np.flatnonzero(ok)[0]]
            corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * sides / 2.0
            rot = np.array([[math.cos(turn), -math.sin(turn)], [math.sin(turn), math.cos(turn)]])
            return centre + corners @ rot.T
    raise RuntimeError("no place for the object in its room")


# --------------------------------------------------------------------------- checking


def check_hospital(world: World, rules: HospitalRules = HospitalRules(),
                   config: CheckConfig = CheckConfig()) -> list[str]:
    """What breaks the hospital rules in ``world`` (empty when it is valid); world frame.

    * rooms: a "hallway" and ``n_rooms`` rooms of four corners (the hallway
      any number), every corner within ``corner_crooked_max_deg`` of 90 degrees
      (270 at the inside corner of an L);
    * walls: every wall lies on room edges and every room edge is wall or
      door, so the building is closed (and the grid finds no way out);
    * doors: ``door_width_m`` wide, on an edge of both their rooms, open (no
      wall or cabinet between its posts), each post ``door_jamb_m`` or more
      from every corner or at most ``corner_door_offset_m[1]`` from one (a
      door at a corner); the robot's disc (radius + ``door_margin_m``) swept straight
      through from ``door_approach_m`` before to after keeps off the walls and
      the object and ends inside the two rooms;
    * the doors form a tree over the rooms (no loops, all connected), some room
      reached only through another, at most ``deepest_doors[1]`` doors deep, and
      the hint picks one room, holding the object;
    * the start: in the hallway, ``start_clearance_m`` from every wall, at most
      ``start_from_parking_m[1]`` from the parking wall (a wall of the hallway),
      which is behind it (the ray backwards meets it) and outside the laser's
      ``laser_half_fov_rad``;
    * furniture (``cabinets``): each stands inside one room (rooms stay the
      building's rooms), and the object neither stands in nor touches one;
      cabinets count as solid in every door and grid test (a door with a
      cabinet in its way is blocked);
    * on a grid of ``cell_m`` with the object in place: no two rooms overlap,
      the disc reaches every room from the start (through grid cells it
      provably moves between and the doors' swept paths), and in every room
      (the hallway too) all but ``pocket_max_m2`` of the cells where it fits,
      so no furniture cuts off a part of a room or the hallway's far end; it
      gets to the parking wall (to ``door_margin_m`` of touching it, from a
      reached cell in a straight line) and within ``object_reach_m`` of the
      object.
    """
    if world.task != "hospital" or world.start is None or world.parking_wall is None:
        return ["task, start and parking_wall are required"]
    rooms = {r.name: np.asarray(r.polygon, dtype=np.float64) for r in world.rooms}
    if HALLWAY not in rooms:
        return [f"no ground-truth '{HALLWAY}'"]
    obj = None if world.object_polygon is None else polygon_edges(world.object_polygon)
    solid = world.segments if obj is None else np.vstack([world.segments, obj])     # all the robot can hit
    problems = _check_rooms(rooms, rules)
    problems += _check_walls(world, rooms, config)
    door_problems, passable = _check_doors(world, rooms, solid, rules, config)
    problems += door_problems
    problems += _check_tree(world, rooms, rules)
    problems += _check_start(world, rooms, rules, config)
    problems += _check_cabinets(world, rooms, config)
    problems += _check_reach(world, rooms, obj, passable, rules, config)
    return problems


def corner_turns_deg(polygon: np.ndarray) -> np.ndarray:
    """The turn [deg] at each vertex k of a polygon: the angle from edge k-1 to edge k, in (-180, 180]."""
    e = np.roll(polygon, -1, axis=0) - polygon
    f = np.roll(e, 1, axis=0)
    return np.degrees(np.arctan2(f[:, 0] * e[:, 1] - f[:, 1] * e[:, 0], (f * e).sum(axis=1)))


def _check_rooms(rooms: dict[str, np.ndarray], rules: HospitalRules) -> list[str]:
    """The number of rooms, four corners each, and every corner (the hallway's too) near square."""
    problems = []
    n = len(rooms) - 1
    if not rules.n_rooms[0] <= n <= rules.n_rooms[1]:
        problems.append(f"{n} rooms, not {rules.n_rooms[0]} to {rules.n_rooms[1]}")
    for name, poly in rooms.items():
        if name != HALLWAY and len(poly) != 4:
            problems.append(f"{name} has {len(poly)} corners, not 4")
        off = np.abs(np.abs(corner_turns_deg(poly)) - 90.0)
        if np.any(off > rules.corner_crooked_max_deg):
            problems.append(f"{name}: a corner {off.max():.2f} deg off square (at most {rules.corner_crooked_max_deg})")
    return problems


def _check_walls(world: World, rooms: dict[str, np.ndarray], config: CheckConfig) -> list[str]:
    """Walls on room edges, and room edges all wall or door (the building closed)."""
    problems = []
    tol = config.tolerance_m
    walls = world.segments[:world.n_walls]
    edges = np.vstack([polygon_edges(p) for p in rooms.values()])
    for k in np.flatnonzero(uncovered_lengths(walls, edges, tol) > tol):
        problems.append(f"wall {k} is not on the edge of a room")
    openings = np.array([d.segment.reshape(4) for d in world.doors]).reshape(-1, 4)
    left = uncovered_lengths(edges, np.vstack([walls, openings]), tol)
    owner = [name for name, p in rooms.items() for _ in p]
    for k in np.flatnonzero(left > tol):
        problems.append(f"the building is not closed: {left[k]:.2f} m of {owner[k]}'s edge is neither wall nor door")
    return problems


def _check_doors(world: World, rooms: dict[str, np.ndarray], solid: np.ndarray, rules: HospitalRules,
                 config: CheckConfig) -> tuple[list[str], list[tuple[np.ndarray, np.ndarray]]]:
    """What is wrong with the doors, and the swept paths ``(a, b)`` of the doors the disc passes (one end in
    each of the door's rooms), through which :func:`_check_reach` joins the rooms.

    A door from ``p`` to ``q`` (width ``w``, unit ``u = (q - p) / w``, normal
    ``n = (-u_y, u_x)``, middle ``m``) is swept from ``a = m - D n`` to
    ``b = m + D n`` with ``D = door_approach_m``.
    """
    if not world.doors:
        return [], []
    problems: list[str] = []
    tol = config.tolerance_m
    disc = config.robot_radius_m + config.door_margin_m
    edges = {name: polygon_edges(p) for name, p in rooms.items()}
    corners = np.vstack(list(rooms.values()))
    seg = np.array([np.asarray(d.segment, dtype=np.float64) for d in world.doors])           # (D, 2, 2)
    width = np.hypot(*(seg[:, 1] - seg[:, 0]).T)
    mid = seg.mean(axis=1)
    u = (seg[:, 1] - seg[:, 0]) / width[:, None]
    n = np.column_stack([-u[:, 1], u[:, 0]])
    a, b = mid - config.door_approach_m * n, mid + config.door_approach_m * n
    # the opening between the posts, a millimetre short of each: a wall or cabinet there blocks the door (a wall
    # running on from a post, as at a door flush with a corner, stays a millimetre off, whatever its angle)
    inset = np.minimum(DOOR_INSET_M, width / 4.0)[:, None] * u
    inner0, inner1 = seg[:, 0] + inset, seg[:, 1] - inset
    opening = _apart(inner0[:, None], inner1[:, None], world.segments[None, :, :2], world.segments[None, :, 2:],
                     tol).min(axis=1)
    swept = segment_segment_distance(a[:, None], b[:, None], solid[None, :, :2], solid[None, :, 2:]).min(axis=1)
    jamb = np.hypot(*(seg[:, :, None] - corners[None, None]).reshape(-1, 2).T).reshape(len(seg), -1).min(axis=1)
    paths = []
    for k, d in enumerate(world.doors):
        label = f"door {d.rooms[0]}-{d.rooms[1]}"
        if not rules.door_width_m[0] - tol <= width[k] <= rules.door_width_m[1] + tol:
            problems.append(f"{label} {width[k]:.3f} m wide, not {rules.door_width_m[0]} to {rules.door_width_m[1]}")
        if opening[k] <= tol:
            problems.append(f"{label} is blocked by a wall or cabinet")
        if rules.corner_door_offset_m[1] + tol < jamb[k] < rules.door_jamb_m - tol:
            problems.append(f"{label}: a post {jamb[k]:.2f} m from a corner (at most "
                            f"{rules.corner_door_offset_m[1]} or at least {rules.door_jamb_m})")
        if any(r not in rooms for r in d.rooms):
            problems.append(f"{label} names an unknown room")
            continue
        for r in d.rooms:
            e = edges[r]
            on = point_segment_distance(seg[k, :, :1], seg[k, :, 1:], e[:, 0], e[:, 1], e[:, 2], e[:, 3]) <= tol
            if not np.any(np.all(on, axis=0)):
                problems.append(f"{label} is not in a wall of {r}")
        in_0, in_1 = (points_in_polygon(np.vstack([a[k], b[k]]), rooms[r]) for r in d.rooms)
        if not ((in_0[0] and in_1[1]) or (in_0[1] and in_1[0])) or swept[k] < disc:
            problems.append(f"{label}: the robot cannot pass straight through it")
        else:
            paths.append((a[k], b[k]))
    return problems, paths


def _apart(p0: np.ndarray, p1: np.ndarray, a0: np.ndarray, a1: np.ndarray, tol_m: float) -> np.ndarray:
    """:func:`sim.geometry.segment_segment_distance` that counts a crossing only when every end point lies more
    than ``tol_m`` off the other segment's line; otherwise the distance is the end points' (the other case of
    that function). Two collinear segments (a wall running on from a door post) have orientations of rounding
    noise, whose signs would read as a crossing."""
    p0, p1, a0, a1 = np.broadcast_arrays(p0, p1, a0, a1)

    def off_line(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:      # |cross(y - x, z - x)| / |y - x|
        e, q = y - x, z - x
        return np.abs(e[..., 0] * q[..., 1] - e[..., 1] * q[..., 0]) / np.hypot(e[..., 0], e[..., 1])

    def to_segment(z: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return point_segment_distance(z[..., 0], z[..., 1], x[..., 0], x[..., 1], y[..., 0], y[..., 1])

    near = np.minimum.reduce([off_line(p0, p1, a0), off_line(p0, p1, a1), off_line(a0, a1, p0),
                              off_line(a0, a1, p1)]) <= tol_m
    ends = np.minimum.reduce([to_segment(p0, a0, a1), to_segment(p1, a0, a1), to_segment(a0, p0, p1),
                              to_segment(a1, p0, p1)])
    return np.where(near, ends, segment_segment_distance(p0, p1, a0, a1))


def _check_tree(world: World, rooms: dict[str, np.ndarray], rules: HospitalRules) -> list[str]:
    """The doors a tree over the rooms, some room behind another, not too deep, the hinted room holding the object."""
    adj: dict[str, list[str]] = {name: [] for name in rooms}
    for d in world.doors:
        if all(r in rooms for r in d.rooms):
            adj[d.rooms[0]].append(d.rooms[1])
            adj[d.rooms[1]].append(d.rooms[0])
    depth = {HALLWAY: 0}
    queue = [HALLWAY]
    while queue:
        r = queue.pop(0)
        for q in adj[r]:
            if q not in depth:
                depth[q] = depth[r] + 1
                queue.append(q)
    n = len(rooms) - 1
    if len(depth) != len(rooms):
        return [f"the doors do not connect {sorted(set(rooms) - set(depth))}"]
    if sum(len(v) for v in adj.values()) // 2 != n:
        return ["the doors make a loop (more doors than a tree over the rooms)"]
    most = max(depth.values())
    problems = []
    if most < 2:
        problems.append("no room is reached only through another room")
    if most > rules.deepest_doors[1]:
        problems.append(f"a room is {most} doors deep (at most {rules.deepest_doors[1]})")
    hint = world.hint or {}
    if hint.get("rule") == HINT_RULE:
        deepest = [r for r, k in depth.items() if k == most]
        if len(deepest) != 1:
            return problems + [f"several rooms need the most doors: {deepest}"]
        target = deepest[0]
    elif hint.get("room") in rooms:
        target = hint["room"]
    else:
        return problems + [f"the hint {hint} names no rule or room of this world"]
    if world.object_polygon is None or not np.all(points_in_polygon(world.object_polygon, rooms[target])):
        problems.append(f"the object is not in {target}, the room the hint points to")
    return problems


def _check_start(world: World, rooms: dict[str, np.ndarray], rules: HospitalRules, config: CheckConfig) -> list[str]:
    """In the hallway, clear of the walls, near the parking wall, which is behind it and out of the laser's view."""
    problems = []
    tol = config.tolerance_m
    s = np.array([world.start.x, world.start.y])
    pw = np.asarray(world.parking_wall, dtype=np.float64)
    hallway = rooms[HALLWAY]
    if not points_in_polygon(s, hallway)[0]:
        problems.append("the start is not in the hallway")
    if uncovered_lengths(pw, polygon_edges(hallway), tol)[0] > tol:
        problems.append("the parking wall is not a wall of the hallway")
    gap = float(clearance(s, pw.reshape(1, 4))[0])
    if gap > rules.start_from_parking_m[1]:
        problems.append(f"start {gap:.2f} m from the parking wall (at most {rules.start_from_parking_m[1]})")
    if world.clearance(s) < rules.start_clearance_m - tol:
        problems.append(f"start {world.clearance(s):.2f} m from a wall (at least {rules.start_clearance_m})")
    back = world.start.a + math.pi
    r = cast_rays(world.segments, (s[0], s[1]), np.array([back]))[0]
    hit = s + r * np.array([math.cos(back), math.sin(back)])
    if not np.isfinite(r) or clearance(hit, pw.reshape(1, 4))[0] > tol:
        problems.append("the parking wall is not behind the start")
    # the blind cone behind (half-angle pi - fov < pi / 2) is convex: both wall ends in it put the wall in it
    bearings = np.arctan2(pw[:, 1] - s[1], pw[:, 0] - s[0]) - world.start.a
    if np.any(np.abs((bearings + math.pi) % (2.0 * math.pi) - math.pi) <= rules.laser_half_fov_rad):
        problems.append("the laser sees the parking wall from the start")
    return problems


def _check_cabinets(world: World, rooms: dict[str, np.ndarray], config: CheckConfig) -> list[str]:
    """Every cabinet inside one room (its centroid in the room, no corner further than the tolerance outside),
    and the object clear of them (no edge of one within the tolerance of the other's, neither inside the other)."""
    problems = []
    tol = config.tolerance_m
    edges = {name: polygon_edges(p) for name, p in rooms.items()}
    for k, cab in enumerate(world.cabinets):
        cab = np.asarray(cab, dtype=np.float64)
        homes = [name for name, poly in rooms.items() if points_in_polygon(cab.mean(axis=0), poly)[0]]
        if len(homes) != 1:
            problems.append(f"cabinet {k} stands in {len(homes)} rooms, not one")
            continue
        poly = rooms[homes[0]]
        out = ~points_in_polygon(cab, poly) & (clearance(cab, edges[homes[0]]) > tol)
        if np.any(out):
            problems.append(f"cabinet {k} reaches out of {homes[0]}")
        if world.object_polygon is not None:
            obj = np.asarray(world.object_polygon, dtype=np.float64)
            apart = float(clearance(obj, polygon_edges(cab)).min())
            apart = min(apart, float(clearance(cab, polygon_edges(obj)).min()))
            if apart <= tol or points_in_polygon(obj, cab).any() or points_in_polygon(cab, obj).any():
                problems.append(f"the object stands in or touches cabinet {k}")
    return problems


def _check_reach(world: World, rooms: dict[str, np.ndarray], obj: np.ndarray | None,
                 paths: list[tuple[np.ndarray, np.ndarray]], rules: HospitalRules, config: CheckConfig) -> list[str]:
    """Rooms apart, the building closed, every room and the object reached by the disc (the object in place);
    before the object appears, no part of a room cut off and the parking wall reached."""
    problems = []
    disc = config.robot_radius_m + config.door_margin_m
    # capped above every threshold used here (the disc's cell threshold, the leak clearance): exact below it
    empty = Grid(world, config, cap_m=max(disc + config.cell_m, config.leak_clearance_m) + config.cell_m)
    grid = empty if obj is None else empty.with_segments(obj)
    inside = np.column_stack([grid.inside(p) for p in rooms.values()])
    if np.any(inside.sum(axis=1) > 1):
        problems.append("rooms overlap")
    s = np.array([world.start.x, world.start.y])
    if grid.reaches_frame(s, config.leak_clearance_m):
        problems.append("the building is not closed: the grid leads from the start outside")
    ok, _ = _reached(grid, s, paths, disc)
    if ok is None:
        return problems + ["the robot cannot move from the start"]
    for k, name in enumerate(rooms):
        if not np.any(ok & inside[:, k]):
            problems.append(f"{name} cannot be reached by the robot")
    # exploring and parking, before the object appears
    explore, labels = _reached(empty, s, paths, disc)
    if explore is None:
        return problems + ["the robot cannot move from the start"]
    solid = np.zeros(len(explore), dtype=bool)     # inside a cabinet: clear of its edges, yet not free
    for poly in world.cabinets:
        solid |= empty.inside(poly)
    cut_off = (empty.disc_labels(disc).ravel() > 0) & ~explore & ~solid    # the disc fits, no proven way leads
    for k, name in enumerate(rooms):
        pocket_m2 = float(np.count_nonzero(cut_off & inside[:, k])) * config.cell_m ** 2
        if np.any(explore & inside[:, k]) and pocket_m2 > config.pocket_max_m2:
            problems.append(f"{pocket_m2:.2f} m2 of {name} cannot be reached by the robot (cut off)")
    if not np.any(np.isin(empty.join(_parking_spots(world, disc, config), disc), list(labels))):
        problems.append("the robot cannot get to the parking wall")
    if obj is not None:
        lo, hi = world.object_polygon.min(axis=0), world.object_polygon.max(axis=0)
        reach = rules.object_reach_m
        near = ok & np.all((grid.points >= lo - reach) & (grid.points <= hi + reach), axis=1)
        if not np.any(clearance(grid.points[near], obj) <= reach):
            problems.append(f"the robot cannot get within {rules.object_reach_m} m of the object")
    return problems


def _reached(grid: Grid, start: np.ndarray, paths: list[tuple[np.ndarray, np.ndarray]],
             disc: float) -> tuple[np.ndarray | None, set[int]]:
    """Which cells (N,) the disc provably reaches from ``start`` and their labels: the grid's components it
    moves between, joined by the doors' swept paths; (None, {}) when it cannot leave the start."""
    joined = grid.join(np.vstack([start[None]] + [np.vstack(p) for p in paths]), disc)
    if joined[0] == 0:
        return None, set()
    reached = linked(int(joined[0]), [tuple(pair) for pair in joined[1:].reshape(-1, 2).tolist()])
    return np.isin(grid.disc_labels(disc).ravel(), list(reached)), reached


def _parking_spots(world: World, disc: float, config: CheckConfig) -> np.ndarray:
    """Where the disc's centre stands touching the parking wall (``disc`` from it, on the start's side), one
    spot a cell apart along it: ``p0 + t u + disc n``."""
    p0, p1 = np.asarray(world.parking_wall, dtype=np.float64)
    length = float(np.linalg.norm(p1 - p0))
    u = (p1 - p0) / length
    n = np.array([-u[1], u[0]])
    if float(np.dot([world.start.x - p0[0], world.start.y - p0[1]], n)) < 0.0:
        n = -n
    t = np.arange(config.cell_m / 2.0, length, config.cell_m)
    return p0 + t[:, None] * u + (disc + config.tolerance_m) * n
