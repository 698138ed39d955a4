"""Openings that need no two posts in line: an exit flush with a room corner, exits seen at grazing angles,
exits partly hidden behind the laser's own view limit; and no opening where there is none.

Every scene is scanned by the simulated PICO laser (noise on) and the gaps are compared with the truth in
the world frame.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from openings import corner_exit_room, facing
from scenes import corridor, laser_from, room_with_exit, with_faults

from pico_bt.perception.config import PerceptionConfig
from pico_bt.perception.features import ON_WALL
from pico_bt.perception.pipeline import extract_features, features_to_frame
from pico_bt.perception.types import NodeKind
from sim.geometry import clearance, points_in_polygon

CFG = PerceptionConfig()
WIDTH_TOL_M = 0.06
CENTRE_TOL_M = 0.08


def world_gaps(segments: np.ndarray, pose, seed: int = 0, faults: bool = False):
    rng = np.random.default_rng(seed)
    scan = laser_from(segments, pose, rng)
    if faults:
        scan = with_faults(scan, rng)
    return features_to_frame(extract_features(scan, CFG), pose).gaps


# --------------------------------------------------------------------------- the corner exit
@pytest.mark.parametrize("width", [0.5, 0.9, 1.5])
@pytest.mark.parametrize("at", ["low", "high"])
@pytest.mark.parametrize("where", [(1.0, 1.0), (2.5, 3.0), (4.2, 2.0), (3.5, 0.5)])
def test_an_exit_flush_with_a_corner_is_one_gap_bounded_by_the_wall_that_continues(width, at, where):
    walls, sides = corner_exit_room(width, at)
    g = world_gaps(walls, facing(where, sides.mean(axis=0), 0.3), seed=int(10 * width))
    assert len(g) == 1, (g.a, g.b)
    assert g.width[0] == pytest.approx(width, abs=WIDTH_TOL_M)
    assert np.linalg.norm(g.centres()[0] - sides.mean(axis=0)) < CENTRE_TOL_M
    assert g.inward[0] @ np.array([1.0, 0.0]) > math.cos(math.radians(5.0))
    found = {int(g.kind_a[0]), int(g.kind_b[0])}
    assert ON_WALL in found or found == {NodeKind.OUTWARD}    # one side where the post's wall line meets


@pytest.mark.parametrize("offset_m", [0.02, 0.05, 0.3])
def test_an_exit_a_few_centimetres_from_a_corner_is_found(offset_m):
    """A stub of wall between the corner and the exit: a few centimetres are no segment (the opening then
    reaches the corner wall, a stub's width wider); 0.3 m is a wall with a post."""
    walls, sides = corner_exit_room(0.8, "low")
    walls = np.vstack([walls[:-2], [[5.0, 0.0, 5.0, offset_m]],
                       [[5.0, offset_m, 9.0, offset_m], [5.0, 0.8 + offset_m, 9.0, 0.8 + offset_m]]])
    walls[3] = [5.0, 0.8 + offset_m, 5.0, 4.0]
    truth = sides + [0.0, offset_m]
    for k, where in enumerate([(1.5, 2.0), (3.0, 3.2), (4.0, 1.2)]):
        g = world_gaps(walls, facing(where, truth.mean(axis=0)), seed=k)
        assert len(g) == 1 and g.width[0] == pytest.approx(0.8, abs=WIDTH_TOL_M)
        assert np.linalg.norm(g.centres()[0] - truth.mean(axis=0)) < CENTRE_TOL_M


# --------------------------------------------------------------------------- grazing angles
@pytest.mark.parametrize("width", [0.5, 0.8, 1.5])
@pytest.mark.parametrize("from_wall_m", [0.3, 0.5])
@pytest.mark.parametrize("along_m", [-1.7, 1.7])
def test_an_exit_seen_at_a_grazing_angle_from_beside_it(width, from_wall_m, along_m):
    """0.3 m from the exit wall and 1.7 m along it, the beams into a 0.5 m exit meet at 10 degrees and end
    on the corridor's side wall a few centimetres behind the mouth; the far post may hide behind it."""
    scene = room_with_exit(width, room_w=5.0, room_h=4.0, corridor_len=4.0)
    mid = scene.posts.mean(axis=0)
    g = world_gaps(scene.segments, facing((2.5 - from_wall_m, along_m), mid), seed=3)
    assert len(g) == 1 and g.width[0] == pytest.approx(width, abs=WIDTH_TOL_M)
    assert np.linalg.norm(g.centres()[0] - mid) < CENTRE_TOL_M


# --------------------------------------------------------------------------- the view limit
@pytest.mark.parametrize("width, hidden_m", [(0.5, 0.1), (1.0, 0.1), (1.0, 0.3), (1.5, 0.1), (1.5, 0.3)])
def test_an_exit_whose_far_side_lies_beyond_the_edge_of_the_view_is_found(width, hidden_m):
    """The laser sees +-2 rad (less the dropped edge beams): the last hidden_m of the exit lie beyond its
    left edge, the far post unseen; its side wall, seen running out of view, carries the opening to its
    true width."""
    scene = room_with_exit(width, room_w=5.0, room_h=4.0, corridor_len=4.0)
    a, b = scene.posts
    here = np.array([2.0, -1.2])
    edge = b - hidden_m * (b - a) / np.linalg.norm(b - a)
    view_edge = -2.0 + 0.004 * (999 - CFG.edge_beams)      # the last beam used
    pose = facing(here, edge, -view_edge)
    bearing_b = math.atan2(b[1] - here[1], b[0] - here[0]) - pose[2]
    assert bearing_b > view_edge + 0.01                                # the far post is out of view
    g = world_gaps(scene.segments, pose, seed=5)
    assert len(g) == 1 and g.width[0] == pytest.approx(width, abs=WIDTH_TOL_M)
    assert np.linalg.norm(g.centres()[0] - scene.posts.mean(axis=0)) < CENTRE_TOL_M


def test_a_door_whose_far_post_may_hide_beyond_the_view_is_not_guessed():
    """A 0.55 m door off a hallway, the room behind it 1 m wider on each side: with the near post in view
    and more than gap_hidden_max_m of the line beyond the view edge, the room's side wall seen through the
    door must not be taken for the far side (that would make a 1.55 m door)."""
    scene = corridor(width_m=1.4, length_m=10.0, closed_end=True, doors=[(3.8, 0.55, "left")])
    g = world_gaps(scene.segments, (4.8, -0.21, 0.35), seed=1)
    for c, w in zip(g.centres(), g.width):
        assert np.linalg.norm(c - np.array([3.8, 0.7])) < CENTRE_TOL_M and w == pytest.approx(0.55, abs=0.06)


# --------------------------------------------------------------------------- no opening where there is none
def crooked_room(rng: np.random.Generator) -> np.ndarray:
    w, h = rng.uniform(2.0, 10.0, size=2)
    d = 0.4 * min(w, h) * math.tan(math.radians(2.0))
    return np.array([[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]]) + rng.uniform(-d, d, size=(4, 2))


@pytest.mark.slow
def test_closed_rooms_from_2_to_10_m_show_no_gap_from_anywhere_in_them_at_any_heading():
    rng = np.random.default_rng(11)
    for k in range(120):
        corners = crooked_room(rng)
        walls = np.hstack([corners, np.roll(corners, -1, axis=0)])
        while True:
            p = rng.uniform(corners.min(axis=0), corners.max(axis=0))
            if points_in_polygon(p, corners)[0] and clearance(p[None], walls)[0] > 0.25:
                break
        g = world_gaps(walls, (p[0], p[1], rng.uniform(-math.pi, math.pi)), seed=k, faults=bool(k % 2))
        assert len(g) == 0, (k, corners, p, g.a, g.b)


@pytest.mark.slow
@pytest.mark.parametrize("deg", range(0, 360, 10))
def test_a_plain_wall_at_any_orientation_and_distance_shows_no_gap(deg):
    t = math.radians(deg)
    n, u = np.array([math.cos(t), math.sin(t)]), np.array([-math.sin(t), math.cos(t)])
    rng = np.random.default_rng(deg)
    for dist in (0.3, 0.7, 2.0, 5.0):
        wall = np.array([[*(dist * n - 8 * u), *(dist * n + 8 * u)]])
        assert len(world_gaps(wall, (0.0, 0.0, rng.uniform(-math.pi, math.pi)), seed=deg)) == 0


@pytest.mark.slow
@pytest.mark.parametrize("width", [0.5, 0.9, 1.5])
def test_inside_a_corridor_anywhere_and_at_any_heading_there_is_no_gap(width):
    scene = corridor(width_m=width, length_m=8.0, closed_start=True)
    rng = np.random.default_rng(int(100 * width))
    for x in np.linspace(0.4, 7.6, 9):
        for heading in np.linspace(-math.pi, math.pi, 8, endpoint=False):
            y = rng.uniform(-width / 2 + 0.22, width / 2 - 0.22)
            assert len(world_gaps(scene.segments, (x, y, heading), seed=int(10 * x))) == 0


@pytest.mark.slow
def test_a_hallway_with_doors_shows_only_the_doors():
    rng = np.random.default_rng(3)
    found = seen = 0
    for k in range(80):
        width = rng.uniform(1.0, 2.0)
        doors = [(rng.uniform(2, 4), rng.uniform(0.5, 1.5), "left"), (rng.uniform(5.5, 7.5), rng.uniform(0.5, 1.5), "right")]
        scene = corridor(width_m=width, length_m=10.0, closed_end=True, doors=doors)
        pose = (rng.uniform(0.5, 9.5), rng.uniform(-width / 2 + 0.25, width / 2 - 0.25), rng.uniform(-math.pi, math.pi))
        g = world_gaps(scene.segments, pose, seed=k)
        mids = scene.posts.reshape(-1, 2, 2).mean(axis=1)
        for c in g.centres():
            assert np.min(np.linalg.norm(mids - c, axis=1)) < CENTRE_TOL_M, (k, c)
        for m, posts in zip(mids, scene.posts.reshape(-1, 2, 2)):
            b = np.arctan2(posts[:, 1] - pose[1], posts[:, 0] - pose[0]) - pose[2]
            if np.all(np.abs((b + np.pi) % (2 * np.pi) - np.pi) < 1.9) and np.hypot(*(m - pose[:2])) < 6.0:
                seen += 1
                found += bool(len(g)) and bool(np.min(np.linalg.norm(g.centres() - m, axis=1)) < CENTRE_TOL_M)
    assert found >= 0.85 * seen
