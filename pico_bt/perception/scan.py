"""Stage 1: a laser message -> points in the robot frame, with a validity mask."""
from __future__ import annotations

import numpy as np

from pico_bt.io import LaserData
from pico_bt.perception.config import PerceptionConfig
from pico_bt.perception.types import ScanPoints


def scan_to_points(laser: LaserData, cfg: PerceptionConfig) -> ScanPoints:
    """Polar scan -> Cartesian points in the robot frame (x forward, y left) [m].

    Beam ``i`` points at ``phi_i = angle_min + i * angle_increment`` (the
    message's own angles); a valid beam of range ``r_i`` gives
    ``p_i = r_i (cos phi_i, sin phi_i)``.

    A beam is valid when its range is finite and
    ``max(range_min + range_min_margin_m, self_hit_m) <= r <= range_max - range_max_margin_m``
    and it lies at least ``edge_beams`` beams and ``edge_angle_margin_rad`` from
    either end of the scan. Ranges that are not finite, below ``range_min`` (the
    2018 simulator's 0.0) or above the upper limit are ``no_return``: nothing
    within range. Ranges under ``self_hit_m`` are the robot itself: neither.
    """
    r = np.asarray(laser.ranges, dtype=np.float64)
    n = len(r)
    phi = laser.angle_min + laser.angle_increment * np.arange(n, dtype=np.float64)
    finite = np.isfinite(r)
    r_lo = laser.range_min + cfg.range_min_margin_m
    r_hi = laser.range_max - cfg.range_max_margin_m
    with np.errstate(invalid="ignore"):
        no_return = ~finite | (r < r_lo) | (r > r_hi)
        self_hit = ~no_return & (r < cfg.self_hit_m)
    inside = np.zeros(n, dtype=bool)
    k = cfg.edge_beams
    if n > 2 * k:
        inside[k:n - k] = True
    if cfg.edge_angle_margin_rad > 0.0 and n:
        lo, hi = min(phi[0], phi[-1]), max(phi[0], phi[-1])
        inside &= (phi >= lo + cfg.edge_angle_margin_rad) & (phi <= hi - cfg.edge_angle_margin_rad)
    valid = ~no_return & ~self_hit & inside
    no_return &= inside
    rv = np.where(valid, r, np.nan)
    xy = np.column_stack([rv * np.cos(phi), rv * np.sin(phi)])
    return ScanPoints(ranges=r, angles=phi, xy=xy, valid=valid, no_return=no_return)
