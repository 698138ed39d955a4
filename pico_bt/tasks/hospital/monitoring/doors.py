"""Door monitoring: confirmed openings become doors of the room the robot is in.

The world model tracks every gap in the walls as an opening with hysteresis
(:func:`pico_bt.worldmodel.openings.track_gaps`: confirmed after several
consistent sightings). Each tick, every confirmed opening of door width
(``door_min_width_m`` .. ``door_max_width_m``) is

* the same door as one already known when its midpoint lies within
  ``door_associate_m`` of that door's and the two lines are parallel (seen
  again, perhaps from the other side): the door's posts move towards the
  opening's, ``x <- (1 - w) x + w x_new`` (``w = door_smoothing``, posts
  paired by distance), and it counts a sighting;
* otherwise a new door of the current room, if the point ``door_side_probe_m``
  before it on the robot's side lies in the current room's region, bounded
  by every door *and* every opening not yet confirmed (an opening seen
  through another door belongs to that other room, and waits until the
  robot is there). Its normal points away from the robot, into the opening.
  In the hallway an opening counts (as a door, or a barrier) only once its
  sightings with a post on both sides alone confirm it
  (:func:`hallway_refuses`).

A sighting whose line runs on a merged wall for more than ``door_line_wall_m``
(:func:`pico_bt.tasks.hospital.monitoring.posts.wall_across`) saw across a wall
the map holds (a grazing view, a cabinet's shadow): it neither moves a door's
posts nor makes a door. Without this a door beside a cabinet grew, sighting by
sighting, to the cabinet's corner and was then crossed into its wall.

Should a door still be taken for the wrong room's (seen through an opening
no scan had shown yet), :func:`reattribute_doors` moves it to the room its
entry point turns out to lie in.
"""
from __future__ import annotations

import math

import numpy as np

from pico_bt.common.frames import norm
from pico_bt.mapping.grid import OccupancyGrid
from pico_bt.tasks.hospital.barriers import hallway_refuses
from pico_bt.tasks.hospital.config import HospitalConfig
from pico_bt.tasks.hospital.model import Door, HospitalModel
from pico_bt.tasks.hospital.monitoring.posts import solid_post, wall_across
from pico_bt.tasks.hospital.monitoring.rooms import Region, room_region
from pico_bt.worldmodel.openings import ExitCandidate

#: two door lines are the same door when their directions are within this angle [rad]
_PARALLEL_RAD = math.radians(30.0)


def find_door(doors: list[Door], c: ExitCandidate, cfg: HospitalConfig) -> Door | None:
    """The known door that opening ``c`` is (its tracked opening, or the nearest parallel one close by)."""
    for d in doors:
        if d.opening == c.ident:
            return d
    best, best_d = None, cfg.door_associate_m
    u = (c.b - c.a) / max(c.width, 1e-9)
    for d in doors:
        du = (d.b - d.a) / max(d.width, 1e-9)
        dist = float(norm(d.midpoint - c.midpoint))
        if dist <= best_d and abs(float(np.dot(u, du))) >= math.cos(_PARALLEL_RAD):
            best, best_d = d, dist
    return best


def blend_posts(d: Door, c: ExitCandidate, w: float) -> None:
    """Move door ``d``'s posts towards opening ``c``'s (paired by distance) with weight ``w``."""
    ca, cb = c.a, c.b
    if norm(d.a - cb) + norm(d.b - ca) < norm(d.a - ca) + norm(d.b - cb):
        ca, cb = cb, ca
    d.a = (1 - w) * d.a + w * ca
    d.b = (1 - w) * d.b + w * cb
    # the normal keeps its side (from room_from), re-squared to the new door line
    t = (d.b - d.a) / max(d.width, 1e-9)
    n = np.array([-t[1], t[0]])
    d.normal = n if float(np.dot(n, d.normal)) >= 0.0 else -n


def reattribute_doors(hm: HospitalModel, region: Region, grid: OccupancyGrid, cfg: HospitalConfig,
                      barriers: np.ndarray) -> list[Door]:
    """Doors whose entry point lies in the current room's region, and not in the region of the room they are
    booked to, lead from the current room: a door first seen through another opening, before that one was
    known, was taken for a door of the wrong room; and a door passed from a room that a door found later cut
    in two (a door at a corner of the hallway, decided with the robot beyond it: what had been the hallway's
    far side is a room, and the door the robot went through from there leads from that room). A door whose
    entry point lies in both regions stays where it is (the two regions are one through an opening no scan
    has shown: nothing tells which room it is); nor is a door rebooked to a room it leads to, or to one
    beyond it (the door tree has no loops). Regions are bounded by ``barriers``. Returns the doors moved."""
    moved = []
    here = hm.current_room
    owners: dict[int, Region | None] = {}
    above = hm.ancestors(here)
    for d in hm.doors:
        if d.room_from == here or (d.room_to is not None and d.room_to in above):
            continue
        entry = d.entry(cfg.entry_offset_m)[None]
        if not region.contains(grid, entry)[0]:
            continue
        if d.room_from not in owners:
            owners[d.room_from] = room_region(grid, hm.room(d.room_from).seed, barriers)
        own = owners[d.room_from]
        if own is not None and own.contains(grid, entry)[0]:
            continue
        hm.rebook_door(d, here)
        moved.append(d)
    return moved


