"""Features made by hand, without a laser: what perception would hand the world model, placed exactly.

Robot frame: x forward, y left, metres; the odometry frame is the start pose's.
:func:`features` gives gaps (opening posts) and scan points; :func:`wall_features`
gives fitted wall segments exactly on given walls with points sampled along them;
:func:`scan` feeds one such scan to a world model as one tick.
"""
from __future__ import annotations

import numpy as np

from pico_bt.perception.types import Features, Gaps, Nodes, ScanPoints, Segments
from pico_bt.tasks.escape.wallfollow import wall_lines
from pico_bt.worldmodel import WorldModel, odom_to_robot

#: a 1 m opening 2 m ahead, to the left (robot frame)
EXIT_AHEAD_LEFT = ((2.0, 0.5), (2.0, 1.5))


def features(gaps: list[tuple[tuple[float, float], tuple[float, float]]] = (),
             points: np.ndarray | None = None) -> Features:
    """Robot-frame features with the given gaps (posts a, b) and scan points."""
    pts = np.zeros((0, 2)) if points is None else np.asarray(points, float)
    sp = ScanPoints(ranges=np.hypot(pts[:, 0], pts[:, 1]), angles=np.arctan2(pts[:, 1], pts[:, 0]),
                    xy=pts, valid=np.ones(len(pts), bool))
    if gaps:
        a = np.array([g[0] for g in gaps], float)
        b = np.array([g[1] for g in gaps], float)
        d = b - a
        n = np.column_stack([-d[:, 1], d[:, 0]]) / np.linalg.norm(d, axis=1)[:, None]
        n *= np.where(((a + b) * n).sum(axis=1) < 0, -1.0, 1.0)[:, None]
        g = Gaps(a=a, b=b, width=np.linalg.norm(d, axis=1), inward=n)
    else:
        g = Gaps.empty()
    return Features(points=sp, segments=Segments.empty(), nodes=Nodes.empty(), gaps=g)


def scan(wm: WorldModel, f: Features, t: float) -> None:
    """One tick at time ``t`` [s]: the world model's pose held, ``f`` its scan."""
    wm.begin_tick(t)
    wm.update_odometry(*wm.pose)
    wm.update_scan(f, 1000)


def wall_features(walls_odom: list, pose: np.ndarray, spacing_m: float = 0.05) -> Features:
    """Features of a scan from ``pose`` seeing the walls ``((x0, y0), (x1, y1))`` (odometry frame):
    TLS segments exactly on the walls and points sampled along them, in the robot frame."""
    w = np.asarray(walls_odom, float).reshape(-1, 2, 2)
    p0, p1 = odom_to_robot(w[:, 0], pose), odom_to_robot(w[:, 1], pose)
    n, c = wall_lines(p0, p1)
    pts = np.vstack([np.zeros((0, 2))] + [np.linspace(a, b, max(2, int(np.linalg.norm(b - a) / spacing_m)))
                                          for a, b in zip(p0, p1)])
    sp = ScanPoints(ranges=np.hypot(pts[:, 0], pts[:, 1]), angles=np.arctan2(pts[:, 1], pts[:, 0]),
                    xy=pts, valid=np.ones(len(pts), bool))
    k = len(p0)
    seg = Segments(p0=p0, p1=p1, normal=n, offset=c, i0=np.zeros(k, int), i1=np.full(k, 10), rms=np.zeros(k))
    return Features(points=sp, segments=seg, nodes=Nodes.empty(), gaps=Gaps.empty())
