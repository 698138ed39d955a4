"""The wall map: every scan's fitted wall segments, merged in the start frame into straight walls.

Each wall keeps the second moments of the wall length merged into it, so
its line is the total-least-squares fit of all of it, whatever its
orientation (no ``y = ax + b``). A segment from ``p`` to ``q`` of length
``L`` (uniform along its length) adds::

    m   += L
    S1  += L (p + q) / 2
    S2  += L ((p p^T + q q^T) / 3 + (p q^T + q p^T) / 6)      (= integral of r r^T over the segment)

and the wall's line goes through the centroid ``c = S1 / m`` along the major
eigenvector ``u`` of the scatter ``S2 / m - c c^T``; its extent is the range of
the merged end points projected on ``u``.

A new segment merges into the wall whose direction is within
``wall_merge_angle_rad``, whose line both its ends lie within
``wall_merge_offset_m`` of, and whose extent it overlaps or continues across
at most ``wall_merge_gap_m`` (a door is wider: its jambs stay two walls).
Every ``wall_consolidate_scans`` scans, walls that have grown into each other merge. A wall is
reported once ``wall_min_sightings`` scans have added to it.
"""
from __future__ import annotations

import math

import numpy as np

from pico_bt.common.frames import columns, norms
from pico_bt.mapping.config import MappingConfig


