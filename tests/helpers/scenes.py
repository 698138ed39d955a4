"""Synthetic scenes and scans for tests: walls as segments, scans as the 2018 PICO laser sees them.

World frame: metres, radians, heading counter-clockwise from +x. Walls are
(W, 4) rows ``(x1, y1, x2, y2)``. :func:`laser_from` casts the PICO laser
(1000 beams from -2 to 1.996 rad, 0.004 rad apart; the message's increment says 4/999), or
another laser, with
``sim.laser.cast_rays``; a beam that hits nothing within 10 m reads 0.0, as
in the 2018 simulator.

Reusable builders: :func:`square_room`, :func:`room_with_exit`,
:func:`corridor`, and :func:`laser_from`; :func:`stamped` and :func:`odom`
make the messages a controller is ticked with, :func:`with_faults` puts the
simulator's laser faults on a scan.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Sequence

import numpy as np

from pico_bt.robot.io import LaserData, OdometryData
from sim.laser import cast_rays

#: the 2018 PICO laser (emc.md)
N_BEAMS = 1000
ANGLE_MIN_RAD = -2.0
TRUE_STEP_RAD = 0.004
REPORTED_STEP_RAD = 4.0 / 999.0
RANGE_MIN_M = 0.01
RANGE_MAX_M = 10.0


@dataclass
class Scene:
    """Walls plus the ground truth a test checks against (world frame)."""

    segments: np.ndarray                                       # (W, 4)
    corners: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # room corners (K, 2)
    posts: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))    # exit/door posts, pairs (2G, 2)
    name: str = ""


def _pose(pose: Any) -> tuple[float, float, float]:
    if hasattr(pose, "x"):
        return float(pose.x), float(pose.y), float(pose.a)
    x, y, a = pose
    return float(x), float(y), float(a)


def stamped(laser: LaserData, timestamp: float) -> LaserData:
    """``laser`` as a message taken at ``timestamp`` [s] (the controller ages a scan by its timestamp)."""
    return replace(laser, timestamp=timestamp)


def odom(x: float = 0.0, y: float = 0.0, a: float = 0.0, t: float = 0.0) -> OdometryData:
    """An odometry message: the pose ``(x, y, a)`` in the odometry frame [m, rad], taken at ``t`` [s]."""
    return OdometryData(x, y, a, t)


def with_faults(scan: LaserData, rng: np.random.Generator, nan_prob: float = 0.05, spike_prob: float = 0.01,
                self_hit_beams: int = 5) -> LaserData:
    """The sim's faults on a scan, in place: spikes (uniform in range), self-hits at both ends, then NaNs."""
    r = scan.ranges.astype(np.float64)
    n = len(r)
    spike = rng.random(n) < spike_prob
    r[spike] = rng.uniform(scan.range_min, scan.range_max, int(spike.sum()))
    r[:self_hit_beams] = rng.uniform(0.05, 0.15, self_hit_beams)
    r[n - self_hit_beams:] = rng.uniform(0.05, 0.15, self_hit_beams)
    r[rng.random(n) < nan_prob] = np.nan
    scan.ranges = r.astype(np.float32)
    return scan


def laser_from(segments: np.ndarray, pose: Any, rng: np.random.Generator | None = None,
               noise_m: float = 0.01, timestamp: float = 0.0, n_beams: int = N_BEAMS,
               angle_min_rad: float = ANGLE_MIN_RAD, step_rad: float = TRUE_STEP_RAD,
               reported_increment_rad: float | None = None) -> LaserData:
    """The scan a laser at ``pose`` ((x, y, a) or a ``Pose``) sees of ``segments``.

    By default PICO's: beam ``i`` points at world angle ``a - 2 + 0.004 i``;
    the message gives the true first and last beam (-2 and 1.996) and the
    increment PICO reports (4/999). Another laser: ``n_beams``,
    ``angle_min_rad``, ``step_rad`` (the true step) and the increment it
    reports (default: the true step). Hits get uniform noise in
    ``[-noise_m, noise_m]`` when ``rng`` is given (none otherwise); misses read 0.0.
    """
    x, y, a = _pose(pose)
    beams = angle_min_rad + step_rad * np.arange(n_beams)
    r = cast_rays(np.asarray(segments, dtype=np.float64), (x, y), a + beams, max_range=RANGE_MAX_M)
    hit = np.isfinite(r)
    if rng is not None and noise_m > 0.0:
        r = r + rng.uniform(-noise_m, noise_m, size=r.shape)
    r = np.where(hit, r, 0.0).astype(np.float32)
    if reported_increment_rad is None:
        pico = n_beams == N_BEAMS and angle_min_rad == ANGLE_MIN_RAD and step_rad == TRUE_STEP_RAD
        reported_increment_rad = REPORTED_STEP_RAD if pico else step_rad
    return LaserData(range_min=RANGE_MIN_M, range_max=RANGE_MAX_M, angle_min=angle_min_rad,
                     angle_max=float(beams[-1]), angle_increment=reported_increment_rad,
                     timestamp=timestamp, ranges=r)


