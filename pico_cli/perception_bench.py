"""Perception speed: every stage on 1000-beam scans the simulator's laser takes in generated escape rooms.

``pico bench perception`` prints p50/p99/max of :func:`extract_features` over
scans from random poses (sensor noise on, as in a run). It lives here, not in
``pico_bt``, because it uses the simulator's laser model to make its scans.
"""
from __future__ import annotations

import time

import numpy as np

from pico_bt.perception.config import PerceptionConfig
from pico_bt.perception.pipeline import extract_features
from sim.config import SimConfig
from sim.generate import generate_escape_room
from sim.laser import beam_angles, cast_rays, draw_scan, measured_ranges, scan_message


def sample_scans(n_scans: int, seed: int, worlds: int = 10):
    """``n_scans`` scans from random free poses (0.4 m clearance) in ``worlds`` generated rooms."""
    rng = np.random.default_rng(seed)
    cfg = SimConfig()
    rel = beam_angles(cfg.laser)
    scans = []
    rooms = [generate_escape_room(seed + i) for i in range(worlds)]
    while len(scans) < n_scans:
        world = rooms[len(scans) % worlds]
        x0, y0, x1, y1 = world.bounds()
        x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
        if not world.enclosed(np.array([x, y])) or world.clearance(np.array([x, y])) < 0.4:
            continue
        a = rng.uniform(-np.pi, np.pi)
        true = cast_rays(world.segments, (x, y), a + rel, cfg.laser.range_max_m)
        ranges = measured_ranges(true, draw_scan(rng, cfg.laser, cfg.faults), cfg.laser)
        scans.append(scan_message(ranges, 0.0, cfg.laser))
    return scans


def main(n_scans: int = 300, seed: int = 0) -> dict[str, float]:
    """Time ``extract_features`` over ``n_scans`` scans; print and return p50/p99/max [ms]."""
    cfg = PerceptionConfig()
    scans = sample_scans(n_scans, seed)
    for scan in scans[:10]:                      # warm-up
        extract_features(scan, cfg)
    times, n_seg, n_gap = [], 0, 0
    for scan in scans:
        t0 = time.perf_counter()
        f = extract_features(scan, cfg)
        times.append(1e3 * (time.perf_counter() - t0))
        n_seg += len(f.segments)
        n_gap += len(f.gaps)
    t = np.asarray(times)
    out = {"p50_ms": float(np.percentile(t, 50)), "p99_ms": float(np.percentile(t, 99)), "max_ms": float(t.max())}
    print(f"perception, {n_scans} scans of 1000 beams in generated escape rooms: "
          f"p50 {out['p50_ms']:.3f} ms, p99 {out['p99_ms']:.3f} ms, max {out['max_ms']:.3f} ms; "
          f"{n_seg / n_scans:.1f} segments and {n_gap / n_scans:.2f} gaps per scan")
    return out


if __name__ == "__main__":
    main()
