"""Shortest paths on the robot's own occupancy grid, kept clear of walls and of what it has not seen.

Planning happens in a window of the map (:meth:`PathPlanner.window`), at a
coarser cell (``cell_m``, a whole number ``k`` of map cells):

1. *clearance*: ``d(p)``, the distance [m] from each map cell to the nearest
   cell that is not known free (occupied, unknown, or on a barrier line: a
   door the robot must not cross), by ``cv2.distanceTransform``;
2. a planning cell's clearance is the smallest ``d`` of its map cells; it is
   *traversable* when that is at least ``min_clearance_m``;
3. Dijkstra over the traversable cells, 8-connected (``scipy.sparse.csgraph``),
   from the robot; a step of length ``l`` between cells of clearance ``c_a``
   and ``c_b`` costs ``l (1 + (w(c_a) + w(c_b)) / 2)``, with
   ``w(c) = clearance_cost * max(0, 1 - c / preferred_clearance_m)``, so paths
   keep to the middle of free space;
4. the path to a goal follows the predecessors back, then is shortened: a
   waypoint is dropped when the straight line between its neighbours keeps
   ``min_clearance_m`` all along (sampled every half map cell).

Everything is in the start frame [m].
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from pico_bt.common.frames import norm, norms
from pico_bt.mapping.grid import OccupancyGrid, Window
from pico_bt.navigation.config import NavigationConfig

#: the 8-connected steps (drow, dcol, length in cells); the other four are their reverses
_STEPS = ((0, 1, 1.0), (1, 0, 1.0), (1, 1, math.sqrt(2.0)), (1, -1, math.sqrt(2.0)))


@dataclass
class PlanGrid:
    """The clearance of a window of the map, fine (map cells) and coarse (planning cells)."""

    win: Window              # in map cells; a whole number of planning cells
    k: int                   # map cells per planning cell
    cell_m: float            # planning cell [m]
    x0: float                # start-frame corner of the window [m]
    y0: float
    clearance: np.ndarray    # (rows, cols) map-cell clearance [m]
    coarse: np.ndarray       # (rows / k, cols / k) planning-cell clearance [m]

    def cell_of(self, xy: np.ndarray) -> np.ndarray:
        """(row, col) planning cells of start-frame points (..., 2)."""
        xy = np.asarray(xy, float)
        return np.stack([np.floor((xy[..., 1] - self.y0) / self.cell_m), np.floor((xy[..., 0] - self.x0) / self.cell_m)],
                        axis=-1).astype(int)

    def centre_of(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        return np.stack([self.x0 + (np.asarray(cols) + 0.5) * self.cell_m,
                         self.y0 + (np.asarray(rows) + 0.5) * self.cell_m], axis=-1)

    def clearance_at(self, xy: np.ndarray) -> np.ndarray:
        """Map-cell clearance [m] at start-frame points (N, 2); 0 outside the window."""
        xy = np.asarray(xy, float).reshape(-1, 2)
        fine = self.cell_m / self.k
        r = np.floor((xy[:, 1] - self.y0) / fine).astype(int)
        c = np.floor((xy[:, 0] - self.x0) / fine).astype(int)
        ok = (r >= 0) & (r < self.clearance.shape[0]) & (c >= 0) & (c < self.clearance.shape[1])
        out = np.zeros(len(xy))
        out[ok] = self.clearance[r[ok], c[ok]]
        return out

    def line_clear(self, a: np.ndarray, b: np.ndarray, min_clearance_m: float) -> bool:
        """Does the straight line a -> b keep ``min_clearance_m`` all along (sampled every half map cell)?"""
        a, b = np.asarray(a, float), np.asarray(b, float)
        n = max(2, int(math.ceil(norm(b - a) / (0.5 * self.cell_m / self.k))) + 1)
        t = np.linspace(0.0, 1.0, n)[:, None]
        return bool(np.all(self.clearance_at(a + t * (b - a)) >= min_clearance_m))

    def lines_clear(self, a: np.ndarray, b: np.ndarray, min_clearance_m: float) -> np.ndarray:
        """:meth:`line_clear` for the lines ``a -> b_j`` from one point ``a`` (2,) to each of ``b`` (J, 2) at
        once: the same samples, one clearance lookup for all of them. Returns (J,) bool."""
        a, b = np.asarray(a, float), np.asarray(b, float).reshape(-1, 2)
        if len(b) == 0:
            return np.zeros(0, bool)
        d = b - a
        n = np.maximum(2, np.ceil(norms(d) / (0.5 * self.cell_m / self.k)).astype(int) + 1)   # samples per line
        line = np.repeat(np.arange(len(b)), n)
        start = np.concatenate([[0], np.cumsum(n)[:-1]])
        k = np.arange(len(line)) - start[line]                  # sample index along its line
        t = k * (1.0 / (n - 1))[line]                          # as np.linspace: k * step, the last one exactly 1
        t[start + n - 1] = 1.0
        ok = self.clearance_at(a + t[:, None] * d[line]) >= min_clearance_m
        return np.logical_and.reduceat(ok, start)


@dataclass
class DistanceField:
    """Dijkstra from one start over a :class:`PlanGrid`: cost to every planning cell (inf: unreachable)."""

    grid: PlanGrid
    cost: np.ndarray         # (rows, cols) [m, weighted]
    pred: np.ndarray         # (rows * cols,) predecessor flat index, -9999 at the start and unreachable
    start: np.ndarray        # (2,) the start point [m]
    start_cell: tuple[int, int]

    def reachable(self) -> np.ndarray:
        return np.isfinite(self.cost)


class PathPlanner:
    """Grid planning on an :class:`~pico_bt.mapping.grid.OccupancyGrid` (see the module docstring)."""

    def __init__(self, grid: OccupancyGrid, cfg: NavigationConfig) -> None:
        self.map = grid
        self.cfg = cfg
        self.k = max(1, int(round(cfg.cell_m / grid.cell)))
        self.cell_m = self.k * grid.cell

    def window(self, points: np.ndarray, barriers: np.ndarray | None = None) -> PlanGrid:
        """The clearance of the window covering ``points`` (N, 2) plus ``margin_m``, with ``barriers``
        (B, 4) segments (start frame) drawn as obstacles."""
        g = self.map
        w = g.window_around(np.asarray(points, float).reshape(-1, 2), self.cfg.margin_m)
        k = self.k
        # snap to whole planning cells inside the grid
        i0, j0 = (w.i0 // k) * k, (w.j0 // k) * k
        i1 = min(i0 + max(1, -(-(w.i1 - i0) // k)) * k, (g.n // k) * k)
        j1 = min(j0 + max(1, -(-(w.j1 - j0) // k)) * k, (g.n // k) * k)
        win = Window(i0, i1, j0, j1)
        free = g.free(win).astype(np.uint8)
        if barriers is not None and len(barriers):
            pts = g.to_cell(np.asarray(barriers, float).reshape(-1, 2, 2)) - np.array([win.j0, win.i0])
            pts = np.rint(pts * 16).astype(np.int32)
            cv2.polylines(free, list(pts), False, 0, thickness=2, lineType=cv2.LINE_8, shift=4)
        clear = cv2.distanceTransform(free, cv2.DIST_L2, 5).astype(float) * g.cell
        rows, cols = clear.shape
        coarse = clear.reshape(rows // k, k, cols // k, k).min(axis=(1, 3))
        x0, y0 = g.x0 + win.j0 * g.cell, g.y0 + win.i0 * g.cell
        return PlanGrid(win, k, self.cell_m, x0, y0, clear, coarse)

    def distances(self, pg: PlanGrid, start: np.ndarray, search_m: float = 0.6) -> DistanceField | None:
        """Dijkstra from ``start`` [m]; a start on a cell that is not traversable (the robot close to a
        wall) begins at the traversable cell nearest to it within ``search_m``. None if there is none."""
        cfg = self.cfg
        ok = pg.coarse >= cfg.min_clearance_m
        rows, cols = ok.shape
        start = np.asarray(start, float)
        start_cell = pg.cell_of(start)
        r, c = np.nonzero(ok)
        if len(r) == 0:
            return None
        if not (0 <= start_cell[0] < rows and 0 <= start_cell[1] < cols and ok[start_cell[0], start_cell[1]]):
            d = np.hypot(r - start_cell[0], c - start_cell[1]) * pg.cell_m
            i = int(np.argmin(d))
            if d[i] > search_m:
                return None
            start_cell = np.array([r[i], c[i]])
        idx = np.full((rows, cols), -1)
        idx[ok] = np.arange(len(r))
        w = cfg.clearance_cost * np.clip(1.0 - pg.coarse / cfg.preferred_clearance_m, 0.0, 1.0)
        src, dst, weight = [], [], []
        pad = np.pad(idx, 1, constant_values=-1)
        wpad = np.pad(w, 1)
        for dr, dc, length in _STEPS:
            nb = pad[1 + dr:1 + dr + rows, 1 + dc:1 + dc + cols]
            m = ok & (nb >= 0)
            wn = wpad[1 + dr:1 + dr + rows, 1 + dc:1 + dc + cols]
            step = length * pg.cell_m * (1.0 + 0.5 * (w[m] + wn[m]))
            src += [idx[m], nb[m]]
            dst += [nb[m], idx[m]]
            weight += [step, step]
        n = len(r)
        graph = csr_matrix((np.concatenate(weight), (np.concatenate(src), np.concatenate(dst))), shape=(n, n))
        s = int(idx[start_cell[0], start_cell[1]])
        cost_nodes, pred_nodes = dijkstra(graph, directed=True, indices=s, return_predecessors=True)
        cost = np.full((rows, cols), np.inf)
        cost[ok] = cost_nodes
        flat = np.flatnonzero(ok.ravel())                     # node -> flat cell index
        pred = np.full(rows * cols, -9999)
        has = pred_nodes >= 0
        pred[flat[has]] = flat[pred_nodes[has]]
        return DistanceField(pg, cost, pred, start, (int(start_cell[0]), int(start_cell[1])))

    def nearest_reachable(self, field: DistanceField, goal: np.ndarray, within_m: float) -> np.ndarray | None:
        """The centre [m] of the reachable planning cell nearest to ``goal``, if one lies within ``within_m``."""
        r, c = np.nonzero(field.reachable())
        if len(r) == 0:
            return None
        xy = field.grid.centre_of(r, c)
        d = norms(xy - np.asarray(goal, float))
        i = int(np.argmin(d))
        return xy[i] if d[i] <= within_m else None

    def path(self, field: DistanceField, goal: np.ndarray) -> np.ndarray | None:
        """Waypoints (K, 2) [m] from the field's start to ``goal`` (its cell must be reachable), shortened;
        the last waypoint is ``goal`` itself. None when the goal cell cannot be reached."""
        pg = field.grid
        rows, cols = pg.coarse.shape
        gc = pg.cell_of(np.asarray(goal, float))
        if not (0 <= gc[0] < rows and 0 <= gc[1] < cols) or not np.isfinite(field.cost[gc[0], gc[1]]):
            return None
        cells = [int(gc[0] * cols + gc[1])]
        start_flat = field.start_cell[0] * cols + field.start_cell[1]
        while cells[-1] != start_flat:
            p = int(field.pred[cells[-1]])
            if p < 0:
                return None
            cells.append(p)
        cells = np.array(cells[::-1])
        pts = pg.centre_of(cells // cols, cells % cols)
        pts = np.vstack([field.start, pts[1:-1], np.asarray(goal, float)]) if len(pts) > 1 \
            else np.vstack([field.start, np.asarray(goal, float)])
        return self.shorten(pg, pts)

    def shorten(self, pg: PlanGrid, pts: np.ndarray) -> np.ndarray:
        """Drop waypoints while the straight line past them keeps ``min_clearance_m`` (greedy, from the start)."""
        out = [pts[0]]
        i = 0
        while i < len(pts) - 1:
            clear = np.flatnonzero(pg.lines_clear(pts[i], pts[i + 2:], self.cfg.min_clearance_m))
            j = i + 2 + int(clear[-1]) if len(clear) else i + 1     # the farthest waypoint in straight sight
            out.append(pts[j])
            i = j
        return np.asarray(out)
