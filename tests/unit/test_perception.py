"""Perception as scenarios: rooms, exits and doors seen by a simulated PICO laser."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scenes import corridor, laser_from, room_with_exit, square_room, with_faults

from pico_bt.common.errors import ConfigError
from pico_bt.common.params import apply_overrides, check_all_documented
from pico_bt.perception.config import PerceptionConfig
from pico_bt.perception.pipeline import extract_features, features_to_frame
from pico_bt.perception.scan import scan_to_points
from pico_bt.perception.segments import fit_line
from pico_bt.perception.types import NodeKind

CFG = PerceptionConfig()
#: corners and posts must be found this close to the truth [m]
CORNER_TOL_M = 0.03
WIDTH_TOL_M = 0.05
POST_TOL_M = 0.05


def world_features(scene, pose, seed=0, noise_m=0.01):
    """Features of the scan seen at ``pose``, mapped to the world frame."""
    rng = np.random.default_rng(seed)
    return features_to_frame(extract_features(laser_from(scene.segments, pose, rng, noise_m), CFG), pose)


def bearing_in_view(points_world, pose, margin_rad):
    """Which world points lie inside the laser's field of view from ``pose`` (by bearing)."""
    x, y, a = pose
    b = np.arctan2(points_world[:, 1] - y, points_world[:, 0] - x) - a
    b = (b + np.pi) % (2 * np.pi) - np.pi
    return np.abs(b) <= 2.0 - margin_rad


def distance_to_segment(p, seg):
    a, b = seg[:2], seg[2:]
    e = b - a
    s = np.clip((p - a) @ e / (e @ e), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + s * e)))


# --- the line fit ----------------------------------------------------------------------------

def test_tls_fit_of_a_vertical_wall_has_normal_along_x_and_no_residual():
    xy = np.column_stack([np.full(50, 2.0), np.linspace(-1.5, 1.5, 50)])
    normal, offset, rms = fit_line(xy)
    assert abs(abs(normal[0]) - 1.0) < 1e-12 and abs(normal[1]) < 1e-12
    assert offset == pytest.approx(2.0, abs=1e-12)
    assert rms < 1e-9


@pytest.mark.parametrize("deg", range(0, 180, 15))
def test_tls_fit_recovers_a_noisy_wall_at_any_orientation(deg):
    rng = np.random.default_rng(deg)
    t = math.radians(deg)
    d, n_true = np.array([math.cos(t), math.sin(t)]), np.array([-math.sin(t), math.cos(t)])
    xy = 1.5 * n_true + np.linspace(-1, 1, 200)[:, None] * d + rng.uniform(-0.01, 0.01, (200, 1)) * n_true
    normal, offset, rms = fit_line(xy)
    assert abs(normal @ n_true) > math.cos(math.radians(0.5))
    assert offset == pytest.approx(1.5, abs=0.005)
    assert 0.003 < rms < 0.008      # uniform +-0.01 m: std 0.0058 m


# --- scan filtering --------------------------------------------------------------------------

def test_corners_carry_no_bearing_bias_from_the_reported_increment():
    """A corner far to the left, where 4/999 against 0.004 makes 4 mrad: 2 cm at 5 m."""
    from dataclasses import replace
    room = square_room(10.0)
    pose = (0.0, 0.0, -0.8)                                  # the room's (5, 5) corner 0.8 + pi/4 rad to the left
    truth = np.array([5.0, 5.0])
    scan = laser_from(room.segments, pose)
    c, s_ = np.cos(-pose[2]), np.sin(-pose[2])
    want = np.array([c * truth[0] - s_ * truth[1], s_ * truth[0] + c * truth[1]])

    def error(cfg) -> float:
        nodes = extract_features(scan, cfg).nodes.xy
        return float(np.min(np.linalg.norm(nodes - want, axis=1)))
    assert error(CFG) < 0.005
    assert error(replace(CFG, beam_step_rule="increment")) > 0.01


