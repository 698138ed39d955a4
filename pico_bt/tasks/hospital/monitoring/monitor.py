"""The hospital's monitoring step, once per tick after perception: map, nodes, doors, rooms.

On good scans (placed with the pose they were taken from, the EKF's):

1. mapping: the occupancy grid takes every scan, the wall map (until the map
   is saved) every other one
   (:class:`pico_bt.mapping.grid.OccupancyGrid`, :class:`pico_bt.mapping.walls.WallMap`);
2. the current room's region and frontiers (:mod:`pico_bt.tasks.hospital.monitoring.rooms`),
   and in the hallway its end point (the seed's: its free point farthest
   from the start);
3. the scan's corner nodes inside that region join the room's nodes;
4. confirmed openings become doors of the room their near side lies in
   (:mod:`pico_bt.tasks.hospital.monitoring.doors`); furniture is told from
   the building (closed boxes), and a door not passed yet whose sides meet
   round it, or behind which lies a niche, is dropped
   (:mod:`pico_bt.tasks.hospital.monitoring.furniture`);
5. the room's explored flag;
6. once the map is saved and the search is on: object sightings against it
   (:mod:`pico_bt.tasks.hospital.search.objects`).

The planning machine reads the result from the :class:`~pico_bt.tasks.hospital.model.HospitalModel`.
"""
from __future__ import annotations

import numpy as np

from pico_bt.common.frames import robot_to_odom
from pico_bt.mapping.config import MappingConfig
from pico_bt.tasks.hospital.barriers import opening_barriers
from pico_bt.tasks.hospital.config import HospitalConfig, SearchConfig
from pico_bt.tasks.hospital.model import HALLWAY, HospitalModel
from pico_bt.tasks.hospital.monitoring.corners import WANT_A_LOOK, corner_door
from pico_bt.tasks.hospital.monitoring.doors import reattribute_doors, update_doors
from pico_bt.tasks.hospital.monitoring.furniture import (
    building_walls,
    closed_boxes,
    door_test,
    hidden_walls,
    no_door_reason,
)
from pico_bt.tasks.hospital.monitoring.posts import edge_wall, opening_ends, post_and_direction, solid_post
from pico_bt.tasks.hospital.monitoring.rooms import (
    Region,
    drop_given_up,
    farthest_cell,
    frontiers,
    room_explored,
    room_region,
    update_nodes,
)
from pico_bt.tasks.hospital.search.objects import ObjectConfigView, object_sightings
from pico_bt.worldmodel.core import WorldModel


