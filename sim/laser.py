"""Ray casting: the distance along each beam to the nearest segment, vectorised over beams and walls.

A beam from ``p`` in unit direction ``d`` meets the segment ``a + s (b - a)``,
``s in [0, 1]``, at distance ``t`` where, with ``e = b - a``, ``q = a - p`` and
``cross(u, v) = u_x v_y - u_y v_x``::

    den = cross(d, e)
    t   = cross(q, e) / den        (t > 0: in front of the sensor)
    s   = cross(q, d) / den        (0 <= s <= 1: on the segment)

``den = 0`` means the beam is parallel to the wall and never meets it.
"""
from __future__ import annotations

import numpy as np


def cast_rays(segments: np.ndarray, origin: tuple[float, float], angles: np.ndarray,
              max_range: float = np.inf) -> np.ndarray:
    """Distance [m] from ``origin`` along each world-frame beam angle to the nearest segment.

    ``segments`` is (W, 4) rows (x1, y1, x2, y2); ``angles`` (N,) world-frame
    beam directions [rad]. Beams that hit nothing within ``max_range`` give ``inf``.
    """
    angles = np.asarray(angles, dtype=np.float64)
    if len(segments) == 0:
        return np.full(angles.shape, np.inf)
    px, py = origin
    ax = segments[:, 0] - px
    ay = segments[:, 1] - py
    ex = segments[:, 2] - segments[:, 0]
    ey = segments[:, 3] - segments[:, 1]
    if np.isfinite(max_range):
        # Walls wholly out of range cannot be hit: distance from origin to segment > max_range.
        ee = ex * ex + ey * ey
        s0 = np.clip(-(ax * ex + ay * ey) / np.where(ee > 0, ee, 1.0), 0.0, 1.0)
        near = np.hypot(ax + s0 * ex, ay + s0 * ey) <= max_range
        ax, ay, ex, ey = ax[near], ay[near], ex[near], ey[near]
        if len(ax) == 0:
            return np.full(angles.shape, np.inf)
    dx = np.cos(angles)[:, None]
    dy = np.sin(angles)[:, None]
    den = dx * ey - dy * ex                                                  # cross(d, e), (N, W)
    qe = ax * ey - ay * ex                                                   # cross(q, e), (W,)
    qd = ax * dy - ay * dx                                                   # cross(q, d), (N, W)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / den
        t = qe * inv
        s = qd * inv
    hit = (t > 0.0) & (s >= 0.0) & (s <= 1.0)
    t = np.where(hit, t, np.inf)
    dist = t.min(axis=1)
    if np.isfinite(max_range):
        dist[dist > max_range] = np.inf
    return dist
