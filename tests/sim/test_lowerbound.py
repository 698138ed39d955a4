"""Scenarios for the escape room's lower bound (sim/lowerbound.py): shortest escape of a disc."""
from __future__ import annotations

import math

import numpy as np
import pytest

from pico_bt.common.errors import WorldError
from sim.geometry import clearance, segment_segment_distance
from sim.lowerbound import LowerBoundConfig, escape_lower_bound, path_length, shortest_escape_path
from sim.world import Pose, World

R = 0.2


def make_world(segments: list[list[float]], start: tuple[float, float], finish: list[list[float]],
               name: str = "test") -> World:
    seg = np.array(segments, dtype=np.float64).reshape(-1, 4)
    return World(name=name, segments=seg, n_walls=len(seg), task="escape-room",
                 start=Pose(start[0], start[1], 0.0), finish=np.array(finish, dtype=np.float64))


def corridor(width: float = 2.0, length: float = 12.0, start_x: float = 1.0, finish_x: float = 6.0) -> World:
    """A straight corridor along +x, walls at y = 0 and y = width, closed at both ends."""
    return make_world([[0, 0, length, 0], [0, width, length, width], [0, 0, 0, width],
                       [length, 0, length, width]],
                      (start_x, width / 2), [[finish_x, 0], [finish_x, width]])


def detour_world() -> World:
    """Start at the origin; a wall x = 2, y in [-5, 1] blocks the way to the finish line x = 4."""
    return make_world([[2, -5, 2, 1]], (0.0, 0.0), [[4, -5], [4, 5]])


def detour_analytic(r: float) -> float:
    """Tangent from the start to the disc at (2, 1), the arc to its top, then straight to x = 4 + r."""
    d = math.hypot(2.0, 1.0)
    heading = math.atan2(1.0, 2.0) + math.asin(r / d)   # direction of the tangent that passes above
    return math.sqrt(d * d - r * r) + r * heading + (4.0 + r - 2.0)


def sampled_clearance(path: np.ndarray, segments: np.ndarray, step: float = 0.005) -> float:
    """Smallest clearance of points sampled every ``step`` metres along the polyline."""
    pts = [path[:1]]
    for a, b in zip(path[:-1], path[1:]):
        k = max(2, int(np.ceil(np.hypot(*(b - a)) / step)) + 1)
        pts.append(a + np.linspace(0.0, 1.0, k)[:, None] * (b - a))
    return float(clearance(np.vstack(pts), segments).min())


@pytest.mark.parametrize("start_x, finish_x", [(1.0, 6.0), (11.0, 6.0)])
def test_empty_corridor_length_is_distance_to_finish_plus_radius(start_x, finish_x):
    """Start on the axis of an empty corridor: the disc drives straight and stops r past the line."""
    world = corridor(start_x=start_x, finish_x=finish_x)
    path = shortest_escape_path(world, R)
    assert path_length(path) == pytest.approx(abs(finish_x - start_x) + R, abs=1e-9)
    # Ends on the far side of the finish line from the start.
    assert np.sign(path[-1, 0] - finish_x) == -np.sign(start_x - finish_x)
    assert escape_lower_bound(world, R, 0.5) == pytest.approx((abs(finish_x - start_x) + R) / 0.5, abs=1e-8)


def test_wall_forces_a_detour_around_its_end_point_tangent_plus_arc():
    """A wall between start and finish: the path hugs the wall's end point; length = tangent + arc + straight."""
    world = detour_world()
    exact = detour_analytic(R)
    cfg = LowerBoundConfig()
    path = shortest_escape_path(world, R, cfg)
    length = path_length(path)
    excess_bound = 2.0 * math.pi * R * (1.0 / math.cos(math.pi / cfg.points_per_end) - 1.0)
    assert exact - 1e-9 <= length <= exact + excess_bound + 1e-6
    assert length == pytest.approx(exact, rel=0.01)
    assert path[:, 1].max() > 1.0                      # went over the top end point, not below y = -5


def test_finer_polygons_converge_to_the_analytic_detour():
    """More points per end point bring the length closer to the true optimum, from above."""
    world = detour_world()
    exact = detour_analytic(R)
    coarse = path_length(shortest_escape_path(world, R, LowerBoundConfig(points_per_end=12)))
    fine = path_length(shortest_escape_path(world, R, LowerBoundConfig(points_per_end=64)))
    assert exact - 1e-9 <= fine < coarse
    assert fine - exact < 0.2 * (coarse - exact)


