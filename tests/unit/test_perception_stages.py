"""The stages of the one-post openings (``_wall_end_openings``), each against the formula it states, and the
out-of-view memory's cheap-tests-first order against computing every test for every point."""
from __future__ import annotations

import math

import numpy as np
import pytest

from pico_bt.perception.config import PerceptionConfig
from pico_bt.perception.features import (
    ON_WALL,
    _wall_end_openings,
    carried_walls,
    first_crossings,
    view_edges,
)
from pico_bt.perception.pipeline import extract_features
from pico_bt.perception.types import NodeKind, Nodes, Segments
from pico_bt.worldmodel.config import WorldModelConfig
from pico_bt.worldmodel.unseen import remember_unseen
from scenes import laser_from
from openings import corner_exit_room, facing

CFG = PerceptionConfig()


def _segments(p0, p1) -> Segments:
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    d = p1 - p0
    n = np.column_stack([-d[:, 1], d[:, 0]]) / np.hypot(d[:, 0], d[:, 1])[:, None]
    off = (n * p0).sum(axis=1)
    n[off < 0] *= -1
    m = len(p0)
    return Segments(p0, p1, n, np.abs(off), np.arange(m) * 100, np.arange(m) * 100 + 50, np.zeros(m))


def _rays_by_the_old_loop(segments: Segments, nodes: Nodes, cfg: PerceptionConfig):
    """The rows as ``_wall_end_openings`` built them before it was split into stages (a loop over posts)."""
    m = len(segments)
    kind = nodes.kind
    is_post = (kind == int(NodeKind.OUTWARD)) | ((kind == int(NodeKind.OPEN)) & ~nodes.occluded)
    lengths = segments.lengths()
    rows = []
    for k in is_post.nonzero()[0]:
        j = int(nodes.segment[k])
        if kind[k] == int(NodeKind.OUTWARD):
            rows += [(k, j, 1.0), (k, min(j + 1, m - 1), -1.0)]
        else:
            rows.append((k, j, 1.0 if nodes.end[k] == 1 else -1.0))
    return [r for r in rows if lengths[r[1]] >= cfg.gap_wall_min_m]


@pytest.mark.parametrize("seed", range(20))
def test_every_post_carries_its_walls_on_as_the_loop_over_posts_did(seed):
    rng = np.random.default_rng(seed)
    m, k = int(rng.integers(2, 9)), int(rng.integers(1, 12))
    p0 = rng.uniform(-4, 4, (m, 2))
    segs = _segments(p0, p0 + rng.uniform(-2, 2, (m, 2)))
    nodes = Nodes(xy=rng.uniform(-4, 4, (k, 2)), kind=rng.integers(0, 3, k), segment=rng.integers(0, m, k),
                  end=rng.integers(0, 2, k), beam=np.sort(rng.integers(0, 1000, k)),
                  occluded=rng.random(k) < 0.3)
    rays = carried_walls(segs, nodes, CFG)
    want = _rays_by_the_old_loop(segs, nodes, CFG)
    assert list(zip(rays.node.tolist(), rays.wall.tolist(), rays.side.tolist())) == \
        [(int(a), int(b), c) for a, b, c in want]
    dirs = (segs.p1 - segs.p0) / segs.lengths()[:, None]
    np.testing.assert_array_equal(rays.e, dirs[rays.wall] * rays.side[:, None])
    np.testing.assert_array_equal(rays.post, nodes.xy[rays.node])


def test_a_corner_post_carries_both_its_walls_the_earlier_forward_the_later_back():
    # two walls meeting at (2, 0) seen from the origin: the earlier one ends there, the later one starts there
    segs = _segments([[2.0, -2.0], [2.0, 0.0]], [[2.0, 0.0], [4.0, 0.0]])
    nodes = Nodes(xy=np.array([[2.0, 0.0]]), kind=np.array([int(NodeKind.OUTWARD)]), segment=np.array([0]),
                  end=np.array([1]), beam=np.array([50]), occluded=np.array([False]))
    rays = carried_walls(segs, nodes, CFG)
    assert rays.wall.tolist() == [0, 1] and rays.side.tolist() == [1.0, -1.0]
    np.testing.assert_allclose(rays.e, [[0.0, 1.0], [-1.0, 0.0]])


