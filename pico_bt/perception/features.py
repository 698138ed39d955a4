"""Stage 3: segments -> corner nodes (INWARD, OUTWARD, OPEN) and gaps (candidate doors and exits).

All in the robot frame at scan time; the robot is the origin. Per scan only:
the world model adds hysteresis over many scans.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pico_bt.common.frames import columns, norms
from pico_bt.perception.config import PerceptionConfig
from pico_bt.perception.scan import beam_directions, jump_threshold, known_neighbours
from pico_bt.perception.segments import beam_links
from pico_bt.perception.types import Gaps, NodeKind, Nodes, ScanPoints, Segments

#: below this |cross(n_j, n_k)| two lines count as parallel (no intersection) [-]
_PARALLEL = 1e-6
#: ``Gaps.kind_a`` / ``kind_b`` of a side that is no node: where a post's wall line, carried across
#: the opening, meets a wall that continues (see :func:`find_gaps`)
ON_WALL = -1


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """z of the 2-D cross product, row-wise: ``u_x v_y - u_y v_x``."""
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def _unit(v: np.ndarray) -> np.ndarray:
    n = norms(v)[..., None]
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
    x = columns((cj * nk[:, 1] - ck * nj[:, 1]) / d, (nj[:, 0] * ck - nk[:, 0] * cj) / d)
    gap_j = norms(segments.p1[:-1] - x)
    gap_k = norms(segments.p0[1:] - x)
    u = _unit(segments.p0[:-1] - segments.p1[:-1])
    v = _unit(segments.p1[1:] - segments.p0[1:])
    angle = np.arccos((u * v).sum(axis=1).clip(-1.0, 1.0))
    is_corner = (ok & (gap_j <= cfg.corner_max_gap_m) & (gap_k <= cfg.corner_max_gap_m)
                 & (angle >= cfg.corner_angle_min_rad) & (angle <= cfg.corner_angle_max_rad))
    w = -x
    uv = _cross(u, v)
    uv = np.where(np.abs(uv) > _PARALLEL, uv, 1.0)
    s = _cross(w, v) / uv
    t = _cross(u, w) / uv
    kind = np.where((s > 0.0) & (t > 0.0), int(NodeKind.INWARD), int(NodeKind.OUTWARD))
    return is_corner, x, kind


def _beyond_is_occluded(points: ScanPoints, end_beam: np.ndarray, out_beam: np.ndarray,
                        cfg: PerceptionConfig) -> np.ndarray:
    """For segment ends at ``end_beam`` whose beam beyond is ``out_beam`` (-1: none): is what lies beyond hidden?

    The beam beyond is the nearest *known* one outward (valid or no-return),
    past at most ``bridge_max_beams`` unknown beams (a NaN next to a wall end
    says nothing, see :func:`pico_bt.perception.scan.known_neighbours`).
    Hidden (True) when there is none (the edge of the field of view, the
    robot itself, the dropped far ends, a long run of unknown beams) or it is
    valid and nearer than the end by more than a range jump,
    ``r_end - r_out > jump_abs_m + jump_rel * r_out`` (something in front).
    Not hidden (False) when it got no return or ends farther: the wall
    really stops there, as seen from here; nor when it is nearer by less than
    a jump: the surface runs on from the end without a break, around a bend
    whose short piece was too short to fit (the corridor wall behind an
    exit's post, seen at a grazing angle), so the wall stops there too.
    """
    found = out_beam >= 0
    ob = np.where(found, out_beam, 0)
    r_end, r_out = points.ranges[end_beam], points.ranges[ob]
    with np.errstate(invalid="ignore"):
        nearer = points.valid[ob] & (r_end - r_out > jump_threshold(r_out, r_end, cfg))
    return ~found | nearer


def find_nodes(segments: Segments, points: ScanPoints, cfg: PerceptionConfig,
               links: np.ndarray | None = None) -> Nodes:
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
    links = beam_links(points, cfg) if links is None else links
    breaks = np.concatenate([[0], (~links).cumsum()])   # breaks[i]: breaks before beam i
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
    occl = [_beyond_is_occluded(points, i0, prev[i0], cfg),
            np.zeros(is_corner.sum(), dtype=bool),
            _beyond_is_occluded(points, i1, nxt[i1], cfg)]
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

    With the depth of a point beyond the post line, ``h = n_in . (p - a)``,
    and the distance the beam travels beyond that line before it ends,
    ``e = h / (n_in . u)`` (``u`` the beam's unit direction: a beam that
    crosses the line obliquely travels farther behind it than it gets deep):

    * no valid beam may have ``h < -gap_block_tol_m`` (something in front of
      the opening), and
    * at least ``gap_open_fraction`` of the beams that are valid or no-return
      must get no return or have ``e > gap_depth_m`` and ``h > gap_block_tol_m``.

    Measured along the beam, an exit seen at a grazing angle, whose beams all
    end on the corridor's side wall a few centimetres behind its mouth, is
    seen through; a wall on the post line (``h`` within the noise) never is.
    """
    sl = slice(ia + 1, ib)
    if ib - ia - 1 < cfg.gap_min_beams:
        return False
    valid = points.valid[sl]
    nothing = points.no_return[sl]
    h = np.where(valid, (points.xy[sl] - a) @ n_in, 0.0)
    if (valid & (h < -cfg.gap_block_tol_m)).any():
        return False
    counted = int((valid | nothing).sum())
    if counted < cfg.gap_min_beams:
        return False
    cos, sin = beam_directions(points.angles)
    cos_in = cos[sl] * n_in[0] + sin[sl] * n_in[1]
    beyond = h / np.maximum(cos_in, 1e-3)
    deep = int((nothing | (valid & (h > cfg.gap_block_tol_m) & (beyond > cfg.gap_depth_m))).sum())
    return deep >= cfg.gap_open_fraction * counted


def _inward_normals(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Unit normals (G, 2) of the lines ``a b``, ``unit(perp(b - a))`` with ``perp(x, y) = (-y, x)``,
    signed so that ``n . (a + b) / 2 > 0``: away from the robot, into the opening."""
    n_in = _unit((b - a) @ np.array([[0.0, 1.0], [-1.0, 0.0]]))
    return n_in * np.where(((a + b) * n_in).sum(axis=1) < 0.0, -1.0, 1.0)[:, None]


@dataclass
class OpeningCandidates:
    """Candidate openings before the see-through test, G rows (robot frame at scan time).

    ``a``, ``b`` (G, 2) [m]: the two sides, ``a`` at the lower beam index;
    ``ia``, ``ib`` (G,): their beam indices; ``kind_a``, ``kind_b`` (G,): their
    node kinds (:class:`~pico_bt.perception.types.NodeKind`), or :data:`ON_WALL`
    for a side that is a wall's crossing point, not a node.
    """

    a: np.ndarray
    b: np.ndarray
    ia: np.ndarray
    ib: np.ndarray
    kind_a: np.ndarray
    kind_b: np.ndarray

    def __len__(self) -> int:
        return len(self.a)

    @classmethod
    def empty(cls) -> "OpeningCandidates":
        zi = np.zeros(0, dtype=int)
        return cls(np.zeros((0, 2)), np.zeros((0, 2)), zi, zi.copy(), zi.copy(), zi.copy())


def _post_pairs(segments: Segments, nodes: Nodes, cfg: PerceptionConfig) -> OpeningCandidates:
    """Candidate openings between two posts in line (node pairs ``ka < kb`` by beam), before the see-through
    test; see :func:`find_gaps` for the conditions."""
    kind = nodes.kind
    outward = kind == int(NodeKind.OUTWARD)
    free_end = (kind == int(NodeKind.OPEN)) & ~nodes.occluded
    cand_a = (outward | (free_end & (nodes.end == 1))).nonzero()[0]
    cand_b = (outward | (free_end & (nodes.end == 0))).nonzero()[0]
    ka, kb = np.repeat(cand_a, len(cand_b)), np.tile(cand_b, len(cand_a))      # every pair (a, b)
    width = norms(nodes.xy[kb] - nodes.xy[ka])
    fits = ((nodes.beam[ka] < nodes.beam[kb])
            & (width >= cfg.gap_width_min_m - cfg.gap_width_tol_m)
            & (width <= cfg.gap_width_max_m + cfg.gap_width_tol_m))
    ka, kb = ka[fits], kb[fits]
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

    ok = aligned(ka, b) & aligned(kb, a)
    ka, kb = ka[ok], kb[ok]
    return OpeningCandidates(nodes.xy[ka], nodes.xy[kb], nodes.beam[ka], nodes.beam[kb], kind[ka], kind[kb])


def _beam_of(points: ScanPoints, xy: np.ndarray) -> np.ndarray:
    """Index (K,) of the beam nearest in bearing to each robot-frame point ``xy`` (K, 2); -1 outside the scan."""
    ang = points.angles
    if len(ang) < 2:
        return np.full(len(xy), -1)
    bearing = np.arctan2(xy[:, 1], xy[:, 0])
    i = np.clip(np.searchsorted(ang, bearing), 1, len(ang) - 1)
    i = np.where(np.abs(ang[i - 1] - bearing) < np.abs(ang[i] - bearing), i - 1, i)
    half = 0.5 * abs(float(ang[1] - ang[0]))
    inside = (bearing >= ang[0] - half) & (bearing <= ang[-1] + half)
    return np.where(inside, i, -1)


# --------------------------------------------------------------------------- one post and a wall that continues
@dataclass
class CarriedWalls:
    """Posts' walls carried on past their posts, R rays ``P + s e`` (robot frame).

    ``node`` (R,): the post's index in :class:`~pico_bt.perception.types.Nodes`; ``wall`` (R,): the
    segment carried on; ``side`` (R,): +1 when the opening would follow the post in beam order, -1 when
    it would precede it; ``post`` (R, 2) [m]: ``P``; ``e`` (R, 2): the wall's unit direction past ``P``.
    """

    node: np.ndarray
    wall: np.ndarray
    side: np.ndarray
    post: np.ndarray
    e: np.ndarray

    def __len__(self) -> int:
        return len(self.node)


@dataclass
class ViewEdges:
    """Where a scan's field of view ends: ``first``, ``last``, the first and last beams that know anything
    (readings or no-returns); ``cut_lo`` / ``cut_hi`` (M,): segments whose ``p0`` / ``p1`` end lies within
    ``bridge_max_beams + 1`` beams of that edge (cut by it, not ended)."""

    first: int
    last: int
    cut_lo: np.ndarray
    cut_hi: np.ndarray


@dataclass
class Crossings:
    """The first wall each carried ray meets, for the R' rays whose crossing fits the width window.

    ``ray`` (R',): indices into :class:`CarriedWalls`; ``s`` (R',) [m]: ``|PQ|`` along the ray;
    ``segment`` (R',): the wall crossed; ``q`` (R', 2) [m]: ``Q = P + s e``.
    """

    ray: np.ndarray
    s: np.ndarray
    segment: np.ndarray
    q: np.ndarray


def carried_walls(segments: Segments, nodes: Nodes, cfg: PerceptionConfig) -> CarriedWalls:
    """Every post's wall at least ``gap_wall_min_m`` long, as a ray past the post, in node order.

    A post is an OUTWARD corner or an OPEN end that is not occluded. For a
    ``p1`` end, and for the earlier wall ``j`` of a corner, the ray runs along
    ``e = unit(p1_j - p0_j)`` and the opening would follow ``P`` in beam
    order (``side = +1``); for a ``p0`` end, and for a corner's later wall
    ``j + 1``, along ``e = unit(p0 - p1)``, preceding it (``side = -1``).
    """
    m = len(segments)
    kind = nodes.kind
    lengths = segments.lengths()
    rows: list[tuple[int, int, float]] = []       # (post, wall, side): a few posts a scan, so a loop over them
    for k in ((kind == int(NodeKind.OUTWARD)) | ((kind == int(NodeKind.OPEN)) & ~nodes.occluded)).nonzero()[0]:
        j = int(nodes.segment[k])
        if kind[k] == int(NodeKind.OUTWARD):
            rows += [(k, j, 1.0), (k, min(j + 1, m - 1), -1.0)]
        else:
            rows.append((k, j, 1.0 if nodes.end[k] == 1 else -1.0))
    rows = [r for r in rows if lengths[r[1]] >= cfg.gap_wall_min_m]
    node = np.array([r[0] for r in rows], dtype=int)
    wall = np.array([r[1] for r in rows], dtype=int)
    side = np.array([r[2] for r in rows], dtype=float)
    e = _unit(segments.p1 - segments.p0)[wall] * side[:, None]
    return CarriedWalls(node=node, wall=wall, side=side, post=nodes.xy[node], e=e)


def view_edges(segments: Segments, points: ScanPoints, cfg: PerceptionConfig) -> ViewEdges | None:
    """The scan's field of view and the segments it cuts (:class:`ViewEdges`); None when no beam knows
    anything."""
    known = (points.valid | points.no_return).nonzero()[0]
    if len(known) == 0:
        return None
    first, last = int(known[0]), int(known[-1])
    reach = cfg.bridge_max_beams + 1
    return ViewEdges(first=first, last=last, cut_lo=segments.i0 <= first + reach,
                     cut_hi=segments.i1 >= last - reach)


def first_crossings(rays: CarriedWalls, segments: Segments, nodes: Nodes, view: ViewEdges,
                    cfg: PerceptionConfig) -> Crossings:
    """The first wall each ray ``P + s e`` crosses, kept where ``|PQ|`` fits the width window.

    Segment ``k`` (``p0_k + w q_k``, ``q_k = p1_k - p0_k``) meets the ray where,
    with ``a x b = a_x b_y - a_y b_x``::

        s = ((p0_k - P) x q_k) / (e x q_k),    w = ((p0_k - P) x e) / (e x q_k)

    It counts when it crosses at ``|sin| = |e x unit(q_k)| >= sin(gap_cross_min_rad)``,
    ahead (``s > 0``), on its fitted extent,
    ``-gap_inline_m <= w |q_k| <= |q_k| + gap_inline_m`` (either bound waived
    at an end the view cuts), and is not the post's own wall (for a corner,
    neither of its two). The first such crossing (smallest ``s``) is kept when
    ``gap_width_min_m - tol <= s <= gap_width_max_m + tol``.
    """
    m = len(segments)
    lengths = segments.lengths()
    post, e = rays.post, rays.e
    q = segments.p1 - segments.p0                                 # (M, 2)
    d0 = segments.p0[None, :, :] - post[:, None, :]               # (R, M, 2)
    den = _cross(e[:, None, :], q[None, :, :])                    # (R, M)
    crosses = np.abs(den) >= np.sin(cfg.gap_cross_min_rad) * lengths[None, :]
    den = np.where(crosses, den, 1.0)
    s = _cross(d0, q[None, :, :]) / den
    w_m = _cross(d0, e[:, None, :]) / den * lengths[None, :]      # along segment k from p0_k [m]
    k = np.arange(m)[None, :]
    own = (k == rays.wall[:, None]) | \
        ((nodes.kind[rays.node] == int(NodeKind.OUTWARD))[:, None]
         & (np.abs(k - nodes.segment[rays.node][:, None] - 0.5) < 1.0))
    on_extent = ((w_m >= -cfg.gap_inline_m) | view.cut_lo[None, :]) & \
        ((w_m <= lengths[None, :] + cfg.gap_inline_m) | view.cut_hi[None, :])
    hit = crosses & ~own & (s > 0.0) & on_extent
    s = np.where(hit, s, np.inf)
    first = s.argmin(axis=1)
    s_first = s[np.arange(len(rays)), first]
    lo, hi = cfg.gap_width_min_m - cfg.gap_width_tol_m, cfg.gap_width_max_m + cfg.gap_width_tol_m
    r = (np.isfinite(s_first) & (s_first >= lo) & (s_first <= hi)).nonzero()[0]
    return Crossings(ray=r, s=s_first[r], segment=first[r], q=post[r] + s_first[r, None] * e[r])


def seen_far_sides(rays: CarriedWalls, cross: Crossings, segments: Segments, points: ScanPoints,
                   view: ViewEdges, cfg: PerceptionConfig) -> tuple[np.ndarray, np.ndarray]:
    """Which crossings ``Q`` the scan saw, and the beam index each stands at: ``(seen (R',) bool, iq (R',))``.

    Seen in view: the beam nearest ``Q``'s bearing (:func:`_beam_of`) lies in the
    field of view and within the crossed segment's beams, ``bridge_max_beams + 1``
    either side. Seen beyond the view: ``Q``'s bearing lies past the edge on the
    side the opening runs to, the crossed wall runs out of view there (the
    view cuts its end), and the hidden stretch ``|Q - E|`` is at most
    ``gap_hidden_max_m``, ``E = P + t e`` where the edge beam ``u`` crosses
    ``PQ``: ``t = (u x P) / (e x u)`` (``t = 0`` when parallel), clipped to
    ``[0, s]``; its beam index is then one past the edge.
    """
    reach = cfg.bridge_max_beams + 1
    ang = points.angles
    qxy, seg_q, after = cross.q, cross.segment, rays.side[cross.ray] > 0
    iq = _beam_of(points, qxy)
    bq = np.arctan2(qxy[:, 1], qxy[:, 0])
    in_view = (iq >= view.first) & (iq <= view.last) & (bq >= ang[view.first]) & (bq <= ang[view.last])
    seen = in_view & (iq >= segments.i0[seg_q] - reach) & (iq <= segments.i1[seg_q] + reach)
    # beyond the view limit: the wall that continues runs out of view towards Q, the opening up to the edge
    beyond_hi = ~in_view & (bq > ang[view.last]) & view.cut_hi[seg_q] & after
    beyond_lo = ~in_view & (bq < ang[view.first]) & view.cut_lo[seg_q] & ~after
    # ... and only a short stretch of it hidden: no post with a door's width of wall beside it fits there
    edge = np.where(beyond_hi, ang[view.last], ang[view.first])
    u_edge = columns(np.cos(edge), np.sin(edge))
    p_r, e_r = rays.post[cross.ray], rays.e[cross.ray]
    den_e = _cross(e_r, u_edge)
    crossed = np.abs(den_e) > _PARALLEL
    t_edge = np.where(crossed, _cross(u_edge, p_r) / np.where(crossed, den_e, 1.0), 0.0)
    short = cross.s - np.clip(t_edge, 0.0, cross.s) <= cfg.gap_hidden_max_m
    beyond_hi &= short
    beyond_lo &= short
    iq = np.where(beyond_hi, view.last + 1, np.where(beyond_lo, view.first - 1, iq))
    return seen | beyond_hi | beyond_lo, iq


def _wall_end_openings(segments: Segments, nodes: Nodes, points: ScanPoints,
                       cfg: PerceptionConfig) -> OpeningCandidates:
    """Candidate openings bounded by one post and a wall that continues, before the see-through test.

    Each post's wall is carried on past the post (:func:`carried_walls`); the
    first other wall it crosses within the width window (:func:`first_crossings`)
    is the opening's other side ``Q``, when the scan saw it there or it lies
    just beyond the edge of the view (:func:`seen_far_sides`): the corner
    exit, whose corridor wall carries a room wall on, or an opening whose far
    post hides behind its own corridor wall. The post is side ``a`` when the
    opening follows it in beam order, ``b`` otherwise; ``Q`` has kind
    :data:`ON_WALL`.
    """
    rays = carried_walls(segments, nodes, cfg)
    if len(rays) == 0 or len(segments) < 2:
        return OpeningCandidates.empty()
    view = view_edges(segments, points, cfg)
    if view is None:
        return OpeningCandidates.empty()
    cross = first_crossings(rays, segments, nodes, view, cfg)
    if len(cross.ray) == 0:
        return OpeningCandidates.empty()
    seen, iq = seen_far_sides(rays, cross, segments, points, view, cfg)
    r, qxy, iq = cross.ray[seen], cross.q[seen], iq[seen]
    node = rays.node[r]
    ip, pk, post = nodes.beam[node], nodes.kind[node], rays.post[r]
    after = rays.side[r] > 0
    wk = np.full(len(r), ON_WALL)
    return OpeningCandidates(a=np.where(after[:, None], post, qxy), b=np.where(after[:, None], qxy, post),
                             ia=np.where(after, ip, iq), ib=np.where(after, iq, ip),
                             kind_a=np.where(after, pk, wk), kind_b=np.where(after, wk, pk))


def _beyond(near: tuple[np.ndarray, ...], a: np.ndarray, b: np.ndarray, cfg: PerceptionConfig) -> bool:
    """Do both posts ``a``, ``b`` lie ``gap_behind_m`` or more beyond the line of the opening ``near`` (a chosen
    row: its post ``a`` first, its inward normal last), on its far side: an opening seen through it?"""
    pa, n = near[0], near[-1]
    return bool(min(float(np.dot(a - pa, n)), float(np.dot(b - pa, n))) >= cfg.gap_behind_m)


def find_gaps(segments: Segments, nodes: Nodes, points: ScanPoints, cfg: PerceptionConfig) -> Gaps:
    """Openings 0.5-1.5 m wide in the walls, behind which the scan sees farther (robot frame).

    Posts are OUTWARD corners and OPEN ends that are not occluded. Two kinds
    of candidate, each with its own evidence of where the opening's sides are:

    * **Two posts in line** (:func:`_post_pairs`): the lower post ``a`` an
      OUTWARD corner or the ``p1`` end of its segment (the opening follows it
      in beam order), the upper post ``b`` an OUTWARD corner or a ``p0`` end,
      with ``gap_width_min_m - tol <= |b - a| <= gap_width_max_m + tol`` and
      each post ending a wall that runs along the post-to-post line: for the
      post's segment (either of the two at a corner),
      ``|unit(p1 - p0) . unit(b - a)| >= cos(gap_align_rad)`` and the other
      post lies within ``gap_inline_m`` of its line, ``|n . q - c|``: a door
      sits in a wall, and two wall ends seen across a narrow corridor are no
      door. A corridor mouth seen obliquely has one post as an OPEN room-wall
      end; it pairs with the corner across.
    * **One post and a wall that continues** (:func:`_wall_end_openings`):
      the post's wall carried on past the post meets another wall, crossing
      it, within the width window. This is the exit flush with a room corner
      (the corridor's wall carries the room wall on, so there is no second
      post), and the exit seen at a grazing angle, whose far post hides behind
      its own corridor wall; the other side is then the crossing point
      (kind :data:`ON_WALL`), not a node.

    Either must be seen through (:func:`_sees_through`; measured along the
    beams, which a grazing view needs). The inward normal is
    ``n = unit(perp(b - a))`` with ``perp(x, y) = (-y, x)``, signed so that
    ``n . (a + b)/2 > 0``: away from the robot, into the opening. Openings
    that overlap in beam range are one opening seen twice, or one seen
    through another (a corridor's mouth and its open far end): pairs are
    taken before one-post openings (two seen posts are the stronger
    evidence), and within each kind the one nearest the robot is kept. With
    ``gap_behind_kept``, one lying wholly beyond the line of every nearer one
    it overlaps (by ``gap_behind_m``) is seen through them and kept as well:
    a door behind the gap between a cabinet and the wall beside it.
    """
    if len(nodes) < 1 or len(segments) == 0:
        return Gaps.empty()
    cands = [_post_pairs(segments, nodes, cfg) if len(nodes) >= 2 else None,
             _wall_end_openings(segments, nodes, points, cfg)]
    chosen: list[tuple[np.ndarray, ...]] = []
    spans: list[tuple[int, int]] = []
    for cand in cands:
        if cand is None or len(cand) == 0:
            continue
        a, b, ia, ib = cand.a, cand.b, cand.ia, cand.ib
        n_in = _inward_normals(a, b)
        order = np.argsort(norms(0.5 * (a + b)), kind="stable")   # nearest first; few
        for i in order:
            lo, hi = int(ia[i]), int(ib[i])
            if lo >= hi:
                continue
            over = [k for k, (s0, s1) in enumerate(spans) if not (hi <= s0 or lo >= s1)]
            if over and not (cfg.gap_behind_kept and all(_beyond(chosen[k], a[i], b[i], cfg) for k in over)):
                continue
            if _sees_through(points, lo, hi, a[i], n_in[i], cfg):
                spans.append((lo, hi))
                chosen.append((a[i], b[i], ia[i], ib[i], cand.kind_a[i], cand.kind_b[i], n_in[i]))
    if not chosen:
        return Gaps.empty()
    chosen.sort(key=lambda row: int(row[2]))
    a, b, ia, ib, ka, kb, n_in = (np.array(col) for col in zip(*chosen))
    return Gaps(a=a.reshape(-1, 2), b=b.reshape(-1, 2), width=norms(b - a).reshape(-1),
                inward=n_in.reshape(-1, 2), kind_a=ka.astype(int), kind_b=kb.astype(int),
                ia=ia.astype(int), ib=ib.astype(int))
