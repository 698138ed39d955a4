"""Grid checks shared by the world generators: leaks (a point robot) and passability (the robot's disc)."""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from sim.geometry import clearance
from sim.world import World


@dataclass(frozen=True)
class CheckConfig:
    """Grid checks of a world: leaks (a point robot) and passability (the robot's disc)."""

    cell_m: float = 0.05
    leak_clearance_m: float = 0.04         # > cell/sqrt(2): the grid cannot step through a wall
    robot_radius_m: float = 0.2
    passage_margin_m: float = 0.05         # hospital doors: radius + margin must fit
    frame_margin_m: float = 0.5            # grid border outside the world's bounds



def line_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Distance from p to the infinite line through a and b: |cross(b - a, p - a)| / |b - a|."""
    e = b - a
    return abs(float(e[0] * (p[1] - a[1]) - e[1] * (p[0] - a[0]))) / float(np.linalg.norm(e))


class Grid:
    """Clearance on a grid over the world (plus a frame margin), for connectivity checks."""

    def __init__(self, world: World, config: CheckConfig):
        xmin, ymin, xmax, ymax = world.bounds()
        m, c = config.frame_margin_m, config.cell_m
        self.xs = np.arange(xmin - m, xmax + m + c, c)
        self.ys = np.arange(ymin - m, ymax + m + c, c)
        gx, gy = np.meshgrid(self.xs, self.ys, indexing="ij")
        self.points = np.column_stack([gx.ravel(), gy.ravel()])
        self.clear = clearance(self.points, world.segments)
        self.shape = gx.shape
        self.cell = c
        self._cache: dict[float, np.ndarray] = {}

    def with_segments(self, extra: np.ndarray) -> "Grid":
        """The same grid with ``extra`` segments (W, 4) added to the walls."""
        out = object.__new__(Grid)
        out.__dict__.update(self.__dict__)
        out.clear = np.minimum(self.clear, clearance(self.points, extra))
        out._cache = {}
        return out

    def _labels(self, radius_m: float) -> np.ndarray:
        if radius_m not in self._cache:
            free = (self.clear > radius_m).reshape(self.shape).astype(np.uint8)
            self._cache[radius_m] = cv2.connectedComponents(free, connectivity=8)[1]
        return self._cache[radius_m]

    def _cell(self, xy: np.ndarray) -> tuple[int, int]:
        return int(round((xy[0] - self.xs[0]) / self.cell)), int(round((xy[1] - self.ys[0]) / self.cell))

    def _label_at(self, labels: np.ndarray, xy: np.ndarray, radius_m: float) -> int:
        """Label of the free cell nearest xy (the cell of xy itself may be blocked by the grid's rounding)."""
        i, j = self._cell(xy)
        win = labels[max(i - 1, 0):i + 2, max(j - 1, 0):j + 2]
        vals = win[win > 0]
        return int(vals[0]) if len(vals) else 0

    def reaches_frame(self, xy: np.ndarray, radius_m: float) -> bool:
        labels = self._labels(radius_m)
        lab = self._label_at(labels, xy, radius_m)
        frame = np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]])
        return lab > 0 and bool(np.any(frame == lab))

    def connected(self, a: np.ndarray, b: np.ndarray, radius_m: float) -> bool:
        labels = self._labels(radius_m)
        la, lb = self._label_at(labels, a, radius_m), self._label_at(labels, b, radius_m)
        return la > 0 and la == lb
