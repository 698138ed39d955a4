"""Stage 1: a laser message -> points in the robot frame, with a validity mask.

Two steps, as in laser_line_extraction's pipeline before the split:

1. :func:`classify_ranges` / :func:`filter_ranges` (filter ranges): every beam
   is a *reading* (a range within limits), a *no-return* (nothing within
   range: free space as far as the laser knows) or *unknown* (NaN, -inf, the
   robot itself, the dropped far ends: no information either way);
2. :func:`drop_outliers` (drop outliers): a reading that agrees in range with
   neither neighbour, or lies off the line its neighbours span, is a spike
   and becomes unknown.

Unknown beams are not breaks in a wall: split-and-merge bridges short runs of
them (:func:`pico_bt.perception.segments.beam_links`).
"""
from __future__ import annotations

import math

import numpy as np

from pico_bt.common.frames import columns
from pico_bt.perception.config import PerceptionConfig
from pico_bt.perception.types import ScanPoints
from pico_bt.robot.io import LaserData


def classify_ranges(ranges: np.ndarray, range_min: float, range_max: float) -> tuple[np.ndarray, np.ndarray]:
    """(reading, no_return) masks of raw ranges [m], by the laser's own limits.

    * reading: finite and ``range_min <= r <= range_max``;
    * no-return: ``+inf``, finite below ``range_min`` (the 2018 simulator's
      0.0 for "nothing within 10 m") or above ``range_max`` (later simulators):
      the beam went out and found nothing, which is evidence of free space;
    * neither: NaN and ``-inf`` (REP 117: an erroneous or too-close
      measurement): no information at all.
    """
    r = np.asarray(ranges, dtype=np.float64)
    finite = np.isfinite(r)
    with np.errstate(invalid="ignore"):
        reading = finite & (r >= range_min) & (r <= range_max)
        no_return = (finite & ~reading) | (r == np.inf)
    return reading, no_return


def beam_step(laser: LaserData, cfg: PerceptionConfig) -> float:
    """The angle [rad] between neighbouring beams of this message, by ``cfg.beam_step_rule``.

    'range' (the default): the message's count and range decide,
    ``step = (angle_max - angle_min) / (count - 1)``, and ``angle_increment``
    is not used. This is the rule for PICO's 2018 quirk: its 1000 beams run
    from -2 to 1.996 rad (0.004 apart) while the message's angle_increment says
    4/999 (0.004004); reading by the increment would put the last beam 4 mrad
    off. 'increment' takes ``angle_increment``; 'fixed' takes ``beam_step_rad``.
    NaN when the rule gives no usable step (see :func:`geometry_problem`).
    """
    n = len(laser.ranges)
    if cfg.beam_step_rule == "increment":
        return float(laser.angle_increment)
    if cfg.beam_step_rule == "fixed":
        return float(cfg.beam_step_rad)
    if n < 2:
        return math.nan
    return (float(laser.angle_max) - float(laser.angle_min)) / (n - 1)


def geometry_problem(laser: LaserData, cfg: PerceptionConfig) -> str | None:
    """Why this message's beam geometry cannot be read (a sensor fault), or None.

    Refused: fewer than two beams, a non-finite angle_min, a step that is not
    finite and positive, or beams spanning more than a full turn.
    """
    n = len(laser.ranges)
    if n < 2:
        return f"scan has {n} beams"
    step = beam_step(laser, cfg)
    if not (math.isfinite(float(laser.angle_min)) and math.isfinite(step) and step > 0.0):
        return (f"scan geometry unusable (angle_min {laser.angle_min}, angle_max {laser.angle_max}, "
                f"{n} beams: step {step})")
    if step * (n - 1) > 2.0 * math.pi + 1e-9:
        return f"scan spans {step * (n - 1):.3f} rad, more than a full turn"
    return None


def beam_angles(laser: LaserData, cfg: PerceptionConfig) -> np.ndarray:
    """Beam directions (N,) [rad] in the robot frame: ``phi_i = angle_min + i * step`` (:func:`beam_step`).

    Read-only, and the same array for every scan of one geometry (see :func:`beam_directions`)."""
    return _beam_table(len(laser.ranges), float(laser.angle_min), float(beam_step(laser, cfg)))[0]