def test_a_wall_carried_past_its_post_meets_the_wall_across_the_door_at_the_door_width():
    # a post at (3, 0.5) ending a wall along +y; a wall across the opening 0.9 m further on, along x
    segs = _segments([[3.0, -1.5], [2.0, 1.4]], [[3.0, 0.5], [5.0, 1.4]])
    nodes = Nodes(xy=np.array([[3.0, 0.5]]), kind=np.array([int(NodeKind.OPEN)]), segment=np.array([0]),
                  end=np.array([1]), beam=np.array([50]), occluded=np.array([False]))
    points = laser_from(np.hstack([segs.p0, segs.p1]), (0.0, 0.0, 0.0))
    view = view_edges(segs, extract_features(points, CFG).points, CFG)
    cross = first_crossings(carried_walls(segs, nodes, CFG), segs, nodes, view, CFG)
    assert cross.segment.tolist() == [1]
    assert cross.s[0] == pytest.approx(0.9)
    np.testing.assert_allclose(cross.q, [[3.0, 1.4]])


@pytest.mark.parametrize("width", [0.6, 1.2])
def test_the_exit_flush_with_a_corner_is_one_post_and_the_wall_that_continues(width):
    walls, sides = corner_exit_room(width, "low")
    scan = laser_from(walls, facing((2.0, 2.5), sides.mean(axis=0)), np.random.default_rng(1))
    f = extract_features(scan, CFG)
    cand = _wall_end_openings(f.segments, f.nodes, f.points, CFG)
    assert len(cand) >= 1
    assert ON_WALL in set(cand.kind_a.tolist()) | set(cand.kind_b.tolist())
    assert (cand.ia < cand.ib).all()


def _remember_every_test_for_every_point(memory_xy, memory_t, seen_xy, seen_t, pose, a0, a1, now, cfg):
    """The memory's rule as one mask over every point (the order before the cheap tests went first)."""
    from pico_bt.common.frames import wrap_angle
    xy = np.concatenate([seen_xy, memory_xy])
    t = np.concatenate([np.full(len(seen_xy), float(seen_t)), memory_t])
    rel = xy - pose[:2]
    bearing = wrap_angle(np.arctan2(rel[:, 1], rel[:, 0]) - pose[2])
    keep = ((bearing < a0 + cfg.unseen_edge_rad) | (bearing > a1 - cfg.unseen_edge_rad)) \
        & (np.hypot(rel[:, 0], rel[:, 1]) <= cfg.unseen_radius_m) & (now - t <= cfg.unseen_max_age_s) \
        & np.isfinite(xy).all(axis=1)
    xy, t = xy[keep], t[keep]
    order = np.argsort(-t, kind="stable")
    xy, t = xy[order], t[order]
    cells = np.floor(xy / cfg.unseen_cell_m).astype(np.int64)
    _, first = np.unique((cells[:, 0] << 32) + (cells[:, 1] + (1 << 31)), return_index=True)
    return xy[first], t[first]


@pytest.mark.parametrize("seed", range(10))
def test_the_out_of_view_memory_keeps_what_every_test_on_every_point_keeps(seed):
    rng = np.random.default_rng(seed)
    cfg = WorldModelConfig()
    seen = rng.uniform(-2, 2, (400, 2))
    seen[rng.random(400) < 0.05] = np.nan
    memory, memory_t = rng.uniform(-1.5, 1.5, (60, 2)), rng.uniform(0.0, 30.0, 60)
    pose = np.array([rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-math.pi, math.pi)])
    got = remember_unseen(memory, memory_t, seen, 29.0, pose, -2.0, 2.0, 30.0, cfg)
    want = _remember_every_test_for_every_point(memory, memory_t, seen, 29.0, pose, -2.0, 2.0, 30.0, cfg)
    assert len(got[0]) > 0
    np.testing.assert_array_equal(got[0], want[0])
    np.testing.assert_array_equal(got[1], want[1])
