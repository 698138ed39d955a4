"""The safety guard: scale down, stop or back off a command that would hit a wall.

Pure functions, vectorised over the scan points (robot frame, current pose).
The footprint is a circle of radius ``r`` (it covers PICO at any heading, so
rotating in place never makes contact). A translation ``v = s u`` (``|u| = 1``)
sweeps the circle along ``u``. For a point ``p``:

    along  = p . u                 (how far ahead along the motion)
    across = |p x u| = |p_x u_y - p_y u_x|

The point is in the swept band when ``across < R = r + side_margin`` and
``along > 0``; the circle touches it after travelling

    free(p) = along - sqrt(R^2 - across^2).

With ``d = min free(p)`` the allowed speed is

    v_allow = min( (d - stop_gap) / horizon,  sqrt(2 a_brake (d - stop_gap)) ),   clipped at >= 0,

and the translation is scaled by ``min(1, v_allow / s)`` (rotation kept).
A point already within ``r + backoff_margin`` makes the guard move away from
it unless the command already does. Motion into the unseen zone behind the
robot (bearing beyond ``fov_half - blind_margin``) is capped in speed and in
total distance (``blind_distance_m``): never reverse blind further than that.
And only into a place recent scans looked at (``blind_seen``, e.g.
:meth:`pico_bt.worldmodel.WorldModel.looked_towards`): the points remembered
out of view stand for what was seen there, and at the start nothing behind
the robot has been seen at all.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from pico_bt.control.config import SafetyConfig
from pico_bt.robot.io import Command


@dataclass
class Verdict:
    """What the guard did and why: ``action`` in clear, slowed, stopped, back off, blind."""

    action: str
    free_m: float = math.inf     # free travel along the motion before contact [m]
    scale: float = 1.0           # factor applied to the translation


def free_distance(points: np.ndarray, ux: float, uy: float, radius_m: float) -> float:
    """Travel along unit direction (ux, uy) before a circle of ``radius_m`` touches a point [m].

    ``free = min over band points of along - sqrt(R^2 - across^2)``; inf when
    nothing lies in the band.
    """
    if len(points) == 0:
        return math.inf
    along = points[:, 0] * ux + points[:, 1] * uy
    across = np.abs(points[:, 0] * uy - points[:, 1] * ux)
    band = (across < radius_m) & (along > 0)
    if not band.any():
        return math.inf
    return float(np.min(along[band] - np.sqrt(radius_m ** 2 - across[band] ** 2)))


def allowed_speed(free_m: float, cfg: SafetyConfig, brake_m_s2: float) -> float:
    """v_allow = min((d - stop_gap) / horizon, sqrt(2 a (d - stop_gap))), >= 0 [m/s]."""
    margin = free_m - cfg.stop_gap_m
    if margin <= 0:
        return 0.0
    return min(margin / cfg.horizon_s, math.sqrt(2.0 * brake_m_s2 * margin))


def is_blind(vx: float, vy: float, cfg: SafetyConfig) -> bool:
    """Does the translation (vx, vy) point into the zone the laser does not see?"""
    return abs(math.atan2(vy, vx)) > cfg.fov_half_rad - cfg.blind_margin_rad


def guard(cmd: Command, points: np.ndarray, cfg: SafetyConfig, brake_m_s2: float,
          blind_travel_m: float = 0.0,
          blind_seen: Callable[[float, float], bool] | None = None) -> tuple[Command, Verdict]:
    """The command made safe against the valid scan ``points`` (N, 2), robot frame.

    ``brake_m_s2``: the braking the base can do (motion's decel limit);
    ``blind_travel_m``: distance already travelled into the unseen zone;
    ``blind_seen(ux, uy)``: was the unseen zone along unit direction ``(ux, uy)`` looked at recently (so that
    ``points`` hold what is there)? None: assume it was. A blind move where it was not is refused.
    Points that are not finite (a broken pose or scan upstream) mean the guard
    cannot see: it stops the translation rather than call the way clear.
    """
    if not np.isfinite(points).all():
        return Command(va=0.0, say=list(cmd.say)), Verdict("stopped", 0.0, 0.0)
    r = cfg.footprint_radius_m
    band = r + cfg.side_margin_m
    s = math.hypot(cmd.vx, cmd.vy)
    if len(points):
        dist = np.hypot(points[:, 0], points[:, 1])
        i = int(dist.argmin())
        if dist[i] < r + cfg.backoff_margin_m:
            near = points[i]
            moving_away = s > 0 and (cmd.vx * near[0] + cmd.vy * near[1]) < 0
            if not moving_away:
                away = -near / max(dist[i], 1e-9)
                vx, vy = cfg.backoff_speed_m_s * away
                if is_blind(vx, vy, cfg) and (blind_travel_m >= cfg.blind_distance_m
                                              or (blind_seen is not None and not blind_seen(*away))):
                    return Command(va=cmd.va, say=list(cmd.say)), Verdict("stopped", 0.0, 0.0)
                return Command(vx=float(vx), vy=float(vy), va=cmd.va, say=list(cmd.say)), \
                    Verdict("back off", 0.0, 0.0)
    if s < 1e-9:
        return cmd, Verdict("clear")
    ux, uy = cmd.vx / s, cmd.vy / s
    free = free_distance(points, ux, uy, band)
    v_allow = allowed_speed(free, cfg, brake_m_s2)
    action = "clear"
    if is_blind(cmd.vx, cmd.vy, cfg):
        if blind_travel_m >= cfg.blind_distance_m or (blind_seen is not None and not blind_seen(ux, uy)):
            return Command(va=cmd.va, say=list(cmd.say)), Verdict("blind", free, 0.0)
        v_allow = min(v_allow, cfg.blind_speed_m_s)
        action = "blind"
    scale = min(1.0, v_allow / s)
    if scale <= 0.0:
        action = "stopped"
    elif scale < 1.0 and action == "clear":
        action = "slowed"
    return Command(vx=cmd.vx * scale, vy=cmd.vy * scale, va=cmd.va, say=list(cmd.say)), \
        Verdict(action, free, scale)


def stop_if_unknown_ahead(cmd: Command, known_fraction: Callable[[float, float], float | None],
                          cfg: SafetyConfig) -> Command:
    """``cmd`` without its translation when the last good scan knows too little in its direction.

    With ``s = |(vx, vy)| > 0`` and bearing ``b = atan2(vy, vx)``: when
    ``known_fraction(b, known_sector_rad)`` (the share of the last good scan's
    beams within ``known_sector_rad`` of ``b`` that told something, see
    :meth:`pico_bt.worldmodel.WorldModel.known_fraction`) is below
    ``min_known_fraction`` the translation is zeroed (rotation kept). A
    direction outside the scan's field of view (None) is left to the safety
    guard's blind-zone rule.
    """
    if math.hypot(cmd.vx, cmd.vy) < 1e-9:
        return cmd
    known = known_fraction(math.atan2(cmd.vy, cmd.vx), cfg.known_sector_rad)
    if known is None or known >= cfg.min_known_fraction:
        return cmd
    return Command(va=cmd.va, say=list(cmd.say))
