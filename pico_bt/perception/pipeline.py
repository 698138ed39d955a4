"""The whole perception pipeline, and the map from the scan's frame into another."""
from __future__ import annotations

from typing import Any

import numpy as np

from pico_bt.perception.config import PerceptionConfig
from pico_bt.perception.features import find_gaps, find_nodes
from pico_bt.perception.scan import scan_to_points
from pico_bt.perception.segments import beam_links, split_and_merge
from pico_bt.perception.types import Features, Gaps, Nodes, ScanPoints, Segments
from pico_bt.robot.io import LaserData


def extract_features(laser: LaserData, cfg: PerceptionConfig | None = None) -> Features:
    """One scan -> points, wall segments, corner nodes and gaps, all in the robot frame at scan time.

    The stages, as laser_line_extraction's: filter ranges, drop outliers,
    split and fit (total least squares) and merge, then the features.
    """
    cfg = cfg if cfg is not None else PerceptionConfig()
    points = scan_to_points(laser, cfg)          # filter_ranges, then drop_outliers
    links = beam_links(points, cfg)              # which neighbouring beams see one surface, shared
    segments = split_and_merge(points, cfg, links)
    nodes = find_nodes(segments, points, cfg, links)
    gaps = find_gaps(segments, nodes, points, cfg)
    return Features(points=points, segments=segments, nodes=nodes, gaps=gaps)


def _pose_tuple(pose: Any) -> tuple[float, float, float]:
    if hasattr(pose, "x") and hasattr(pose, "y") and hasattr(pose, "a"):
        return float(pose.x), float(pose.y), float(pose.a)
    x, y, a = pose
    return float(x), float(y), float(a)


def features_to_frame(features: Features, pose: Any) -> Features:
    """The same features expressed in another frame, in which the robot stood at ``pose``.

    ``pose`` is ``(x, y, a)`` [m, m, rad] (a tuple or anything with ``x``,
    ``y``, ``a``, e.g. :class:`pico_bt.robot.io.OdometryData`): the robot frame's
    origin and heading in the target frame. Points map as::

        p_world = R(a) p + t,   R(a) = [[cos a, -sin a], [sin a, cos a]],   t = (x, y)

    directions (segment normals, gap normals) as ``n_world = R(a) n``, and a
    line ``n . p = c`` becomes ``n_world . p_world = c + n_world . t``. The
    robot-frame convention ``offset >= 0`` does not hold in the new frame.
    Ranges, angles, masks, indices and kinds are copied unchanged.
    """
    x, y, a = _pose_tuple(pose)
    c, s = np.cos(a), np.sin(a)
    rot_t = np.array([[c, s], [-s, c]])      # R(a)^T, for row vectors: p @ R^T = (R p)^T
    t = np.array([x, y])

    def pts(p: np.ndarray) -> np.ndarray:
        return p @ rot_t + t

    def dirs(d: np.ndarray) -> np.ndarray:
        return d @ rot_t

    p = features.points
    points = ScanPoints(ranges=p.ranges.copy(), angles=p.angles.copy(), xy=pts(p.xy),
                        valid=p.valid.copy(), no_return=p.no_return.copy())
    sg = features.segments
    normal = dirs(sg.normal)
    segments = Segments(p0=pts(sg.p0), p1=pts(sg.p1), normal=normal, offset=sg.offset + normal @ t,
                        i0=sg.i0.copy(), i1=sg.i1.copy(), rms=sg.rms.copy(), count=sg.count.copy())
    nd = features.nodes
    nodes = Nodes(xy=pts(nd.xy), kind=nd.kind.copy(), segment=nd.segment.copy(), end=nd.end.copy(),
                  beam=nd.beam.copy(), occluded=nd.occluded.copy())
    g = features.gaps
    gaps = Gaps(a=pts(g.a), b=pts(g.b), width=g.width.copy(), inward=dirs(g.inward),
                kind_a=g.kind_a.copy(), kind_b=g.kind_b.copy(), ia=g.ia.copy(), ib=g.ib.copy())
    return Features(points=points, segments=segments, nodes=nodes, gaps=gaps)
