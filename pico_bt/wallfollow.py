"""The wall follower: a set-point along a fitted wall, at a set distance, on one side.

Pure functions on the total-least-squares wall segments perception fits
(robot frame, end points ``p0 -> p1``), so the follower works at every wall
orientation and knows a corner from a far wall by geometry, not by the three
booleans that fooled the 2018 follower. The escape machine's ``Follow_Wall``
state calls :func:`follow_wall_setpoint` each tick.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pico_bt.config import EscapeConfig

#: which way the travel direction lies from a wall's normal: t = side * R(+90 deg) n
SIDE_SIGN: dict[str, float] = {"right": 1.0, "left": -1.0}
#: numerical guard, not a tunable: walls within ~3 deg of parallel (|n1 x n2| below this) do not form a corner
PARALLEL_SIN = 0.05


@dataclass
class WallFollowPlan:
    """One tick of :func:`follow_wall_setpoint`, in the robot frame at the current pose.

    ``case``: ``along`` (follow the wall), ``inward corner`` (a wall ahead:
    follow it next), ``outward corner`` (the wall ends ahead: go around its
    end) or ``no wall`` (nothing long enough seen: ``target`` is None, look
    around). ``direction``: unit travel direction along the wall now followed;
    ``wall``: index of that segment (-1: none).
    """

    case: str
    target: np.ndarray | None = None
    direction: np.ndarray | None = None
    wall: int = -1


def wall_lines(p0: np.ndarray, p1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals ``n`` (M, 2), pointing away from the robot, and offsets ``c`` (M,) of segment lines.

    ``p0``, ``p1`` are the total-least-squares fits' end points (projected on
    the fitted lines), robot frame, so the line through them is the fitted
    line ``{p : n . p = c}``: ``u = (p1 - p0) / |p1 - p0|``,
    ``n = +-(-u_y, u_x)`` with the sign making ``c = n . p0 >= 0``.
    """
    q = p1 - p0
    u = q / np.maximum(np.linalg.norm(q, axis=1, keepdims=True), 1e-12)
    n = np.column_stack([-u[:, 1], u[:, 0]])
    c = np.einsum("ij,ij->i", n, p0)
    flip = np.where(c < 0, -1.0, 1.0)
    return n * flip[:, None], c * flip


def segment_distances(p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """Distance from the robot (the origin) to each segment [m]: ``|p0 + clip(w, 0, 1) q|``,
    ``w = -p0 . q / |q|^2``, ``q = p1 - p0``."""
    q = p1 - p0
    w = np.clip(-np.einsum("ij,ij->i", p0, q) / np.maximum(np.einsum("ij,ij->i", q, q), 1e-12), 0.0, 1.0)
    return np.linalg.norm(p0 + w[:, None] * q, axis=1)


def ray_hits(direction: np.ndarray, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """Distance along the ray ``s t`` (from the robot, unit ``t``) to each segment; inf where it misses.

    Solving ``s t = p0 + w q`` with 2-D cross products ``a x b = a_x b_y - a_y b_x``:
    ``s = (p0 x q) / (t x q)``, ``w = (p0 x t) / (t x q)``; a hit needs
    ``s > 0`` and ``0 <= w <= 1`` (parallel segments, ``t x q = 0``, miss).
    """
    q = p1 - p0
    tx, ty = float(direction[0]), float(direction[1])
    den = tx * q[:, 1] - ty * q[:, 0]
    ok = np.abs(den) > 1e-9
    den = np.where(ok, den, 1.0)
    s = (p0[:, 0] * q[:, 1] - p0[:, 1] * q[:, 0]) / den
    w = (p0[:, 0] * ty - p0[:, 1] * tx) / den
    return np.where(ok & (s > 0) & (w >= 0) & (w <= 1), s, np.inf)


def follow_wall_setpoint(p0: np.ndarray, p1: np.ndarray, cfg: EscapeConfig,
                         previous_direction: np.ndarray | None = None) -> WallFollowPlan:
    """The wall follower's set-point from the fitted wall segments ``p0 -> p1`` (M, 2), robot frame.

    With ``sigma = +1`` for the right side (-1 left), ``d`` the set distance,
    ``L`` the look-ahead and, per wall, normal ``n`` and offset ``c``
    (:func:`wall_lines`), the travel direction that keeps the wall on that
    side is ``t = sigma R(+90 deg) n = sigma (-n_y, n_x)``.

    * The followed wall is the nearest segment (:func:`segment_distances`) at
      least ``follow_min_wall_m`` long, among those whose ``t`` turns at most
      ``follow_max_turn_rad`` from ``previous_direction`` (if any does: the
      follower never turns back on itself, e.g. between two corridor walls).
    * Along it: ``target = (c - d) n + L t``, the point ``L`` ahead on the line
      at distance ``d`` from the wall. The holonomic base translates straight
      at it, so a distance error is corrected sideways while driving.
    * Inward corner: another segment crosses the ray ``s t`` at
      ``s < follow_corner_m`` (:func:`ray_hits`). Follow that wall next:
      with its ``n2, c2, t2``, the path corner ``k`` solves
      ``n . k = c - d, n2 . k = c2 - d`` and ``target = k + L t2`` (a left
      turn when following the right wall).
    * Outward corner / opening: nothing ahead and the wall's far end ``e``
      (along ``t``) is less than ``L`` ahead, ``e . t < L``. Go around ``e`` on
      the circle of radius ``d``: ``target = e + d R(-sigma delta) r``,
      ``r = -e / |e|`` (from the end towards the robot), ``delta = follow_pivot_rad``.
    """
    sigma = SIDE_SIGN[cfg.follow_side]
    d, look = cfg.follow_distance_m, cfg.follow_lookahead_m
    p0, p1 = np.asarray(p0, float).reshape(-1, 2), np.asarray(p1, float).reshape(-1, 2)
    long_enough = np.linalg.norm(p1 - p0, axis=1) >= max(cfg.follow_min_wall_m, 1e-6)
    if not long_enough.any():
        return WallFollowPlan("no wall")
    n, c = wall_lines(p0, p1)
    t = sigma * np.column_stack([-n[:, 1], n[:, 0]])
    dist = np.where(long_enough, segment_distances(p0, p1), np.inf)
    if previous_direction is not None:
        keeps_on = t @ np.asarray(previous_direction, float) >= math.cos(cfg.follow_max_turn_rad)
        if (keeps_on & long_enough).any():
            dist = np.where(keeps_on, dist, np.inf)
    i = int(np.argmin(dist))
    ti = t[i]
    hits = np.where(long_enough, ray_hits(ti, p0, p1), np.inf)
    j = int(np.argmin(hits))
    meet = np.stack([n[i], n[j]])
    if hits[j] < cfg.follow_corner_m and abs(np.linalg.det(meet)) > PARALLEL_SIN:
        corner = np.linalg.solve(meet, np.array([c[i] - d, c[j] - d]))
        return WallFollowPlan("inward corner", corner + look * t[j], t[j].copy(), j)
    ends = np.stack([p0[i], p1[i]])
    e = ends[int(np.argmax(ends @ ti))]
    if float(e @ ti) < look:
        r = -e / max(float(np.linalg.norm(e)), 1e-9)
        cs, sn = math.cos(-sigma * cfg.follow_pivot_rad), math.sin(-sigma * cfg.follow_pivot_rad)
        return WallFollowPlan("outward corner", e + d * np.array([cs * r[0] - sn * r[1], sn * r[0] + cs * r[1]]),
                              ti.copy(), i)
    return WallFollowPlan("along", (c[i] - d) * n[i] + look * ti, ti.copy(), i)
