"""The rule book: when a run is finished, bumped, stalled or timed out, and the hospital's scores.

Outcomes (contracts.md): "finished", "bumped", "stalled", "timeout" (the
runner adds "error"). Everything here is ground truth in the world frame [m];
the controller never sees it. The tests are pure functions on poses and
polygons; :class:`Standstill` is the one piece of state (a window that
restarts whenever the robot moves sensibly).

Sensible motion: the robot stands still from time ``t0`` for as long as its
centre stays within ``still_move_m`` of where it was at ``t0`` and its heading
within ``still_turn_rad`` of the heading then. The first pose outside either
bound restarts the window there. ``standstill_limit_s`` of standing still ends
the run as "stalled"; the longest such stretch is reported as max_standstill_s.

Net progress (:class:`NoProgress`, the stricter reading of the 2018 rule):
the robot makes no net progress from ``t0`` for as long as its centre stays
within ``progress_m`` of where it was at ``t0``; turning does not count, so
spinning or rocking in place is no progress. The first position outside
restarts the stretch there. The longest stretch is reported as
max_no_progress_s; with ``standstill_rule = "progress"`` it is this stretch
that ends the run as "stalled" after ``standstill_limit_s``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sim.base import Pose3, wrap_angle
from sim.config import RulesConfig
from sim.geometry import points_in_polygon

FINISHED, BUMPED, STALLED, TIMEOUT = "finished", "bumped", "stalled", "timeout"
TASKS = ("escape-room", "hospital")


def time_limit_s(task: str, cfg: RulesConfig) -> float:
    """The task's time limit [s]."""
    return cfg.time_limit_escape_s if task == "escape-room" else cfg.time_limit_hospital_s


def phrase_matches(text: str, phrase: str) -> bool:
    """``text`` says ``phrase``: equal after trimming, ignoring case and runs of spaces."""
    def norm(s: str) -> str:
        return " ".join(s.split()).casefold()
    return norm(text) == norm(phrase)


@dataclass(frozen=True)
class FinishLine:
    """The finish segment seen from the start side.

    ``a`` an end point, ``tangent`` unit along it, ``length`` [m], ``normal``
    the unit normal pointing away from the start side, ``margin`` [m] the
    footprint's bounding radius.
    """

    a: tuple[float, float]
    tangent: tuple[float, float]
    normal: tuple[float, float]
    length: float
    margin: float

    def passed(self, x: float, y: float) -> bool:
        """The whole footprint is past the line: ``n . (p - a) > margin`` and ``-margin <= t . (p - a) <= L + margin``."""
        dx, dy = x - self.a[0], y - self.a[1]
        if self.normal[0] * dx + self.normal[1] * dy <= self.margin:
            return False
        u = self.tangent[0] * dx + self.tangent[1] * dy
        return -self.margin <= u <= self.length + self.margin


def finish_line(finish: np.ndarray, start_xy: tuple[float, float], margin_m: float) -> FinishLine:
    """The :class:`FinishLine` of segment ``finish`` (2, 2), its normal pointing away from ``start_xy``."""
    (ax, ay), (bx, by) = np.asarray(finish, dtype=float)
    length = math.hypot(bx - ax, by - ay)
    tx, ty = ((bx - ax) / length, (by - ay) / length) if length > 0 else (1.0, 0.0)
    nx, ny = -ty, tx
    if nx * (start_xy[0] - ax) + ny * (start_xy[1] - ay) > 0:
        nx, ny = -nx, -ny
    return FinishLine((float(ax), float(ay)), (tx, ty), (nx, ny), length, margin_m)


def rooms_containing(rooms: list, x: float, y: float) -> list[str]:
    """Names of the rooms (records with ``name`` and ``polygon``) whose polygon holds ``(x, y)``."""
    return [r.name for r in rooms if points_in_polygon(np.array([x, y]), r.polygon)[0]]


def path_length_m(path_xy: np.ndarray) -> float:
    """Length [m] of a polyline (K, 2)."""
    p = np.asarray(path_xy, dtype=float)
    return float(np.hypot(*np.diff(p, axis=0).T).sum()) if len(p) > 1 else 0.0


@dataclass
class Standstill:
    """The current standing-still window (see the module docstring)."""

    anchor: Pose3
    since_s: float
    max_s: float = 0.0

    def update(self, pose: Pose3, now_s: float, cfg: RulesConfig) -> float:
        """Account for ``pose`` at ``now_s``; returns how long the robot has been standing still [s]."""
        dx, dy = pose[0] - self.anchor[0], pose[1] - self.anchor[1]
        if (dx * dx + dy * dy >= cfg.still_move_m ** 2
                or abs(wrap_angle(pose[2] - self.anchor[2])) >= cfg.still_turn_rad):
            self.anchor, self.since_s = pose, now_s
            return 0.0
        still = now_s - self.since_s
        if still > self.max_s:
            self.max_s = still
        return still


@dataclass
class NoProgress:
    """The current stretch without net progress (see the module docstring)."""

    anchor: tuple[float, float]
    since_s: float
    max_s: float = 0.0

    def update(self, pose: Pose3, now_s: float, cfg: RulesConfig) -> float:
        """Account for ``pose`` at ``now_s``; returns how long the robot has made no net progress [s]."""
        dx, dy = pose[0] - self.anchor[0], pose[1] - self.anchor[1]
        if dx * dx + dy * dy >= cfg.progress_m ** 2:
            self.anchor, self.since_s = (pose[0], pose[1]), now_s
            return 0.0
        stretch = now_s - self.since_s
        if stretch > self.max_s:
            self.max_s = stretch
        return stretch


@dataclass
class Score:
    """What a run has achieved so far (ground truth)."""

    outcome: str | None = None
    bumps: int = 0
    parking_touched: bool = False
    parked: bool = False
    object_found: bool = False
    rooms_visited: list[str] = field(default_factory=list)


def hospital_finished(score: Score) -> bool:
    """The hospital task is done: parked, then found the object."""
    return score.parked and score.object_found
