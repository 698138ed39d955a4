"""The simulated laser: geometry of ray casting, PICO's beam layout, noise, no-return and faults."""
from __future__ import annotations

import math

import numpy as np
import pytest
from simulated import box

from sim.config import FaultConfig, LaserConfig, SimConfig
from sim.laser import beam_angles, cast_rays, cast_rays_brute, draw_scan, measured_ranges
from sim.simulator import Simulator
from sim.world import Pose, World


def test_beam_into_a_wall_at_an_angle_travels_perpendicular_distance_over_cosine():
    # Wall x = 3 from y = -10 to 10; sensor at the origin; beams at known angles off the normal.
    wall = np.array([[3.0, -10.0, 3.0, 10.0]])
    angles = np.array([0.0, 0.3, -0.7, 1.2])
    d = cast_rays(wall, (0.0, 0.0), angles)
    np.testing.assert_allclose(d, 3.0 / np.cos(angles), rtol=1e-12)


def test_beam_past_the_end_of_a_wall_or_away_from_it_hits_nothing():
    wall = np.array([[3.0, -1.0, 3.0, 1.0]])
    d = cast_rays(wall, (0.0, 0.0), np.array([math.pi / 3, math.pi, -math.pi / 2]))
    assert np.all(np.isinf(d))


def test_nearest_wall_wins_and_range_limit_applies():
    walls = np.array([[5.0, -1.0, 5.0, 1.0], [2.0, -1.0, 2.0, 1.0], [12.0, -20, 12.0, 20]])
    d = cast_rays(walls, (0.0, 0.0), np.array([0.0, 1.2]), max_range=10.0)
    assert d[0] == pytest.approx(2.0)
    assert np.isinf(d[1])           # only the wall at x = 12 lies that way: beyond 10 m


def test_fast_cast_matches_brute_force_on_random_walls_and_poses():
    rng = np.random.default_rng(3)
    walls = np.vstack([box(10, 10), np.column_stack([rng.uniform(0, 10, (60, 2)),
                                                      rng.uniform(0, 10, (60, 2))])])
    for _ in range(20):
        o = tuple(rng.uniform(0.5, 9.5, 2))
        ang = rng.uniform(-np.pi, np.pi) + beam_angles(LaserConfig())
        fast, brute = cast_rays(walls, o, ang, 10.0), cast_rays_brute(walls, o, ang, 10.0)
        assert np.array_equal(np.isfinite(fast), np.isfinite(brute))
        np.testing.assert_allclose(fast[np.isfinite(fast)], brute[np.isfinite(brute)], rtol=1e-9)


def test_unsorted_angles_give_the_same_answer_as_sorted():
    ang = np.linspace(-3, 3, 200)
    perm = np.random.default_rng(0).permutation(200)
    d = cast_rays(box(4, 3), (1.0, 1.0), ang)
    np.testing.assert_allclose(cast_rays(box(4, 3), (1.0, 1.0), ang[perm]), d[perm])


def test_pico_beam_layout_true_step_and_reported_increment():
    cfg = LaserConfig()
    a = beam_angles(cfg)
    assert len(a) == 1000 and a[0] == -2.0 and a[-1] == pytest.approx(-2.0 + 0.004 * 999)
    world = World(name="box", segments=box(4, 4), n_walls=4, start=Pose(2, 2, 0))
    scan = Simulator(world, SimConfig(), 0, "escape-room").read_laser_data()
    assert scan.angle_increment == pytest.approx(4 / 999)
    assert scan.angle_min == -2.0 and scan.range_min == 0.01 and scan.range_max == 10.0
    assert scan.angle_max == pytest.approx(-2.0 + 0.004 * 999)        # the true last beam: count and range decide
    assert scan.ranges.dtype == np.float32 and scan.ranges.shape == (1000,)


def test_scan_in_an_open_world_reads_zero_for_no_return():
    # One short wall in front: beams that miss it return nothing -> 0.0.
    world = World(name="wall", segments=np.array([[3.0, -0.5, 3.0, 0.5]]), n_walls=1, start=Pose(0, 0, 0))
    r = Simulator(world, SimConfig(), 1, "escape-room").read_laser_data().ranges
    front = np.abs(beam_angles(LaserConfig())) < 0.1
    assert np.all(np.abs(r[front] - 3.0 / np.cos(beam_angles(LaserConfig())[front])) <= 0.01 + 1e-6)
    side = np.abs(beam_angles(LaserConfig())) > 0.5
    assert np.all(r[side] == 0.0)


def test_noise_is_uniform_within_the_half_width_and_not_zero():
    cfg = LaserConfig()
    true = np.full(cfg.n_beams, 2.0)
    rng = np.random.default_rng(5)
    errs = np.concatenate([measured_ranges(true, draw_scan(rng, cfg, FaultConfig()), cfg) - 2.0
                           for _ in range(20)])
    assert np.abs(errs).max() <= cfg.noise_m + 1e-6
    assert errs.std() == pytest.approx(cfg.noise_m / math.sqrt(3), rel=0.05)   # uniform: h / sqrt(3)


def test_faults_nan_spikes_and_self_hits_at_the_ends():
    cfg = LaserConfig()
    faults = FaultConfig(nan_prob=0.1, spike_prob=0.1, self_hit_beams=5)
    true = np.full(cfg.n_beams, 2.0)
    r = measured_ranges(true, draw_scan(np.random.default_rng(2), cfg, faults), cfg)
    nan_frac = np.isnan(r).mean()
    assert 0.05 < nan_frac < 0.15
    ends = np.r_[0:5, cfg.n_beams - 5:cfg.n_beams]
    ok = ~np.isnan(r[ends])
    assert np.all((r[ends][ok] >= 0.05) & (r[ends][ok] <= 0.15))
    middle = r[5:-5][~np.isnan(r[5:-5])]
    spikes = np.abs(middle - 2.0) > cfg.noise_m + 1e-6
    assert 0.05 < spikes.mean() < 0.15


def test_dropped_scans_are_never_delivered():
    world = World(name="box", segments=box(4, 4), n_walls=4, start=Pose(2, 2, 0))
    cfg = SimConfig(faults=FaultConfig(drop_scan_prob=0.5))
    sim = Simulator(world, cfg, 0, "escape-room")
    got = 0
    for _ in range(300):
        sim.clock.sleep(1 / 30)
        got += sim.read_laser_data() is not None
    assert 100 < got < 200
