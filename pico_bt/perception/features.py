"""Stage 3: segments -> corner nodes (INWARD, OUTWARD, OPEN) and gaps (candidate doors and exits).

All in the robot frame at scan time; the robot is the origin. Per scan only:
the world model adds hysteresis over many scans.
"""
from __future__ import annotations

import numpy as np

from pico_bt.perception.config import PerceptionConfig
from pico_bt.perception.scan import known_neighbours
from pico_bt.perception.segments import beam_links
from pico_bt.perception.types import Gaps, NodeKind, Nodes, ScanPoints, Segments

#: below this |cross(n_j, n_k)| two lines count as parallel (no intersection) [-]
_PARALLEL = 1e-6


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """z of the 2-D cross product, row-wise: ``u_x v_y - u_y v_x``."""
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0.0, n, 1.0)


def corner_candidates(segments: Segments, cfg: PerceptionConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Corners between neighbouring segments ``j`` and ``j + 1`` (beam order), vectorised.

    The lines ``n_j . p = c_j`` and ``n_k . p = c_k`` (``k = j + 1``) meet at::

        det = cross(n_j, n_k)
        X   = ((c_j n_k,y - c_k n_j,y) / det, (n_j,x c_k - n_k,x c_j) / det)

    A corner needs ``|p1_j - X|`` and ``|p0_k - X|`` both at most
    ``corner_max_gap_m`` and the angle between the walls,
    ``acos(u . v)`` with ``u = unit(p0_j - p1_j)`` and ``v = unit(p1_k - p0_k)``
    (each wall's direction away from the corner), within
    ``[corner_angle_min_rad, corner_angle_max_rad]``.

    Kind: write the robot's position relative to the corner, ``w = 0 - X``,
    in the wedge's basis, ``w = s u + t v``::

        s = cross(w, v) / cross(u, v),   t = cross(u, w) / cross(u, v)

    The robot lies inside the angle the two walls span iff ``s > 0`` and
    ``t > 0``: the corner is INWARD (concave seen from the robot, a room
    corner). Otherwise it is OUTWARD (convex: a door post, a corridor mouth,
    the corner points at the robot).

    Returns ``(is_corner (M-1,) bool, X (M-1, 2), kind (M-1,) int)``.
    """
    m = len(segments)
    if m < 2:
        return np.zeros(0, dtype=bool), np.zeros((0, 2)), np.zeros(0, dtype=int)
    nj, nk = segments.normal[:-1], segments.normal[1:]
    cj, ck = segments.offset[:-1], segments.offset[1:]
    det = _cross(nj, nk)
    ok = np.abs(det) > _PARALLEL
    d = np.where(ok, det, 1.0)
    x = np.column_stack([(cj * nk[:, 1] - ck * nj[:, 1]) / d, (nj[:, 0] * ck - nk[:, 0] * cj) / d])
    gap_j = np.linalg.norm(segments.p1[:-1] - x, axis=1)
    gap_k = np.linalg.norm(segments.p0[1:] - x, axis=1)
    u = _unit(segments.p0[:-1] - segments.p1[:-1])
    v = _unit(segments.p1[1:] - segments.p0[1:])
    angle = np.arccos(np.clip((u * v).sum(axis=1), -1.0, 1.0))
    is_corner = (ok & (gap_j <= cfg.corner_max_gap_m) & (gap_k <= cfg.corner_max_gap_m)
                 & (angle >= cfg.corner_angle_min_rad) & (angle <= cfg.corner_angle_max_rad))
    w = -x
    uv = _cross(u, v)
    uv = np.where(np.abs(uv) > _PARALLEL, uv, 1.0)
    s = _cross(w, v) / uv
    t = _cross(u, w) / uv
    kind = np.where((s > 0.0) & (t > 0.0), int(NodeKind.INWARD), int(NodeKind.OUTWARD))
    return is_corner, x, kind


def _beyond_is_occluded(points: ScanPoints, end_beam: np.ndarray, out_beam: np.ndarray) -> np.ndarray:
    """For segment ends at ``end_beam`` whose beam beyond is ``out_beam`` (-1: none): is what lies beyond hidden?

    The beam beyond is the nearest *known* one outward (valid or no-return),
    past at most ``bridge_max_beams`` unknown beams (a NaN next to a wall end
    says nothing, see :func:`pico_bt.perception.scan.known_neighbours`).
    Hidden (True) when there is none (the edge of the field of view, the
    robot itself, the dropped far ends, a long run of unknown beams) or it is
    valid and nearer than the end. Not hidden (False) when it got no return
    or ends farther: the wall really stops there, as seen from here.
    """
    found = out_beam >= 0
    ob = np.where(found, out_beam, 0)
    nearer = points.valid[ob] & (points.ranges[ob] < points.ranges[end_beam])
    return ~found | nearer


def find_nodes(segments: Segments, points: ScanPoints, cfg: PerceptionConfig) -> Nodes:
    """Corner and open nodes of a scan, sorted by beam index (robot frame).

    * Corners (INWARD / OUTWARD) between neighbouring segments: see
      :func:`corner_candidates` for the test and the cross-product definition
      of the two kinds.
    * Neighbouring segments that are not a corner but follow each other with
      no break between their facing ends (no no-return, no range jump: one
      unbroken run, e.g. a bent wall) are joined: no node.
    * Every other segment end is OPEN: beyond it the scan jumps in range, is
      invalid, or leaves the field of view. ``occluded`` is False when the
      known beam just beyond the end (unknown beams, NaN or dropped spikes,
      skipped: at most ``bridge_max_beams``) reaches farther or gets no return
      (the wall ends or turns away: a post candidate), True when it is nearer
      (an object in front hides the rest of the wall) or there is none (the
      robot itself, the edge of view, a long run of unknown beams): the wall
      may go on there.
    """
    m = len(segments)
    if m == 0:
        return Nodes.empty()
    is_corner, x, ckind = corner_candidates(segments, cfg)
    # joined: no break (invalid beam, range jump) between the facing ends
    breaks = np.concatenate([[0], np.cumsum(~beam_links(points, cfg))])   # breaks[i]: breaks before beam i
    lo, hi = segments.i1[:-1], segments.i0[1:]
    joined = is_corner | (hi <= lo) | (breaks[np.maximum(hi, lo)] == breaks[lo])
    open_p0 = np.concatenate([[True], ~joined])            # (M,): p0 of j is OPEN
    open_p1 = np.concatenate([~joined, [True]])            # (M,): p1 of j is OPEN
    j = np.arange(m)

    seg_idx = [j[open_p0], j[:-1][is_corner], j[open_p1]]
    xy = [segments.p0[open_p0], x[is_corner], segments.p1[open_p1]]
    kind = [np.full(open_p0.sum(), int(NodeKind.OPEN)), ckind[is_corner],
            np.full(open_p1.sum(), int(NodeKind.OPEN))]
    end = [np.zeros(open_p0.sum(), dtype=int), np.ones(is_corner.sum(), dtype=int),
           np.ones(open_p1.sum(), dtype=int)]
    beam = [segments.i0[open_p0], segments.i1[:-1][is_corner], segments.i1[open_p1]]
    prev, nxt = known_neighbours(points.valid | points.no_return, cfg.bridge_max_beams)
    i0, i1 = segments.i0[open_p0], segments.i1[open_p1]
    occl = [_beyond_is_occluded(points, i0, prev[i0]),
            np.zeros(is_corner.sum(), dtype=bool),
            _beyond_is_occluded(points, i1, nxt[i1])]
    beam_a = np.concatenate(beam)
    # stable sort by beam; at a shared beam a p1 end (end=1) precedes the next segment's p0
    order = np.lexsort((-np.concatenate(end), beam_a))
    return Nodes(xy=np.concatenate(xy)[order], kind=np.concatenate(kind)[order].astype(int),
                 segment=np.concatenate(seg_idx)[order].astype(int),
                 end=np.concatenate(end)[order], beam=beam_a[order].astype(int),
                 occluded=np.concatenate(occl)[order].astype(bool))


def _sees_through(points: ScanPoints, ia: int, ib: int, a: np.ndarray, n_in: np.ndarray,
                  cfg: PerceptionConfig) -> bool:
    """Do the beams strictly between posts ``a`` (beam ia) and ``b`` (beam ib) see through the opening?

    With the depth of a point beyond the post line, ``h = n_in . (p - a)``:
    no valid beam may have ``h < -gap_block_tol_m`` (something in front of
    the opening), and at least ``gap_open_fraction`` of the beams that are
    valid or no-return must have ``h > gap_depth_m`` or no return.
    """
    sl = slice(ia + 1, ib)
    if ib - ia - 1 < cfg.gap_min_beams:
        return False
    valid = points.valid[sl]
    nothing = points.no_return[sl]
    h = np.where(valid, (points.xy[sl] - a) @ n_in, 0.0)
    if np.any(valid & (h < -cfg.gap_block_tol_m)):
        return False
    counted = int((valid | nothing).sum())
    if counted < cfg.gap_min_beams:
        return False
    deep = int((nothing | (valid & (h > cfg.gap_depth_m))).sum())
    return deep >= cfg.gap_open_fraction * counted


def find_gaps(segments: Segments, nodes: Nodes, points: ScanPoints, cfg: PerceptionConfig) -> Gaps:
    """Openings 0.5-1.5 m wide between two posts, behind which the scan sees farther (robot frame).

    Posts are OUTWARD corners and OPEN ends that are not occluded; the lower
    post ``a`` must be an OUTWARD corner or the ``p1`` end of its segment (the
    opening follows it in beam order), the upper post ``b`` an OUTWARD corner
    or a ``p0`` end. A pair is a gap when

    * ``gap_width_min_m - tol <= |b - a| <= gap_width_max_m + tol``,
    * each post ends a wall that runs along the post-to-post line: for the
      post's segment (either of the two at a corner),
      ``|unit(p1 - p0) . unit(b - a)| >= cos(gap_align_rad)`` and the other
      post lies within ``gap_inline_m`` of its line, ``|n . q - c|``: a door
      sits in a wall, and two wall ends seen across a narrow corridor are no door, and
    * the beams between the posts see through it (:func:`_sees_through`).

    The inward normal is ``n = unit(perp(b - a))`` with ``perp(x, y) = (-y, x)``,
    signed so that ``n . (a + b)/2 > 0``: away from the robot, into the opening.
    A corridor mouth seen obliquely has one post as an OPEN room-wall end; it
    pairs with the corner across. When accepted pairs overlap in beam range
    (e.g. a corridor's mouth and its open far end, seen through it), the one
    nearest the robot is kept: the rest is seen through it.
    """
    if len(nodes) < 2:
        return Gaps.empty()
    kind = nodes.kind
    outward = kind == int(NodeKind.OUTWARD)
    free_end = (kind == int(NodeKind.OPEN)) & ~nodes.occluded
    cand_a = np.flatnonzero(outward | (free_end & (nodes.end == 1)))
    cand_b = np.flatnonzero(outward | (free_end & (nodes.end == 0)))
    if len(cand_a) == 0 or len(cand_b) == 0:
        return Gaps.empty()
    ka, kb = np.meshgrid(cand_a, cand_b, indexing="ij")
    ka, kb = ka.ravel(), kb.ravel()
    width = np.linalg.norm(nodes.xy[kb] - nodes.xy[ka], axis=1)
    fits = ((nodes.beam[ka] < nodes.beam[kb])
            & (width >= cfg.gap_width_min_m - cfg.gap_width_tol_m)
            & (width <= cfg.gap_width_max_m + cfg.gap_width_tol_m))
    ka, kb, width = ka[fits], kb[fits], width[fits]
    if len(ka) == 0:
        return Gaps.empty()
    # a door sits in a wall: each post ends a wall (for a corner, one of its two) along a-b
    a, b = nodes.xy[ka], nodes.xy[kb]
    along = _unit(b - a)
    dirs = _unit(segments.p1 - segments.p0)
    cos_tol = np.cos(cfg.gap_align_rad)

    def aligned(k: np.ndarray, other: np.ndarray) -> np.ndarray:
        def wall_ok(j: np.ndarray) -> np.ndarray:
            parallel = np.abs((dirs[j] * along).sum(axis=1)) >= cos_tol
            inline = np.abs((segments.normal[j] * other).sum(axis=1) - segments.offset[j]) <= cfg.gap_inline_m
            return parallel & inline
        j = nodes.segment[k]
        j2 = np.minimum(j + 1, len(segments) - 1)             # a corner's second wall
        return wall_ok(j) | ((kind[k] == int(NodeKind.OUTWARD)) & wall_ok(j2))

    inline = aligned(ka, b) & aligned(kb, a)
    ka, kb, width, a, b = ka[inline], kb[inline], width[inline], a[inline], b[inline]
    if len(ka) == 0:
        return Gaps.empty()
    n_in = _unit((b - a) @ np.array([[0.0, 1.0], [-1.0, 0.0]]))   # perp(x, y) = (-y, x)
    n_in *= np.where(((a + b) * n_in).sum(axis=1) < 0.0, -1.0, 1.0)[:, None]
    ok = np.array([_sees_through(points, int(nodes.beam[p]), int(nodes.beam[q]), a[i], n_in[i], cfg)
                   for i, (p, q) in enumerate(zip(ka, kb))])
    if not ok.any():
        return Gaps.empty()
    idx = np.flatnonzero(ok)
    idx = idx[np.argsort(np.linalg.norm(0.5 * (a[idx] + b[idx]), axis=1), kind="stable")]
    chosen: list[int] = []
    for i in idx:                       # nearest first; few candidates
        lo, hi = nodes.beam[ka[i]], nodes.beam[kb[i]]
        if all(hi <= nodes.beam[ka[c]] or lo >= nodes.beam[kb[c]] for c in chosen):
            chosen.append(int(i))
    sel = np.array(sorted(chosen, key=lambda i: nodes.beam[ka[i]]), dtype=int)
    return Gaps(a=a[sel], b=b[sel], width=width[sel], inward=n_in[sel],
                kind_a=kind[ka[sel]].astype(int), kind_b=kind[kb[sel]].astype(int),
                ia=nodes.beam[ka[sel]].astype(int), ib=nodes.beam[kb[sel]].astype(int))
