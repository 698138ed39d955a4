"""Worlds: the walls the laser sees and the robot must not hit, plus the task's ground truth.

Frame: world metres and radians; a heading ``a`` is counter-clockwise from +x.
Loading (JSON world files, EMC vector maps, EMC heightmaps) is in this module;
everything refused is a :class:`pico_bt.errors.WorldError` with one line that
names the file, the key and what is wrong.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Pose:
    """A pose in the world frame [m, m, rad]."""

    x: float
    y: float
    a: float


@dataclass
class Room:
    """A ground-truth room: a name and a polygon (K, 2) [m], for scoring only."""

    name: str
    polygon: np.ndarray


@dataclass
class World:
    """A loaded, validated world.

    ``segments`` holds every solid edge the laser sees, walls and cabinet edges
    alike, as rows ``(x1, y1, x2, y2)`` [m]; ``n_walls`` of them (the first ones)
    come from ``walls``, the rest from cabinets. ``object_polygon`` is not in
    ``segments``: it appears only after parking (the simulator adds it).
    """

    name: str
    segments: np.ndarray                      # (W, 4) float64
    n_walls: int
    task: str | None = None                   # "escape-room" | "hospital" | None
    start: Pose | None = None
    finish: np.ndarray | None = None          # (2, 2): a segment
    rooms: list[Room] = field(default_factory=list)
    parking_wall: np.ndarray | None = None    # (2, 2)
    object_polygon: np.ndarray | None = None  # (K, 2)
    hint: dict | None = None
    source: str = "<memory>"                  # the file it came from, for messages

    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) of all segments [m]."""
        pts = self.segments.reshape(-1, 2)
        return float(pts[:, 0].min()), float(pts[:, 1].min()), float(pts[:, 0].max()), float(pts[:, 1].max())
