"""A map of wall-line landmarks in the odometry (start) frame: long straight walls the pose is corrected on.

Corners are rare in a hallway (a door post of a thin wall is a wall end, not a
corner), walls are everywhere. A long fitted wall segment fixes two of the
pose's three degrees of freedom: the heading, through its direction, and
the distance across it. A line is ``{p : n . p = d}`` with unit normal ``n``
(``|n| = 1``); its extent is the range of the merged ends projected on it.

Life of a line (:func:`update_lines`), as of a corner landmark
(:mod:`pico_bt.localisation.corners`): a wall segment at least ``line_min_length_m``
long, seen for the first time, starts a tentative line when the estimate
is sure enough of it; consistent sightings average it (normal and offset,
weighted by length) until ``line_confirm_sightings`` confirm and freeze it.
Only confirmed lines correct the pose. Its extent keeps growing with what
is seen of it, so that association knows where the wall is.

Association (:func:`associate_lines`): a segment (map frame, through the
current estimate) and a line are the same wall when their normals are within
``line_angle_gate_rad`` (either sign), the segment's midpoint lies within
``line_offset_gate_m`` of the line, and along the line the segment overlaps
its extent or continues it across at most ``line_extent_gap_m``. The nearest
line (by offset) wins; each line takes at most one segment per scan (the
longest).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pico_bt.common.frames import columns, norms


@dataclass
class LineMap:
    """L lines, odometry frame: unit normals (L, 2), offsets (L,), extents as end points (L, 2, 2),
    sightings (L,), confirmed (L,), the scan counter of the last sighting (L,), merged length (L,) [m]."""

    normal: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    offset: np.ndarray = field(default_factory=lambda: np.zeros(0))
    ends: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 2)))
    sightings: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    confirmed: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    last_seen: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    weight: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __len__(self) -> int:
        return len(self.offset)

    def select(self, keep: np.ndarray) -> "LineMap":
        return LineMap(self.normal[keep], self.offset[keep], self.ends[keep], self.sightings[keep],
                       self.confirmed[keep], self.last_seen[keep], self.weight[keep])


def segment_lines(p0: np.ndarray, p1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(unit normals (N, 2), offsets (N,)) of the lines through segments ``p0 -> p1``, with ``d >= 0`` for the
    origin's side: ``n = perp(unit(p1 - p0))``, flipped so that ``n . p0 >= 0``."""
    d = np.asarray(p1, float) - np.asarray(p0, float)
    u = d / np.maximum(norms(d)[..., None], 1e-12)
    n = columns(-u[:, 1], u[:, 0])
    c = np.einsum("ij,ij->i", n, p0)
    flip = c < 0
    n[flip] *= -1.0
    return n, np.abs(c)


@dataclass
class MapSegments:
    """One scan's wall segments carried into the map: ends ``p0``, ``p1`` (N, 2), their lines (:func:`segment_lines`:
    unit normals (N, 2), offsets (N,)) and lengths (N,) [m], computed once for association and the map update."""

    p0: np.ndarray
    p1: np.ndarray
    normal: np.ndarray
    offset: np.ndarray
    length: np.ndarray

    @classmethod
    def of(cls, p0: np.ndarray, p1: np.ndarray, length: np.ndarray | None = None) -> MapSegments:
        n, d = segment_lines(p0, p1)
        return cls(p0, p1, n, d, norms(p1 - p0) if length is None else length)

    def __len__(self) -> int:
        return len(self.p0)


def associate_lines(seg: MapSegments, lines: LineMap, angle_gate: float, offset_gate: float,
                    extent_gap: float) -> np.ndarray:
    """Pairs (P, 2) of (segment index, line index) for the segments ``seg`` (map frame)."""
    if len(seg) == 0 or len(lines) == 0:
        return np.zeros((0, 2), int)
    p0, p1, sn = seg.p0, seg.p1, seg.normal
    cos = np.abs(sn @ lines.normal.T)                                        # (N, L)
    mid = 0.5 * (p0 + p1)
    off = np.abs(mid @ lines.normal.T - lines.offset[None, :])               # (N, L)
    t = columns(-lines.normal[:, 1], lines.normal[:, 0])            # (L, 2) along each line
    te = np.einsum("lij,lj->li", lines.ends, t)                               # (L, 2)
    lo, hi = te.min(axis=1), te.max(axis=1)
    ta, tb = p0 @ t.T, p1 @ t.T                                               # (N, L)
    gap = np.maximum(np.minimum(ta, tb) - hi[None, :], lo[None, :] - np.maximum(ta, tb))
    ok = (cos >= np.cos(angle_gate)) & (off <= offset_gate) & (gap <= extent_gap)
    if not ok.any():
        return np.zeros((0, 2), int)
    hit = ok.any(axis=1).nonzero()[0]
    line = np.where(ok, off, np.inf).argmin(axis=1)[hit]               # the nearest line per segment
    order = np.lexsort((-seg.length[hit], line))                            # by line, longest segment first
    hit, line = hit[order], line[order]
    first = np.concatenate([[True], line[1:] != line[:-1]])                 # each line keeps its longest
    return columns(hit[first], line[first]).astype(int)


