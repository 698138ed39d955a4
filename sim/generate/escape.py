"""Seeded escape rooms for the 2018 challenge, and the check that a room keeps the rules.

Every random draw comes from the ``numpy.random.Generator`` made from the seed
and passed down (no global state), so ``generate_escape_room(seed)`` is a pure
function of the seed. The rule ranges live in :class:`EscapeRoomRules`.

Frame: world metres and radians; the room is a crooked quadrilateral near
``[0, w] x [0, h]``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.generate.checks import CheckConfig, Grid, line_distance
from sim.geometry import clearance, points_in_polygon
from sim.world import Pose, Room, World

#: a wall piece beside the exit shorter than this is no wall: the exit is flush with the corner [m]
_FLUSH_M = 1e-6

@dataclass(frozen=True)
class EscapeRoomRules:
    """The 2018 Escape Room rules as generator ranges (lo, hi) and the shares of the special cases.

    The rules (emc.md): a rectangular room of unknown size, walls slightly
    crooked; one exit corridor perpendicular to its wall, 0.5 to 1.5 m wide,
    walls not exactly parallel, open at the far end; the finish more than 3 m
    in; a random start pose. The ranges below cover all of it: the exit
    anywhere along any wall (``flush_share`` of the rooms have it flush with
    one of that wall's corners, so the corridor's wall continues a room wall),
    and starts anywhere legal: ``wall_start_share`` of them
    ``start_clearance_m`` from a wall, facing it, ``corner_start_share`` as
    close into a corner.
    """

    room_side_m: tuple[float, float] = (2.0, 10.0)
    wall_crooked_max_deg: float = 2.0          # a wall's deviation from the rectangle
    corridor_width_m: tuple[float, float] = (0.5, 1.5)
    corridor_skew_max_deg: float = 1.0         # each corridor wall's deviation from the wall normal
    finish_depth_m: tuple[float, float] = (3.0, 10.0)
    corridor_past_finish_m: tuple[float, float] = (1.0, 2.0)
    exit_corner_margin_m: float = 0.0          # wall left at least between the exit and a room corner
    flush_share: float = 0.2                   # exits flush with a corner (either end of the wall)
    start_clearance_m: float = 0.3             # centre to the nearest wall: 0.1 m between footprint and wall
    wall_start_share: float = 0.2              # starts that clearance from a wall, facing it
    corner_start_share: float = 0.1            # starts that clearance from both walls of a corner
    min_finish_depth_m: float = 3.0            # the rule the finish depth range must respect
    min_past_finish_m: float = 1.0


def build_escape_room(corners: np.ndarray, exit_wall: int, exit_centre_m: float, width_m: float,
                      skew_rad: tuple[float, float], finish_depth_m: float, corridor_length_m: float,
                      start: Pose, name: str = "escape-room", description: str = "") -> World:
    """An escape room from its geometry.

    ``corners`` (4, 2) counter-clockwise; the exit is in wall ``C_i -> C_i+1``
    (``i = exit_wall``), centred ``exit_centre_m`` from ``C_i``, ``width_m``
    wide: ``A = C_i + (t - w/2) u``, ``B = C_i + (t + w/2) u`` with ``u`` the
    wall's unit direction. The corridor runs along the outward normal
    ``n = (u_y, -u_x)``; its walls leave A and B turned by ``skew_rad`` and end
    at axial depth ``corridor_length_m`` (open there). The finish joins the two
    corridor walls at axial depth ``finish_depth_m``: a wall turned by ``s``
    reaches depth ``d`` after ``d / cos s``.
    """
    c = np.asarray(corners, dtype=np.float64)
    ci, cj = c[exit_wall], c[(exit_wall + 1) % 4]
    u = (cj - ci) / np.linalg.norm(cj - ci)
    n = np.array([u[1], -u[0]])
    a = ci + (exit_centre_m - width_m / 2.0) * u
    b = ci + (exit_centre_m + width_m / 2.0) * u

    def along(p: np.ndarray, s: float, depth: float) -> np.ndarray:
        d = np.cos(s) * n + np.sin(s) * u
        return p + depth / np.cos(s) * d

    a2, b2 = along(a, skew_rad[0], corridor_length_m), along(b, skew_rad[1], corridor_length_m)
    fa, fb = along(a, skew_rad[0], finish_depth_m), along(b, skew_rad[1], finish_depth_m)
    rows = []
    for k in range(4):
        p, q = c[k], c[(k + 1) % 4]
        if k == exit_wall:             # an exit flush with a corner leaves no wall on that side
            rows += [[*e0, *e1] for e0, e1 in ((p, a), (b, q)) if np.linalg.norm(e1 - e0) > _FLUSH_M]
        else:
            rows.append([*p, *q])
    rows += [[*a, *a2], [*b, *b2]]
    return World(name=name, segments=np.array(rows), n_walls=len(rows), task="escape-room",
                 start=start, finish=np.vstack([fa, fb]), description=description,
                 rooms=[Room("room", c.copy()), Room("corridor", np.vstack([a, a2, b2, b]))])


def generate_escape_room(seed: int, rules: EscapeRoomRules = EscapeRoomRules()) -> World:
    """A random 2018 escape room (see :class:`EscapeRoomRules`), a pure function of ``seed``."""
    rng = np.random.default_rng(seed)
    w, h = rng.uniform(*rules.room_side_m, size=2)
    rect = np.array([[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]])
    # Corners moved by at most d: a wall of length >= L turns by at most atan(2d / (L - 2d)) < crooked_max.
    d = 0.4 * min(w, h) * math.tan(math.radians(rules.wall_crooked_max_deg))
    corners = rect + rng.uniform(-d, d, size=(4, 2))
    exit_wall = int(rng.integers(4))
    wall_len = float(np.linalg.norm(corners[(exit_wall + 1) % 4] - corners[exit_wall]))
    width = _corridor_width(rng, rules, wall_len)
    half = width / 2.0 + rules.exit_corner_margin_m
    placement = rng.random()
    if placement < rules.flush_share / 2.0:
        centre = width / 2.0                                   # flush with the wall's first corner
    elif placement < rules.flush_share:
        centre = wall_len - width / 2.0                        # flush with its second corner
    else:
        centre = rng.uniform(half, wall_len - half)
    finish = rng.uniform(*rules.finish_depth_m)
    length = finish + rng.uniform(*rules.corridor_past_finish_m)
    skew = _corridor_skew(rng, rules, width, length)
    room = World("tmp", np.hstack([corners, np.roll(corners, -1, axis=0)]), 4)
    start = _random_start(rng, room, corners, rules)
    return build_escape_room(corners, exit_wall, centre, width, skew, finish, length, start,
                             name=f"escape-room-seed{seed}",
                             description=f"generated escape room (seed {seed})")


def _corridor_width(rng: np.random.Generator, rules: EscapeRoomRules, wall_len_m: float) -> float:
    lo, hi = rules.corridor_width_m
    return float(rng.uniform(lo, min(hi, wall_len_m - 2.0 * rules.exit_corner_margin_m)))


def _corridor_skew(rng: np.random.Generator, rules: EscapeRoomRules, width_m: float,
                   length_m: float) -> tuple[float, float]:
    """Skews of the two corridor walls, redrawn until the width stays in range all along.

    With skews ``s_a``, ``s_b`` (towards ``+u``) the width at depth ``d`` is
    ``w + d (tan s_b - tan s_a)``; it is linear in d, so checking the far end suffices.
    """
    s_max = math.radians(rules.corridor_skew_max_deg)
    lo, hi = rules.corridor_width_m
    for _ in range(100):
        sa, sb = rng.uniform(-s_max, s_max, size=2)
        if lo <= width_m + length_m * (math.tan(sb) - math.tan(sa)) <= hi:
            return float(sa), float(sb)
    return 0.0, 0.0


def _random_start(rng: np.random.Generator, room: World, polygon: np.ndarray, rules: EscapeRoomRules) -> Pose:
    """A random start pose in the room ``polygon`` (4, 2), counter-clockwise, ``start_clearance_m`` or more
    from every wall.

    One of three kinds, by the shares of ``rules``: ``start_clearance_m`` in
    front of a random point of a random wall, facing it (give or take 0.3
    rad); in a random corner, that clearance from both its walls, any
    heading; otherwise uniform over the room's points with at least that
    clearance (rejection sampling), any heading.
    """
    c = rules.start_clearance_m * (1.0 + 1e-6)            # "at least": never a hair under by rounding
    kind = rng.random()
    if kind < rules.wall_start_share + rules.corner_start_share:
        k = int(rng.integers(4))
        p, q = polygon[k], polygon[(k + 1) % 4]
        u = (q - p) / np.linalg.norm(q - p)
        inward = np.array([-u[1], u[0]])                  # counter-clockwise polygon: the room is on the left
        if kind < rules.wall_start_share:
            along = rng.uniform(0.0, 1.0) * np.linalg.norm(q - p)
            xy = p + along * u + c * inward
            a = math.atan2(-inward[1], -inward[0]) + rng.uniform(-0.3, 0.3)
        else:
            # the corner at p, between wall k-1 (ending at p) and wall k (leaving it): c from both lines
            prev = polygon[(k - 1) % 4]
            v = (p - prev) / np.linalg.norm(p - prev)
            inward_prev = np.array([-v[1], v[0]])
            xy = p + np.linalg.solve(np.stack([inward, inward_prev]), np.array([c, c]))
            a = rng.uniform(-math.pi, math.pi)
        if points_in_polygon(xy, polygon)[0] and room.clearance(xy) >= rules.start_clearance_m:
            return Pose(float(xy[0]), float(xy[1]), float(math.remainder(a, 2.0 * math.pi)))
    lo, hi = polygon.min(axis=0), polygon.max(axis=0)
    while True:
        p = rng.uniform(lo, hi, size=(64, 2))
        ok = points_in_polygon(p, polygon) & (room.clearance(p) >= rules.start_clearance_m)
        if ok.any():
            x, y = p[np.flatnonzero(ok)[0]]
            return Pose(float(x), float(y), float(rng.uniform(-math.pi, math.pi)))


def check_escape_room(world: World, rules: EscapeRoomRules = EscapeRoomRules(),
                      config: CheckConfig = CheckConfig()) -> list[str]:
    """What breaks the escape-room rules in ``world`` (empty when it is valid).

    Needs the ground-truth rooms "room" (4 corners) and "corridor" ([A, A', B', B]).
    Checked: room sides and corner angles, exit width at both ends and the
    corridor perpendicular to its wall, finish across the corridor more than
    ``min_finish_depth_m`` in and at least ``min_past_finish_m`` before the open
    end, start inside with clearance, the building closed except the corridor's
    far end, and the finish reachable by the robot's disc.
    """
    problems: list[str] = []
    rooms = {r.name: np.asarray(r.polygon, dtype=float) for r in world.rooms}
    if world.task != "escape-room" or world.finish is None or world.start is None:
        return ["task, finish and start are required"]
    if "room" not in rooms or "corridor" not in rooms or len(rooms["room"]) != 4:
        return ["ground-truth rooms 'room' (4 corners) and 'corridor' are required"]
    room, (a, a2, b2, b) = rooms["room"], rooms["corridor"]
    sides = np.linalg.norm(np.roll(room, -1, axis=0) - room, axis=1)
    lo, hi = rules.room_side_m
    if np.any(sides < 0.95 * lo) or np.any(sides > 1.05 * hi):
        problems.append(f"room sides {np.round(sides, 2)} out of {rules.room_side_m}")
    e = np.roll(room, -1, axis=0) - room
    f = np.roll(e, -1, axis=0)
    turn = np.degrees(np.arctan2(e[:, 0] * f[:, 1] - e[:, 1] * f[:, 0], (e * f).sum(1)))
    if np.any(np.abs(turn - 90.0) > 2.0 * rules.wall_crooked_max_deg + 1e-6):
        problems.append(f"corner angles {np.round(turn, 2)} too crooked")
    wlo, whi = rules.corridor_width_m
    for label, w in (("exit", np.linalg.norm(b - a)), ("far end", _width_across(a, a2, b, b2))):
        if not wlo - 1e-9 <= w <= whi + 1e-9:
            problems.append(f"corridor width at the {label} {w:.3f} m out of {rules.corridor_width_m}")
    u = (b - a) / np.linalg.norm(b - a)
    axis = (a2 - a) / np.linalg.norm(a2 - a) + (b2 - b) / np.linalg.norm(b2 - b)
    off = math.degrees(math.asin(abs(float(np.dot(axis / np.linalg.norm(axis), u)))))
    if off > rules.corridor_skew_max_deg + 1e-6:
        problems.append(f"corridor {off:.2f} deg off perpendicular")
    f = np.asarray(world.finish, dtype=float)
    on_walls = clearance(f, np.array([[*a, *a2], [*b, *b2]]))
    if np.any(on_walls > 1e-3):                       # 1 mm: hand-written worlds round coordinates
        problems.append("finish does not span the corridor wall to wall")
    mid = f.mean(axis=0)
    depth = line_distance(mid, a, b)
    past = line_distance(mid, a2, b2)
    if depth <= rules.min_finish_depth_m:
        problems.append(f"finish only {depth:.2f} m into the corridor")
    if past < rules.min_past_finish_m - 1e-9:
        problems.append(f"corridor ends {past:.2f} m past the finish")
    s = np.array([world.start.x, world.start.y])
    if not points_in_polygon(s, room)[0] or world.clearance(s) < rules.start_clearance_m - 1e-9:
        problems.append(f"start {s} not inside the room with {rules.start_clearance_m} m clearance")
    grid = Grid(world, config)
    if not grid.reaches_frame(s, config.leak_clearance_m):
        problems.append("the corridor is not open at its far end")
    capped = grid.with_segments(np.array([[*a2, *b2]]))
    if capped.reaches_frame(s, config.leak_clearance_m):
        problems.append("the building leaks somewhere other than the corridor's end")
    far = (a2 + b2) / 2.0
    beyond = far + (mid - far) * (config.robot_radius_m + config.passage_margin_m) / np.linalg.norm(mid - far)
    if not grid.connected(s, beyond, config.robot_radius_m):
        problems.append("the robot cannot reach past the finish")
    return problems


def _width_across(a: np.ndarray, a2: np.ndarray, b: np.ndarray, b2: np.ndarray) -> float:
    """Corridor width at the far end: distance from the far end of one wall to the other wall's line."""
    return min(line_distance(a2, b, b2), line_distance(b2, a, a2))
