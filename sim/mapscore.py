"""How good a saved map is: precision and recall of its walls against a world's true walls (scoring only).

The map is in the robot's start frame; it is moved into the world frame by
the true start pose, ``p_w = R(a0) p + (x0, y0)``. Both sets of walls are
sampled every ``step_m`` along their length; with ``d(p, W)`` the distance
from a point to the nearest segment of ``W``:

* precision: the share of mapped wall length with ``d(p, true walls) <= tol_m``;
* recall: the share of true wall length (the object excluded) with
  ``d(p, mapped walls) <= tol_m``.

contracts.md fixes ``tol_m = 0.15``.
"""
from __future__ import annotations

import math

import numpy as np

from sim.geometry import clearance
from sim.world import Pose, World

TOLERANCE_M = 0.15
STEP_M = 0.02


def sample_segments(segments: np.ndarray, step_m: float = STEP_M) -> np.ndarray:
    """Points (N, 2) every ``step_m`` along segments (W, 4), the midpoints of equal pieces (length-weighted)."""
    segs = np.asarray(segments, float).reshape(-1, 4)
    if len(segs) == 0:
        return np.zeros((0, 2))
    length = np.hypot(segs[:, 2] - segs[:, 0], segs[:, 3] - segs[:, 1])
    n = np.maximum(1, np.ceil(length / step_m).astype(int))
    idx = np.repeat(np.arange(len(segs)), n)
    k = np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)
    t = ((k + 0.5) / np.repeat(n, n))[:, None]
    return segs[idx, :2] + t * (segs[idx, 2:] - segs[idx, :2])


def to_world(segments: np.ndarray, start: Pose) -> np.ndarray:
    """Start-frame segments (W, 4) in the world frame: each end ``R(a0) p + (x0, y0)``."""
    c, s = math.cos(start.a), math.sin(start.a)
    p = np.asarray(segments, float).reshape(-1, 2)
    w = np.column_stack([start.x + c * p[:, 0] - s * p[:, 1], start.y + s * p[:, 0] + c * p[:, 1]])
    return w.reshape(-1, 4)


def score_map(map_walls: np.ndarray, world: World, start: Pose, tol_m: float = TOLERANCE_M,
              step_m: float = STEP_M) -> tuple[float | None, float | None]:
    """(precision, recall) of ``map_walls`` (start frame) against ``world``'s walls; None where there is
    nothing to measure (no mapped walls: precision; no true walls: recall)."""
    mapped = to_world(map_walls, start)
    true = np.asarray(world.segments, float).reshape(-1, 4)
    mp, tp = sample_segments(mapped, step_m), sample_segments(true, step_m)
    precision = float(np.mean(clearance(mp, true) <= tol_m)) if len(mp) and len(true) else None
    recall = float(np.mean(clearance(tp, mapped) <= tol_m)) if len(tp) and len(mapped) else None
    if len(tp) and not len(mapped):
        recall = 0.0
    return precision, recall
