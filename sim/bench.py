"""Benchmarks of the simulator alone: ray casting against the number of walls, and the real-time factor.

``python -m sim.bench`` (or ``pico bench sim``) prints both tables. Targets:
a 1000-beam scan of the hospital in well under 1 ms; the simulator alone
(a do-nothing controller) faster than 200x real time.
"""
from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from sim.config import RulesConfig, SimConfig
from sim.laser import beam_angles, cast_rays, cast_rays_brute
from sim.simulator import Simulator
from sim.world import Pose, World

HOSPITAL = Path(__file__).parent / "worlds" / "hospital-2018.json"
ROOM_M = 10.0


def _room(w: float, h: float) -> np.ndarray:
    return np.array([[0, 0, w, 0], [w, 0, w, h], [w, h, 0, h], [0, h, 0, 0]], float)


def random_walls(n: int, rng: np.random.Generator) -> np.ndarray:
    """A 10 m square room plus ``n - 4`` random walls 0.3-2 m long inside it."""
    c = rng.uniform(0.5, ROOM_M - 0.5, (max(n - 4, 0), 2))
    a = rng.uniform(0.0, np.pi, len(c))
    half = rng.uniform(0.15, 1.0, len(c))[:, None] * np.column_stack([np.cos(a), np.sin(a)])
    return np.vstack([_room(ROOM_M, ROOM_M), np.hstack([c - half, c + half])])[:n]


def _time_casts(segments: np.ndarray, origins: np.ndarray, headings: np.ndarray, cast, max_range: float) -> float:
    beams = beam_angles(SimConfig().laser)
    t0 = time.perf_counter()
    for o, h in zip(origins, headings):
        cast(segments, (o[0], o[1]), beams + h, max_range)
    return (time.perf_counter() - t0) / len(origins) * 1e6


def bench_raycast(wall_counts: tuple[int, ...] = (4, 16, 64, 256), scans: int = 300,
                  seed: int = 0) -> list[dict]:
    """Mean time [us] of one 1000-beam scan against ``wall_counts`` random walls (and the hospital, if built in)."""
    rng = np.random.default_rng(seed)
    cases = [(f"{n} random walls", random_walls(n, rng), (0.5, ROOM_M - 0.5, 0.5, ROOM_M - 0.5))
             for n in wall_counts]
    if HOSPITAL.exists():
        try:
            from sim.world import load_world
            world = load_world(HOSPITAL)
            xmin, ymin, xmax, ymax = world.bounds()
            cases.append((f"hospital-2018 ({len(world.segments)} walls)", world.segments, (xmin, xmax, ymin, ymax)))
        except Exception as exc:  # the loader belongs to another module: skip the row, say why
            print(f"(hospital row skipped: {exc})")
    rows = []
    max_range = SimConfig().laser.range_max_m
    for name, segs, (x0, x1, y0, y1) in cases:
        origins = np.column_stack([rng.uniform(x0, x1, scans), rng.uniform(y0, y1, scans)])
        headings = rng.uniform(-np.pi, np.pi, scans)
        fast = _time_casts(segs, origins, headings, cast_rays, max_range)
        brute = _time_casts(segs, origins[:50], headings[:50], cast_rays_brute, max_range)
        rows.append({"case": name, "walls": len(segs), "cast_us": round(fast, 1), "brute_us": round(brute, 1)})
    return rows


def bench_realtime(sim_seconds: float = 120.0, controller_period_s: float = 0.05, seed: int = 0,
                   motion: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> dict:
    """Real-time factor of the simulator with a trivial controller in a closed 6 x 4 m room, by the wall clock
    and by the thread's CPU time.

    The controller reads laser and odometry every ``controller_period_s`` of sim
    time and commands ``motion`` (default: zero). Standstill and time limits are
    lifted so the run lasts ``sim_seconds``.
    """
    rules = RulesConfig(standstill_limit_s=1e6, time_limit_escape_s=1e6)
    cfg = replace(SimConfig(), rules=rules)
    world = World(name="room", segments=_room(6.0, 4.0), n_walls=4, start=Pose(3.0, 2.0, 0.0))
    sim = Simulator(world, cfg, seed, "escape-room")
    scans = 0
    t0, c0 = time.perf_counter(), time.thread_time()
    while sim.ok() and sim.time_s < sim_seconds - 1e-9:
        scans += sim.read_laser_data() is not None
        sim.read_odometry_data()
        sim.send_base_reference(*motion)
        sim.clock.sleep(controller_period_s)
    wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
    # the wall clock counts other processes' turns on a shared machine; the thread's CPU time does not
    return {"motion": str(motion), "sim_s": round(sim.time_s, 2), "wall_s": round(wall, 3),
            "realtime_factor": round(sim.time_s / wall, 1), "cpu_s": round(cpu, 3),
            "realtime_factor_cpu": round(sim.time_s / max(cpu, 1e-9), 1), "scans_read": scans,
            "outcome": sim.outcome}


def _table(rows: list[dict]) -> str:
    keys = list(rows[0])
    widths = [max(len(k), *(len(str(r[k])) for r in rows)) for k in keys]
    lines = ["  ".join(k.ljust(w) for k, w in zip(keys, widths))]
    lines += ["  ".join(str(r[k]).ljust(w) for k, w in zip(keys, widths)) for r in rows]
    return "\n".join(lines)


def main() -> dict:
    """Run both benchmarks, print their tables, return the numbers."""
    ray = bench_raycast()
    print("Ray casting, one 1000-beam scan (mean over random poses):")
    print(_table(ray))
    rtf = [bench_realtime(), bench_realtime(motion=(0.0, 0.0, 0.8))]
    print("\nSimulator alone, 120 s simulated, controller at 20 Hz:")
    print(_table(rtf))
    return {"raycast": ray, "realtime": rtf}


if __name__ == "__main__":
    main()
