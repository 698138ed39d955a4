"""The simulator's own benchmark (``pico bench sim``), on small inputs: what it counts, not how fast it is."""
from __future__ import annotations

import numpy as np

from sim import bench
from sim.config import SimConfig
from sim.laser import cast_rays, cast_rays_brute


def test_the_random_walls_of_the_ray_casting_table_are_centred_in_the_room_with_its_four_walls_first():
    walls = bench.random_walls(20, np.random.default_rng(0))
    assert walls.shape == (20, 4)
    assert np.array_equal(walls[:4], bench._room(bench.ROOM_M, bench.ROOM_M))
    mid = 0.5 * (walls[4:, :2] + walls[4:, 2:])
    assert mid.min() >= 0.5 and mid.max() <= bench.ROOM_M - 0.5
    lengths = np.hypot(walls[4:, 2] - walls[4:, 0], walls[4:, 3] - walls[4:, 1])
    assert np.all((lengths >= 0.3 - 1e-9) & (lengths <= 2.0 + 1e-9))


def test_the_ray_casting_table_times_the_fast_cast_and_the_brute_one_for_every_case():
    rows = bench.bench_raycast(wall_counts=(4, 16), scans=3)
    assert [r["walls"] for r in rows[:2]] == [4, 16]
    assert all(r["cast_us"] > 0 and r["brute_us"] > 0 for r in rows)
    # what it times is one and the same cast: both give the same ranges
    walls = bench.random_walls(16, np.random.default_rng(1))
    beams = np.linspace(-2.0, 2.0, 50)
    np.testing.assert_allclose(cast_rays(walls, (5.0, 5.0), beams, 10.0),
                               cast_rays_brute(walls, (5.0, 5.0), beams, 10.0))


def test_the_real_time_table_runs_the_simulator_alone_for_the_simulated_seconds_asked():
    row = bench.bench_realtime(sim_seconds=2.0, motion=(0.0, 0.0, 0.8))
    assert row["sim_s"] == 2.0 and row["outcome"] is None           # lifted limits: nothing ended the run
    rate = SimConfig().laser.rate_hz
    assert abs(row["scans_read"] - min(rate, 20.0) * 2.0) <= 2        # a new scan at most once per 20 Hz read
