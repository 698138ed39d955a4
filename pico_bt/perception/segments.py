"""Stage 2: points -> wall segments by split-and-merge with total-least-squares fits.

Reads as its stages: :func:`find_runs` (break at range jumps and no-returns,
bridge short runs of unknown beams), :func:`split_run` (recursive split at the point farthest from the
chord), :func:`fit_lines` (TLS fit of every piece at once), :func:`merge_collinear`
(join neighbouring pieces of one wall), then a length/point-count filter.

Why total least squares: the 2018 group fitted ``y = a x + b``, which cannot
represent a vertical wall and degrades near it. The principal-axis fit below
minimises the orthogonal distances and has no preferred orientation.
"""
from __future__ import annotations

import numpy as np

from pico_bt.common.frames import columns, norms
from pico_bt.perception.config import PerceptionConfig
from pico_bt.perception.scan import jump_threshold
from pico_bt.perception.types import ScanPoints, Segments

#: below this a chord or a direction is degenerate [m]
_EPS_M = 1e-9


def _tls_from_moments(n: np.ndarray, sx: np.ndarray, sy: np.ndarray, sxx: np.ndarray,
                      sxy: np.ndarray, syy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """TLS lines from point counts and raw sums (vectorised); see :func:`fit_line`."""
    n = np.maximum(n, 1)
    mx, my = sx / n, sy / n
    cxx = sxx / n - mx * mx
    cxy = sxy / n - mx * my
    cyy = syy / n - my * my
    theta = 0.5 * np.arctan2(2.0 * cxy, cxx - cyy)          # direction of the major axis
    normal = columns(-np.sin(theta), np.cos(theta))
    offset = normal[:, 0] * mx + normal[:, 1] * my
    flip = offset < 0.0                                      # normal away from the robot
    normal[flip] *= -1.0
    offset = np.abs(offset)
    lam_min = 0.5 * (cxx + cyy) - np.sqrt((0.5 * (cxx - cyy)) ** 2 + cxy * cxy)
    rms = np.sqrt(np.maximum(lam_min, 0.0))
    return normal, offset, rms


def fit_line(xy: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Total-least-squares line through points ``xy`` (K, 2) [m], K >= 2.

    With the centroid ``c = mean(p)`` and the covariance
    ``C = mean((p - c)(p - c)^T) = [[cxx, cxy], [cxy, cyy]]``, the line that
    minimises the sum of squared orthogonal distances passes through ``c``
    along the eigenvector of the largest eigenvalue; its normal ``n`` is the
    eigenvector of the smallest one. In closed form::

        theta   = 1/2 atan2(2 cxy, cxx - cyy)            (direction of the line)
        n       = (-sin theta, cos theta)
        offset  = n . c                                   (line: n . p = offset)
        lam_min = (cxx + cyy)/2 - sqrt(((cxx - cyy)/2)^2 + cxy^2)
        rms     = sqrt(lam_min)                           (orthogonal RMS residual)

    The sign of ``n`` is chosen so that ``offset >= 0``: the normal points away
    from the origin (the robot). Works at every orientation, vertical included.
    Returns ``(normal (2,), offset, rms)``.
    """
    p = np.asarray(xy, dtype=np.float64)
    c = p.mean(axis=0)
    d = p - c
    cxx, cxy, cyy = np.mean(d[:, 0] ** 2), np.mean(d[:, 0] * d[:, 1]), np.mean(d[:, 1] ** 2)
    theta = 0.5 * np.arctan2(2.0 * cxy, cxx - cyy)
    normal = np.array([-np.sin(theta), np.cos(theta)])
    offset = float(normal @ c)
    if offset < 0.0:
        normal, offset = -normal, -offset
    lam_min = 0.5 * (cxx + cyy) - np.sqrt((0.5 * (cxx - cyy)) ** 2 + cxy * cxy)
    return normal, offset, float(np.sqrt(max(lam_min, 0.0)))


class _Moments:
    """Prefix sums of the valid points' moments, so any beam range fits in O(1)."""

    def __init__(self, points: ScanPoints) -> None:
        v = points.valid
        x = np.where(v, points.xy[:, 0], 0.0)
        y = np.where(v, points.xy[:, 1], 0.0)
        cols = columns(v.astype(np.float64), x, y, x * x, x * y, y * y)
        self.cum = np.concatenate([np.zeros((1, 6)), cols.cumsum(axis=0)])

    def fit(self, i0: np.ndarray, i1: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """TLS fits of the valid points in beam ranges ``[i0, i1]`` (inclusive): normal, offset, rms, count."""
        s = self.cum[np.asarray(i1) + 1] - self.cum[np.asarray(i0)]
        if s.ndim == 1:
            s = s[None, :]
        normal, offset, rms = _tls_from_moments(s[:, 0], s[:, 1], s[:, 2], s[:, 3], s[:, 4], s[:, 5])
        return normal, offset, rms, np.rint(s[:, 0]).astype(int)


def beam_links(points: ScanPoints, cfg: PerceptionConfig) -> np.ndarray:
    """(N-1,) bool: beam ``i`` and beam ``i + 1`` belong to one unbroken run.

    Consecutive valid beams ``j < k`` (every beam between them invalid) are
    linked when

    * at most ``bridge_max_beams`` beams lie between them and none of those is
      a no-return (unknown beams, NaN or a dropped spike, say nothing about
      the wall: they are bridged; a no-return is seen open space: a break), and
    * ``|r_k - r_j| <= jump_abs_m + jump_rel * min(r_j, r_k)`` (no range jump).

    A link ``j -> k`` sets every entry ``j .. k-1``, so a bridged unknown beam
    lies inside its run. Vectorised: the links over the valid beams are
    painted onto the beams with a difference array.
    """
    v, r = points.valid, points.ranges
    n = len(r)
    if n < 2:
        return np.zeros(0, dtype=bool)
    idx = v.nonzero()[0]
    if len(idx) < 2:
        return np.zeros(n - 1, dtype=bool)
    j, k = idx[:-1], idx[1:]
    noret = np.concatenate([[0], points.no_return.cumsum()])     # noret[i]: no-returns before beam i
    between_free = noret[k] == noret[j + 1]                           # no no-return strictly between
    with np.errstate(invalid="ignore"):
        close = np.abs(r[k] - r[j]) <= jump_threshold(r[j], r[k], cfg)
    ok = (k - j - 1 <= cfg.bridge_max_beams) & between_free & close
    paint = np.zeros(n + 1, dtype=int)
    paint[j[ok]] += 1              # the j are distinct, so are the k: plain fancy indexing adds once each
    paint[k[ok]] -= 1
    return paint.cumsum()[:n - 1] > 0


def find_runs(points: ScanPoints, cfg: PerceptionConfig,
              links: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Maximal runs of linked beams (:func:`beam_links`, or ``links`` if given): (starts, ends) beam indices,
    inclusive."""
    v = points.valid
    if not v.any():
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    linked = beam_links(points, cfg) if links is None else links
    prev_linked = np.concatenate([[False], linked])
    next_linked = np.concatenate([linked, [False]])
    return (v & ~prev_linked).nonzero()[0], (v & ~next_linked).nonzero()[0]


def split_run(xy: np.ndarray, ranges: np.ndarray, i0: int, i1: int,
              cfg: PerceptionConfig) -> list[tuple[int, int]]:
    """Recursive split of one run ``[i0, i1]`` (valid beams, and bridged unknown ones) into straight pieces.

    A piece ``[a, b]`` splits at ``k = argmax_k d_k``, the point farthest from
    the chord ``p_a p_b``, when ``d_k > split_base_m + split_per_m * r_k``
    (beams spread with range), with ``d_k = |cross(p_b - p_a, p_k - p_a)| / |p_b - p_a|``.
    Both halves keep the split point ``k``. Pieces with fewer than ``min_points``
    points are not split further (they are dropped later anyway).
    Returns the pieces as (start, end) beam indices, in beam order.
    """
    out: list[tuple[int, int]] = []
    stack = [(i0, i1)]
    while stack:
        a, b = stack.pop()
        if b - a + 1 < max(cfg.min_points, 3):
            out.append((a, b))
            continue
        pa, pb = xy[a], xy[b]
        e = pb - pa
        length = np.hypot(e[0], e[1])
        q = xy[a + 1:b] - pa
        if length < _EPS_M:
            d = np.hypot(q[:, 0], q[:, 1])
        else:
            d = np.abs(e[0] * q[:, 1] - e[1] * q[:, 0]) / length
        d = np.where(np.isnan(d), -1.0, d)           # bridged unknown beams are never split points
        k = int(d.argmax())
        kk = a + 1 + k
        if d[k] > cfg.split_base_m + cfg.split_per_m * ranges[kk]:
            stack.append((kk, b))       # popped after (a, kk): output stays in beam order
            stack.append((a, kk))
        else:
            out.append((a, b))
    return out


def _build(moments: _Moments, xy: np.ndarray, i0: np.ndarray, i1: np.ndarray) -> Segments:
    """Fit the pieces ``[i0, i1]`` and project their first/last points on the fitted lines."""
    if len(i0) == 0:
        return Segments.empty()
    normal, offset, rms, count = moments.fit(i0, i1)

    def project(p: np.ndarray) -> np.ndarray:
        # p - (n . p - offset) n: the foot of p on the line n . x = offset
        return p - ((normal * p).sum(axis=1) - offset)[:, None] * normal

    return Segments(p0=project(xy[i0]), p1=project(xy[i1]), normal=normal, offset=offset,
                    i0=np.asarray(i0, dtype=int), i1=np.asarray(i1, dtype=int), rms=rms, count=count)


def merge_collinear(segs: Segments, moments: _Moments, xy: np.ndarray,
                    cfg: PerceptionConfig) -> Segments:
    """Join neighbouring segments (in beam order) that are pieces of one wall, refitting the union.

    Segments ``j`` and ``j + 1`` merge when the angle between their normals is
    below ``merge_angle_rad``, each one's end points lie within
    ``merge_offset_m`` of the other's line, and the gap ``|p0_{j+1} - p1_j|``
    is at most ``merge_gap_m``. The merged fit uses every valid beam of
    ``[i0_j, i1_{j+1}]``.
    """
    if len(segs) < 2:
        return segs
    cos_tol = np.cos(cfg.merge_angle_rad)

    def close(n_a, c_a, ends_a, n_b, c_b, ends_b) -> np.ndarray:
        """Rows (K,): is segment b (normal, offset, ends (K, 2, 2)) a continuation of segment a?"""
        return ((np.einsum("ij,ij->i", n_a, n_b) >= cos_tol)
                & (np.abs(np.einsum("kpj,kj->kp", ends_b, n_a) - c_a[:, None]).max(axis=1) <= cfg.merge_offset_m)
                & (np.abs(np.einsum("kpj,kj->kp", ends_a, n_b) - c_b[:, None]).max(axis=1) <= cfg.merge_offset_m)
                & (norms(ends_b[:, 0] - ends_a[:, 1]) <= cfg.merge_gap_m))

    ends = np.stack([segs.p0, segs.p1], axis=1)                  # (M, 2, 2)
    # every neighbour pair as fitted; a pair after a merge is tested again against the refitted union
    joins = close(segs.normal[:-1], segs.offset[:-1], ends[:-1], segs.normal[1:], segs.offset[1:], ends[1:])
    if not joins.any():
        return segs
    i0s, i1s = [int(segs.i0[0])], [int(segs.i1[0])]
    cur: Segments | None = None                                  # the refitted union ending at the last segment
    for j in range(1, len(segs)):
        if cur is None:
            join = bool(joins[j - 1])
        else:
            join = bool(close(cur.normal, cur.offset, np.stack([cur.p0, cur.p1], axis=1),
                              segs.normal[j:j + 1], segs.offset[j:j + 1], ends[j:j + 1])[0])
        if join:                           # refit the union, compare the next one with it
            i1s[-1] = int(segs.i1[j])
            cur = _build(moments, xy, np.array([i0s[-1]]), np.array([i1s[-1]]))
        else:
            i0s.append(int(segs.i0[j]))
            i1s.append(int(segs.i1[j]))
            cur = None
    return _build(moments, xy, np.array(i0s), np.array(i1s))


def _select(segs: Segments, keep: np.ndarray) -> Segments:
    return Segments(segs.p0[keep], segs.p1[keep], segs.normal[keep], segs.offset[keep],
                    segs.i0[keep], segs.i1[keep], segs.rms[keep], segs.count[keep])


def split_and_merge(points: ScanPoints, cfg: PerceptionConfig, links: np.ndarray | None = None) -> Segments:
    """Wall segments of a scan, in beam order (robot frame); ``links``: the scan's :func:`beam_links`, if known.

    1. runs of valid beams, broken at range jumps and no-returns, bridging short
       runs of unknown beams (:func:`find_runs`);
    2. recursive split of each run at the point farthest from its chord (:func:`split_run`);
    3. TLS fit of every piece (:func:`fit_line`, batched through prefix sums);
    4. pieces with fewer than ``min_points`` points are dropped (no reliable direction);
    5. merge of neighbouring collinear pieces (:func:`merge_collinear`);
    6. segments shorter than ``min_length_m`` are dropped.
    """
    starts, ends = find_runs(points, cfg, links)
    if len(starts) == 0:
        return Segments.empty()
    xy, r = points.xy, points.ranges
    pieces: list[tuple[int, int]] = []
    for a, b in zip(starts.tolist(), ends.tolist()):
        if b - a + 1 >= cfg.min_points:
            pieces.extend(split_run(xy, r, a, b, cfg))
    if not pieces:
        return Segments.empty()
    moments = _Moments(points)
    idx = np.asarray(pieces, dtype=int)
    segs = _build(moments, xy, idx[:, 0], idx[:, 1])
    segs = _select(segs, segs.count >= cfg.min_points)     # too few points: no reliable direction
    segs = merge_collinear(segs, moments, xy, cfg)
    return _select(segs, segs.lengths() >= cfg.min_length_m)
