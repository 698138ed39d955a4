"""Rooms with an exit at or near a corner, and poses that face a point: the openings' test scenes."""
from __future__ import annotations

import math

import numpy as np


def corner_exit_room(width: float, at: str, room=(5.0, 4.0), corridor_m: float = 4.0) -> tuple[np.ndarray, np.ndarray]:
    """A room [0, w] x [0, h] whose exit in the east wall is flush with its south-east ("low") or
    north-east ("high") corner: that corridor wall carries the room's south (north) wall on. Returns the
    walls and the exit's two sides (the corner and the post)."""
    w, h = room
    if at == "low":
        lo, hi = 0.0, width
    else:
        lo, hi = h - width, h
    walls = [[0, 0, w, 0], [w, h, 0, h], [0, h, 0, 0]]
    walls += [[w, hi, w, h]] if at == "low" else [[w, 0, w, lo]]
    walls += [[w, lo, w + corridor_m, lo], [w, hi, w + corridor_m, hi]]
    return np.array(walls, float), np.array([[w, lo], [w, hi]])


def facing(xy, target, off: float = 0.0) -> tuple[float, float, float]:
    return (float(xy[0]), float(xy[1]), math.atan2(target[1] - xy[1], target[0] - xy[0]) + off)
