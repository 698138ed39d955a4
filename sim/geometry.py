"""Plane geometry on numpy arrays: distances to segments and polygons, inside tests.

Segments are rows ``(x1, y1, x2, y2)`` [m]; polygons are vertex arrays (K, 2),
closed implicitly (vertex K-1 joins vertex 0). Every function broadcasts or
vectorises over points and segments; none loops in Python per element.
"""
from __future__ import annotations

import numpy as np

#: points per block in :func:`clearance`: bounds the (N, W) temporaries
CLEARANCE_CHUNK = 4096


def cross(ax: np.ndarray, ay: np.ndarray, bx: np.ndarray, by: np.ndarray) -> np.ndarray:
    """``cross(a, b) = a_x b_y - a_y b_x``."""
    return ax * by - ay * bx


def _segment_parameter(qx, qy, ex, ey):
    """``s = clamp((q . e) / (e . e), 0, 1)``; 0 for a zero-length segment."""
    ee = ex * ex + ey * ey
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(ee > 0.0, (qx * ex + qy * ey) / np.where(ee > 0.0, ee, 1.0), 0.0)
    return np.clip(s, 0.0, 1.0)


def point_segment_distance(px: np.ndarray, py: np.ndarray, ax: np.ndarray, ay: np.ndarray,
                           bx: np.ndarray, by: np.ndarray) -> np.ndarray:
    """Distance [m] from point ``p`` to segment ``a b``, broadcast over all arguments.

    The nearest point is ``a + s e`` with ``e = b - a`` and
    ``s = clamp((p - a) . e / |e|^2, 0, 1)``; ``d = |p - a - s e|``.
    A zero-length segment is its point ``a``.
    """
    ex, ey = bx - ax, by - ay
    qx, qy = px - ax, py - ay
    s = _segment_parameter(qx, qy, ex, ey)
    return np.hypot(qx - s * ex, qy - s * ey)


def distances_to_segments(segments: np.ndarray, x: float, y: float) -> np.ndarray:
    """Distance (W,) [m] from the point ``(x, y)`` to each segment."""
    s = segments
    return point_segment_distance(x, y, s[:, 0], s[:, 1], s[:, 2], s[:, 3])


def nearest_points_on_segments(segments: np.ndarray, x: float, y: float) -> np.ndarray:
    """The point (W, 2) of each segment nearest to ``(x, y)``: ``a + s e`` as above."""
    ax, ay = segments[:, 0], segments[:, 1]
    ex, ey = segments[:, 2] - ax, segments[:, 3] - ay
    s = _segment_parameter(x - ax, y - ay, ex, ey)
    return np.column_stack([ax + s * ex, ay + s * ey])


