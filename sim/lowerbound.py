"""Lower bounds on a run's time: the shortest collision-free path of a disc through the task, at full speed.

* the escape room (:func:`escape_lower_bound`), this docstring: from the start until the whole footprint
  is past the finish;
* the hospital (:func:`hospital_lower_bound`, the comment above it): from the start into every room, to
  the parking wall, then within reach of the object.

The escape room.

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

from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from pico_bt.common.errors import WorldError
from pico_bt.common.params import param
from sim.geometry import clearance, points_in_polygon, polygon_edges, segment_segment_distance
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
    target_spacing_m: float = param(0.05, "m", "hospital: spacing of the points sampled along each door and "
                                    "the parking wall (besides their free intervals' ends)", lo=0.001, hi=1.0)


# ----------------------------------------------------------------------------------------------
# Visibility


def _visible(p: np.ndarray, q: np.ndarray, segments: np.ndarray, r: float) -> np.ndarray:
    """Whether each segment ``p[i] q[i]`` (E, 2) keeps distance >= ``r`` from every wall (W, 4).

    Walls are taken one at a time, each tested only against the edges still
    alive whose bounding box, grown by ``r``, overlaps the wall's: a room's
    walls are long and thin, so most pairs never reach the exact distance.
    The edges still alive are kept compacted (one coordinate per array), so
    each wall's box test runs over those alone.
    """
    alive = np.ones(len(p), dtype=bool)
    if len(p) == 0:
        return alive
    idx = np.arange(len(p))
    x0, y0 = np.minimum(p[:, 0], q[:, 0]) - r, np.minimum(p[:, 1], q[:, 1]) - r
    x1, y1 = np.maximum(p[:, 0], q[:, 0]) + r, np.maximum(p[:, 1], q[:, 1]) + r
    for w in segments:
        a, b = w[0:2], w[2:4]
        cand = np.flatnonzero((x0 <= max(a[0], b[0])) & (x1 >= min(a[0], b[0]))
                              & (y0 <= max(a[1], b[1])) & (y1 >= min(a[1], b[1])))
        if len(cand) == 0:
            continue
        e = idx[cand]
        d = segment_segment_distance(p[e], q[e], a[None, :], b[None, :])
        hit = d < r
        if hit.any():
            alive[e[hit]] = False
            keep = np.ones(len(idx), dtype=bool)
            keep[cand[hit]] = False
            idx, x0, y0, x1, y1 = idx[keep], x0[keep], y0[keep], x1[keep], y1[keep]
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


# ----------------------------------------------------------------------------------------------
# The hospital


@dataclass(frozen=True)
class HospitalTour:
    """The shortest hospital tour found, world frame: its length [m] (``inf`` when there is none), the rooms
    in the order they are first entered, and the path (K, 2) through each room's entry point, the parking
    touch point and the point within reach of the object."""

    length_m: float
    rooms: tuple[str, ...]
    path: np.ndarray
    parking_xy: np.ndarray | None = None
    reach_xy: np.ndarray | None = None


def _uncovered(a: np.ndarray, b: np.ndarray, walls: np.ndarray, tol_m: float) -> list[tuple[float, float]]:
    """The parameter intervals ``[t0, t1]`` (in [0, 1]) of segment ``a b`` that no collinear wall covers.

    A wall counts when both its end points lie within ``tol_m`` of the line
    through ``a`` and ``b``; it covers the interval between its end points'
    projections ``t = (p - a) . (b - a) / |b - a|^2``.
    """
    e = b - a
    ee = float(e @ e)
    w = walls.reshape(-1, 2, 2) - a
    off = np.abs(e[0] * w[..., 1] - e[1] * w[..., 0]) / math.sqrt(ee)
    t = (w @ e) / ee
    use = np.all(off <= tol_m, axis=1)
    spans = sorted(zip(np.clip(t[use].min(axis=1), 0.0, 1.0).tolist(), np.clip(t[use].max(axis=1), 0.0, 1.0).tolist()))
    out, cur = [], 0.0
    for lo, hi in spans:
        if lo > cur:
            out.append((cur, lo))
        cur = max(cur, hi)
    if cur < 1.0:
        out.append((cur, 1.0))
    return [(lo, hi) for lo, hi in out if (hi - lo) * math.sqrt(ee) > tol_m]


def _samples(g0: np.ndarray, g1: np.ndarray, segments: np.ndarray, r: float, cfg: LowerBoundConfig) -> np.ndarray:
    """Points (P, 2) of segment ``g0 g1`` where the disc fits: its free intervals' ends (shrunk by the margin)
    and every ``target_spacing_m`` between them."""
    length = float(np.hypot(*(g1 - g0)))
    shrink = cfg.margin * r / length
    out = []
    for lo, hi in _free_intervals(g0, g1, segments, r * (1.0 + cfg.margin)):
        lo, hi = lo + shrink * (lo > 0.0), hi - shrink * (hi < 1.0)
        if hi < lo:
            continue
        k = max(1, int(math.ceil((hi - lo) * length / cfg.target_spacing_m)))
        out.append(g0 + np.linspace(lo, hi, k + 1)[:, None] * (g1 - g0))
    return np.vstack(out) if out else np.empty((0, 2))


def _ring_points(segments: np.ndarray, r: float, cfg: LowerBoundConfig) -> np.ndarray:
    """The m-gon corners around every distinct end point of ``segments`` (module docstring), unfiltered."""
    ends = np.unique(np.round(segments.reshape(-1, 2), 9), axis=0)
    m = cfg.points_per_end
    radius = r / math.cos(math.pi / m) * (1.0 + cfg.margin)
    ang = 2.0 * math.pi * np.arange(m) / m
    ring = radius * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    return (ends[:, None, :] + ring[None, :, :]).reshape(-1, 2)


def _graph(points: np.ndarray, segments: np.ndarray, r: float, usable: np.ndarray,
           extra: list[tuple[int, int, float]] = ()) -> tuple[csr_matrix, np.ndarray, np.ndarray, np.ndarray]:
    """The visibility graph over the usable ``points``: an edge of length ``|p q|`` where segment ``p q`` keeps
    ``r`` from every segment; plus ``extra`` edges (i, j, weight) (node indices may go one past the points).
    Returns the graph and the visible pairs (i, j) with their lengths."""
    n = len(points) + (1 if extra else 0)
    idx = np.flatnonzero(usable)
    ii, jj = np.triu_indices(len(idx), k=1)
    i, j = idx[ii], idx[jj]
    ok = _visible(points[i], points[j], segments, r)
    i, j = i[ok], j[ok]
    w = np.hypot(*(points[j] - points[i]).T)
    if extra:
        ei, ej, ew = (np.array(v) for v in zip(*extra))
        i, j, w = np.concatenate([i, ei]), np.concatenate([j, ej]), np.concatenate([w, ew])
    return csr_matrix((w, (i, j)), shape=(n, n)), i, j, w


def _nearest_on_segments(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """The point (N, 2) of ``segments`` (W, 4) nearest each point (N, 2): ``a + s e`` with
    ``s = clamp((p - a) . e / |e|^2, 0, 1)`` on each segment, the nearest of those."""
    a, e = segments[None, :, :2], segments[None, :, 2:] - segments[None, :, :2]
    q = points[:, None, :] - a
    s = np.clip((q * e).sum(axis=2) / np.maximum((e * e).sum(axis=2), 1e-300), 0.0, 1.0)
    foot = a + s[..., None] * e
    k = np.argmin(np.hypot(*(foot - points[:, None, :]).transpose(2, 0, 1)), axis=1)
    return foot[np.arange(len(points)), k]


def _chain(pred: np.ndarray, target: int) -> list[int]:
    """Nodes from the Dijkstra source to ``target``, by the predecessor row (-9999 ends it)."""
    out = [target]
    while pred[out[-1]] >= 0:
        out.append(int(pred[out[-1]]))
    return out[::-1]


def shortest_hospital_tour(world: World, radius_m: float, reach_m: float,
                           config: LowerBoundConfig | None = None) -> HospitalTour:
    """The shortest collision-free hospital tour of a disc of radius ``radius_m`` [m], world frame.

    Problem. The disc's centre starts at ``world.start`` and must (1) enter
    every ground-truth room (its centre inside the room's polygon, as the
    simulator scores rooms_visited; the room holding the start is entered),
    in any order, (2) then touch the parking wall (centre ``r`` from it, on
    the start's side), (3) then come within ``reach_m`` of the object (the
    distance the simulator scores object_found with), which stands as a wall
    only after parking. Walls and cabinets are solid throughout, the object
    in leg (3); the centre keeps ``r`` from all of them.

    Method. A room is entered only through an opening of its boundary (a
    door: the part of its edges no wall covers), so "enter X" is "reach a
    point of one of X's doors" (in the limit). Sampling each door's free part
    (every ``target_spacing_m`` plus the free intervals' ends) and the
    parking touch line (the parking wall shifted by ``r``) gives key points.
    On the escape room's visibility graph (m-gons around every segment end
    point, inside the building) plus the key points, Dijkstra gives the
    shortest distance ``D(a, b)`` between any two key points. The order of
    the rooms is a shortest path through one point of every room, solved
    exactly by dynamic programming over subsets (Held-Karp; ``n <= 6`` rooms
    make ``2^n`` subsets)::

        C({k}, b)      = D(start, b)                                 b a point of room k
        C(S + {k}, b)  = min_a C(S, a) + D(a, b)                     a a point of S's last room
        L              = min_{a, p} C(all, a) + D(a, p) + E(p)       p a parking touch point

    ``C(S, a)``: the shortest path from the start that has entered every room
    of ``S``, reaching ``a`` last; ``E(p)``: the shortest path from ``p`` to
    within reach of the object on the graph with the object in place, by
    Dijkstra from a sink joined to every vertex ``v`` by its straight leg to
    the reach region, ``d(v, object) - reach`` long (0 within reach), where
    that leg is free (the nearest point of a convex region is the foot of
    the perpendicular). Every tour, its rooms taken in the order first
    entered, has this form, so ``L`` is the optimum up to the discretisation.

    Bound. Every leg is checked collision-free, so the tour is a real path
    and ``L >= L*``. It exceeds ``L*`` by the m-gons (at most ``2 pi (R - r)``,
    6 mm for m = 32, per bend: the escape room's docstring) and by the sampled
    points: a shortest path meets a door or the parking line where its length,
    smooth in that point, is least, inside an interval or at a sampled end,
    so the excess is second order in the spacing (under a millimetre at 5 cm).

    Raises :class:`WorldError` when the world has no start, parking wall,
    object or rooms, or the disc at the start overlaps a wall.
    """
    cfg = config or LowerBoundConfig()
    r = float(radius_m)
    if not r > 0.0:
        raise ValueError(f"radius_m must be positive, got {radius_m}")
    for key, value in (("start", world.start), ("parking_wall", world.parking_wall),
                       ("object", world.object_polygon), ("rooms", world.rooms or None)):
        if value is None:
            raise WorldError(f"{world.source}: the hospital's lower bound needs {key}")
    segments = np.asarray(world.segments, dtype=np.float64).reshape(-1, 4)
    obj_poly = np.asarray(world.object_polygon, dtype=np.float64)
    obj = polygon_edges(obj_poly)
    start = np.array([world.start.x, world.start.y], dtype=np.float64)
    if float(clearance(start, segments)[0]) < r:
        raise WorldError(f"{world.source}: start: a footprint of radius {r} m overlaps a wall")
    tol = 1e-6
    walls = segments[:world.n_walls]

    # Key points: the start, each room's door points, the parking touch points.
    rooms = [room for room in world.rooms if not points_in_polygon(start, room.polygon)[0]]
    groups, keys = [], [start[None]]
    count = 1
    for room in rooms:
        pts = []
        for a, b in polygon_edges(np.asarray(room.polygon, dtype=np.float64)).reshape(-1, 2, 2):
            for lo, hi in _uncovered(a, b, walls, tol):
                pts.append(_samples(a + lo * (b - a), a + hi * (b - a), segments, r, cfg))
        pts = np.vstack(pts) if pts else np.empty((0, 2))
        groups.append(np.arange(count, count + len(pts)))
        keys.append(pts)
        count += len(pts)
    p0, p1 = np.asarray(world.parking_wall, dtype=np.float64)
    u = (p1 - p0) / np.hypot(*(p1 - p0))
    n = np.array([-u[1], u[0]])
    if float((start - p0) @ n) < 0.0:
        n = -n
    touch = r * (1.0 + 2.0 * cfg.margin)      # a hair off the disc's touch, so the samples keep r(1 + margin)
    park = _samples(p0 + touch * n, p1 + touch * n, segments, r, cfg)
    parking_idx = np.arange(count, count + len(park))
    keys.append(park)
    keys = np.vstack(keys)
    nk = len(keys)
    none = HospitalTour(math.inf, tuple(r_.name for r_ in rooms), np.empty((0, 2)))
    if any(len(g) == 0 for g in groups) or len(park) == 0:
        return none

    # Vertices: the key points, then the m-gon corners inside the building and clear of the walls.
    ring = _ring_points(np.vstack([segments, obj]), r, cfg)
    inside = np.zeros(len(ring), dtype=bool)
    for room in world.rooms:
        inside |= points_in_polygon(ring, room.polygon)
    ring = ring[inside & (clearance(ring, segments) >= r * (1.0 + cfg.margin))]
    points = np.vstack([keys, ring])
    everywhere = np.ones(len(points), dtype=bool)

    # Legs before the object appears: shortest distances between key points.
    g1, i, j, w = _graph(points, segments, r, everywhere)
    dist, pred = dijkstra(g1, directed=False, indices=np.arange(nk), return_predecessors=True)
    d = dist[:, :nk]

    # The last leg, the object in place: from every vertex to within reach, through a sink (node len(points)).
    clear_of_obj = (clearance(points, obj) >= r * (1.0 + cfg.margin)) & ~points_in_polygon(points, obj_poly)
    keep = clear_of_obj[i] & clear_of_obj[j]
    keep[keep] = _visible(points[i[keep]], points[j[keep]], obj, r)
    to_obj = clearance(points, obj)
    near = _nearest_on_segments(points, obj)
    away = points - near
    feet = near + reach_m * away / np.maximum(np.hypot(*away.T), 1e-12)[:, None]
    far = clear_of_obj & (to_obj > reach_m)
    leg_ok = np.zeros(len(points), dtype=bool)
    leg_ok[far] = _visible(points[far], feet[far], np.vstack([segments, obj]), r)
    within = clear_of_obj & (to_obj <= reach_m)
    sink = len(points)
    term = [(int(k), sink, 0.0) for k in np.flatnonzero(within)] + \
           [(int(k), sink, float(to_obj[k] - reach_m)) for k in np.flatnonzero(leg_ok)]
    if not term:
        return none
    ti, tj, tw = (np.array(v) for v in zip(*term))
    g2 = csr_matrix((np.concatenate([w[keep], tw]), (np.concatenate([i[keep], ti]), np.concatenate([j[keep], tj]))),
                    shape=(sink + 1, sink + 1))
    dist2, pred2 = dijkstra(g2, directed=False, indices=sink, return_predecessors=True)
    final = d[:, parking_idx] + dist2[parking_idx][None, :]           # (key, parking point)

    # Held-Karp over the rooms (comment above): best[S][a], a the point of the last room entered.
    n_rooms = len(rooms)
    full = (1 << n_rooms) - 1
    best = {0: np.full(nk, math.inf)}
    best[0][0] = 0.0
    back: dict[tuple[int, int], tuple[int, int]] = {}
    for mask in range(full + 1):
        if mask not in best or not np.isfinite(best[mask]).any():
            continue
        cur = best[mask]
        src = np.flatnonzero(np.isfinite(cur))
        via = cur[src][:, None] + d[src]                                # (sources, keys)
        arg = np.argmin(via, axis=0)
        reach_cost = via[arg, np.arange(nk)]
        for k in range(n_rooms):
            if mask & (1 << k):
                continue
            nxt = mask | (1 << k)
            row = best.setdefault(nxt, np.full(nk, math.inf))
            g = groups[k]
            better = reach_cost[g] < row[g]
            row[g[better]] = reach_cost[g][better]
            for b in g[better]:
                back[(nxt, int(b))] = (mask, int(src[arg[b]]))
    last = best.get(full, np.full(nk, math.inf))
    total = last[:, None] + final
    if not np.isfinite(total).any():
        return none
    a, p = np.unravel_index(int(np.argmin(total)), total.shape)
    length = float(total[a, p])

    # The path back: room entry points, then the parking point, then the last leg to the reach point.
    stops, mask, node = [], full, int(a)
    while mask:
        stops.append(node)
        mask, node = back[(mask, node)]
    stops = [0] + stops[::-1]
    legs = stops + [int(parking_idx[p])]
    path = [points[0]]
    for s, t in zip(legs[:-1], legs[1:]):
        path.extend(points[_chain(pred[s], t)[1:]])
    chain2 = _chain(pred2, int(parking_idx[p]))[::-1]                  # parking point ... last vertex, sink
    path.extend(points[chain2[1:-1]])
    last_vertex = chain2[-2]
    reach_xy = points[last_vertex] if within[last_vertex] else feet[last_vertex]
    if not within[last_vertex]:
        path.append(reach_xy)
    path = np.vstack(path)
    path = path[np.r_[True, np.any(np.diff(path, axis=0) != 0.0, axis=1)]]
    return HospitalTour(length, _first_entered(path, rooms, tol), path, points[parking_idx[p]], reach_xy)


def _first_entered(path: np.ndarray, rooms: list, tol_m: float, step_m: float = 0.01) -> tuple[str, ...]:
    """The rooms' names in the order the polyline first comes within ``tol_m`` of each (sampled every ``step_m``)."""
    pts = [path[:1]]
    for a, b in zip(path[:-1], path[1:]):
        k = max(2, int(math.ceil(np.hypot(*(b - a)) / step_m)) + 1)
        pts.append(a + np.linspace(0.0, 1.0, k)[1:, None] * (b - a))
    pts = np.vstack(pts)
    first = {}
    for room in rooms:
        poly = np.asarray(room.polygon, dtype=np.float64)
        hit = points_in_polygon(pts, poly) | (clearance(pts, polygon_edges(poly)) <= tol_m)
        first[room.name] = int(np.argmax(hit)) if hit.any() else len(pts)
    return tuple(sorted(first, key=first.get))


def hospital_lower_bound(world: World, radius_m: float = 0.2, speed_m_s: float = 0.5, reach_m: float = 0.8,
                         config: LowerBoundConfig | None = None) -> float:
    """Lower bound [s] on a hospital mission: the shortest tour (:func:`shortest_hospital_tour`) / ``speed_m_s``.

    ``T >= L* / v_max`` as for the escape room (:func:`escape_lower_bound`,
    whose note on PICO's diagonal speed holds here too); ``reach_m`` is the
    simulator's ``object_found_distance_m``. ``inf`` when no tour exists.
    """
    if not speed_m_s > 0.0:
        raise ValueError(f"speed_m_s must be positive, got {speed_m_s}")
    return shortest_hospital_tour(world, radius_m, reach_m, config).length_m / speed_m_s