def test_invalid_ranges_are_masked_and_no_returns_told_apart_from_self_hits():
    scan = laser_from(square_room(4.0).segments, (0.0, 0.0, 0.0))
    bad = {100: 0.0, 200: np.nan, 300: np.inf, 400: 10.5, 500: 0.1, 600: -1.0}
    for i, r in bad.items():
        scan.ranges[i] = r
    pts = scan_to_points(scan, CFG)
    idx = np.array(list(bad))
    assert not pts.valid[idx].any()
    assert np.isnan(pts.xy[idx]).all()
    # 0.0 (2018 sim), +inf, beyond range_max and below range_min: nothing there; NaN: no information;
    # 0.1 m: the robot itself
    assert pts.no_return[[100, 300, 400, 600]].all()
    assert not pts.no_return[200] and not pts.no_return[500]
    assert not pts.valid[:CFG.edge_beams].any() and not pts.valid[-CFG.edge_beams:].any()
    assert pts.valid.sum() == 1000 - 2 * CFG.edge_beams - len(bad)
    # PICO's true beam step is used (beam i at angle_min + 0.004 i), not the reported 4/999
    assert pts.angles[999] == pytest.approx(-2.0 + 0.004 * 999)
    f = extract_features(scan, CFG)
    assert len(f.segments) >= 3          # single bad beams do not break the walls apart for good


@pytest.mark.parametrize("fill", [0.0, np.nan, np.inf, 12.0])
def test_a_scan_with_no_reading_gives_empty_results(fill):
    scan = laser_from(np.zeros((0, 4)), (0.0, 0.0, 0.0))
    scan.ranges[:] = fill
    f = extract_features(scan, CFG)
    assert len(f.segments) == len(f.nodes) == len(f.gaps) == 0
    assert f.segments.p0.shape == (0, 2) and f.nodes.xy.shape == (0, 2) and f.gaps.a.shape == (0, 2)
    inner = f.points.no_return[CFG.edge_beams:-CFG.edge_beams]
    assert inner.all() if np.isinf(fill) or fill == 0.0 or fill > 10.0 else not inner.any()


# --- rooms -----------------------------------------------------------------------------------

@pytest.mark.parametrize("heading_deg", range(0, 360, 15))
def test_square_room_from_its_centre_at_every_heading(heading_deg):
    scene = square_room(4.0)
    pose = (0.0, 0.0, math.radians(heading_deg))
    f = world_features(scene, pose, seed=heading_deg)
    # every segment lies on a wall; every wall seen over more than 1 m has a segment
    for p0, p1 in zip(f.segments.p0, f.segments.p1):
        assert min(max(distance_to_segment(p0, w), distance_to_segment(p1, w)) for w in scene.segments) < 0.03
    for w in scene.segments:
        samples = w[:2] + np.linspace(0, 1, 41)[:, None] * (w[2:] - w[:2])
        seen_m = bearing_in_view(samples, pose, 0.05).mean() * 4.0
        on_wall = [max(distance_to_segment(p0, w), distance_to_segment(p1, w)) < 0.03
                   for p0, p1 in zip(f.segments.p0, f.segments.p1)]
        if seen_m > 1.0:
            assert any(on_wall), f"wall {w} seen over {seen_m:.1f} m has no segment"
    corners = f.nodes.xy[f.nodes.kind != NodeKind.OPEN]
    kinds = f.nodes.kind[f.nodes.kind != NodeKind.OPEN]
    assert (kinds == NodeKind.INWARD).all()
    for c in corners:
        assert np.min(np.linalg.norm(scene.corners - c, axis=1)) < CORNER_TOL_M
    for truth in scene.corners[bearing_in_view(scene.corners, pose, 0.15)]:
        assert len(corners) and np.min(np.linalg.norm(corners - truth, axis=1)) < CORNER_TOL_M, \
            f"corner {truth} in view but not found"
    assert len(f.gaps) == 0


# --- exits and doors -------------------------------------------------------------------------