class HospitalMonitor:
    """Turns the world model's scans and openings into the hospital model's map, rooms and doors."""

    #: scans one round of the work takes (:meth:`update`): walls and nodes, the room, the doors
    PHASES = 3

    def __init__(self, hm: HospitalModel, cfg: HospitalConfig, mapping: MappingConfig, search: SearchConfig,
                 fov_half_rad: float, footprint_radius_m: float = 0.2) -> None:
        self.hm = hm
        self.footprint_radius_m = footprint_radius_m
        self.cfg = cfg
        self.mapping = mapping
        self.object_view = ObjectConfigView(search.tolerance_m, search.gap_m, search.min_points, search.min_size_m,
                                            search.max_size_m, search.door_clearance_m)
        self.fov_half_rad = fov_half_rad
        self.region: Region | None = None      # the current room's, bounded by the doors, at the last good scan
        self.strict_region: Region | None = None   # ... bounded by the openings not yet doors too
        self.frozen = False                     # once the map is saved: walls, nodes and doors stay as saved
                                                # (the object must not join them); the grid goes on, for driving
        self._last_scan = 0
        self._opening_hits: dict[int, int] = {}
        self._no_door_checks: dict[int, int] = {}   # per door: checks in a row that found it no door
        self._corner_checks: dict[int, int] = {}    # per opening: checks in a row that showed a room behind it
        self._turn = 0

    def update(self, wm: WorldModel) -> None:
        """One tick: does nothing until a new good scan arrived.

        The grid takes every scan (the planner drives on it); the rest takes turns, scan by scan, so that no
        tick does all of it: the walls and nodes, then the room's region and frontiers, then the doors (at
        20 Hz, each about seven times a second).
        """
        if wm.features is None or wm.scans == self._last_scan:
            return
        self._last_scan = wm.scans
        self._turn = (self._turn + 1) % self.PHASES
        hm, f, pose = self.hm, wm.features, wm.scan_pose
        seg = f.segments
        good = seg.rms <= self.mapping.wall_max_rms_m
        hm.grid.update(pose, f.points, seg.as_rows()[good])
        if self._turn == 0 or not hm.rooms:
            if not self.frozen:
                hm.walls.add_scan(robot_to_odom(seg.p0[good], pose), robot_to_odom(seg.p1[good], pose))
                self._nodes(f, pose)
        elif self._turn == 1:
            self._room()
        else:
            self._doors(wm)
        if hm.rooms and self.region is not None:
            room = hm.room(hm.current_room)
            room.explored = room.explored or room_explored(room)
        if hm.reference is not None and hm.objects is not None:
            pts = robot_to_odom(f.points.xy[f.points.valid], pose)
            fov = wm.scan_fov_half_rad()
            hm.objects.update(object_sightings(pts, hm.reference, self.object_view), pose,
                              self.fov_half_rad if fov is None else min(fov, self.fov_half_rad))

    def _nodes(self, f, pose: np.ndarray) -> None:
        """The scan's corner nodes inside the current room's region join its nodes."""
        hm = self.hm
        if not hm.rooms or self.region is None or not len(f.nodes):
            return
        room = hm.room(hm.current_room)
        nxy = robot_to_odom(f.nodes.xy, pose)
        inside = self.region.contains(hm.grid, nxy, grow_cells=3)
        room.nodes = update_nodes(room.nodes, nxy[inside], np.asarray(f.nodes.kind)[inside], self.mapping)

    def _room_barriers(self) -> np.ndarray:
        """What bounds a room's region (B, 4) [m]: every door and, with ``seal_regions_with_walls``, every
        merged wall. The walls seal what the grid alone may not: a thin wall seen at grazing angles is worn
        to free cells by the beams' free polygons (where two rooms' walls meet at a corner, say), and one
        such hole joins the room with the one beyond (the saved map's outlines are sealed so too,
        :func:`pico_bt.tasks.hospital.mapfile.save.room_outline`)."""
        doors = self.hm.barriers(self.cfg.door_barrier_extend_m)
        if not self.cfg.seal_regions_with_walls:
            return doors
        return np.vstack([doors, self.hm.walls.walls()])

    def _room(self) -> None:
        """The current room's region and frontiers, the hallway's end."""
        hm = self.hm
        room = hm.room(hm.current_room)
        # the room the planning is in, from its own seed: while the robot crosses a door it may already
        # stand in the next room, whose doors must not become this room's
        self.region = room_region(hm.grid, room.seed, self._room_barriers())
        if self.region is not None:
            xy, sizes = frontiers(hm.grid, self.region, self.cfg.frontier_min_cells)
            xy, sizes = drop_given_up(xy, sizes, room.given_up, self.cfg.frontier_blacklist_m)
            room.frontiers, room.frontier_sizes = list(xy), list(sizes)
            room.region_cells = int(self.region.mask.sum())
            if room.ident == HALLWAY:
                hm.hallway_end = farthest_cell(hm.grid, self.region, hm.parking.pose[:2])

    def _doors(self, wm: WorldModel) -> None:
        """Doors from the openings, attributed to the room their near side lies in."""
        hm = self.hm
        if self.frozen:
            return
        room = hm.room(hm.current_room)
        # doors belong to the room their near side lies in: bounded by the openings not yet doors too
        barriers = np.vstack([self._room_barriers(), opening_barriers(hm, wm.candidates, self.cfg)])
        self.strict_region = room_region(hm.grid, room.seed, barriers)
        if self.strict_region is None:
            return
        for d in reattribute_doors(hm, self.strict_region, hm.grid, self.cfg, barriers):
            hm.note(wm.now_s, f"door {d.ident} belongs to {room.name}: its entry point lies there")
        walls = hm.walls.walls()
        if hm.current_room == HALLWAY and self.cfg.hallway_corner_doors:
            self._corner_doors(wm, walls)
        cut = len(hm.cut_openings)
        created = update_doors(hm, wm.candidates, self.strict_region, hm.grid, self.cfg, self._opening_hits,
                               walls, solid_posts=self.cfg.solid_post_no_door, barriers=barriers)
        for why in list(hm.cut_openings.values())[cut:]:
            hm.note(wm.now_s, why)
        for d in created:
            self._inside_new_room(wm, d)
        self._no_doors(wm)
        for d in hm.doors_of(hm.current_room):
            if d.room_from == hm.current_room:
                d.entry_here = bool(self.strict_region.contains(hm.grid, d.entry(self.cfg.entry_offset_m)[None])[0])

    def _corner_doors(self, wm: WorldModel, walls: np.ndarray) -> None:
        """One-post openings of the hallway that the map shows a room behind, ``corner_door_checks`` checks in a
        row, become doors of the hallway (:mod:`pico_bt.tasks.hospital.monitoring.corners`)."""
        hm, cfg = self.hm, self.cfg
        known = {d.opening for d in hm.doors}
        fits = [c for c in wm.candidates if c.confirmed and not c.rejected
                and cfg.door_min_width_m <= c.width <= cfg.door_max_width_m]
        lines = {c.ident: np.concatenate([c.a, c.b]) for c in fits}
        doors = hm.barriers(cfg.door_barrier_extend_m)
        for c in fits:
            if c.two_posts_confirmed or c.ident in known or c.ident in hm.corner_doors or \
                    hm.near_no_door(c.midpoint, cfg.door_associate_m):
                # decided since (a door, no door, or two posts): no look through it is wanted any more; a look
                # left behind was offered for ever (furnished seed 14 looked through a door's opening 700 times)
                hm.corner_looks.pop(c.ident, None)
                continue
            others = np.array([v for k, v in lines.items() if k != c.ident]).reshape(-1, 4)
            v = corner_door(hm.grid, hm.room(HALLWAY).seed, c, walls, doors, others, cfg)
            k = self._corner_checks[c.ident] = (self._corner_checks.get(c.ident, 0) + 1) if v.normal is not None else 0
            hm.corner_looks.pop(c.ident, None)
            if k >= cfg.corner_door_checks:
                hm.corner_doors[c.ident] = v.normal
                hm.note(wm.now_s, f"opening ({c.midpoint[0]:.2f}, {c.midpoint[1]:.2f}) has one post, and the map "
                                  f"shows {v.why}: a door at a corner of the hallway")
            elif v.normal is None and v.why in WANT_A_LOOK:
                # undecided for want of a view: the hallway's exploration looks through it, twice at most
                looks = hm.corner_looks_at(c.midpoint, cfg.door_associate_m)
                if looks < 2:
                    hm.corner_looks[c.ident] = (v.view if looks == 0 else v.close_view,
                                                c.midpoint + cfg.corner_view_m * v.side)
        for k in [k for k in hm.corner_looks if k not in lines]:
            del hm.corner_looks[k]          # no longer tracked

    def _inside_new_room(self, wm: WorldModel, d) -> None:
        """A door found while the robot stands beyond it (the room's exploration had run on through the opening
        before it was one: a door at a corner of the hallway, or one whose post a cabinet hid): the robot is in the
        room behind it, so that room is created and the door booked as passed into it."""
        hm = self.hm
        here = wm.pose[:2]
        if d.side(here) <= 0.0:
            return
        before = room_region(hm.grid, hm.room(d.room_from).seed, self._room_barriers())   # the new door bounds it
        if before is None or before.contains(hm.grid, here[None], grow_cells=2)[0]:
            return
        room = hm.add_room(here, d.ident)
        d.room_to = room.ident
        hm.pass_door(d.ident, True)
        hm.note(wm.now_s, f"door {d.ident} of {hm.room(d.room_from).name} found with the robot beyond it: the robot "
                          f"is in {room.name} ({room.depth} door(s) from the hallway)")

    def _post_reason(self, d, walls: np.ndarray) -> str:
        """Why door ``d`` is no door from what its ends are (:mod:`pico_bt.tasks.hospital.monitoring.posts`), ""
        when they say nothing: a door of the hallway at one of its corners whose far side a long wall bounds at
        its post (the bend of an L, seen better now); any other one-post door whose post is a solid's corner (a
        cabinet's), or the end of a wall with no free space before it. A door seen with a post on both sides
        keeps its door (a cabinet may stand by it)."""
        cfg = self.cfg
        if d.two_posts:
            return ""
        post = opening_ends(walls, d.a, d.b, cfg).one_post
        if post is None:
            return ""
        if d.room_from == HALLWAY and (d.corner or d.opening in self.hm.corner_doors):
            e, u = post_and_direction(d.a, d.b, post)
            return "a wall bounds its far side at its post: the bend of an L" \
                if edge_wall(walls, e, u, d.normal, cfg) else ""
        if cfg.solid_post_no_door and solid_post(walls, d.a, d.b, d.normal, cfg, self.hm.grid):
            return "its post is the corner of something solid (a wall runs from it into the far side)"
        return ""

    def _no_doors(self, wm: WorldModel) -> None:
        """The doors the map shows to be no doors, after ``door_no_door_checks`` checks in a row: by their ends
        (:meth:`_post_reason`), and with ``furniture`` by the closed boxes of the map
        (:mod:`pico_bt.tasks.hospital.monitoring.furniture`, whose outlines the model keeps as its furniture). One
        not passed yet is dropped; through one passed, the room beyond is the room before (merged)."""
        hm, cfg = self.hm, self.cfg
        merged = hm.walls.walls()
        test = None
        if cfg.furniture:
            boxes = closed_boxes(hm.grid, cfg, merged)
            hm.furniture = boxes.outlines
            walls = building_walls(merged, boxes, hm.grid) if cfg.seal_regions_with_walls else np.zeros((0, 4))
            walls = np.vstack([walls, hidden_walls(merged, boxes, hm.grid, cfg.furniture_max_side_m,
                                                    cfg.furniture_face_cells)])
            # doors passed bound the rooms, drawn to their posts only: one stretched past its posts would close
            # the way round its own post that shows it no door
            passed = np.array([d.barrier(0.0) for d in hm.doors if d.room_to is not None]).reshape(-1, 4)
            test = door_test(hm.grid, boxes, np.vstack([walls, passed]), self.footprint_radius_m, cfg)
        changed = False
        for d in list(hm.doors):
            why = self._post_reason(d, merged) or (no_door_reason(d, test, cfg) if test is not None else "")
            n = self._no_door_checks[d.ident] = (self._no_door_checks.get(d.ident, 0) + 1) if why else 0
            if n < cfg.door_no_door_checks:
                continue
            before = hm.room(d.room_from).name
            if d.room_to is None:
                hm.drop_door(d.ident, why)
                hm.note(wm.now_s, f"door {d.ident} of {before} is no door: {why}")
            else:
                gone = hm.room(d.room_to).name
                hm.merge_through(d.ident, why)
                hm.note(wm.now_s, f"door {d.ident} of {before} is no door: {why}; {gone} is {before}")
            changed = True
        if changed:      # the room's region and frontiers without the door, before the planning reads them
            self._room()