def room_with_exit() -> World:
    """A 4 x 4 room with a cabinet in the middle and a door in the right wall into a corridor."""
    walls = [[0, 0, 4, 0], [0, 0, 0, 4], [0, 4, 4, 4],
             [4, 0, 4, 1.5], [4, 2.3, 4, 4],                  # door 0.8 m wide at y in [1.5, 2.3]
             [4, 1.5, 7, 1.5], [4, 2.3, 7, 2.3],              # corridor
             [1.5, 1.5, 2.5, 1.5], [2.5, 1.5, 2.5, 2.5], [2.5, 2.5, 1.5, 2.5], [1.5, 2.5, 1.5, 1.5]]
    return make_world(walls, (0.6, 3.4), [[6.5, 1.5], [6.5, 2.3]], name="room")


@pytest.mark.parametrize("world", [detour_world(), room_with_exit()], ids=["detour", "room"])
def test_path_never_comes_within_r_of_a_wall(world):
    path = shortest_escape_path(world, R)
    assert len(path) >= 2
    assert sampled_clearance(path, world.segments) >= R * (1.0 - 1e-9)
    assert np.allclose(path[0], [world.start.x, world.start.y])


def test_room_path_leaves_through_the_door_and_ends_past_the_finish():
    world = room_with_exit()
    path = shortest_escape_path(world, R)
    assert path[-1, 0] == pytest.approx(6.5 + R)
    assert 1.5 + R - 1e-9 <= path[-1, 1] <= 2.3 - R + 1e-9
    # Longer than the straight line from start to goal line, which crosses the room wall.
    assert path_length(path) > math.hypot(6.7 - 0.6, 3.4 - 1.9)


def narrowing_corridor(gap: float) -> World:
    """A 2 m wide hall; the way to the finish goes through a straight passage ``gap`` wide."""
    lo, hi = 1.0 - gap / 2, 1.0 + gap / 2
    walls = [[0, 0, 3, 0], [0, 2, 3, 2], [0, 0, 0, 2],
             [3, 0, 3, lo], [3, hi, 3, 2],
             [3, lo, 6, lo], [3, hi, 6, hi], [6, lo, 6, hi]]
    return make_world(walls, (1.0, 1.0), [[5.0, lo], [5.0, hi]])


def test_passage_narrower_than_the_footprint_has_no_escape():
    narrow = narrowing_corridor(2 * R - 0.05)
    assert len(shortest_escape_path(narrow, R)) == 0
    assert escape_lower_bound(narrow, R) == math.inf
    # The same passage slightly wider than the disc lets it through, straight along the axis.
    wide = narrowing_corridor(2 * R + 0.01)
    assert escape_lower_bound(wide, R, 0.5) == pytest.approx((4.0 + R) / 0.5, abs=1e-6)


def test_finish_wholly_blocked_by_walls_has_no_escape():
    """The finish lies across a dead end too tight for the disc: the goal segment has no free point."""
    world = make_world([[0, 0, 5, 0], [0, 0.3, 5, 0.3], [0, 0, 0, 0.3]], (-1.0, 1.0), [[3, 0], [3, 0.3]])
    assert escape_lower_bound(world, R) == math.inf


def test_worlds_the_bound_cannot_score_are_refused_in_one_line():
    with pytest.raises(WorldError, match="overlaps"):
        shortest_escape_path(corridor(width=0.3), R)
    no_finish = corridor()
    no_finish.finish = None
    with pytest.raises(WorldError, match="start and a finish"):
        escape_lower_bound(no_finish)
    with pytest.raises(WorldError, match="finish line"):
        shortest_escape_path(corridor(start_x=6.0, finish_x=6.0), R)


@pytest.mark.slow
def test_segment_segment_distance_matches_dense_sampling():
    """The closed-form distance agrees with the minimum over densely sampled point pairs."""
    rng = np.random.default_rng(3)
    p = rng.uniform(-1, 1, (100, 4))
    q = rng.uniform(-1, 1, (100, 4))
    q[:20, 2:] = q[:20, :2]                               # some zero-length segments
    q[20:30] = p[20:30] * 0.5                             # some collinear, overlapping pairs
    d = segment_segment_distance(p[:, :2], p[:, 2:], q[:, :2], q[:, 2:])
    s = np.linspace(0, 1, 201)
    a = p[:, None, :2] + s[None, :, None] * (p[:, None, 2:] - p[:, None, :2])   # (N, S, 2)
    b = q[:, None, :2] + s[None, :, None] * (q[:, None, 2:] - q[:, None, :2])
    brute = np.hypot(*(a[:, :, None, :] - b[:, None, :, :]).transpose(3, 0, 1, 2)).min(axis=(1, 2))
    assert np.all(d <= brute + 1e-12)
    assert np.allclose(d, brute, atol=0.01)


def test_generated_escape_rooms_all_have_a_finite_lower_bound():
    from sim.generate import generate_escape_room

    for seed in range(21):
        world = generate_escape_room(seed)
        bound = escape_lower_bound(world, R)
        assert math.isfinite(bound) and bound > 0.0, f"seed {seed}"
