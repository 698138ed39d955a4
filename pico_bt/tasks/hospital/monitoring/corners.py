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
2. its post is no solid's corner (a bend's inner corner has the second leg's
   inner wall running from it into the far side, a cabinet's corner its
   side face), and no wall lies on the perpendicular through the post
   within a door's width on the far side (the second leg's inner wall
   beyond a door at the inner corner);
3. a room lies behind it: the far side's free space runs on behind the
   post's wall (a room is wider than its door; the second leg is exactly as
   wide as the bend).

When all three hold in ``corner_door_checks`` checks in a row the opening
is a door of the hallway (``HospitalModel.corner_doors`` keeps its
orientation), found from the hallway like any other; until then the
hallway's region runs on through it, as before.
"""
from __future__ import annotations

import numpy as np

from pico_bt.mapping.grid import OccupancyGrid
from pico_bt.tasks.hospital.config import HospitalConfig
from pico_bt.tasks.hospital.monitoring.posts import (
    edge_wall,
    opening_ends,
    post_and_direction,
    room_behind,
    solid_corner,
)
from pico_bt.tasks.hospital.monitoring.rooms import room_region
from pico_bt.worldmodel.openings import ExitCandidate


def corner_door_normal(grid: OccupancyGrid, hallway_seed: np.ndarray, c: ExitCandidate, walls: np.ndarray,
                       barriers: np.ndarray, cfg: HospitalConfig) -> tuple[np.ndarray | None, str]:
    """(the unit normal from the hallway into the room, or None; what decided it) for opening ``c`` of the
    hallway (see the module docstring). ``walls`` (W, 4): the merged walls; ``barriers`` (B, 4): the doors and
    the other openings [m]."""
    a, b = np.asarray(c.a, float), np.asarray(c.b, float)
    ends = opening_ends(walls, a, b, cfg)
    if ends.one_post is None:
        return None, "not one post"
    n = np.asarray(c.inward, float) / max(float(np.hypot(*c.inward)), 1e-9)
    line = np.concatenate([a, b])[None]
    region = room_region(grid, hallway_seed, np.vstack([barriers, walls, line]))
    if region is None:
        return None, "no hallway region"
    mid = 0.5 * (a + b)
    near, far = region.contains(grid, np.array([mid - cfg.door_side_probe_m * n, mid + cfg.door_side_probe_m * n]))
    if far and not near:
        n = -n
    elif near == far:
        return None, "it does not separate"
    e, u = post_and_direction(a, b, ends.one_post)
    if solid_corner(walls, e, u, n, cfg):
        return None, "its post is a solid's corner"
    if edge_wall(walls, e, u, n, cfg):
        return None, "a wall bounds the far side at its post"
    if not room_behind(grid, walls, barriers, a, b, n, ends.one_post, cfg):
        return None, "no room seen behind it"
    return n, "a room behind it"
