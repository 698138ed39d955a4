"""A second program's memory: the hospital model rebuilt from a saved map (``HospitalRoom.json``).

Everything is in the saved map's frame, the first run's start frame:

* the occupancy grid: every room's outline free, every wall occupied (what
  the robot saw, as it saved it; new scans update it from there);
* the wall map: the saved walls, each counted as seen;
* rooms (name, depth, outline, doors; the seed is the outline's centroid) and
  doors (posts, the normal from ``room_from`` to ``room_to`` along entry ->
  exit, flags), with each room's parent door the one that leads into it;
* parking: done (the first program parked), at the saved parked pose;
* the hallway's far end, where the object search looks last;
* the EKF's landmarks: the saved corners and walls, confirmed, so the robot
  localises on the map from its first scan.
"""
from __future__ import annotations

import numpy as np

from pico_bt.common.frames import norm, norms
from pico_bt.config import ControllerConfig
from pico_bt.localisation.corners import LandmarkMap
from pico_bt.localisation.ekf import CornerLocaliser
from pico_bt.localisation.lines import LineMap, segment_lines
from pico_bt.mapping.grid import OccupancyGrid
from pico_bt.mapping.walls import WallMap
from pico_bt.tasks.hospital.mapfile.save import SavedMap
from pico_bt.tasks.hospital.model import Door, HospitalModel, Room, polygon_centroid


def model_from_saved(saved: SavedMap, cfg: ControllerConfig) -> HospitalModel:
    """The hospital model a second program starts with (see the module docstring)."""
    grid = OccupancyGrid(cfg.mapping)
    outlines = [np.asarray(r["polygon"], float) for r in saved.rooms if "polygon" in r]
    faces = [np.hstack([c, np.roll(c, -1, axis=0)]) for c in saved.cabinets]
    grid.paint(outlines, np.vstack([saved.walls, *faces]) if faces else saved.walls)   # furniture is solid
    walls = WallMap(cfg.mapping)
    if len(saved.walls):
        walls.add_scan(saved.walls[:, :2], saved.walls[:, 2:])
        walls.sightings[:] = max(cfg.mapping.wall_min_sightings, 1)
    hm = HospitalModel(grid, walls)
    hm.furniture = [np.asarray(c, float) for c in saved.cabinets]
    ids = {str(r["name"]): int(r["id"]) for r in saved.rooms}
    for r in sorted(saved.rooms, key=lambda r: int(r["id"])):
        outline = np.asarray(r["polygon"], float) if "polygon" in r else None
        seed = polygon_centroid(outline) if outline is not None else np.zeros(2)
        room = Room(int(r["id"]), str(r["name"]), seed, depth=int(r.get("depth", 0)),
                    doors=[int(d) for d in r.get("doors", [])], looked=True, explored=bool(r.get("explored", True)),
                    outline=outline, merged_into=r.get("merged_into"))
        hm.rooms.append(room)
    for d in saved.doors:
        a, b = np.asarray(d["segment"], float).reshape(2, 2)
        entry = np.array([d["entry"]["x"], d["entry"]["y"]], float)
        exit_ = np.array([d["exit"]["x"], d["exit"]["y"]], float)
        n = exit_ - entry
        names = list(d["rooms"])
        door = Door(int(d["id"]), a, b, n / max(float(norm(n)), 1e-9), ids[names[0]],
                    ids.get(names[1]), bool(d.get("door_in", False)), bool(d.get("door_out", False)))
        hm.doors.append(door)
        if door.room_to is not None:
            hm.rooms[door.room_to].parent_door = door.ident
            if hm.rooms[door.room_to].outline is None:        # no outline saved: the door's exit point is inside
                hm.rooms[door.room_to].seed = door.exit(cfg.hospital.exit_offset_m)
    hm.next_door_id = 1 + max((d.ident for d in hm.doors), default=-1)
    hm.parking.parked = True
    hm.parking.parked_pose = saved.parked_pose
    hm.hallway_end = None if saved.hallway_end is None else saved.hallway_end.copy()
    hm.task = "search"
    return hm


def seed_landmarks(localiser: CornerLocaliser, saved: SavedMap, cfg: ControllerConfig) -> None:
    """Put the saved corners into the localiser's corner map, and the saved walls long enough to be lines
    (``line_min_length_m``) into its line map, all confirmed: the robot localises on the map it was given."""
    n = len(saved.landmarks)
    if n:
        localiser.landmarks = LandmarkMap(saved.landmarks.copy(), saved.landmark_kinds.copy(),
                                          np.full(n, cfg.estimation.confirm_sightings), np.ones(n, bool),
                                          np.zeros(n, int), np.zeros(n, int))
    w = saved.walls
    w = w[norms(w[:, 2:] - w[:, :2]) >= cfg.estimation.line_min_length_m]
    k = len(w)
    if k:
        normal, offset = segment_lines(w[:, :2], w[:, 2:])
        localiser.lines = LineMap(normal, offset, w.reshape(-1, 2, 2).copy(),
                                  np.full(k, cfg.estimation.line_confirm_sightings), np.ones(k, bool),
                                  np.zeros(k, int), norms(w[:, 2:] - w[:, :2]))
