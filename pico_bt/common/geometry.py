"""Plane geometry on arrays of segments, shared by the stages (pure functions, metres)."""
from __future__ import annotations

import numpy as np

from pico_bt.common.frames import norms


def segment_distances(p0: np.ndarray, p1: np.ndarray, point: np.ndarray | None = None) -> np.ndarray:
    """Distance from ``point`` (default: the robot, the origin) to each segment [m]:
    ``|p0' + clip(w, 0, 1) q|`` with ``p0' = p0 - point``, ``w = -p0' . q / |q|^2``, ``q = p1 - p0``."""
    q = p1 - p0
    a = p0 if point is None else p0 - np.asarray(point, float)
    w = np.clip(-np.einsum("ij,ij->i", a, q) / np.maximum(np.einsum("ij,ij->i", q, q), 1e-12), 0.0, 1.0)
    return norms(a + w[:, None] * q)
