"""Object monitoring: what the live scan sees that the saved map does not explain.

The reference is the saved map itself (:class:`ReferenceMap`): its walls
drawn on a grid, its rooms' outlines filled as known free space, and the
distance from every cell to the nearest mapped wall (``cv2.distanceTransform``).
A scan point (start frame) is *unexplained* when it lies in known free
space farther than ``object_tolerance_m`` from every mapped wall. Unexplained
points are grouped in beam order (a break wherever neighbours are more than
``object_gap_m`` apart); a group of at least ``object_min_points`` points whose
extent is between ``object_min_size_m`` and ``object_max_size_m``, not on a
door line, is an object sighting. Sightings are tracked with hysteresis: a
sighting joins the track within ``object_associate_m``; ``object_confirm_hits``
sightings confirm it, ``object_drop_misses`` misses in a row (while it is in
view) drop a track that is not confirmed. A track's *near* point, the surface
the robot drives up to, is the sighting's point nearest to the robot among
those within ``object_associate_m`` of the track's centre: a group may run on
into something the map does not hold beside the object (a cabinet's face the
robot never saw before), and the robot is to stand by the object, not by that.

The same reference serves the run that saved the map and a second program
that starts from the file: both judge against what was saved.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from pico_bt.common.frames import norm, norms, odom_to_robot

#: cells of margin around the map's extent in the reference grid
_MARGIN_CELLS = 10


@dataclass
class ObjectConfigView:
    """The object-detection settings the functions here use (from :class:`pico_bt.tasks.hospital.config.SearchConfig`)."""

    tolerance_m: float
    gap_m: float
    min_points: int
    min_size_m: float
    max_size_m: float
    door_clearance_m: float


class ReferenceMap:
    """The saved map as a grid: wall distance [m] and known free space, start frame."""

    def __init__(self, walls: np.ndarray, rooms: list[np.ndarray], doors: np.ndarray, cell_m: float) -> None:
        walls = np.asarray(walls, float).reshape(-1, 4)
        pts = [walls.reshape(-1, 2)] + [np.asarray(r, float).reshape(-1, 2) for r in rooms] + [np.zeros((1, 2))]
        allp = np.vstack(pts)
        self.cell = float(cell_m)
        self.x0, self.y0 = allp.min(axis=0) - _MARGIN_CELLS * self.cell
        hi = allp.max(axis=0) + _MARGIN_CELLS * self.cell
        self.shape = (int(math.ceil((hi[1] - self.y0) / self.cell)), int(math.ceil((hi[0] - self.x0) / self.cell)))
        wall_img = np.zeros(self.shape, np.uint8)
        if len(walls):
            cv2.polylines(wall_img, list(self._px(walls.reshape(-1, 2, 2))), False, 1, 1, cv2.LINE_8, 4)
        self.wall_distance = cv2.distanceTransform((wall_img == 0).astype(np.uint8), cv2.DIST_L2, 5) * self.cell
        free = np.zeros(self.shape, np.uint8)
        for r in rooms:
            cv2.fillPoly(free, [self._px(np.asarray(r, float))], 1, cv2.LINE_8, 4)
        self.known_free = free.astype(bool)
        self.doors = np.asarray(doors, float).reshape(-1, 4)

    def _px(self, xy: np.ndarray) -> np.ndarray:
        """cv2 fixed-point (shift 4) pixel coordinates (column, row) of start-frame points."""
        xy = np.asarray(xy, float)
        c = np.stack([(xy[..., 0] - self.x0) / self.cell, (xy[..., 1] - self.y0) / self.cell], axis=-1) - 0.5
        return np.rint(c * 16).astype(np.int32)

    def _cells(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        xy = np.asarray(xy, float).reshape(-1, 2)
        r = np.floor((xy[:, 1] - self.y0) / self.cell).astype(int)
        c = np.floor((xy[:, 0] - self.x0) / self.cell).astype(int)
        ok = (r >= 0) & (r < self.shape[0]) & (c >= 0) & (c < self.shape[1])
        return r, c, ok

    def distance_to_walls(self, xy: np.ndarray) -> np.ndarray:
        """Distance [m] from points (N, 2) to the nearest mapped wall (0 outside the reference)."""
        r, c, ok = self._cells(xy)
        out = np.zeros(len(r))
        out[ok] = self.wall_distance[r[ok], c[ok]]
        return out

    def is_known_free(self, xy: np.ndarray) -> np.ndarray:
        """Per point (N,): inside a saved room's outline."""
        r, c, ok = self._cells(xy)
        out = np.zeros(len(r), bool)
        out[ok] = self.known_free[r[ok], c[ok]]
        return out

    def near_door(self, xy: np.ndarray, clearance_m: float) -> np.ndarray:
        """Per point (N,): within ``clearance_m`` of a saved door's line."""
        xy = np.asarray(xy, float).reshape(-1, 2)
        if len(self.doors) == 0 or len(xy) == 0:
            return np.zeros(len(xy), bool)
        a, b = self.doors[:, :2], self.doors[:, 2:]
        d = b - a
        t = np.clip(np.einsum("nij,ij->ni", xy[:, None, :] - a[None], d) / np.maximum((d * d).sum(1), 1e-12), 0, 1)
        near = norms(xy[:, None, :] - (a[None] + t[..., None] * d[None]))
        return near.min(axis=1) <= clearance_m