def _rotate(p: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return p @ np.array([[c, s], [-s, c]])


def square_room(side_m: float = 4.0) -> Scene:
    """A closed square room centred on the origin."""
    h = side_m / 2.0
    c = np.array([[-h, -h], [h, -h], [h, h], [-h, h]])
    return Scene(segments=np.hstack([c, np.roll(c, -1, axis=0)]), corners=c, name=f"square {side_m} m")


_SIDES = {"east": 0.0, "north": np.pi / 2, "west": np.pi, "south": 3 * np.pi / 2}


def room_with_exit(width_m: float = 1.0, room_w: float = 5.0, room_h: float = 4.0,
                   corridor_len: float = 3.0, exit_side: str = "east",
                   exit_offset: float = 0.0) -> Scene:
    """A ``room_w`` x ``room_h`` room centred on the origin with one exit corridor (escape room).

    The exit, ``width_m`` wide, sits in the ``exit_side`` wall ("east": +x,
    "north": +y, "west", "south"), its centre ``exit_offset`` from the wall's
    middle (counter-clockwise along the wall, as seen from inside); the
    corridor runs perpendicular to that wall for ``corridor_len`` and is open
    at its far end. ``posts`` are the exit's two corners.
    """
    theta = _SIDES[exit_side]
    d, length = (room_w, room_h) if exit_side in ("east", "west") else (room_h, room_w)
    hd, hl, hw = d / 2.0, length / 2.0, width_m / 2.0
    if abs(exit_offset) + hw >= hl:
        raise ValueError("the exit does not fit in its wall")
    lo, hi = exit_offset - hw, exit_offset + hw
    walls = np.array([
        [-hd, -hl, -hd, hl], [-hd, -hl, hd, -hl], [-hd, hl, hd, hl],       # west, south, north
        [hd, -hl, hd, lo], [hd, hi, hd, hl],                              # exit wall, two pieces
        [hd, lo, hd + corridor_len, lo], [hd, hi, hd + corridor_len, hi],  # corridor
    ])
    corners = np.array([[-hd, -hl], [hd, -hl], [hd, hl], [-hd, hl]])
    posts = np.array([[hd, lo], [hd, hi]])
    seg = np.hstack([_rotate(walls[:, :2], theta), _rotate(walls[:, 2:], theta)])
    return Scene(segments=seg, corners=_rotate(corners, theta), posts=_rotate(posts, theta),
                 name=f"room {room_w}x{room_h} m, {width_m} m exit {exit_side}")


def _wall_with_openings(x0: float, x1: float, y: float,
                        openings: Sequence[tuple[float, float]]) -> list[list[float]]:
    """Pieces of the wall ``y`` from ``x0`` to ``x1`` with openings ``(lo, hi)`` cut out."""
    pieces, start = [], x0
    for lo, hi in sorted(openings):
        pieces.append([start, y, lo, y])
        start = hi
    pieces.append([start, y, x1, y])
    return [p for p in pieces if p[2] > p[0]]


def corridor(width_m: float = 1.2, length_m: float = 8.0, closed_start: bool = True,
             closed_end: bool = False, doors: Sequence[tuple[float, float, str]] = (), room_depth_m: float = 3.0,
             room_margin_m: float = 1.0) -> Scene:
    """A corridor along +x from x = 0 to ``length_m``, walls at ``y = +-width_m / 2``, open at the far end.

    ``closed_start`` puts a wall across x = 0, ``closed_end`` one across
    x = ``length_m`` (an open end is itself an opening, seen as a gap when its
    width fits). Each door ``(x_centre, width,
    side)`` ("left": +y, "right": -y) cuts an opening into that wall with a
    closed room behind it, ``room_depth_m`` deep and ``room_margin_m`` wider
    than the door on each side. ``posts`` lists the doors' corners, two per door.
    """
    hw = width_m / 2.0
    rows: list[list[float]] = []
    posts: list[list[float]] = []
    corners: list[list[float]] = []
    if closed_start:
        rows.append([0.0, -hw, 0.0, hw])
    if closed_end:
        rows.append([length_m, -hw, length_m, hw])
    for side, y in (("left", hw), ("right", -hw)):
        cuts = [(xc - w / 2.0, xc + w / 2.0) for xc, w, s in doors if s == side]
        rows += _wall_with_openings(0.0, length_m, y, cuts)
        sgn = 1.0 if side == "left" else -1.0
        for lo, hi in cuts:
            posts += [[lo, y], [hi, y]]
            rx0, rx1, ry = lo - room_margin_m, hi + room_margin_m, y + sgn * room_depth_m
            # the room's wall along the corridor is the corridor wall itself
            rows += [[rx0, y, rx0, ry], [rx1, y, rx1, ry], [rx0, ry, rx1, ry]]
            corners += [[rx0, y], [rx1, y], [rx0, ry], [rx1, ry]]
    return Scene(segments=np.array(rows, dtype=np.float64), corners=np.array(corners).reshape(-1, 2),
                 posts=np.array(posts).reshape(-1, 2), name=f"corridor {width_m} x {length_m} m")
