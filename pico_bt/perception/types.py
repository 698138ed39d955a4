"""Records perception produces. All coordinates are in the robot frame at scan time [m].

Robot frame: x forward, y left, angles counter-clockwise. Beam order is the
scan's order (increasing angle, i.e. right to left); every record below is
sorted by beam index.
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from pico_bt.common.frames import norms


class NodeKind(IntEnum):
    """Corner-node kinds, as in the 2018 design.

    Precise definitions (see :func:`pico_bt.perception.features.find_nodes`):

    * ``OPEN``: a segment end that is not a corner: the next beam beyond it is
      invalid, out of range or the edge of the view, or it jumps in range.
      ``Nodes.occluded`` tells the two cases apart: False when beyond the end
      the scan sees farther or nothing (the wall really stops here, as seen from
      here: a post candidate); True when something nearer (another object, the
      robot itself, the edge of the field of view) hides what lies beyond.
    * ``INWARD``: two walls meeting with the robot inside the angle they span
      (a room corner, concave as seen from the robot).
    * ``OUTWARD``: two walls meeting with the robot outside the angle they span
      (convex: a door post or corridor mouth pointing at the robot).
    """

    OPEN = 0
    INWARD = 1
    OUTWARD = 2


@dataclass
class ScanPoints:
    """A scan as points in the robot frame. Rows for invalid beams hold NaN in ``xy``.

    ``valid`` marks beams that are readings of the world; ``no_return`` marks
    the invalid beams that saw nothing within range (0.0, NaN, inf, beyond
    ``range_max``): space that is free as far as the laser knows. Beams too
    short (the robot itself) or at the scan's edges are neither.
    """

    ranges: np.ndarray   # (N,) float64 [m]
    angles: np.ndarray   # (N,) float64 [rad]
    xy: np.ndarray       # (N, 2) float64 [m]
    valid: np.ndarray    # (N,) bool
    no_return: np.ndarray | None = None  # (N,) bool; None: all False

    def __post_init__(self) -> None:
        if self.no_return is None:
            self.no_return = np.zeros(len(self.ranges), dtype=bool)

    def __len__(self) -> int:
        return len(self.ranges)


@dataclass
class Segments:
    """Wall segments fitted by total least squares: M rows, sorted by beam index.

    A segment's line is ``{p : normal . p = offset}`` with ``|normal| = 1``;
    ``normal`` points away from the robot, so ``offset >= 0`` is the line's
    distance from the robot. ``p0``/``p1`` are the fitted end points (the
    first/last point of the run projected on the line); ``i0``/``i1`` are the
    beam indices of the run (inclusive); ``rms`` is the fit's orthogonal RMS
    residual [m]; ``count`` the number of valid points fitted.
    """

    p0: np.ndarray       # (M, 2)
    p1: np.ndarray       # (M, 2)
    normal: np.ndarray   # (M, 2)
    offset: np.ndarray   # (M,)
    i0: np.ndarray       # (M,) int
    i1: np.ndarray       # (M,) int
    rms: np.ndarray      # (M,)
    count: np.ndarray | None = None  # (M,) int; None: i1 - i0 + 1

    def __post_init__(self) -> None:
        if self.count is None:
            self.count = np.asarray(self.i1, dtype=int) - np.asarray(self.i0, dtype=int) + 1

    def __len__(self) -> int:
        return len(self.p0)

    def lengths(self) -> np.ndarray:
        """Length of each segment [m]."""
        return norms(self.p1 - self.p0)

    def as_rows(self) -> np.ndarray:
        """(M, 4) rows ``(x0, y0, x1, y1)``, e.g. for :class:`pico_bt.robot.loop.Beliefs`."""
        return np.hstack([self.p0, self.p1]) if len(self) else np.zeros((0, 4))

    @classmethod
    def empty(cls) -> "Segments":
        z2, z1, zi = np.zeros((0, 2)), np.zeros(0), np.zeros(0, dtype=int)
        return cls(z2, z2.copy(), z2.copy(), z1, zi, zi.copy(), z1.copy(), zi.copy())


@dataclass
class Nodes:
    """Corner nodes: K rows, sorted by beam index.

    ``segment`` is a segment this node ends (for a corner, the earlier one by
    beam index); ``end`` says which end of it (0: ``p0``, 1: ``p1``; a corner
    is always the ``p1`` end of the earlier segment); ``beam`` is the beam
    index of that end; ``occluded`` (OPEN nodes only) is True when something
    nearer hides what lies beyond the end (see :class:`NodeKind`).
    """

    xy: np.ndarray       # (K, 2)
    kind: np.ndarray     # (K,) int, values of NodeKind
    segment: np.ndarray  # (K,) int: a segment this node ends (the earlier one, by beam index)
    end: np.ndarray | None = None       # (K,) int, 0 or 1; None: all 1
    beam: np.ndarray | None = None      # (K,) int; None: all -1 (unknown)
    occluded: np.ndarray | None = None  # (K,) bool; None: all False

    def __post_init__(self) -> None:
        k = len(self.xy)
        if self.end is None:
            self.end = np.ones(k, dtype=int)
        if self.beam is None:
            self.beam = np.full(k, -1, dtype=int)
        if self.occluded is None:
            self.occluded = np.zeros(k, dtype=bool)

    def __len__(self) -> int:
        return len(self.xy)

    @classmethod
    def empty(cls) -> "Nodes":
        zi = np.zeros(0, dtype=int)
        return cls(np.zeros((0, 2)), zi, zi.copy(), zi.copy(), zi.copy(), np.zeros(0, dtype=bool))


@dataclass
class Gaps:
    """Openings between two segment ends: G rows (candidate exits and doors), by beam index.

    ``a`` and ``b`` are the two posts, ``a`` the one at the lower beam index;
    ``width`` is ``|b - a|`` [m]; ``inward`` is the unit normal of the gap
    pointing away from the robot (into the opening). ``kind_a``/``kind_b`` are
    the posts' node kinds (OUTWARD: a seen corner, the stronger evidence;
    OPEN: a wall end); ``ia``/``ib`` their beam indices.
    """

    a: np.ndarray        # (G, 2)
    b: np.ndarray        # (G, 2)
    width: np.ndarray    # (G,)
    inward: np.ndarray   # (G, 2)
    kind_a: np.ndarray | None = None  # (G,) int; None: all OPEN
    kind_b: np.ndarray | None = None  # (G,) int; None: all OPEN
    ia: np.ndarray | None = None      # (G,) int; None: all -1
    ib: np.ndarray | None = None      # (G,) int; None: all -1

    def __post_init__(self) -> None:
        g = len(self.a)
        for name, fill in (("kind_a", int(NodeKind.OPEN)), ("kind_b", int(NodeKind.OPEN)),
                           ("ia", -1), ("ib", -1)):
            if getattr(self, name) is None:
                setattr(self, name, np.full(g, fill, dtype=int))

    def __len__(self) -> int:
        return len(self.a)

    def two_posts(self) -> np.ndarray:
        """(G,) bool: a post (a corner or a wall end) on both sides, not a wall that goes on at one of them
        (kind ``ON_WALL``, -1: :func:`pico_bt.perception.features.find_gaps`)."""
        return (np.asarray(self.kind_a) >= 0) & (np.asarray(self.kind_b) >= 0)

    def centres(self) -> np.ndarray:
        """(G, 2) mid-points of the openings [m]."""
        return 0.5 * (self.a + self.b)

    def as_rows(self) -> np.ndarray:
        """(G, 4) rows ``(ax, ay, bx, by)``, e.g. for :class:`pico_bt.robot.loop.Beliefs`."""
        return np.hstack([self.a, self.b]) if len(self) else np.zeros((0, 4))

    @classmethod
    def empty(cls) -> "Gaps":
        zi = np.zeros(0, dtype=int)
        return cls(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0), np.zeros((0, 2)),
                   zi, zi.copy(), zi.copy(), zi.copy())


@dataclass
class Features:
    """Everything one scan yields."""

    points: ScanPoints
    segments: Segments
    nodes: Nodes
    gaps: Gaps
