"""The world model: frames, exit hypothesis with hysteresis, clearances, standstill progress."""
from __future__ import annotations

import numpy as np
import pytest
from handmade import EXIT_AHEAD_LEFT, features, scan

from pico_bt.common.frames import bounds, clamp, columns
from pico_bt.worldmodel import WorldModel, clearances, odom_to_robot, robot_to_odom
from pico_bt.worldmodel.config import WorldModelConfig

CFG = WorldModelConfig()


def test_frames_round_trip():
    pose = np.array([1.0, -2.0, 0.7])
    p = np.array([[0.3, 0.4], [-1.0, 2.0]])
    assert np.allclose(odom_to_robot(robot_to_odom(p, pose), pose), p)
    assert np.allclose(robot_to_odom(np.array([1.0, 0.0]), np.array([0.0, 0.0, np.pi / 2])), [0.0, 1.0])


def test_the_frame_helpers_give_what_the_numpy_forms_they_replace_give():
    rng = np.random.default_rng(3)
    for n in (0, 1, 7, 1000):
        x, y, k = rng.normal(size=n), rng.normal(size=n), rng.integers(0, 9, n)
        assert np.array_equal(columns(x, y), np.column_stack([x, y]))
        assert columns(k, x).dtype == np.column_stack([k, x]).dtype == np.float64
        assert columns(k, k).dtype == np.column_stack([k, k]).dtype
        assert columns(x, y).flags.c_contiguous
    xy = rng.normal(size=(500, 2))
    lo, hi = bounds(xy)
    assert np.array_equal(lo, xy.min(axis=0)) and np.array_equal(hi, xy.max(axis=0))
    xy[7, 1] = np.nan
    assert np.isnan(bounds(xy)[0][1]) and np.isnan(bounds(xy)[1][1]) and not np.isnan(bounds(xy)[0][0])
    for v in (-3.0, -0.5, 0.0, 0.7, 4.0, np.nan, np.float64(2.5)):
        assert np.array_equal(clamp(v, -1.0, 1.0), float(np.clip(v, -1.0, 1.0)), equal_nan=True)
        assert type(clamp(v, -1.0, 1.0)) is float
    assert clamp(0.3, 1.0, 0.5) == float(np.clip(0.3, 1.0, 0.5)) == 0.5          # bounds crossed: the upper


def test_gap_seen_once_then_lost_is_not_confirmed_and_is_dropped():
    wm = WorldModel(cfg=CFG)
    scan(wm, features([EXIT_AHEAD_LEFT]), 0.0)
    assert len(wm.candidates) == 1 and wm.exit() is None
    for k in range(CFG.drop_misses):
        scan(wm, features(), 0.05 * (k + 1))
    assert wm.exit() is None and wm.candidates == []


def test_gap_seen_consistently_is_confirmed_and_survives_a_few_misses():
    wm = WorldModel(cfg=CFG)
    rng = np.random.default_rng(1)
    for k in range(CFG.confirm_hits):
        jitter = rng.uniform(-0.02, 0.02, size=(2, 2))
        a, b = np.array(EXIT_AHEAD_LEFT) + jitter
        scan(wm, features([(tuple(a), tuple(b))]), 0.05 * k)
    ex = wm.exit()
    assert ex is not None and ex.confirmed
    assert np.allclose(ex.midpoint, [2.0, 1.0], atol=0.03)
    assert np.allclose(ex.inward, [1.0, 0.0], atol=0.05)              # into the opening, away from the robot
    for k in range(CFG.drop_misses - 1):                               # hysteresis: not one flickering scan
        scan(wm, features(), 1.0 + 0.05 * k)
    assert wm.exit() is ex
    scan(wm, features(), 2.0)
    assert wm.exit() is None


def test_candidate_out_of_view_collects_no_misses():
    wm = WorldModel(cfg=CFG)
    for k in range(CFG.confirm_hits):
        scan(wm, features([EXIT_AHEAD_LEFT]), 0.05 * k)
    wm.pose = np.array([0.0, 0.0, np.pi])                              # turned away: the exit is behind
    for k in range(3 * CFG.drop_misses):
        scan(wm, features(), 1.0 + 0.05 * k)
    assert wm.exit() is not None and wm.exit().misses == 0


def test_candidates_are_tracked_in_the_odometry_frame_while_the_robot_moves():
    wm = WorldModel(cfg=CFG)
    posts_odom = np.array(EXIT_AHEAD_LEFT)
    for k in range(CFG.confirm_hits + 2):
        pose = np.array([0.1 * k, 0.05 * k, 0.1 * k])
        wm.pose = pose
        seen = odom_to_robot(posts_odom, pose)
        scan(wm, features([(tuple(seen[0]), tuple(seen[1]))]), 0.2 * k)   # at a speed the base can do
    assert len(wm.candidates) == 1
    assert np.allclose(wm.exit().midpoint, posts_odom.mean(axis=0), atol=1e-6)


def test_openings_of_impossible_width_are_ignored():
    wm = WorldModel(cfg=CFG)
    scan(wm, features([((2.0, 0.0), (2.0, 0.2)), ((3.0, -2.0), (3.0, 2.0))]), 0.0)
    assert wm.candidates == []


def test_clearances_per_sector():
    pts = np.array([[1.0, 0.0], [0.1, 0.4], [-0.1, -0.3], [0.0, 3.0]])
    c = clearances(pts, CFG)
    assert c.front == pytest.approx(1.0) and c.left == pytest.approx(0.4) and c.right == pytest.approx(0.3)
    assert c.nearest == pytest.approx(np.hypot(0.1, 0.3))


def test_scan_age_and_progress_window():
    wm = WorldModel(cfg=CFG)
    assert wm.scan_age_s() == np.inf
    scan(wm, features(), 0.0)
    for k in range(1, 41):
        wm.begin_tick(0.1 * k)
        wm.update_odometry(0.001 * k, 0.0, 0.0)
    assert wm.scan_age_s() == pytest.approx(4.0)
    moved, turned, span = wm.progress(3.0)
    assert moved == pytest.approx(0.03, abs=1e-6) and turned == 0.0 and span == pytest.approx(3.0)


def test_a_rejected_dead_end_is_remembered_when_seen_again_after_being_out_of_view():
    wm = WorldModel(cfg=CFG)
    for k in range(CFG.confirm_hits):
        scan(wm, features([EXIT_AHEAD_LEFT]), 0.05 * k)
    wm.exit().rejected = True
    for k in range(3 * CFG.drop_misses):                       # in view, not seen: misses pile up
        scan(wm, features(), 1.0 + 0.05 * k)
    scan(wm, features([EXIT_AHEAD_LEFT]), 5.0)                 # the same opening again
    for k in range(CFG.confirm_hits):
        scan(wm, features([EXIT_AHEAD_LEFT]), 5.05 + 0.05 * k)
    assert wm.exit() is None