def segment_moments(p: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(m (N,), S1 (N, 2), S2 (N, 2, 2)) of segments ``p -> q`` (N, 2), see the module docstring."""
    p, q = np.asarray(p, float), np.asarray(q, float)
    m = norms(q - p)
    s1 = m[:, None] * 0.5 * (p + q)
    pp = p[:, :, None] * p[:, None, :]
    qq = q[:, :, None] * q[:, None, :]
    pq = p[:, :, None] * q[:, None, :]
    s2 = m[:, None, None] * ((pp + qq) / 3.0 + (pq + np.transpose(pq, (0, 2, 1))) / 6.0)
    return m, s1, s2


def lines_of(m: np.ndarray, s1: np.ndarray, s2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(centroids c (K, 2), unit directions u (K, 2)) of the total-least-squares lines of moments.

    With the scatter ``C = S2 / m - c c^T``, the major axis has the angle
    ``theta = atan2(2 C_xy, C_xx - C_yy) / 2`` (the closed form of the 2 x 2 eigenvector).
    """
    c = s1 / m[:, None]
    cxx = s2[:, 0, 0] / m - c[:, 0] ** 2
    cyy = s2[:, 1, 1] / m - c[:, 1] ** 2
    cxy = s2[:, 0, 1] / m - c[:, 0] * c[:, 1]
    theta = 0.5 * np.arctan2(2.0 * cxy, cxx - cyy)
    return c, columns(np.cos(theta), np.sin(theta))


def qualifies(centroid: np.ndarray, direction: np.ndarray, ends: np.ndarray, p: np.ndarray, q: np.ndarray,
              cfg: MappingConfig) -> tuple[np.ndarray, np.ndarray]:
    """(ok (K, N) bool, offset (K, N) [m]): may segment ``p_i -> q_i`` (N, 2 each) merge into wall k?

    Walls are given by their centroids (K, 2), unit directions ``u`` (K, 2) and
    end points (K, 2, 2). Segment i qualifies for wall k when
    ``|u_k . unit(q_i - p_i)| >= cos(wall_merge_angle_rad)``, both ends lie within
    ``wall_merge_offset_m`` of the wall's line (``|n_k . (x - c_k)|``, ``n_k``
    the normal), and along ``u_k`` the gap between the wall's extent and the
    segment's is at most ``wall_merge_gap_m``; of those, the wall whose line is
    nearest (the sum of the two offsets) wins.
    """
    d = q - p
    ud = d / np.maximum(norms(d)[..., None], 1e-12)      # (N, 2)
    u = direction                                                              # (K, 2)
    normal = columns(-u[:, 1], u[:, 0])
    cos_ok = np.abs(u @ ud.T) >= math.cos(cfg.wall_merge_angle_rad)           # (K, N)
    nc = np.sum(normal * centroid, axis=1)[:, None]
    off_p, off_q = np.abs(normal @ p.T - nc), np.abs(normal @ q.T - nc)
    near = (off_p <= cfg.wall_merge_offset_m) & (off_q <= cfg.wall_merge_offset_m)
    t_ends = np.einsum("kij,kj->ki", ends - centroid[:, None, :], u)
    lo, hi = t_ends.min(axis=1)[:, None], t_ends.max(axis=1)[:, None]
    cu = np.sum(centroid * u, axis=1)[:, None]
    tp, tq = u @ p.T - cu, u @ q.T - cu                                        # (K, N)
    gap = np.maximum(np.minimum(tp, tq) - hi, lo - np.maximum(tp, tq))
    return cos_ok & near & (gap <= cfg.wall_merge_gap_m), off_p + off_q


class WallMap:
    """Walls in the start frame, merged from scan segments (see the module docstring)."""

    def __init__(self, cfg: MappingConfig) -> None:
        self.cfg = cfg
        self.m = np.zeros(0)
        self.s1 = np.zeros((0, 2))
        self.s2 = np.zeros((0, 2, 2))
        self.centroid = np.zeros((0, 2))
        self.direction = np.zeros((0, 2))
        self.ends = np.zeros((0, 2, 2))      # the extent on the line: its two end points
        self.sightings = np.zeros(0, int)    # scans that added to the wall
        self.scans = 0

    def __len__(self) -> int:
        return len(self.m)

    # ----------------------------------------------------------------- updates
    def add_scan(self, p: np.ndarray, q: np.ndarray) -> None:
        """One scan's wall segments ``p -> q`` (N, 2 each), start frame: each merges into the wall whose
        line is nearest among those it qualifies for (:func:`qualifies`), or starts a wall.

        Every ``wall_consolidate_scans`` scans, walls that have grown into each other merge.
        """
        self.scans += 1
        p, q = np.asarray(p, float).reshape(-1, 2), np.asarray(q, float).reshape(-1, 2)
        keep = norms(q - p) >= self.cfg.wall_min_length_m
        p, q = p[keep], q[keep]
        if len(p):
            target = np.full(len(p), -1)
            if len(self):
                ok, offset = qualifies(self.centroid, self.direction, self.ends, p, q, self.cfg)
                best = np.argmin(np.where(ok, offset, np.inf), axis=0)
                target = np.where(ok.any(axis=0), best, -1)
            hit = target >= 0
            if hit.any():
                self._merge_into(target[hit], *segment_moments(p[hit], q[hit]), np.stack([p[hit], q[hit]], axis=1))
                touched = np.unique(target[hit])
                self.sightings[touched] += 1
            if (~hit).any():
                self._start(p[~hit], q[~hit])
        if self.scans % self.cfg.wall_consolidate_scans == 0:
            self.consolidate()

    def _start(self, p: np.ndarray, q: np.ndarray) -> None:
        m, s1, s2 = segment_moments(p, q)
        self.m = np.append(self.m, m)
        self.s1 = np.vstack([self.s1, s1])
        self.s2 = np.concatenate([self.s2, s2])
        self.centroid = np.vstack([self.centroid, 0.5 * (p + q)])
        self.direction = np.vstack([self.direction, (q - p) / norms(q - p)[..., None]])
        self.ends = np.concatenate([self.ends, np.stack([p, q], axis=1)])
        self.sightings = np.append(self.sightings, np.ones(len(p), int))

    def _merge_into(self, k: np.ndarray, m: np.ndarray, s1: np.ndarray, s2: np.ndarray, ends: np.ndarray) -> None:
        """Add the moments of pieces (N) to walls ``k`` (N,), refit those walls, stretch their ends over
        the pieces' ``ends`` (N, 2, 2)."""
        np.add.at(self.m, k, m)
        np.add.at(self.s1, k, s1)
        np.add.at(self.s2, k, s2)
        touched = np.unique(k)
        c, u = lines_of(self.m[touched], self.s1[touched], self.s2[touched])
        t_old = np.einsum("kij,kj->ki", self.ends[touched] - c[:, None, :], u)        # (T, 2)
        lo, hi = t_old.min(axis=1), t_old.max(axis=1)
        pos = np.searchsorted(touched, k)
        t_new = np.einsum("nij,nj->ni", ends - c[pos][:, None, :], u[pos])              # (N, 2)
        np.minimum.at(lo, pos, t_new.min(axis=1))
        np.maximum.at(hi, pos, t_new.max(axis=1))
        self.centroid[touched], self.direction[touched] = c, u
        self.ends[touched] = np.stack([c + lo[:, None] * u, c + hi[:, None] * u], axis=1)

    def consolidate(self, passes: int = 3) -> None:
        """Merge walls that have grown into each other: a wall whose two ends qualify as a segment for
        another wall (:func:`qualifies`) merges into it (the longer one keeps its place).

        Each pass merges disjoint pairs, nearest lines first; at most ``passes`` passes per call (what
        is left merges at the next call), so one call stays cheap.
        """
        for _ in range(passes):
            if len(self) < 2:
                return
            ok, offset = qualifies(self.centroid, self.direction, self.ends, self.ends[:, 0], self.ends[:, 1],
                                   self.cfg)
            np.fill_diagonal(ok, False)
            if not ok.any():
                return
            pairs = np.argwhere(ok)
            pairs = pairs[np.argsort(offset[ok], kind="stable")]
            used = np.zeros(len(self), bool)
            gone = []
            for keep, drop in pairs:
                if used[keep] or used[drop]:
                    continue
                if self.m[drop] > self.m[keep]:
                    keep, drop = drop, keep
                used[keep] = used[drop] = True
                self._merge_into(np.array([keep]), self.m[drop:drop + 1], self.s1[drop:drop + 1],
                                 self.s2[drop:drop + 1], self.ends[drop:drop + 1])
                self.sightings[keep] += self.sightings[drop]
                gone.append(drop)
            self._drop(np.array(gone))

    def _drop(self, rows: np.ndarray) -> None:
        keep = np.ones(len(self), bool)
        keep[rows] = False
        for name in ("m", "s1", "s2", "centroid", "direction", "ends", "sightings"):
            setattr(self, name, getattr(self, name)[keep])

    # ----------------------------------------------------------------- queries
    def walls(self, min_sightings: int | None = None) -> np.ndarray:
        """The mapped walls (K, 4), rows ``x0, y0, x1, y1`` (start frame), seen in enough scans."""
        n = self.cfg.wall_min_sightings if min_sightings is None else min_sightings
        keep = self.sightings >= n
        return self.ends[keep].reshape(-1, 4).copy()
