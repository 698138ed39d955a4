"""What the laser no longer sees: scan points kept while they lie outside its field of view.

The laser sees only ``[angle_min, angle_max]`` (PICO: +-2 rad). A wall the
robot has just turned its back on is in no scan, and the safety guard
cannot stop for what it is not shown; the blind-zone rule only caps how far
it reverses. So the world model keeps the points it has seen near the robot
for as long as they stay out of view, and the guard checks its motion
against them too. Odometry frame (the frame of ``WorldModel.points_odom``).

Each new scan (taken at pose ``(x, y, a)``) updates the memory: the memory
and the previous scan's points are kept where

* the bearing ``b = atan2(p_y - y, p_x - x) - a`` (wrapped) lies outside
  ``[phi_first + edge, phi_last - edge]``: the new scan does not look there,
  so only memory can say what is there (what it does look at, it shows);
* ``|p - (x, y)| <= radius_m``: near enough to matter to the guard;
* they were seen at most ``max_age_s`` ago (odometry drift grows with time);

and one point per ``cell_m`` square is kept (the newest), which bounds the
memory by the area of the blind sector within ``radius_m``.

The memory can only vouch for what some scan looked at: a place that was
never in view (behind the robot at the start) holds no points because
nothing was seen there, not because it is free. :class:`ViewLog` keeps where
the recent scans looked from, and :meth:`ViewLog.looked_at` tells whether a
point lay in the view of one of them (within ``radius_m`` of where it stood,
at most ``max_age_s`` ago): only then is the memory's silence about it
evidence that it is free.
"""
from __future__ import annotations

from collections import deque

import numpy as np

from pico_bt.common.frames import wrap_angle
from pico_bt.worldmodel.config import WorldModelConfig


def remember_unseen(memory_xy: np.ndarray, memory_t: np.ndarray, seen_xy: np.ndarray, seen_t: float,
                    scan_pose: np.ndarray, angle_first: float, angle_last: float, now_s: float,
                    cfg: WorldModelConfig) -> tuple[np.ndarray, np.ndarray]:
    """The new memory (points (M, 2), times seen (M,)) after a scan from ``scan_pose`` (see the module)."""
    xy = np.concatenate([np.asarray(seen_xy, float).reshape(-1, 2), memory_xy])
    t = np.concatenate([np.full(len(xy) - len(memory_xy), float(seen_t)), memory_t])
    if len(xy) == 0 or cfg.unseen_radius_m <= 0.0:
        return np.zeros((0, 2)), np.zeros(0)
    rel = xy - scan_pose[:2]
    # the cheap tests first, the bearing only for what passes them (most points lie beyond the radius)
    idx = ((np.hypot(rel[:, 0], rel[:, 1]) <= cfg.unseen_radius_m) & (now_s - t <= cfg.unseen_max_age_s)).nonzero()[0]
    idx = idx[np.isfinite(xy[idx]).all(axis=1)]
    bearing = wrap_angle(np.arctan2(rel[idx, 1], rel[idx, 0]) - scan_pose[2])
    lo, hi = angle_first + cfg.unseen_edge_rad, angle_last - cfg.unseen_edge_rad
    idx = idx[(bearing < lo) | (bearing > hi)]
    if len(idx) == 0:
        return np.zeros((0, 2)), np.zeros(0)
    xy, t = xy[idx], t[idx]
    order = np.argsort(-t, kind="stable")                  # newest first: np.unique keeps the first of a cell
    xy, t = xy[order], t[order]
    cells = np.floor(xy / cfg.unseen_cell_m).astype(np.int64)
    key = (cells[:, 0] << 32) + (cells[:, 1] + (1 << 31))   # one int per cell, in (column, row) order
    _, first = np.unique(key, return_index=True)
    return xy[first], t[first]


class ViewLog:
    """Where the recent scans looked from: time, pose (odometry frame) and the bearings of their first and last
    beams, for at most ``unseen_max_age_s`` (see the module docstring)."""

    def __init__(self, cfg: WorldModelConfig) -> None:
        self.cfg = cfg
        self._rows: deque[tuple[float, float, float, float, float, float]] = deque()

    def add(self, t: float, pose: np.ndarray, angle_first: float, angle_last: float) -> None:
        self._rows.append((float(t), float(pose[0]), float(pose[1]), float(pose[2]),
                           float(angle_first), float(angle_last)))
        while self._rows and self._rows[0][0] < t - self.cfg.unseen_max_age_s:
            self._rows.popleft()

    def looked_at(self, xy: np.ndarray, now_s: float) -> np.ndarray:
        """Per point (K, 2), odometry frame: did a scan of the last ``unseen_max_age_s`` have it in view, at
        most ``unseen_radius_m`` from where it stood, inside its first and last beams by ``unseen_edge_rad``?"""
        xy = np.asarray(xy, float).reshape(-1, 2)
        if not self._rows:
            return np.zeros(len(xy), bool)
        cfg = self.cfg
        v = np.asarray(self._rows)                                      # (S, 6)
        v = v[now_s - v[:, 0] <= cfg.unseen_max_age_s]
        rel = xy[:, None, :] - v[None, :, 1:3]                          # (K, S, 2)
        bearing = wrap_angle(np.arctan2(rel[..., 1], rel[..., 0]) - v[None, :, 3])
        inside = (bearing >= v[None, :, 4] + cfg.unseen_edge_rad) & (bearing <= v[None, :, 5] - cfg.unseen_edge_rad)
        near = np.hypot(rel[..., 0], rel[..., 1]) <= cfg.unseen_radius_m
        return (inside & near).any(axis=1)