EXIT_POSES = [(0.0, 0.0, 0.0), (-1.0, -1.0, 0.3), (1.0, 1.2, -0.5), (0.5, -1.2, 0.8)]


@pytest.mark.parametrize("width", [0.5, 1.0, 1.5])
@pytest.mark.parametrize("pose", EXIT_POSES)
def test_room_with_an_exit_shows_one_gap_of_the_exits_width_at_the_exit(width, pose):
    scene = room_with_exit(width, room_w=5.0, room_h=4.0, corridor_len=3.0, exit_side="east")
    f = world_features(scene, pose, seed=int(100 * width))
    assert len(f.gaps) == 1
    assert f.gaps.width[0] == pytest.approx(width, abs=WIDTH_TOL_M)
    found = np.stack([f.gaps.a[0], f.gaps.b[0]])
    # a is the lower beam index: the right-hand post as seen from inside, the one at lower y
    assert np.linalg.norm(found - scene.posts, axis=1).max() < POST_TOL_M
    assert f.gaps.inward[0] @ np.array([1.0, 0.0]) > math.cos(math.radians(5.0))


@pytest.mark.parametrize("width", [0.3, 2.0])
@pytest.mark.parametrize("pose", EXIT_POSES)
def test_an_opening_too_narrow_or_too_wide_is_no_gap(width, pose):
    scene = room_with_exit(width, room_w=5.0, room_h=4.0, corridor_len=3.0)
    f = world_features(scene, pose, seed=7)
    assert len(f.gaps) == 0


@pytest.mark.parametrize("side", ["north", "west", "south"])
def test_an_exit_in_any_wall_is_found(side):
    scene = room_with_exit(0.8, room_w=5.0, room_h=4.0, exit_side=side, exit_offset=0.6)
    mid = scene.posts.mean(axis=0)
    pose = (0.0, 0.0, math.atan2(mid[1], mid[0]))
    f = world_features(scene, pose, seed=3)
    assert len(f.gaps) == 1 and f.gaps.width[0] == pytest.approx(0.8, abs=WIDTH_TOL_M)
    assert np.linalg.norm(f.gaps.centres()[0] - mid) < POST_TOL_M
    wall_normal = {"north": (0.0, 1.0), "west": (-1.0, 0.0), "south": (0.0, -1.0)}[side]
    assert f.gaps.inward[0] @ np.array(wall_normal) > 0.99


def test_corridor_mouth_posts_are_outward_corners_and_room_corners_inward():
    scene = room_with_exit(1.0, room_w=5.0, room_h=4.0)
    f = world_features(scene, (0.0, 0.0, 0.0))
    for post in scene.posts:
        d = np.linalg.norm(f.nodes.xy - post, axis=1)
        assert d.min() < CORNER_TOL_M and f.nodes.kind[np.argmin(d)] == NodeKind.OUTWARD
    for corner in scene.corners[[1, 2]]:           # the two corners of the exit wall, in view
        d = np.linalg.norm(f.nodes.xy - corner, axis=1)
        assert d.min() < CORNER_TOL_M and f.nodes.kind[np.argmin(d)] == NodeKind.INWARD
    assert f.gaps.kind_a[0] == f.gaps.kind_b[0] == NodeKind.OUTWARD


def test_exit_seen_obliquely_pairs_an_open_wall_end_with_the_corner_across():
    # from the lower left the near post's corridor wall is out of sight: that post is an OPEN end
    scene = room_with_exit(1.0, room_w=5.0, room_h=4.0)
    f = world_features(scene, (-1.5, -1.5, 0.4))
    assert len(f.gaps) == 1 and f.gaps.width[0] == pytest.approx(1.0, abs=WIDTH_TOL_M)
    assert {int(f.gaps.kind_a[0]), int(f.gaps.kind_b[0])} == {NodeKind.OPEN, NodeKind.OUTWARD}


