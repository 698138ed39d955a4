"""The simulated laser: ray casting against segments, and a PICO scan with noise and faults.

Ray casting. A beam from ``p`` in unit direction ``d`` meets the segment
``a + s (b - a)``, ``s in [0, 1]``, at distance ``t`` where, with ``e = b - a``,
``q = a - p`` and ``cross(u, v) = u_x v_y - u_y v_x``::

    den = cross(d, e)
    t   = cross(q, e) / den        (t > 0: in front of the sensor)
    s   = cross(q, d) / den        (0 <= s <= 1: on the segment)

``den = 0`` means the beam is parallel to the wall and never meets it.

Instead of testing every beam against every wall (N x W pairs), each wall is
tested only against the beams inside the angular interval it subtends seen
from ``p``: a wall not through ``p`` subtends the arc from the direction of
one end point to the other, of width ``atan2(|cross(q_a, q_b)|, q_a . q_b) < pi``,
starting at the end point that the other lies counter-clockwise of
(``cross(q_a, q_b) > 0``: from ``a``). Inside that arc ``0 <= s <= 1`` holds by
construction, so only ``t`` is computed, for the few (beam, wall) pairs that
can hit; the nearest per beam is a ``minimum.at`` reduction.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pico_bt.robot.io import LaserData
from sim.config import FaultConfig, LaserConfig

TWO_PI = 2.0 * np.pi
# Widening of each wall's arc [rad], so a beam through an end point is never lost to rounding.
_ARC_PAD_RAD = 1e-9


def cast_rays(segments: np.ndarray, origin: tuple[float, float], angles: np.ndarray,
              max_range: float = np.inf) -> np.ndarray:
    """Distance [m] from ``origin`` along each world-frame beam angle to the nearest segment.

    ``segments`` is (W, 4) rows (x1, y1, x2, y2); ``angles`` (N,) world-frame
    beam directions [rad]. Beams that hit nothing within ``max_range`` give ``inf``.
    Walls through ``origin`` (zero thickness, seen edge-on) are not hit.
    """
    angles = np.asarray(angles, dtype=np.float64)
    dist = np.full(angles.shape, np.inf)
    segments = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    if angles.size == 0 or len(segments) == 0:
        return dist
    px, py = float(origin[0]), float(origin[1])
    ax = segments[:, 0] - px
    ay = segments[:, 1] - py
    bx = segments[:, 2] - px
    by = segments[:, 3] - py
    ex = bx - ax
    ey = by - ay
    qe = ax * by - ay * bx                      # cross(q, e) = cross(q_a, q_b)
    keep = qe != 0.0
    if np.isfinite(max_range):
        # Walls wholly out of range cannot be hit: distance from origin to segment > max_range.
        ee = ex * ex + ey * ey
        s0 = np.clip(-(ax * ex + ay * ey) / np.where(ee > 0, ee, 1.0), 0.0, 1.0)
        keep &= np.hypot(ax + s0 * ex, ay + s0 * ey) <= max_range
    if not keep.all():
        ax, ay, bx, by, ex, ey, qe = (v[keep] for v in (ax, ay, bx, by, ex, ey, qe))
    if len(qe) == 0:
        return dist

    # Each wall's arc, relative to the first beam, as [lo, lo + width] with lo in [0, 2 pi).
    theta0 = angles.flat[0]
    ccw = qe > 0.0
    start = np.where(ccw, np.arctan2(ay, ax), np.arctan2(by, bx))
    width = np.arctan2(np.abs(qe), ax * bx + ay * by)
    lo = np.mod(start - theta0 - _ARC_PAD_RAD, TWO_PI)
    hi = lo + width + 2.0 * _ARC_PAD_RAD

    # Beams as sorted offsets from the first beam (a PICO scan is sorted already).
    phi = angles.ravel() - theta0
    if phi.min() < 0.0 or phi.max() >= TWO_PI:
        phi = np.mod(phi, TWO_PI)
    order = None
    if phi.size > 1 and np.any(phi[1:] < phi[:-1]):
        order = np.argsort(phi, kind="stable")
        phi = phi[order]
    i0 = np.searchsorted(phi, lo, "left")
    i1 = np.searchsorted(phi, hi, "right")
    wall = np.arange(len(qe))
    wraps = hi > TWO_PI                           # the arc passes the first beam's direction
    if wraps.any():
        i0 = np.concatenate([i0, np.zeros(int(wraps.sum()), dtype=i0.dtype)])
        i1 = np.concatenate([i1, np.searchsorted(phi, hi[wraps] - TWO_PI, "right")])
        wall = np.concatenate([wall, wall[wraps]])
    counts = i1 - i0
    total = int(counts.sum())
    if total == 0:
        return dist

    # All (beam, wall) pairs whose beam lies in the wall's arc.
    pair_wall = np.repeat(wall, counts)
    pair_beam = np.arange(total) - np.repeat(np.cumsum(counts) - counts - i0, counts)
    if order is not None:
        pair_beam = order[pair_beam]
    flat = angles.ravel()
    dx = np.cos(flat)[pair_beam]
    dy = np.sin(flat)[pair_beam]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = qe[pair_wall] / (dx * ey[pair_wall] - dy * ex[pair_wall])
    t[~(t > 0.0)] = np.inf                         # padding past a near-pi arc; NaN from 0/0
    out = dist.reshape(-1)
    np.minimum.at(out, pair_beam, t)
    if np.isfinite(max_range):
        out[out > max_range] = np.inf
    return dist


def cast_rays_brute(segments: np.ndarray, origin: tuple[float, float], angles: np.ndarray,
                    max_range: float = np.inf) -> np.ndarray:
    """Reference implementation of :func:`cast_rays`: every beam against every wall (N x W)."""
    angles = np.asarray(angles, dtype=np.float64)
    if len(segments) == 0:
        return np.full(angles.shape, np.inf)
    px, py = origin
    ax = segments[:, 0] - px
    ay = segments[:, 1] - py
    ex = segments[:, 2] - segments[:, 0]
    ey = segments[:, 3] - segments[:, 1]
    dx = np.cos(angles)[:, None]
    dy = np.sin(angles)[:, None]
    den = dx * ey - dy * ex
    qe = ax * ey - ay * ex
    qd = ax * dy - ay * dx
    with np.errstate(divide="ignore", invalid="ignore"):
        t = qe / den
        s = qd / den
    hit = (t > 0.0) & (s >= 0.0) & (s <= 1.0)
    dist = np.where(hit, t, np.inf).min(axis=1)
    dist[dist > max_range] = np.inf
    return dist


def beam_angles(cfg: LaserConfig) -> np.ndarray:
    """True beam directions in the robot frame [rad]: ``angle_min + beam_step * i``."""
    return cfg.angle_min_rad + cfg.beam_step_rad * np.arange(cfg.n_beams)


@dataclass
class ScanDraws:
    """The random part of one scan, drawn when the scan is published (so casting may be lazy).

    ``noise`` (N,) [m] is added to every hit; ``nan`` and ``spike`` (N,) bool
    mark faulty beams, ``spike_value`` (N,) [m] their readings; ``self_hit``
    (N,) [m] is the self-seen reading, NaN for beams that do not see the robot.
    """

    noise: np.ndarray
    nan: np.ndarray
    spike: np.ndarray
    spike_value: np.ndarray
    self_hit: np.ndarray


def draw_scan(rng: np.random.Generator, laser: LaserConfig, faults: FaultConfig) -> ScanDraws:
    """Draw the noise and faults of one scan from ``rng``. The number of draws never depends on the pose."""
    n = laser.n_beams
    noise = rng.uniform(-laser.noise_m, laser.noise_m, n) if laser.noise_m > 0 else np.zeros(n)
    nan = rng.random(n) < faults.nan_prob if faults.nan_prob > 0 else np.zeros(n, bool)
    if faults.spike_prob > 0:
        spike = rng.random(n) < faults.spike_prob
        spike_value = rng.uniform(laser.range_min_m, laser.range_max_m, n)
    else:
        spike, spike_value = np.zeros(n, bool), np.zeros(n)
    self_hit = np.full(n, np.nan)
    k = min(faults.self_hit_beams, n // 2)
    if k > 0:
        ends = {"both": np.r_[0:k, n - k:n], "first": np.arange(k), "last": np.arange(n - k, n)}[faults.self_hit_ends]
        self_hit[ends] = rng.uniform(faults.self_hit_min_m, faults.self_hit_max_m, len(ends))
    return ScanDraws(noise, nan, spike, spike_value, self_hit)


def measured_ranges(true_ranges: np.ndarray, draws: ScanDraws, laser: LaserConfig) -> np.ndarray:
    """What the laser reports [m], float32: true range + noise; no return -> ``no_return_value_m``; faults on top.

    A beam returns nothing when its true range is beyond ``range_max_m`` (``inf``).
    Faults are applied in order: spikes, self-hits (the robot is nearer than any wall), NaNs.
    """
    hit = true_ranges <= laser.range_max_m
    r = np.where(hit, true_ranges + draws.noise, laser.no_return_value_m)
    r = np.where(draws.spike, draws.spike_value, r)
    r = np.where(np.isnan(draws.self_hit), r, draws.self_hit)
    r[draws.nan] = np.nan
    return r.astype(np.float32)


def scan_message(ranges: np.ndarray, timestamp: float, laser: LaserConfig) -> LaserData:
    """A :class:`LaserData` as PICO sends it: the true first and last beam directions, and
    ``angle_increment`` as reported (PICO 2018: 4/999 for a true 0.004 rad step; a laser that
    reports correctly has ``reported_increment_rad == beam_step_rad``)."""
    return LaserData(range_min=laser.range_min_m, range_max=laser.range_max_m,
                     angle_min=laser.angle_min_rad, angle_max=laser.angle_max_rad(),
                     angle_increment=laser.reported_increment_rad, timestamp=timestamp, ranges=ranges)
