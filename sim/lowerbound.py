"""The escape room's lower bound: the shortest collision-free escape of a disc, and its time.

Ground truth, for scoring only (the controller never sees it).

Problem. A disc of radius ``r`` starts with its centre at ``world.start``; it is
done when its whole footprint has passed the finish segment ``f0 f1``, i.e.
its centre lies on the *goal segment*, the finish segment shifted by ``r``
along the unit normal ``n`` that points away from the start::

    goal(t) = f0 + t (f1 - f0) + r n,   t in [0, 1],   (start - f0) . n < 0

restricted to the points where the disc fits (clearance >= r from every
segment). The configuration-space obstacle of a zero-thickness segment is the
segment inflated by ``r`` (a capsule), so the shortest path of the centre is
the shortest path among capsules: straight tangent segments joined by arcs of
radius ``r`` around segment end points.

Method: a visibility graph (exact for polygonal obstacles up to the arc
discretisation; no grid bias).

* Vertices: the start; around every distinct segment end point ``c`` the ``m``
  corners of a regular m-gon circumscribed about the circle of radius ``r``,
  ``c + R (cos(2 pi k / m), sin(2 pi k / m))`` with ``R = r sec(pi / m) (1 + eps)``,
  kept when they are not inside any capsule. Because ``R cos(pi / m) > r``,
  every edge of the m-gon stays outside the disc of radius ``r``.
* Edges: between two vertices when the straight segment keeps distance
  ``>= r`` from every wall segment (:func:`segment_segment_distance`).
* Goal: from each vertex, the nearest point of each free interval of the goal
  segment (the foot of the perpendicular, clamped to the interval; exact, since
  the goal is a straight segment), plus samples along the free goal and the
  interval end points, each joined to the vertex when visible.
* Dijkstra (dense, O(V^2) in numpy) from the start to a virtual sink behind
  all goal points.

Bound. Every returned path is checked collision-free, so its length ``L`` is
at least the true optimum ``L*``. It exceeds it only through the m-gons: a
taut path around the m-gon of circumradius ``R`` instead of the circle of
radius ``r`` is longer by at most ``2 pi (R - r)`` per end point it bends
around (the m-gon lies inside the disc of radius ``R``, the r-disc's hull
grown by ``R - r``; perimeters of convex hulls grow by ``2 pi (R - r)`` under
that growth). With ``m = 32``, ``R - r = 0.0048 r``: under 6.1 mm per bend for
``r = 0.2`` m, and on the arcs alone the m-gon is longer than the circle by the
factor ``m tan(pi / m) / pi - 1 = 0.32 %`` (0.14 % for m = 48, 0.08 % for 64).
So ``L* <= L <= L* + k 2 pi (R - r)`` for a path with ``k`` bends, provided no
passage is within ``r (sec(pi / m) - 1)`` (about 1 mm) of exactly ``2 r`` wide:
such a passage may read as closed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pico_bt.common.errors import WorldError
from pico_bt.common.params import param
from sim.geometry import clearance, segment_segment_distance
from sim.world import World


@dataclass
class LowerBoundConfig:
    """Resolution of the visibility graph behind :func:`shortest_escape_path`."""

    points_per_end: int = param(32, "-", "corners of the polygon placed around each segment end point",
                                lo=8, hi=256)
    goal_samples: int = param(41, "-", "evenly spaced samples along the goal segment (besides the exact feet)",
                              lo=2, hi=1000)
    margin: float = param(1e-6, "-", "relative clearance margin, so that tangent edges never graze a capsule",
                          lo=0.0, hi=1e-2)


# ----------------------------------------------------------------------------------------------
# Visibility


def _visible(p: np.ndarray, q: np.ndarray, segments: np.ndarray, r: float) -> np.ndarray:
    """Whether each segment ``p[i] q[i]`` (E, 2) keeps distance >= ``r`` from every wall (W, 4).

    Walls are taken one at a time, each tested only against the edges still
    alive whose bounding box, grown by ``r``, overlaps the wall's: a room's
    walls are long and thin, so most pairs never reach the exact distance.
    """
    alive = np.ones(len(p), dtype=bool)
    if len(p) == 0:
        return alive
    lo = np.minimum(p, q) - r
    hi = np.maximum(p, q) + r
    for w in segments:
        a, b = w[0:2], w[2:4]
        wlo, whi = np.minimum(a, b), np.maximum(a, b)
        cand = np.flatnonzero(alive & np.all(lo <= whi, axis=1) & np.all(hi >= wlo, axis=1))
        if len(cand) == 0:
            continue
        d = segment_segment_distance(p[cand], q[cand], a[None, :], b[None, :])
        alive[cand[d < r]] = False
    return alive


# ----------------------------------------------------------------------------------------------
# The goal segment


def _free_intervals(g0: np.ndarray, g1: np.ndarray, segments: np.ndarray, r: float) -> list[tuple[float, float]]:
    """Parameter intervals ``[t0, t1]`` of ``g0 + t (g1 - g0)``, ``t in [0, 1]``, at clearance >= r.

    A capsule is convex, so a line meets it in one interval: the hull of the
    line's intervals in the two end discs and in the rectangle
    ``0 <= (x - a) . e_hat <= |e|, |(x - a) . e_perp| <= r``. The free set is
    ``[0, 1]`` minus the union of those (open) intervals.
    """
    u = g1 - g0
    blocked: list[tuple[float, float]] = []
    uu = float(u @ u)
    for w in segments:
        a, b = w[0:2], w[2:4]
        lo, hi = np.inf, -np.inf
        for c in (a, b):                       # |g0 + t u - c| < r: a quadratic in t
            q = g0 - c
            bq, cq = float(u @ q), float(q @ q) - r * r
            disc = bq * bq - uu * cq
            if disc > 0.0:
                s = math.sqrt(disc)
                lo, hi = min(lo, (-bq - s) / uu), max(hi, (-bq + s) / uu)
        e = b - a
        length = float(np.hypot(*e))
        if length > 0.0:                      # slab clipping against the rectangle
            eh = e / length
            en = np.array([-eh[1], eh[0]])
            t0, t1 = -np.inf, np.inf
            for axis, (smin, smax) in ((eh, (0.0, length)), (en, (-r, r))):
                base, rate = float((g0 - a) @ axis), float(u @ axis)
                if rate == 0.0:
                    if not smin < base < smax:
                        t0, t1 = np.inf, -np.inf
                else:
                    ta, tb = sorted(((smin - base) / rate, (smax - base) / rate))
                    t0, t1 = max(t0, ta), min(t1, tb)
            if t0 < t1:
                lo, hi = min(lo, t0), max(hi, t1)
        if lo < hi:
            blocked.append((lo, hi))
    free: list[tuple[float, float]] = []
    t = 0.0
    for lo, hi in sorted(blocked):
        if lo > t:
            free.append((t, min(lo, 1.0)))
        t = max(t, hi)
        if t >= 1.0:
            break
    if t < 1.0:
        free.append((t, 1.0))
    return [(lo, hi) for lo, hi in free if hi > lo]


# ----------------------------------------------------------------------------------------------
# The graph


def _end_point_vertices(segments: np.ndarray, r: float, cfg: LowerBoundConfig) -> np.ndarray:
    """Corners (M, 2) of the circumscribed polygons around every distinct end point, outside all capsules."""
    ends = np.unique(np.round(segments.reshape(-1, 2), 9), axis=0)
    m = cfg.points_per_end
    radius = r / math.cos(math.pi / m) * (1.0 + cfg.margin)
    ang = 2.0 * math.pi * np.arange(m) / m
    ring = radius * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    pts = (ends[:, None, :] + ring[None, :, :]).reshape(-1, 2)
    return pts[clearance(pts, segments) >= r * (1.0 + cfg.margin)]


def _dense_dijkstra(weights: np.ndarray, source: int, target: int) -> tuple[float, np.ndarray]:
    """Shortest distance and predecessor array on a dense graph (``inf`` = no edge), O(V^2)."""
    n = len(weights)
    dist = np.full(n, np.inf)
    prev = np.full(n, -1)
    done = np.zeros(n, dtype=bool)
    dist[source] = 0.0
    while True:
        tentative = np.where(done, np.inf, dist)
        u = int(np.argmin(tentative))
        if not np.isfinite(tentative[u]) or u == target:
            break
        done[u] = True
        better = dist[u] + weights[u] < dist
        better &= ~done
        dist[better] = dist[u] + weights[u][better]
        prev[better] = u
    return float(dist[target]), prev


def shortest_escape_path(world: World, radius_m: float, config: LowerBoundConfig | None = None) -> np.ndarray:
    """The shortest collision-free escape of a disc of radius ``radius_m`` [m], as a polyline (K, 2), world frame.

    From ``world.start`` (x, y) to the nearest point of the goal segment (the
    finish segment shifted by ``radius_m`` to the side away from the start,
    where the disc fits). Every edge keeps distance ``>= radius_m`` from every
    segment. Empty (0, 2) when there is no such path. See the module docstring
    for the method and how far above the true optimum the length can be.

    Raises :class:`WorldError` when the world has no start or finish, the
    start lies on the finish line, or the disc at the start overlaps a segment.
    """
    cfg = config or LowerBoundConfig()
    r = float(radius_m)
    if not r > 0.0:
        raise ValueError(f"radius_m must be positive, got {radius_m}")
    if world.start is None or world.finish is None:
        raise WorldError(f"{world.source}: the lower bound needs a start and a finish")
    segments = np.asarray(world.segments, dtype=np.float64).reshape(-1, 4)
    start = np.array([world.start.x, world.start.y], dtype=np.float64)
    finish = np.asarray(world.finish, dtype=np.float64).reshape(2, 2)
    f0, f1 = finish
    along = f1 - f0
    if not np.hypot(*along) > 0.0:
        raise WorldError(f"{world.source}: finish: the segment has zero length")
    normal = np.array([-along[1], along[0]]) / np.hypot(*along)
    side = float((start - f0) @ normal)
    if side == 0.0:
        raise WorldError(f"{world.source}: start: lies on the finish line")
    if side > 0.0:
        normal = -normal
    start_clear = float(clearance(start, segments)[0])
    if start_clear < r:
        raise WorldError(f"{world.source}: start: a footprint of radius {r} m overlaps a wall "
                         f"(clearance {start_clear:.3f} m)")

    # Goal segment and its free intervals, shrunk by the margin so goal points never graze a capsule.
    g0, g1 = f0 + r * normal, f1 + r * normal
    gu = g1 - g0
    glen = float(np.hypot(*gu))
    shrink = cfg.margin * r / glen
    intervals = [(lo + shrink * (lo > 0.0), hi - shrink * (hi < 1.0)) for lo, hi in _free_intervals(g0, g1, segments, r)]
    intervals = [(lo, hi) for lo, hi in intervals if hi >= lo]
    if not intervals:
        return np.empty((0, 2))

    verts = np.vstack([start[None, :], _end_point_vertices(segments, r, cfg)])
    n = len(verts)

    # Goal candidates: shared samples and interval ends, plus each vertex's feet on each interval.
    ts = np.linspace(0.0, 1.0, cfg.goal_samples)
    shared_t = np.concatenate([ts[[any(lo <= t <= hi for lo, hi in intervals) for t in ts]],
                               np.array([t for iv in intervals for t in iv])])
    foot_t = ((verts - g0) @ gu) / (glen * glen)                               # (V,)
    feet_t = np.stack([np.clip(foot_t, lo, hi) for lo, hi in intervals], axis=1)  # (V, I)
    cand_t = np.concatenate([feet_t, np.broadcast_to(shared_t, (n, len(shared_t)))], axis=1)
    cand = g0 + cand_t[..., None] * gu                                         # (V, C, 2)
    vi = np.repeat(np.arange(n), cand.shape[1])
    goal_pts = cand.reshape(-1, 2)
    ok = _visible(verts[vi], goal_pts, segments, r)
    cost = np.where(ok, np.hypot(*(goal_pts - verts[vi]).T), np.inf).reshape(n, -1)
    best_goal = np.argmin(cost, axis=1)
    terminal = cost[np.arange(n), best_goal]

    # Vertex-to-vertex edges.
    i, j = np.triu_indices(n, k=1)
    ok = _visible(verts[i], verts[j], segments, r)
    i, j = i[ok], j[ok]
    sink = n
    weights = np.full((n + 1, n + 1), np.inf)
    length = np.hypot(*(verts[j] - verts[i]).T)
    weights[i, j] = length
    weights[j, i] = length
    weights[:n, sink] = terminal

    total, prev = _dense_dijkstra(weights, 0, sink)
    if not np.isfinite(total):
        return np.empty((0, 2))
    chain = []
    node = int(prev[sink])
    last = node
    while node != -1:
        chain.append(node)
        node = int(prev[node])
    path = np.vstack([verts[chain[::-1]], cand[last, best_goal[last]][None, :]])
    return path


def path_length(path: np.ndarray) -> float:
    """Length [m] of a polyline (K, 2): ``sum |p_{k+1} - p_k|``; ``inf`` for an empty one (no path)."""
    path = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    if len(path) == 0:
        return math.inf
    return float(np.hypot(*np.diff(path, axis=0).T).sum())


def escape_lower_bound(world: World, radius_m: float = 0.2, speed_m_s: float = 0.5,
                       config: LowerBoundConfig | None = None) -> float:
    """Lower bound [s] on the escape time: shortest escape length / ``speed_m_s``; ``inf`` without a path.

    ``T >= L* / v_max`` for any robot whose speed along its path never exceeds
    ``v_max``: acceleration and turning are ignored (both only add time). The
    length is that of :func:`shortest_escape_path`, which may exceed the true
    optimum by a few millimetres per bend (module docstring): a ~0.01 s
    excess per bend at 0.5 m/s, far below a run's scatter.

    Note on PICO: the base clamps ``|vx|`` and ``|vy|`` separately, so driving
    diagonally in the robot frame reaches ``sqrt(2) * 0.5`` m/s. The default
    0.5 m/s bounds a robot that drives along one axis; a strict bound over all
    motions passes ``speed_m_s = 0.5 * sqrt(2)``.
    """
    if not speed_m_s > 0.0:
        raise ValueError(f"speed_m_s must be positive, got {speed_m_s}")
    return path_length(shortest_escape_path(world, radius_m, config)) / speed_m_s