@pytest.mark.parametrize("seed", range(10))
def test_laser_noise_does_not_break_the_exit(seed):
    scene = room_with_exit(1.0, room_w=5.0, room_h=4.0)
    f = world_features(scene, (-0.5, 0.5, -0.2), seed=seed, noise_m=0.01)
    assert len(f.gaps) == 1 and f.gaps.width[0] == pytest.approx(1.0, abs=WIDTH_TOL_M)


def test_the_open_far_end_of_a_hallway_is_no_door():
    # its posts end walls that run across the opening, not along it: a door sits in a wall
    scene = corridor(width_m=1.2, length_m=6.0)
    f = world_features(scene, (1.0, 0.0, 0.0))
    far_ends = np.linalg.norm(f.nodes.xy - np.array([[6.0, 0.6], [6.0, -0.6]])[:, None], axis=2).min(axis=1)
    assert (far_ends < POST_TOL_M).all()          # both wall ends are seen...
    assert len(f.gaps) == 0                       # ...and make no gap


def test_door_off_a_hallway_is_a_gap_into_the_room():
    scene = corridor(width_m=1.2, length_m=8.0, closed_end=True, doors=[(3.0, 0.9, "left")])
    f = world_features(scene, (1.0, 0.0, 0.0))
    assert len(f.gaps) == 1 and f.gaps.width[0] == pytest.approx(0.9, abs=WIDTH_TOL_M)
    assert np.linalg.norm(f.gaps.centres()[0] - np.array([3.0, 0.6])) < POST_TOL_M
    assert f.gaps.inward[0] @ np.array([0.0, 1.0]) > 0.99


def test_a_box_in_front_of_a_wall_hides_it_but_makes_no_gap():
    # a 0.8 m box 1 m in front of a wall: the wall's ends beside the box are occluded, not posts
    wall = [[3.0, -3.0, 3.0, 3.0]]
    box = [[2.0, -0.4, 2.0, 0.4], [2.0, 0.4, 2.4, 0.4], [2.4, 0.4, 2.4, -0.4], [2.4, -0.4, 2.0, -0.4]]
    pose = (0.0, 0.0, 0.0)
    f = world_features(type("S", (), {"segments": np.array(wall + box)})(), pose)
    wall_ends = [k for k in range(len(f.nodes)) if abs(f.nodes.xy[k, 0] - 3.0) < 0.03
                 and abs(f.nodes.xy[k, 1]) < 1.0]
    assert len(wall_ends) == 2
    assert all(f.nodes.kind[k] == NodeKind.OPEN and f.nodes.occluded[k] for k in wall_ends)
    assert len(f.gaps) == 0


# --- sensor faults: NaN and spike beams ------------------------------------------------------

def faulty_world_features(scene, pose, seed):
    rng = np.random.default_rng(seed)
    scan = with_faults(laser_from(scene.segments, pose, rng), rng)
    return features_to_frame(extract_features(scan, CFG), pose)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("pose", EXIT_POSES)
def test_nan_and_spike_beams_leave_walls_corners_and_the_exit_intact(pose, seed):
    scene = room_with_exit(1.0, room_w=5.0, room_h=4.0)
    clean = world_features(scene, pose, seed=seed)
    f = faulty_world_features(scene, pose, seed)
    # one gap, the exit, where it is (no spurious gap from NaN holes or spikes)
    assert len(f.gaps) == 1 and f.gaps.width[0] == pytest.approx(1.0, abs=WIDTH_TOL_M)
    assert np.linalg.norm(np.stack([f.gaps.a[0], f.gaps.b[0]]) - scene.posts, axis=1).max() < POST_TOL_M
    # walls are not chopped into pieces: (almost) the segments of the clean scan, each on a wall
    assert abs(len(f.segments) - len(clean.segments)) <= 1
    for p0, p1 in zip(f.segments.p0, f.segments.p1):
        assert min(max(distance_to_segment(p0, w), distance_to_segment(p1, w)) for w in scene.segments) < 0.03
    # every corner seen in the clean scan is found, within a few cm of the truth
    truth = np.vstack([scene.corners, scene.posts])
    for c in clean.nodes.xy[clean.nodes.kind != NodeKind.OPEN]:
        found = f.nodes.xy[f.nodes.kind != NodeKind.OPEN]
        assert len(found) and np.min(np.linalg.norm(found - c, axis=1)) < CORNER_TOL_M
    for c in f.nodes.xy[f.nodes.kind != NodeKind.OPEN]:
        assert np.min(np.linalg.norm(truth - c, axis=1)) < CORNER_TOL_M