def update_lines(lines: LineMap, seg: MapSegments, pairs: np.ndarray, scan: int, confirm: int,
                 forget_scans: int, max_lines: int, mappable: np.ndarray) -> LineMap:
    """The line map after one scan's segments (map frame): matched ones average tentative lines (length-weighted,
    ``n <- unit(w n + l n_s)``, ``d <- (w d + l d_s) / (w + l)``) and stretch every line's extent; unmatched
    mappable ones start tentative lines; tentative lines unseen for ``forget_scans`` scans are forgotten.
    ``pairs`` are :func:`associate_lines`' for ``seg`` (the segments in the map through the same estimate, or the
    estimate before this scan's correction: association tolerates that much)."""
    out = LineMap(lines.normal.copy(), lines.offset.copy(), lines.ends.copy(), lines.sightings.copy(),
                  lines.confirmed.copy(), lines.last_seen.copy(), lines.weight.copy())
    p0, p1, sn, sd, length = seg.p0, seg.p1, seg.normal, seg.offset, seg.length
    mappable = np.asarray(mappable, bool)
    if len(pairs):
        i, j = pairs[:, 0], pairs[:, 1]                  # each line at most once (associate_lines)
        out.last_seen[j] = scan
        good = mappable[i]
        i, j = i[good], j[good]
        sign = np.where(np.einsum("ij,ij->i", sn[i], out.normal[j]) < 0, -1.0, 1.0)
        n, d = sn[i] * sign[:, None], sd[i] * sign      # the same line with the other normal
        tent = ~out.confirmed[j]
        it, jt = tent.nonzero()[0], j[tent]
        w, l = out.weight[jt], length[i[tent]]
        nn = w[:, None] * out.normal[jt] + l[:, None] * n[it]
        out.normal[jt] = nn / norms(nn)[..., None]
        out.offset[jt] = (w * out.offset[jt] + l * d[it]) / (w + l)
        out.weight[jt] = w + l
        out.sightings[jt] += 1
        out.confirmed[jt] = out.sightings[jt] >= confirm
        tdir = columns(-out.normal[j, 1], out.normal[j, 0])
        pts = np.stack([out.ends[j, 0], out.ends[j, 1], p0[i], p1[i]], axis=1)      # (K, 4, 2)
        tt = np.einsum("kpj,kj->kp", pts, tdir)
        foot = out.offset[j, None] * out.normal[j]
        out.ends[j] = np.stack([foot + tt.min(axis=1)[:, None] * tdir, foot + tt.max(axis=1)[:, None] * tdir], axis=1)
    keep = out.confirmed | (scan - out.last_seen <= forget_scans)
    out = out.select(keep)
    new = np.ones(len(p0), bool)
    if len(pairs):
        new[pairs[:, 0]] = False
    new &= mappable
    new_idx = new.nonzero()[0][: max(max_lines - len(out), 0)]
    if len(new_idx) == 0:
        return out
    ends = np.stack([p0[new_idx], p1[new_idx]], axis=1)
    k = len(new_idx)
    return LineMap(np.concatenate([out.normal, sn[new_idx]]), np.concatenate([out.offset, sd[new_idx]]),
                   np.concatenate([out.ends, ends]), np.concatenate([out.sightings, np.ones(k, int)]),
                   np.concatenate([out.confirmed, np.full(k, confirm <= 1)]),
                   np.concatenate([out.last_seen, np.full(k, scan)]),
                   np.concatenate([out.weight, length[new_idx]]))


def line_measurements(normal_map: np.ndarray, offset_map: np.ndarray,
                      pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(h (K, 2), H (K, 2, 3)): the predicted robot-frame lines ``(phi, e)`` of map lines at ``pose``, and their
    Jacobians.

    A map point ``p = R(a) q + t`` lies on ``n . p = d`` iff ``(R(a)^T n) . q = d - n . t``, so the line in
    the robot frame has the normal angle ``phi = atan2(n) - a`` and the offset ``e = d - n . t``; with the sign
    chosen so that ``e >= 0`` (the normal points away from the robot, as perception's do)::

        h = (atan2(n_y, n_x) - a,  d - n_x x - n_y y)
        H = [[0, 0, -1], [-n_x, -n_y, 0]]
    """
    n = np.asarray(normal_map, float).reshape(-1, 2).copy()
    d = np.asarray(offset_map, float).reshape(-1).copy()
    e = d - n @ np.asarray(pose[:2], float)
    flip = e < 0
    n[flip], e[flip] = -n[flip], -e[flip]
    phi = np.arctan2(n[:, 1], n[:, 0]) - pose[2]
    jac = np.zeros((len(d), 2, 3))
    jac[:, 0, 2] = -1.0
    jac[:, 1, 0], jac[:, 1, 1] = -n[:, 0], -n[:, 1]
    return columns(phi, e), jac
