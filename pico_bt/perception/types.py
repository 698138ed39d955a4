"""Records perception produces. All coordinates are in the robot frame at scan time [m]."""
from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np


class NodeKind(IntEnum):
    """Corner-node kinds, as in the 2018 design."""

    OPEN = 0      # the unconfirmed end of a segment (range jump or edge of view)
    INWARD = 1    # two walls meeting with the corner pointing away from the robot (room corner)
    OUTWARD = 2   # two walls meeting with the corner pointing at the robot (door post, corridor mouth)


@dataclass
class ScanPoints:
    """A scan as points. Rows for invalid beams hold NaN in ``xy``."""

    ranges: np.ndarray   # (N,) float64 [m]
    angles: np.ndarray   # (N,) float64 [rad]
    xy: np.ndarray       # (N, 2) float64 [m]
    valid: np.ndarray    # (N,) bool


@dataclass
class Segments:
    """Wall segments fitted by total least squares: M rows.

    A segment's line is ``{p : normal . p = offset}`` with ``|normal| = 1``;
    ``p0``/``p1`` are the fitted end points (the first/last point of the run
    projected on the line); ``i0``/``i1`` are the beam indices of the run
    (inclusive); ``rms`` is the fit's orthogonal RMS residual [m].
    """

    p0: np.ndarray       # (M, 2)
    p1: np.ndarray       # (M, 2)
    normal: np.ndarray   # (M, 2)
    offset: np.ndarray   # (M,)
    i0: np.ndarray       # (M,) int
    i1: np.ndarray       # (M,) int
    rms: np.ndarray      # (M,)

    def __len__(self) -> int:
        return len(self.p0)

    def lengths(self) -> np.ndarray:
        return np.linalg.norm(self.p1 - self.p0, axis=1)


@dataclass
class Nodes:
    """Corner nodes: K rows."""

    xy: np.ndarray       # (K, 2)
    kind: np.ndarray     # (K,) int, values of NodeKind
    segment: np.ndarray  # (K,) int: a segment this node ends (the earlier one, by beam index)


@dataclass
class Gaps:
    """Openings between two segment ends: G rows (candidate exits and doors).

    ``a`` and ``b`` are the two posts, ``a`` the one at the lower beam index;
    ``width`` is ``|b - a|`` [m]; ``inward`` is the unit normal of the gap
    pointing away from the robot (into the opening).
    """

    a: np.ndarray        # (G, 2)
    b: np.ndarray        # (G, 2)
    width: np.ndarray    # (G,)
    inward: np.ndarray   # (G, 2)


@dataclass
class Features:
    """Everything one scan yields."""

    points: ScanPoints
    segments: Segments
    nodes: Nodes
    gaps: Gaps