def test_a_lone_spike_is_dropped_and_its_wall_stays_one_segment():
    scan = laser_from([[3.0, -3.0, 3.0, 3.0]], (0.0, 0.0, 0.0))
    scan.ranges[500] = 1.0                       # a spike 2 m in front of the wall
    scan.ranges[300] = np.nan
    pts = scan_to_points(scan, CFG)
    assert not pts.valid[500] and not pts.no_return[500]
    f = extract_features(scan, CFG)
    assert len(f.segments) == 1
    assert f.segments.count[0] == pts.valid.sum()


def test_two_spikes_around_a_wall_end_do_not_take_the_end_with_them():
    # a wall ending at beam e, open space beyond; spikes on both sides of the last wall beam
    scan = laser_from([[2.0, -3.0, 2.0, 0.0]], (0.0, 0.0, 0.0))
    r = scan.ranges
    e = int(np.flatnonzero(r > 0)[-1])
    r[e - 1], r[e + 1] = 0.7, 5.0
    pts = scan_to_points(scan, CFG)
    assert pts.valid[e] and not pts.valid[e - 1] and not pts.valid[e + 1]


def test_an_opening_full_of_nan_is_not_seen_through():
    # NaN says nothing: an exit whose beams are all NaN is no gap (0.0, nothing there, would be)
    scene = room_with_exit(1.0, room_w=5.0, room_h=4.0)
    scan = laser_from(scene.segments, (0.0, 0.0, 0.0))
    f = extract_features(scan, CFG)
    ia, ib = int(f.gaps.ia[0]), int(f.gaps.ib[0])
    scan.ranges[ia + 1:ib] = np.nan
    assert len(extract_features(scan, CFG).gaps) == 0
    scan.ranges[ia + 1:ib] = 0.0
    assert len(extract_features(scan, CFG).gaps) == 1


def test_outlier_removal_can_be_switched_off():
    scan = laser_from([[3.0, -3.0, 3.0, 3.0]], (0.0, 0.0, 0.0))
    scan.ranges[500] = 1.0
    off = apply_overrides(CFG, {"drop_outliers": False})
    assert scan_to_points(scan, off).valid[500] and not scan_to_points(scan, CFG).valid[500]


# --- frames and config -----------------------------------------------------------------------

def test_features_to_frame_rotates_then_translates():
    scene = square_room(4.0)
    pose = (1.0, 2.0, math.pi / 2)
    f = extract_features(laser_from(scene.segments, (0.0, 0.0, 0.0)), CFG)
    w = features_to_frame(f, pose)
    # p_world = R(a) p + t: (x, y) -> (1 - y, 2 + x)
    np.testing.assert_allclose(w.nodes.xy, np.column_stack([1.0 - f.nodes.xy[:, 1], 2.0 + f.nodes.xy[:, 0]]))
    # the lines still hold their end points: n' . p0' = c'
    np.testing.assert_allclose((w.segments.normal * w.segments.p0).sum(axis=1), w.segments.offset, atol=1e-9)


def test_config_is_documented_and_its_windows_are_checked():
    assert check_all_documented(CFG) == []
    with pytest.raises(ConfigError):
        apply_overrides(CFG, {"corner_angle_min_rad": 2.5, "corner_angle_max_rad": 2.0})
    with pytest.raises(ConfigError):
        apply_overrides(CFG, {"gap_width_min_m": -1.0})
