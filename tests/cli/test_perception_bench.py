"""``pico bench perception`` on a few scans: the scans it times, and what it prints (not how fast it is)."""
from __future__ import annotations

import math

import numpy as np

from pico_cli import perception_bench


def test_the_scans_it_times_are_pico_scans_of_walls_from_free_poses():
    scans = perception_bench.sample_scans(6, seed=0, worlds=2)
    assert len(scans) == 6
    for scan in scans:
        assert len(scan.ranges) == 1000
        hits = np.isfinite(scan.ranges) & (scan.ranges > 0.0)
        assert hits.mean() > 0.5 and float(np.nanmin(scan.ranges[hits])) >= 0.3   # walls seen, none too close


def test_it_prints_and_returns_the_percentiles_of_the_stages_together(capsys):
    out = perception_bench.main(n_scans=12, seed=1)
    assert set(out) == {"p50_ms", "p99_ms", "max_ms"}
    assert all(math.isfinite(v) and v > 0 for v in out.values())
    assert out["p50_ms"] <= out["p99_ms"] <= out["max_ms"]
    text = capsys.readouterr().out
    assert text.startswith("perception, 12 scans of 1000 beams") and "segments" in text and "gaps per scan" in text