def clearance(points: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Distance (N,) [m] from each point (N, 2) to the nearest segment (W, 4); ``inf`` without segments.

    Evaluated in blocks of :data:`CLEARANCE_CHUNK` points.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(segments) == 0:
        return np.full(len(points), np.inf)
    s = np.asarray(segments, dtype=np.float64)
    out = np.empty(len(points))
    for i in range(0, len(points), CLEARANCE_CHUNK):
        p = points[i:i + CLEARANCE_CHUNK]
        d = point_segment_distance(p[:, :1], p[:, 1:], s[:, 0], s[:, 1], s[:, 2], s[:, 3])
        out[i:i + CLEARANCE_CHUNK] = d.min(axis=1)
    return out


def segment_segment_distance(p0: np.ndarray, p1: np.ndarray, a0: np.ndarray, a1: np.ndarray) -> np.ndarray:
    """Distance [m] between segments ``p0 p1`` and ``a0 a1``; arrays (..., 2), broadcast.

    In the plane two segments either cross properly (distance 0) or their
    distance is attained at an end point of one of them::

        o(x, y, z) = cross(y - x, z - x)
        cross properly  <=>  o(p0,p1,a0) o(p0,p1,a1) < 0  and  o(a0,a1,p0) o(a0,a1,p1) < 0
        otherwise  d = min(d(p0, a0a1), d(p1, a0a1), d(a0, p0p1), d(a1, p0p1))

    with ``d(x, ab)`` from :func:`point_segment_distance`. Touching and
    collinear-overlapping pairs have an end point on the other segment, so the
    strict test plus the four point distances covers them.
    """
    p0x, p0y, p1x, p1y = p0[..., 0], p0[..., 1], p1[..., 0], p1[..., 1]
    a0x, a0y, a1x, a1y = a0[..., 0], a0[..., 1], a1[..., 0], a1[..., 1]
    ux, uy = p1x - p0x, p1y - p0y
    vx, vy = a1x - a0x, a1y - a0y
    o1 = cross(ux, uy, a0x - p0x, a0y - p0y)
    o2 = cross(ux, uy, a1x - p0x, a1y - p0y)
    o3 = cross(vx, vy, p0x - a0x, p0y - a0y)
    o4 = cross(vx, vy, p1x - a0x, p1y - a0y)
    crossing = (o1 * o2 < 0.0) & (o3 * o4 < 0.0)
    d = np.minimum(
        np.minimum(point_segment_distance(p0x, p0y, a0x, a0y, a1x, a1y),
                   point_segment_distance(p1x, p1y, a0x, a0y, a1x, a1y)),
        np.minimum(point_segment_distance(a0x, a0y, p0x, p0y, p1x, p1y),
                   point_segment_distance(a1x, a1y, p0x, p0y, p1x, p1y)))
    return np.where(crossing, 0.0, d)


def points_in_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Even-odd rule: True (N,) where a point lies inside the polygon (K, 2).

    A horizontal ray to +x from ``p`` crosses edge ``(v_i, v_j)`` when
    ``(y_i > p_y) != (y_j > p_y)`` and ``p_x < x_i + (p_y - y_i)(x_j - x_i)/(y_j - y_i)``;
    an odd number of crossings means inside.
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    v = np.asarray(polygon, dtype=np.float64)
    xi, yi = v[:, 0], v[:, 1]
    xj, yj = np.roll(xi, -1), np.roll(yi, -1)
    px, py = p[:, :1], p[:, 1:]
    straddle = (yi > py) != (yj > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        xcross = xi + (py - yi) * (xj - xi) / (yj - yi)
    return ((straddle & (px < xcross)).sum(axis=1) % 2) == 1


def polygon_edges(polygon: np.ndarray) -> np.ndarray:
    """Edges (K, 4) of a closed polygon (K, 2): vertex k to vertex k+1."""
    v = np.asarray(polygon, dtype=np.float64)
    return np.hstack([v, np.roll(v, -1, axis=0)])


def polygon_centroid(polygon: np.ndarray) -> np.ndarray:
    """Area centroid (2,) of a simple polygon (K, 2) (shoelace); the vertex mean if its area is zero."""
    v = np.asarray(polygon, dtype=np.float64)
    x, y = v[:, 0], v[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    c = x * yn - xn * y
    area = c.sum() / 2.0
    if abs(area) < 1e-12:
        return v.mean(axis=0)
    return np.array([((x + xn) * c).sum(), ((y + yn) * c).sum()]) / (6.0 * area)


def polygon_area(polygon: np.ndarray) -> float:
    """Unsigned area [m^2] of a polygon (K, 2) by the shoelace formula ``|sum(x_k y_k+1 - x_k+1 y_k)| / 2``."""
    v = np.asarray(polygon, dtype=np.float64)
    x, y = v[:, 0], v[:, 1]
    return float(abs((x * np.roll(y, -1) - np.roll(x, -1) * y).sum()) / 2.0)


def polygon_is_simple(polygon: np.ndarray) -> bool:
    """True when no two edges of the closed polygon (K, 2) meet except neighbours at their shared vertex.

    Edge pairs (i, j) that are not neighbours must be apart:
    :func:`segment_segment_distance` > 0 (a bow-tie's crossing edges, a
    vertex touching another edge, a doubled-back edge all fail). O(K^2).
    """
    v = np.asarray(polygon, dtype=np.float64)
    k = len(v)
    if k < 3:
        return False
    a0, a1 = v, np.roll(v, -1, axis=0)
    i, j = np.triu_indices(k, 1)
    apart = (j - i != 1) & ~((i == 0) & (j == k - 1))          # neighbours share a vertex by design
    i, j = i[apart], j[apart]
    if len(i) and np.any(segment_segment_distance(a0[i], a1[i], a0[j], a1[j]) <= 0.0):
        return False
    # neighbours may only meet at their shared vertex: not fold back over each other
    e = a1 - a0
    en = np.roll(e, -1, axis=0)
    folded = (cross(e[:, 0], e[:, 1], en[:, 0], en[:, 1]) == 0.0) & ((e * en).sum(axis=1) < 0.0)
    return not bool(np.any(folded)) if k > 3 else True


def distance_to_polygon(polygon: np.ndarray, x: float, y: float) -> float:
    """Distance [m] from ``(x, y)`` to the polygon: 0 inside, else to the nearest edge."""
    if points_in_polygon(np.array([x, y]), polygon)[0]:
        return 0.0
    return float(distances_to_segments(polygon_edges(polygon), x, y).min())
