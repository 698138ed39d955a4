"""An occupancy grid in the start frame: log-odds per cell, updated from every good scan.

The grid is a square of ``size_m`` centred on the start pose; cell ``(i, j)``
(row ``i``, column ``j``) covers ``x in [x0 + j c, x0 + (j + 1) c)`` and
``y in [y0 + i c, y0 + (i + 1) c)`` with ``c = cell_m`` and ``(x0, y0)`` the
grid's lower-left corner. Row index grows with y (the picture is flipped only
when drawn).

One scan (:meth:`OccupancyGrid.update`), as in the inverse sensor model of a
range finder, with the beam's free part rasterised as one polygon:

* free: the star-shaped polygon from the robot through every beam's free end,
  ``r_free = r - free_shrink`` for a reading, ``free_no_return_m`` for a beam
  that saw nothing, and the robot itself for an unknown beam (NaN, self-hit),
  is filled (``cv2.fillPoly``) and its cells lose ``miss_logodds``;
* occupied: the cells of the readings within ``max_range_m`` and of the
  fitted wall segments (drawn as lines, so a wall seen at a grazing angle,
  where readings fall several cells apart, has no holes) gain ``hit_logodds``.

Log-odds are clamped to ``+-clamp_logodds``; a cell is occupied above
``occupied_logodds``, free below ``free_logodds``, unknown otherwise. Only the
window the scan covers is touched, so an update costs what the scan sees, not
what the grid holds.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from pico_bt.common.frames import bounds, columns
from pico_bt.mapping.config import MappingConfig
from pico_bt.perception.scan import beam_directions
from pico_bt.perception.types import ScanPoints

#: cv2 fixed-point shift for sub-cell polygon vertices (coordinates scaled by 2^shift)
_SHIFT = 4


@dataclass(frozen=True)
class Window:
    """A rectangle of cells: rows ``[i0, i1)``, columns ``[j0, j1)``."""

    i0: int
    i1: int
    j0: int
    j1: int

    @property
    def slices(self) -> tuple[slice, slice]:
        return slice(self.i0, self.i1), slice(self.j0, self.j1)

    @property
    def shape(self) -> tuple[int, int]:
        return self.i1 - self.i0, self.j1 - self.j0

    def empty(self) -> bool:
        return self.i1 <= self.i0 or self.j1 <= self.j0


class OccupancyGrid:
    """Log-odds occupancy in the start frame (see the module docstring)."""

    def __init__(self, cfg: MappingConfig) -> None:
        self.cfg = cfg
        self.cell = float(cfg.cell_m)
        n = int(math.ceil(cfg.size_m / self.cell))
        self.n = n
        self.x0 = self.y0 = -0.5 * n * self.cell
        self.logodds = np.zeros((n, n), np.float32)
        self.touched: Window | None = None      # bounding window of every cell ever updated
        self.updates = 0

    # ----------------------------------------------------------------- frames
    def to_cell(self, xy: np.ndarray) -> np.ndarray:
        """Continuous cell coordinates (..., 2) as (column, row) of start-frame points [m]: ``(p - p0) / c``."""
        return (np.asarray(xy, float) - (self.x0, self.y0)) / self.cell

    def index(self, xy: np.ndarray) -> np.ndarray:
        """Integer (row, column) (..., 2) of the cells holding start-frame points (may lie outside the grid)."""
        return np.floor(self.to_cell(xy)).astype(int)[..., ::-1]

    def centre(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Start-frame centres (..., 2) [m] of cells (rows, cols)."""
        return np.stack([self.x0 + (np.asarray(cols) + 0.5) * self.cell,
                         self.y0 + (np.asarray(rows) + 0.5) * self.cell], axis=-1)

    def block_centres(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Start-frame centres (R, C, 2) [m] of the block of cells ``rows`` (R,) x ``cols`` (C,): the values
        :meth:`centre` gives them, each row and column computed once."""
        out = np.empty((len(rows), len(cols), 2))
        out[..., 0] = self.x0 + (np.asarray(cols) + 0.5) * self.cell
        out[..., 1] = (self.y0 + (np.asarray(rows) + 0.5) * self.cell)[:, None]
        return out

    def inside(self, rc: np.ndarray) -> np.ndarray:
        rc = np.asarray(rc)
        return (rc[..., 0] >= 0) & (rc[..., 0] < self.n) & (rc[..., 1] >= 0) & (rc[..., 1] < self.n)

    def window_around(self, xy: np.ndarray, margin_m: float = 0.0) -> Window:
        """The window of cells covering points ``xy`` (N, 2) plus ``margin_m``, clipped to the grid."""
        xy = np.asarray(xy, float).reshape(-1, 2)
        lo, hi = bounds(xy)
        (x_lo, y_lo), (x_hi, y_hi) = lo.tolist(), hi.tolist()
        c = self.cell
        return Window(max(math.floor((y_lo - margin_m - self.y0) / c), 0),
                      min(math.floor((y_hi + margin_m - self.y0) / c) + 1, self.n),
                      max(math.floor((x_lo - margin_m - self.x0) / c), 0),
                      min(math.floor((x_hi + margin_m - self.x0) / c) + 1, self.n))

    def known_window(self, margin_cells: int = 2) -> Window:
        """The window of every cell updated so far, widened by ``margin_cells`` (empty before the first scan)."""
        w = self.touched
        if w is None:
            return Window(0, 0, 0, 0)
        m = margin_cells
        return Window(max(w.i0 - m, 0), min(w.i1 + m, self.n), max(w.j0 - m, 0), min(w.j1 + m, self.n))

    # ----------------------------------------------------------------- update
    def update(self, pose: np.ndarray, points: ScanPoints, segments_robot: np.ndarray | None = None) -> None:
        """One scan taken at ``pose`` (start frame): its points (robot frame: beam angles, ranges, the
        masks of readings and no-returns) and its fitted wall segments (M, 4), rows ``x0, y0, x1, y1``
        in the robot frame."""
        cfg = self.cfg
        pose = np.asarray(pose, float)
        valid = np.asarray(points.valid, bool)
        no_return = np.asarray(points.no_return, bool)
        r = np.where(valid, np.asarray(points.ranges, float), 0.0)
        unit = columns(*beam_directions(points.angles))
        hit = valid & (r <= cfg.max_range_m)
        r_free = np.where(valid, np.clip(r - cfg.free_shrink_m, 0.0, cfg.max_range_m), 0.0)
        r_free = np.where(no_return, cfg.free_no_return_m, r_free)
        c, s = math.cos(pose[2]), math.sin(pose[2])
        rot = np.array([[c, -s], [s, c]])
        free_end = (unit * r_free[:, None]) @ rot.T + pose[:2]
        hits = (unit[hit] * r[hit, None]) @ rot.T + pose[:2]
        poly = np.vstack([pose[:2], free_end, pose[:2]])
        segs = None
        if segments_robot is not None and len(segments_robot):
            seg = np.asarray(segments_robot, float).reshape(-1, 2, 2)
            segs = (seg @ rot.T + pose[:2]).reshape(-1, 4)
        extent = [poly] + ([hits] if len(hits) else []) + ([segs.reshape(-1, 2)] if segs is not None else [])
        win = self.window_around(np.concatenate(extent), margin_m=2 * self.cell)
        if win.empty():
            return
        rows, cols = win.shape
        origin = np.array([win.j0, win.i0], float)
        # one delta image: -miss inside the free polygon, then +hit on readings and fitted walls (drawn last,
        # so a wall's own cell is never counted free)
        delta = np.zeros((rows, cols), np.float32)
        pts = np.rint((self.to_cell(poly) - origin) * (1 << _SHIFT)).astype(np.int32)
        cv2.fillPoly(delta, [pts], -cfg.miss_logodds, lineType=cv2.LINE_8, shift=_SHIFT)
        if len(hits):
            rc = self.index(hits) - np.array([win.i0, win.j0])
            ok = (rc[:, 0] >= 0) & (rc[:, 0] < rows) & (rc[:, 1] >= 0) & (rc[:, 1] < cols)
            delta[rc[ok, 0], rc[ok, 1]] = cfg.hit_logodds
        if segs is not None:
            ends = np.rint((self.to_cell(segs.reshape(-1, 2, 2)) - origin) * (1 << _SHIFT)).astype(np.int32)
            cv2.polylines(delta, list(ends), False, cfg.hit_logodds, thickness=1, lineType=cv2.LINE_8, shift=_SHIFT)
        view = self.logodds[win.slices]
        view += delta
        view.clip(-cfg.clamp_logodds, cfg.clamp_logodds, out=view)
        t = self.touched
        self.touched = win if t is None else Window(min(t.i0, win.i0), max(t.i1, win.i1),
                                                    min(t.j0, win.j0), max(t.j1, win.j1))
        self.updates += 1

    def paint(self, free_polygons: list[np.ndarray], walls: np.ndarray) -> None:
        """Mark polygons (each (K, 2), start frame) free and walls (W, 4) occupied, as if seen often:
        a saved map as a starting grid."""
        pts = [np.asarray(p, float).reshape(-1, 2) for p in free_polygons] + [np.asarray(walls, float).reshape(-1, 2)]
        pts = [p for p in pts if len(p)]
        if not pts:
            return
        win = self.window_around(np.vstack(pts), margin_m=2 * self.cell)
        if win.empty():
            return
        origin = np.array([win.j0, win.i0], float)
        img = np.zeros(win.shape, np.float32)
        polys = [np.rint((self.to_cell(p) - origin) * (1 << _SHIFT)).astype(np.int32) for p in free_polygons if len(p)]
        for poly in polys:        # one at a time: cv2 fills overlapping contours of one call even-odd
            cv2.fillPoly(img, [poly], -self.cfg.clamp_logodds, lineType=cv2.LINE_8, shift=_SHIFT)
        w = np.asarray(walls, float).reshape(-1, 2, 2)
        if len(w):
            ends = np.rint((self.to_cell(w) - origin) * (1 << _SHIFT)).astype(np.int32)
            cv2.polylines(img, list(ends), False, self.cfg.clamp_logodds, thickness=1, lineType=cv2.LINE_8,
                          shift=_SHIFT)
        view = self.logodds[win.slices]
        painted = img != 0
        view[painted] = img[painted]
        t = self.touched
        self.touched = win if t is None else Window(min(t.i0, win.i0), max(t.i1, win.i1),
                                                    min(t.j0, win.j0), max(t.j1, win.j1))

    # ----------------------------------------------------------------- queries
    def occupied(self, win: Window | None = None) -> np.ndarray:
        """Boolean mask of occupied cells (in ``win``, default the whole grid)."""
        l = self.logodds if win is None else self.logodds[win.slices]
        return l > self.cfg.occupied_logodds

    def free(self, win: Window | None = None) -> np.ndarray:
        """Boolean mask of free cells."""
        l = self.logodds if win is None else self.logodds[win.slices]
        return l < self.cfg.free_logodds

    def unknown(self, win: Window | None = None) -> np.ndarray:
        """Boolean mask of cells neither occupied nor free."""
        l = self.logodds if win is None else self.logodds[win.slices]
        return (l <= self.cfg.occupied_logodds) & (l >= self.cfg.free_logodds)

    def occupied_points(self, win: Window | None = None) -> np.ndarray:
        """Start-frame centres (K, 2) of the occupied cells."""
        win = win or Window(0, self.n, 0, self.n)
        i, j = np.nonzero(self.occupied(win))
        return self.centre(i + win.i0, j + win.j0)

    def state_at(self, xy: np.ndarray) -> np.ndarray:
        """Per point (N,): +1 occupied, -1 free, 0 unknown or outside the grid."""
        rc = self.index(np.asarray(xy, float).reshape(-1, 2))
        ok = self.inside(rc)
        out = np.zeros(len(rc), int)
        l = self.logodds[rc[ok, 0], rc[ok, 1]]
        out[ok] = np.where(l > self.cfg.occupied_logodds, 1, np.where(l < self.cfg.free_logodds, -1, 0))
        return out
