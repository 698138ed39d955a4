"""Grid and line checks shared by the world generators.

* :class:`Grid`: clearance on a grid over the world, for leaks (a point robot
  cannot step from the inside to the frame) and reachability (the robot's disc).
* :func:`swept_clearance`: how close walls come to the disc moved along a segment.
* :func:`uncovered_lengths`: how much of segments the collinear parts of others leave uncovered.
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import cv2
import numpy as np

from sim.geometry import clearance, points_in_polygon, segment_segment_distance
from sim.world import World

_TINY_M2 = 1e-300                           # a zero-length segment is its first point


@dataclass(frozen=True)
class CheckConfig:
    """Grid checks of a world: leaks (a point robot) and passability (the robot's disc)."""

    cell_m: float = 0.05
    leak_clearance_m: float = 0.04         # > cell/sqrt(2): the grid cannot step through a wall
    robot_radius_m: float = 0.2
    passage_margin_m: float = 0.05         # escape room: the disc must get this far past its radius beyond the finish
    door_margin_m: float = 0.02            # hospital: a door leaves the disc this much each side (a 0.5 m door: 0.05)
    door_approach_m: float = 0.5           # hospital: the disc sweeps through a door from this far before to after
    join_cells: int = 3                    # a point joins the grid through a free cell at most this many cells away
    pocket_max_m2: float = 0.05            # hospital: free area of a room the disc is not proven to reach, tolerated
    tolerance_m: float = 1e-6              # lengths this close count as equal, points this close to a line lie on it
    frame_margin_m: float = 0.5            # grid border outside the world's bounds


def line_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Distance from p to the infinite line through a and b: |cross(b - a, p - a)| / |b - a|."""
    e = b - a
    return abs(float(e[0] * (p[1] - a[1]) - e[1] * (p[0] - a[0]))) / float(np.linalg.norm(e))


def swept_clearance(a: np.ndarray, b: np.ndarray, segments: np.ndarray) -> float:
    """Distance [m] from the segment ``a b`` to the nearest of ``segments`` (W, 4); ``inf`` without any.

    The disc of radius r moved from a to b touches no wall exactly when this is >= r
    (see :func:`sim.geometry.segment_segment_distance`).
    """
    s = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    if len(s) == 0:
        return math.inf
    d = segment_segment_distance(np.asarray(a, float)[None], np.asarray(b, float)[None], s[:, :2], s[:, 2:])
    return float(d.min())


def uncovered_lengths(segs: np.ndarray, covers: np.ndarray, tol_m: float) -> np.ndarray:
    """Length [m] (M,) of each segment (M, 4) left over by the collinear parts of ``covers`` (K, 4).

    A cover counts for segment ``a b`` when both its end points lie within
    ``tol_m`` of the line through a and b; it covers the interval of the
    parameter ``t = (p - a) . u`` (``u = (b - a) / |b - a|``) between its end
    points' projections, clipped to ``[0, |b - a|]``.
    """
    s = np.asarray(segs, dtype=np.float64).reshape(-1, 4)
    c = np.asarray(covers, dtype=np.float64).reshape(-1, 4)
    a = s[:, :2]
    length = np.hypot(*(s[:, 2:] - a).T)
    u = (s[:, 2:] - a) / length[:, None]
    ends = c.reshape(1, -1, 2, 2) - a[:, None, None, :]                       # (M, K, 2 ends, xy)
    off = np.abs(ends[..., 0] * u[:, None, None, 1] - ends[..., 1] * u[:, None, None, 0])
    t = np.einsum("mkex,mx->mke", ends, u)
    lo = np.clip(t.min(axis=2), 0.0, length[:, None])
    hi = np.clip(t.max(axis=2), 0.0, length[:, None])
    use = np.all(off <= tol_m, axis=2) & (hi > lo)
    out = np.empty(len(s))
    for m in range(len(s)):
        left, cur = 0.0, 0.0
        for x, y in sorted(zip(lo[m, use[m]].tolist(), hi[m, use[m]].tolist())):
            left += max(x - cur, 0.0)
            cur = max(cur, y)
        out[m] = left + max(float(length[m]) - cur, 0.0)
    return out


class Grid:
    """Clearance on a grid over the world (plus a frame margin), for connectivity checks.

    Cell centres are exact points; ``clear`` is their exact distance to the
    nearest segment, or, with ``cap_m``, ``min(distance, cap_m)`` (each segment
    then visits only the cells within ``cap_m`` of its bounding box, which is
    far cheaper on large worlds; thresholds below ``cap_m`` stay exact).
    """

    def __init__(self, world: World, config: CheckConfig, cap_m: float = math.inf):
        xmin, ymin, xmax, ymax = world.bounds()
        m, c = config.frame_margin_m, config.cell_m
        self.xs = np.arange(xmin - m, xmax + m + c, c)
        self.ys = np.arange(ymin - m, ymax + m + c, c)
        gx, gy = np.meshgrid(self.xs, self.ys, indexing="ij")
        self.points = np.column_stack([gx.ravel(), gy.ravel()])
        self.shape = gx.shape
        self.cell = c
        self.cap_m = cap_m
        self.join_cells = config.join_cells
        self.segments = np.asarray(world.segments, dtype=np.float64)
        self.clear = self._clearance(self.segments)
        self._cache: dict[float, np.ndarray] = {}

    def _clearance(self, segments: np.ndarray) -> np.ndarray:
        """Distance (N,) of every cell centre to ``segments``, capped at ``cap_m``."""
        if not math.isfinite(self.cap_m):
            return clearance(self.points, segments)
        out = np.full(self.shape, self.cap_m)
        cap, xs, ys = self.cap_m, self.xs.tolist(), self.ys.tolist()
        for x1, y1, x2, y2 in np.asarray(segments, dtype=np.float64).reshape(-1, 4).tolist():
            i0, i1 = bisect.bisect_left(xs, min(x1, x2) - cap), bisect.bisect_right(xs, max(x1, x2) + cap)
            j0, j1 = bisect.bisect_left(ys, min(y1, y2) - cap), bisect.bisect_right(ys, max(y1, y2) + cap)
            if i1 > i0 and j1 > j0:
                # point_segment_distance, written out for one segment against a window of cells
                qx, qy = self.xs[i0:i1, None] - x1, self.ys[None, j0:j1] - y1
                ex, ey = x2 - x1, y2 - y1
                t = np.minimum(np.maximum((qx * ex + qy * ey) / max(ex * ex + ey * ey, _TINY_M2), 0.0), 1.0)
                win = out[i0:i1, j0:j1]
                np.minimum(win, np.hypot(qx - t * ex, qy - t * ey), out=win)
        return out.ravel()

    def with_segments(self, extra: np.ndarray) -> "Grid":
        """The same grid with ``extra`` segments (W, 4) added to the walls."""
        out = object.__new__(Grid)
        out.__dict__.update(self.__dict__)
        extra = np.asarray(extra, dtype=np.float64).reshape(-1, 4)
        out.segments = np.vstack([self.segments, extra])
        out.clear = np.minimum(self.clear, self._clearance(extra))
        out._cache = {}
        return out

    def inside(self, polygon: np.ndarray) -> np.ndarray:
        """True (N,) for the cell centres inside ``polygon`` (only those in its bounding box are tested)."""
        lo, hi = np.asarray(polygon).min(axis=0), np.asarray(polygon).max(axis=0)
        i0, i1 = np.searchsorted(self.xs, [lo[0], hi[0]], side="right")
        j0, j1 = np.searchsorted(self.ys, [lo[1], hi[1]], side="right")
        out = np.zeros(self.shape, dtype=bool)
        gx, gy = np.meshgrid(self.xs[i0:i1], self.ys[j0:j1], indexing="ij")
        out[i0:i1, j0:j1] = points_in_polygon(np.column_stack([gx.ravel(), gy.ravel()]),
                                              polygon).reshape(gx.shape)
        return out.ravel()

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

    # ------------------------------------------------------------------ proofs for the robot's disc

    def disc_threshold_m(self, radius_m: float) -> float:
        """Clearance a cell needs so the disc of ``radius_m`` provably moves to every free 8-neighbour.

        Clearance is 1-Lipschitz, so on the step ``p q`` (``|p q| <= cell sqrt 2``)
        it stays above ``(c_p + c_q - |p q|) / 2``; with ``c_p, c_q > r + cell / sqrt 2``
        that is above ``r``.
        """
        return radius_m + self.cell / math.sqrt(2.0)

    def disc_labels(self, radius_m: float) -> np.ndarray:
        """Components (grid shape, 0 = blocked) of the cells the disc of ``radius_m`` moves between."""
        return self._labels(self.disc_threshold_m(radius_m))

    def join(self, points: np.ndarray, radius_m: float) -> np.ndarray:
        """For each point (P, 2), the label of a free cell the disc of ``radius_m`` reaches from it in a
        straight line; 0 where none does.

        Free cells ``q`` up to ``join_cells`` away are tried, nearest first. The
        move from ``p`` is free when ``(c_p + c_q - |p q|) / 2 >= radius_m``
        (clearance is 1-Lipschitz; the grid's ``c_q`` is never above the
        truth), else when :func:`swept_clearance` of it is at least ``radius_m``.
        """
        labels = self.disc_labels(radius_m)
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        c_p = clearance(pts, self.segments)
        k = self.join_cells
        di, dj = np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1), indexing="ij")
        out = np.zeros(len(pts), dtype=int)
        for m, p in enumerate(pts):
            i, j = self._cell(p)
            ii, jj = (i + di).ravel(), (j + dj).ravel()
            keep = (ii >= 0) & (ii < self.shape[0]) & (jj >= 0) & (jj < self.shape[1])
            ii, jj = ii[keep], jj[keep]
            free = labels[ii, jj] > 0
            ii, jj = ii[free], jj[free]
            cells = np.column_stack([self.xs[ii], self.ys[jj]])
            dist = np.hypot(*(cells - p).T)
            c_q = self.clear.reshape(self.shape)[ii, jj]
            for n in np.argsort(dist, kind="stable"):
                if (c_p[m] + c_q[n] - dist[n]) / 2.0 >= radius_m or \
                        swept_clearance(p, cells[n], self.segments) >= radius_m:
                    out[m] = labels[ii[n], jj[n]]
                    break
        return out


def linked(start: int, links: list[tuple[int, int]]) -> set[int]:
    """The labels reached from ``start`` when each pair in ``links`` joins two labels (0 joins nothing)."""
    nbrs: dict[int, set[int]] = {}
    for a, b in links:
        if a > 0 and b > 0:
            nbrs.setdefault(a, set()).add(b)
            nbrs.setdefault(b, set()).add(a)
    seen, todo = {start}, [start]
    while todo:
        for b in nbrs.get(todo.pop(), ()):
            if b not in seen:
                seen.add(b)
                todo.append(b)
    return seen if start > 0 else set()