def beam_directions(angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(cos phi, sin phi)`` (N,) each of beam directions ``angles``: looked up, not computed, when
    ``angles`` came from :func:`beam_angles`."""
    for phi, cos, sin in _BEAM_TABLES.values():
        if phi is angles:
            return cos, sin
    return np.cos(angles), np.sin(angles)


#: angles, cosines and sines (N,) per laser geometry ``(n, angle_min, step)``, read-only; a few at most
_BEAM_TABLES: dict[tuple[int, float, float], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
_MAX_BEAM_TABLES = 4


def _beam_table(n: int, angle_min: float, step: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    key = (n, angle_min, step)
    table = _BEAM_TABLES.get(key)
    if table is None:
        phi = angle_min + step * np.arange(n, dtype=np.float64)
        table = (phi, np.cos(phi), np.sin(phi))
        for a in table:
            a.flags.writeable = False
        if len(_BEAM_TABLES) >= _MAX_BEAM_TABLES:
            _BEAM_TABLES.clear()
        _BEAM_TABLES[key] = table
    return table


def filter_ranges(laser: LaserData, cfg: PerceptionConfig) -> ScanPoints:
    """Polar scan -> Cartesian points in the robot frame (x forward, y left) [m], no outlier removal.

    Beam ``i`` points at ``phi_i = angle_min + i * step`` with the step of
    :func:`beam_step` (by default the message's count and range decide); a
    valid beam of range ``r_i`` gives ``p_i = r_i (cos phi_i, sin phi_i)``.

    A beam is valid when its range is finite and
    ``max(range_min + range_min_margin_m, self_hit_m) <= r <= range_max - range_max_margin_m``
    and it lies at least ``edge_beams`` beams and ``edge_angle_margin_rad`` from
    either end of the scan. ``no_return`` (nothing within range) marks +inf
    and finite ranges below ``range_min + range_min_margin_m`` or above
    ``range_max - range_max_margin_m``. NaN and -inf are neither (unknown), and
    so are ranges under ``self_hit_m`` (the robot itself) and the edge beams.
    """
    r = np.asarray(laser.ranges, dtype=np.float64)
    n = len(r)
    phi = beam_angles(laser, cfg)
    reading, no_return = classify_ranges(r, laser.range_min + cfg.range_min_margin_m,
                                         laser.range_max - cfg.range_max_margin_m)
    with np.errstate(invalid="ignore"):
        self_hit = reading & (r < cfg.self_hit_m)
    inside = np.zeros(n, dtype=bool)
    k = cfg.edge_beams
    if n > 2 * k:
        inside[k:n - k] = True
    if cfg.edge_angle_margin_rad > 0.0 and n:
        lo, hi = min(phi[0], phi[-1]), max(phi[0], phi[-1])
        inside &= (phi >= lo + cfg.edge_angle_margin_rad) & (phi <= hi - cfg.edge_angle_margin_rad)
    valid = reading & ~self_hit & inside
    no_return &= inside
    rv = np.where(valid, r, np.nan)
    cos, sin = beam_directions(phi)
    xy = columns(rv * cos, rv * sin)
    return ScanPoints(ranges=r, angles=phi, xy=xy, valid=valid, no_return=no_return)


def known_neighbours(known: np.ndarray, reach: int) -> tuple[np.ndarray, np.ndarray]:
    """For each beam, the nearest known beam before and after it, at most ``reach`` unknown beams away.

    ``prev[i]`` is the largest ``j < i`` with ``known[j]`` and ``i - j - 1 <= reach``
    (-1 if none), ``next[i]`` the smallest ``j > i`` likewise (-1 if none).
    Vectorised with running maxima/minima of the known indices.
    """
    n = len(known)
    idx = np.arange(n)
    last = np.maximum.accumulate(np.where(known, idx, -1))           # last known at or before i
    prev = np.concatenate([[-1], last[:-1]])
    first = np.minimum.accumulate(np.where(known, idx, n)[::-1])[::-1]  # first known at or after i
    nxt = np.concatenate([first[1:], [n]])
    prev = np.where((prev >= 0) & (idx - prev - 1 <= reach), prev, -1)
    nxt = np.where((nxt < n) & (nxt - idx - 1 <= reach), nxt, -1)
    return prev, nxt


def jump_threshold(r_a: np.ndarray, r_b: np.ndarray, cfg: PerceptionConfig) -> np.ndarray:
    """Largest range difference between two beams of one surface: ``jump_abs_m + jump_rel * min(r_a, r_b)`` [m]."""
    return cfg.jump_abs_m + cfg.jump_rel * np.minimum(r_a, r_b)


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """z of the 2-D cross product, row-wise."""
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def drop_outliers(points: ScanPoints, cfg: PerceptionConfig) -> ScanPoints:
    """Spikes out: a valid beam its neighbours do not vouch for becomes unknown.

    The neighbours ``a < i < b`` of beam ``i`` are the nearest *known* beams
    on either side (valid or no-return; unknown beams, e.g. NaN, are skipped,
    at most ``bridge_max_beams`` of them, see :func:`known_neighbours`). Two
    valid beams agree when ``|r_i - r_j| <= jump_abs_m + jump_rel * min(r_i, r_j)``
    (:func:`jump_threshold`); a no-return or a missing neighbour never agrees.
    A valid beam ``i`` is an outlier when

    * it agrees with neither neighbour: a spike far off the wall, or a lone
      return in open space (no segment could use it, but it would fake a
      range jump, hide a wall end or block an opening); or
    * its neighbours agree with each other (one surface runs past ``i``) and
      its range is off the chord ``p_a p_b`` along its own beam by more than
      ``outlier_residual_m + outlier_residual_rel * r_i``: a spike that
      landed near the wall, which would otherwise make split-and-merge cut
      the wall there. Along beam ``u_i = (cos phi_i, sin phi_i)`` the chord
      lies at ``r_hat = cross(p_a, p_b) / cross(u_i, p_b - p_a)``.

    The test runs twice: the suspects of the first pass are judged again
    with neighbours taken among the non-suspects (two spikes around a true
    wall end make that end look lonely at first). Outliers are marked
    neither valid nor no-return, with NaN points, like a NaN beam.
    """
    if not cfg.drop_outliers or len(points) < 3:
        return points
    r, xy, n = points.ranges, points.xy, len(points)

    def suspicious(v: np.ndarray, i: np.ndarray) -> np.ndarray:
        """Which beams ``i`` (valid) their neighbours, taken among the valid beams ``v``, do not vouch for."""
        prev, nxt = known_neighbours(v | points.no_return, cfg.bridge_max_beams)
        pa, pb = prev[i], nxt[i]
        a, b = np.maximum(pa, 0), np.maximum(pb, 0)
        ri, ra, rb = r[i], r[a], r[b]
        has_a, has_b = (pa >= 0) & v[a], (pb >= 0) & v[b]
        with np.errstate(invalid="ignore", divide="ignore"):
            agree_a = has_a & (np.abs(ri - ra) <= jump_threshold(ri, ra, cfg))
            agree_b = has_b & (np.abs(ri - rb) <= jump_threshold(ri, rb, cfg))
            one_surface = has_a & has_b & (np.abs(rb - ra) <= jump_threshold(ra, rb, cfg))
            u = xy[i] / ri[:, None]                                  # beam direction (cos phi, sin phi)
            r_hat = _cross(xy[a], xy[b]) / _cross(u, xy[b] - xy[a])
            off = np.abs(ri - r_hat) > cfg.outlier_residual_m + cfg.outlier_residual_rel * ri
        return (~agree_a & ~agree_b) | (one_surface & off)

    v = points.valid
    idx = v.nonzero()[0]
    suspect = idx[suspicious(v, idx)]
    if len(suspect) == 0:
        return points
    v_rest = v.copy()
    v_rest[suspect] = False
    outlier = np.zeros(n, dtype=bool)
    outlier[suspect[suspicious(v_rest, suspect)]] = True
    valid = v & ~outlier
    xy = points.xy.copy()
    xy[outlier] = np.nan
    return ScanPoints(ranges=points.ranges, angles=points.angles, xy=xy, valid=valid,
                      no_return=points.no_return.copy())


def scan_to_points(laser: LaserData, cfg: PerceptionConfig) -> ScanPoints:
    """Filter ranges (:func:`filter_ranges`), then drop outliers (:func:`drop_outliers`)."""
    return drop_outliers(filter_ranges(laser, cfg), cfg)
