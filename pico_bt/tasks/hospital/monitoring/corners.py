"""Doors at the hallway's corners: a one-post opening of the hallway that the map shows a room behind.

In the hallway an opening with a post at one end only (the other side a
wall that goes on across its line) looks, in one scan, exactly like the bend
of an L hallway: the first leg's inner wall ends at the inner corner, and
carried on it meets the second leg's outer wall. So the hallway takes only
two-post openings for doors on sight (:func:`pico_bt.tasks.hospital.barriers.hallway_refuses`).
A door at one of the hallway's corners (the L's inner corner, the far end,
the parking wall's corner) is such a one-post opening too. It is told from a
bend by the map, over time and from the viewpoints the hallway's
exploration takes (:mod:`pico_bt.tasks.hospital.monitoring.posts` for the tests):

1. the opening separates: with its line drawn as a barrier, the hallway's
   region (from the start, bounded by the doors, the other openings and the
   merged walls) holds the point ``door_side_probe_m`` before it and not the
   one as far past it: this orients it (hallway side to far side), and an
   opening whose far side the hallway reaches some other way is no door (the
   2018 rules have no loops);
2. its post ends a wall between two spaces: it is no cabinet's corner (a
   face runs from it into the far side, and its own wall runs on less than
   ``corner_post_wall_m``, nor does its line run on that far within a
   cabinet's side beyond, as the hallway's wall does behind a cabinet
   standing against it by a door's post; a cabinet standing by a door's
   post in the room behind it has such a face too, but there the post's
   wall is the hallway's; a post whose own wall is that short is a door's
   only once the map has seen free space behind it, on the far side, where
   a cabinet's corner has the cabinet); the hallway's free space lies along
   the post's wall (a cabinet against the hallway's wall, whose side face
   carried on across the hallway meets the opposite wall, has itself
   there), and it is the hallway's region (the second leg's inner wall,
   carried back across the first leg and seen so from the second leg, has
   a room behind it, whose floor the robot may have seen through that
   room's door); and no long wall lies on the perpendicular through the
   post on the far side, from it or from within a door's width of it (a
   bend's inner corner has the second leg's inner wall running from it, or
   from beyond a door at that corner; a cabinet standing by the door's post
   in the room has only a short face there, and so has a cabinet's corner
   in the hallway, which 3. tells);
3. a room lies behind it: the far side's free space runs on behind the
   post's wall (a room is wider than its door; the second leg is exactly as
   wide as the bend).

When all three hold in ``corner_door_checks`` checks in a row the opening
is a door of the hallway (``HospitalModel.corner_doors`` keeps its
orientation), found from the hallway like any other; until then the
hallway's region runs on through it, as before. One that separates and
whose post speaks against nothing, but behind which the map has not seen
enough (or behind whose post, its wall short, it has seen nothing yet), is
looked through, from ``corner_view_m`` before it and on the side of its
middle away from its post (``HospitalModel.corner_looks``, for
the hallway's exploration): from there the view through it fans out behind
the post, which from along the hallway it does not (a door at the far end,
seen from the leg that leads to it, shows only the part of the room beyond
its far side). Still undecided after that look, it is looked through once
more, from ``corner_close_view_m`` before its middle (:func:`corner_door`
says why); then it is left to the frontier looks.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pico_bt.mapping.grid import OccupancyGrid
from pico_bt.tasks.hospital.config import HospitalConfig
from pico_bt.tasks.hospital.monitoring.posts import (
    edge_wall,
    face_free,
    opening_ends,
    post_and_direction,
    room_behind,
    solid_corner,
    wall_line,
    wall_run,
)
from pico_bt.tasks.hospital.monitoring.rooms import room_region
from pico_bt.worldmodel.openings import ExitCandidate

#: why a one-post opening is undecided when nothing speaks against it but what lies behind it was not seen
NOT_SEEN_BEHIND = "no room seen behind it"
#: ... when its post's wall is short and the map has seen nothing behind the post: a cabinet's corner or a door's
POST_UNSEEN = ("its post's wall is short and no free space is seen behind the post (a cabinet's corner whose "
               "face into the far side is not seen yet)")
#: the verdicts a look through the opening can change: undecided for want of a view
WANT_A_LOOK = (NOT_SEEN_BEHIND, POST_UNSEEN)


@dataclass
class CornerVerdict:
    """What the map says of a one-post opening of the hallway: ``normal`` (hallway to room, unit) when it is a
    door, else None; ``why``; once it is known to separate, ``side`` (the unit normal from the hallway's side to
    the far side), ``view`` (where to look through it from first, [m]) and ``close_view`` (where from the second
    time, if the first look left it undecided)."""

    normal: np.ndarray | None
    why: str
    side: np.ndarray | None = None
    view: np.ndarray | None = None
    close_view: np.ndarray | None = None


def corner_door(grid: OccupancyGrid, hallway_seed: np.ndarray, c: ExitCandidate, walls: np.ndarray,
                doors: np.ndarray, others: np.ndarray, cfg: HospitalConfig) -> CornerVerdict:
    """The map's verdict on opening ``c`` of the hallway (see the module docstring). ``walls`` (W, 4): the merged
    walls; ``doors`` (D, 4): the doors; ``others`` (O, 4): the other openings [m]. The hallway's region is bounded
    by the doors and the walls (another opening may be its bend); the room behind the post is looked for without
    crossing the other openings either (the bend's opening is not to see the room behind a door at the bend
    through that door).

    The place to look through it from is ``corner_view_m`` before it, a quarter of its width from its middle
    towards its other side: the view through an opening fans out behind its post by the viewpoint's offset from
    the post along the opening over its distance to it, per metre past it. That place may be out of reach (a
    door flush with the hallway's end wall puts it on the wall's clearance) and the robot then looks from
    nearer the post, where the view hardly fans out; so a second look, if the first left the opening
    undecided, is from ``corner_close_view_m`` before its middle: half its width over that distance, a fan of
    more than 0.8 m per metre past it for a door of 0.5 m.
    """
    a, b = np.asarray(c.a, float), np.asarray(c.b, float)
    ends = opening_ends(walls, a, b, cfg)
    if ends.one_post is None:
        return CornerVerdict(None, "not one post")
    t = (b - a) / max(float(np.hypot(*(b - a))), 1e-9)
    n = np.array([-t[1], t[0]])                 # square to its line (the tracked normal is a blend of views)
    if float(np.dot(n, c.inward)) < 0.0:
        n = -n
    line = np.concatenate([a, b])[None]
    region = room_region(grid, hallway_seed, np.vstack([doors, walls, line]))
    if region is None:
        return CornerVerdict(None, "no hallway region")
    mid = 0.5 * (a + b)
    near, far = region.contains(grid, np.array([mid - cfg.door_side_probe_m * n, mid + cfg.door_side_probe_m * n]))
    if far and not near:
        n = -n
    elif near == far:
        return CornerVerdict(None, "it does not separate")
    e, u = post_and_direction(a, b, ends.one_post)
    view = mid - cfg.corner_view_m * n - 0.25 * float(np.hypot(*(b - a))) * u
    close = mid - cfg.corner_close_view_m * n
    short = wall_run(walls, e, u, cfg.corner_post_wall_m) < cfg.corner_post_wall_m and \
        wall_line(walls, e, u, cfg.corner_post_wall_m + cfg.furniture_max_side_m) < cfg.corner_post_wall_m
    if solid_corner(walls, e, u, n, cfg) and short:
        return CornerVerdict(None, "its post is a cabinet's corner (a short wall, a face from it into the far side)",
                             n, view, close)
    if not face_free(grid, e, u, n, cfg):
        return CornerVerdict(None, "its post's wall has no free space before it (a cabinet's face)", n, view, close)
    if not face_free(grid, e, u, n, cfg, region):
        return CornerVerdict(None, "the free space before its post's wall is not the hallway's (a room behind the "
                             "wall: the opening is the line of a wall carried across the hallway at its bend)",
                             n, view, close)
    if short and not face_free(grid, e, u, -n, cfg):
        return CornerVerdict(None, POST_UNSEEN, n, view, close)
    if edge_wall(walls, e, u, n, cfg):
        return CornerVerdict(None, "a wall bounds the far side at its post", n, view, close)
    if not room_behind(grid, walls, np.vstack([doors, others]), a, b, n, ends.one_post, cfg):
        return CornerVerdict(None, NOT_SEEN_BEHIND, n, view, close)
    return CornerVerdict(n, "a room behind it", n, view, close)
