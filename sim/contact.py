"""Contact between the robot's footprint and the walls: distances and overlap tests, vectorised over segments.

The footprint is a circle of radius ``r`` around the centre, or a box of
half-extents ``(hx, hy)`` along the robot's x and y. Segments are rows
``(x1, y1, x2, y2)`` in the world frame [m].
"""
from __future__ import annotations

import math

import numpy as np

from sim.base import Pose3
from sim.config import FootprintConfig
from sim.geometry import distances_to_segments


def box_overlaps(segments: np.ndarray, pose: Pose3, hx: float, hy: float) -> np.ndarray:
    """Which segments meet the box ``|x_r| <= hx, |y_r| <= hy`` of the robot at ``pose``, (W,) bool.

    End points go into the robot frame, ``p_r = R(-a) (p - c)``; then the
    segment ``p0 + s e``, ``s in [0, 1]``, is clipped against both slabs
    (Liang-Barsky): per axis ``s`` lies between ``(-h - p0) / e`` and
    ``(h - p0) / e``; the segment meets the box when the intersection of
    ``[0, 1]`` with both intervals is not empty.
    """
    c, s = math.cos(pose[2]), math.sin(pose[2])
    x0 = segments[:, 0] - pose[0]
    y0 = segments[:, 1] - pose[1]
    x1 = segments[:, 2] - pose[0]
    y1 = segments[:, 3] - pose[1]
    px, py = c * x0 + s * y0, -s * x0 + c * y0
    ex, ey = c * (x1 - x0) + s * (y1 - y0), -s * (x1 - x0) + c * (y1 - y0)
    lo = np.zeros(len(segments))
    hi = np.ones(len(segments))
    for p, e, h in ((px, ex, hx), (py, ey, hy)):
        with np.errstate(divide="ignore", invalid="ignore"):
            s1 = (-h - p) / e
            s2 = (h - p) / e
        flat = e == 0.0
        inside = np.abs(p) <= h
        lo = np.maximum(lo, np.where(flat, np.where(inside, -np.inf, np.inf), np.minimum(s1, s2)))
        hi = np.minimum(hi, np.where(flat, np.inf, np.maximum(s1, s2)))
    return lo <= hi


def footprint_overlaps(segments: np.ndarray, pose: Pose3, fp: FootprintConfig,
                       inflate_m: float = 0.0) -> np.ndarray:
    """Which segments touch or enter the footprint (grown by ``inflate_m``) at ``pose``, (W,) bool."""
    if len(segments) == 0:
        return np.zeros(0, bool)
    if fp.shape == "circle":
        return distances_to_segments(segments, pose[0], pose[1]) <= fp.radius_m + inflate_m
    return box_overlaps(segments, pose, fp.box_length_m / 2.0 + inflate_m, fp.box_width_m / 2.0 + inflate_m)


class ContactChecker:
    """Overlap tests against a fixed set of segments, with a cheap broad phase.

    After a full test at ``ref`` finds the nearest segment ``D`` away, no pose
    whose centre is within ``D - r_bound`` of ``ref`` can touch a wall
    (``r_bound`` is the footprint's bounding radius), whatever its heading; such
    poses are accepted with one ``hypot``.
    """

    def __init__(self, footprint: FootprintConfig, segments: np.ndarray) -> None:
        self.footprint = footprint
        self.r_bound = footprint.bounding_radius_m()
        self.set_segments(segments)

    def set_segments(self, segments: np.ndarray) -> None:
        """Replace the walls (e.g. when the hospital object appears)."""
        self.segments = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
        self._ref: tuple[float, float] | None = None
        self._margin = 0.0

    def overlapping(self, pose: Pose3) -> np.ndarray:
        """Indices of the segments the footprint touches or enters at ``pose``."""
        return np.flatnonzero(footprint_overlaps(self.segments, pose, self.footprint))

    def is_free(self, pose: Pose3) -> bool:
        """True when the footprint at ``pose`` touches no segment."""
        if len(self.segments) == 0:
            return True
        if self._ref is not None and math.hypot(pose[0] - self._ref[0], pose[1] - self._ref[1]) < self._margin:
            return True
        margin = float(distances_to_segments(self.segments, pose[0], pose[1]).min()) - self.r_bound
        if margin > 0.0:
            self._ref, self._margin = (pose[0], pose[1]), margin
            return True
        self._ref = None
        return not footprint_overlaps(self.segments, pose, self.footprint).any()