def oriented(grid: OccupancyGrid, region: Region, seed: np.ndarray, c: ExitCandidate,
             cfg: HospitalConfig) -> np.ndarray:
    """Opening ``c``'s unit normal from the room it belongs to into the far side: square to its line, pointing
    away from the side that the room's region, bounded by the opening's line too, reaches from the room's
    ``seed`` (the tracked normal points away from where the robot stood when it saw it, which is the far side
    when the robot had wandered beyond it, through it while it was not yet an opening); the tracked normal's
    side when the region reaches both sides or neither."""
    t = (c.b - c.a) / max(c.width, 1e-9)
    n = np.array([-t[1], t[0]])
    if float(np.dot(n, c.inward)) < 0.0:
        n = -n
    line = np.concatenate([c.a, c.b])[None]
    bounded = room_region(grid, seed, line, barrier_mask=region.barrier)
    if bounded is None:
        return n
    mid = c.midpoint
    near, far = bounded.contains(grid, np.array([mid - cfg.door_side_probe_m * n, mid + cfg.door_side_probe_m * n]))
    return -n if far and not near else n


def cuts_room(hm: HospitalModel, c: ExitCandidate, inward: np.ndarray, grid: OccupancyGrid, cfg: HospitalConfig,
              barriers: np.ndarray) -> Door | None:
    """A door passed from the current room whose entry point lies beyond opening ``c`` (normal ``inward`` into
    its far side): the far side's region, from the point ``door_side_probe_m`` past ``c``'s middle and bounded
    by ``barriers`` (which hold ``c``'s line), holds it. None if no such door (or the far side is not known)."""
    passed = [d for d in hm.doors if d.room_from == hm.current_room and d.door_in]
    if not passed:
        return None
    far = room_region(grid, c.midpoint + cfg.door_side_probe_m * inward, np.vstack([barriers, np.r_[c.a, c.b]]))
    if far is None:
        return None
    return next((d for d in passed if far.contains(grid, d.entry(cfg.entry_offset_m)[None])[0]), None)


def update_doors(hm: HospitalModel, openings: list[ExitCandidate], region: Region | None, grid: OccupancyGrid,
                 cfg: HospitalConfig, seen: dict[int, int], walls: np.ndarray | None = None,
                 solid_posts: bool = True, barriers: np.ndarray | None = None) -> list[Door]:
    """Doors after this tick's openings (see the module docstring); the doors created this tick.

    ``seen`` maps an opening's ident to its sightings when last looked at, so
    that a sighting counts once (the caller keeps it between ticks). With
    the merged ``walls`` (W, 4) [m], a sighting across a wall counts for nothing
    (the module docstring); with the region's ``barriers`` (B, 4), an opening beyond which lies a door
    passed from the current room (:func:`cuts_room`) is no door; and, with ``solid_posts``, a one-post
    opening whose post is a solid's corner (:func:`pico_bt.tasks.hospital.monitoring.posts.solid_post`)
    is not made a door: unless its sightings with a post on both sides
    confirmed it (a cabinet beside a door, in the room behind it, stands
    against the door's post just as a cabinet's own corner looks), or the map found it a door at a corner of
    the hallway (``hm.corner_doors``: its post was weighed there, a cabinet by it in the room included). Such a
    door takes the normal the map oriented it with.
    """
    created = []
    for c in openings:
        if not c.confirmed or c.rejected or not cfg.door_min_width_m <= c.width <= cfg.door_max_width_m:
            continue
        new_sightings = c.hits - seen.get(c.ident, 0)
        seen[c.ident] = c.hits
        if walls is not None and wall_across(walls, c.a, c.b, cfg) > cfg.door_line_wall_m:
            continue
        d = find_door(hm.doors, c, cfg)
        if d is not None:
            if new_sightings > 0:
                d.opening = c.ident
                blend_posts(d, c, cfg.door_smoothing)
                d.sightings += new_sightings
            d.two_posts = d.two_posts or c.two_posts_confirmed
            continue
        if region is None or c.ident in hm.cut_openings or hallway_refuses(hm, c, cfg) or \
                hm.near_no_door(c.midpoint, cfg.door_associate_m):
            continue
        inward = hm.corner_doors.get(c.ident)
        if inward is None:
            inward = oriented(grid, region, hm.room(hm.current_room).seed, c, cfg)
        probe = c.midpoint - cfg.door_side_probe_m * inward
        if not region.contains(grid, probe[None])[0]:
            continue
        if solid_posts and walls is not None and not c.two_posts_confirmed and c.ident not in hm.corner_doors and \
                solid_post(walls, c.a, c.b, inward, cfg, grid):
            hm.solid_openings.add(c.ident)      # furniture: not a door, nor a barrier of the room
            continue
        if barriers is not None and c.ident not in hm.corner_doors:
            behind = cuts_room(hm, c, inward, grid, cfg, barriers)
            if behind is not None:
                hm.cut_openings[c.ident] = (f"opening ({c.midpoint[0]:.2f}, {c.midpoint[1]:.2f}) is no door: door "
                                            f"{behind.ident}, passed from {hm.room(hm.current_room).name}, lies "
                                            f"beyond it")
                continue
        hm.solid_openings.discard(c.ident)
        created.append(hm.add_door(c.a, c.b, inward, hm.current_room, c.ident))
        created[-1].sightings = c.hits
        created[-1].two_posts = c.two_posts_confirmed
        created[-1].corner = c.ident in hm.corner_doors
    return created