def object_sightings(points_map: np.ndarray, ref: ReferenceMap, cfg: ObjectConfigView) -> list[np.ndarray]:
    """The groups of unexplained points (each (K, 2), start frame) that may be an object (see the module
    docstring). ``points_map`` are one scan's valid points in beam order."""
    pts = np.asarray(points_map, float).reshape(-1, 2)
    if len(pts) == 0:
        return []
    odd = (ref.distance_to_walls(pts) > cfg.tolerance_m) & ref.is_known_free(pts)
    idx = np.flatnonzero(odd)
    if len(idx) < cfg.min_points:
        return []
    p = pts[idx]
    breaks = np.flatnonzero(norms(np.diff(p, axis=0)) > cfg.gap_m) + 1
    out = []
    for g in np.split(p, breaks):
        if len(g) < cfg.min_points:
            continue
        extent = float(norm(g.max(axis=0) - g.min(axis=0)))
        if not cfg.min_size_m <= extent <= cfg.max_size_m:
            continue
        if ref.near_door(g.mean(axis=0)[None], cfg.door_clearance_m)[0]:
            continue
        out.append(g)
    return out


@dataclass
class ObjectTrack:
    """An object hypothesis: ``xy`` the mean of its sightings' centroids, ``near`` the point of the last
    sighting nearest to the robot within ``associate_m`` of ``xy`` (its surface), start frame [m]."""

    xy: np.ndarray
    near: np.ndarray
    hits: int = 1
    misses: int = 0
    confirmed: bool = False


@dataclass
class ObjectTracker:
    """Object sightings over scans, with hysteresis (see the module docstring)."""

    associate_m: float
    confirm_hits: int
    drop_misses: int
    view_range_m: float
    tracks: list[ObjectTrack] = field(default_factory=list)

    def update(self, sightings: list[np.ndarray], pose: np.ndarray, fov_half_rad: float) -> None:
        """One scan's sightings, seen from ``pose`` (start frame)."""
        seen = np.zeros(len(self.tracks), bool)
        for g in sightings:
            c = g.mean(axis=0)
            if self.tracks:
                d = np.array([norm(t.xy - c) for t in self.tracks])
                k = int(np.argmin(d))
                if d[k] <= self.associate_m and not seen[k]:
                    t = self.tracks[k]
                    t.hits += 1
                    t.xy = t.xy + (c - t.xy) / t.hits
                    t.near = self.near_point(g, t.xy, pose, t.near)
                    t.misses = 0
                    t.confirmed = t.confirmed or t.hits >= self.confirm_hits
                    seen[k] = True
                    continue
            near = self.near_point(g, c, pose, c)
            self.tracks.append(ObjectTrack(c.copy(), near.copy(), confirmed=self.confirm_hits <= 1))
            seen = np.append(seen, True)
        kept = []
        for t, s in zip(self.tracks, seen):
            if not s and self._in_view(t, pose, fov_half_rad):
                t.misses += 1
            if t.confirmed or t.misses < self.drop_misses:
                kept.append(t)
        self.tracks = kept

    def near_point(self, g: np.ndarray, centre: np.ndarray, pose: np.ndarray, before: np.ndarray) -> np.ndarray:
        """The point of sighting ``g`` (K, 2) nearest to the robot at ``pose`` among those within ``associate_m``
        of the track's ``centre`` (``before`` if none is), start frame [m]."""
        own = g[norms(g - centre) <= self.associate_m]
        if not len(own):
            return np.asarray(before, float).copy()
        return own[int(np.argmin(norms(own - pose[:2])))].copy()

    def _in_view(self, t: ObjectTrack, pose: np.ndarray, fov_half_rad: float) -> bool:
        rel = odom_to_robot(t.xy[None], pose)[0]
        return bool(np.hypot(*rel) <= self.view_range_m and abs(math.atan2(rel[1], rel[0])) <= fov_half_rad)

    def best(self) -> ObjectTrack | None:
        """The confirmed track with most sightings (None: no object confirmed)."""
        ok = [t for t in self.tracks if t.confirmed]
        return max(ok, key=lambda t: t.hits) if ok else None
