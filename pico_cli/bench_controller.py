"""``pico bench controller``: the controller's own tick time, away from the simulator.

One run of the task in the simulator records every tick's inputs (the scan
and the odometry the controller read, and the time); those inputs are then
fed, tick by tick, into fresh controllers built as the run built its own,
``--rounds`` times. Each replayed tick is timed with the thread's CPU time
(:func:`time.thread_time`: the controller's work, not the simulator's nor
other processes') and by the wall clock, and the time goes to its stages
(:attr:`pico_bt.controller.TreeController.stage_cpu_ms`): perception, the
world model (odometry and the EKF, the scan placed in the model, the
openings tracked), the task's monitoring, the tree (planning machine,
skills, guard) and the motion limits.

The controller decides from its inputs alone, so every replay must send the
commands the run sent, tick for tick: the benchmark checks that and says
where a replay first differs (a controller that read a clock or a random
generator of its own would).

This machine's speed changes by the hour, by more than a code change does,
so the benchmark also times a fixed piece of work before and after the
replays (:func:`reference_ms`: perception of the same 100 scans) and reports
each round's p99 as a multiple of it, a figure that compares across hours.
"""
from __future__ import annotations

import copy
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import trees
from pico_bt.io import Command, LaserData, OdometryData
from pico_bt.loop import percentiles
from pico_cli.configs import Configs, load_configs


#: the controller's stages in the order a tick runs them (pico_bt.controller.TreeController.tick)
STAGES = ("perception", "world model", "monitoring", "tree", "motion limits")


@dataclass
class Tick:
    """What the controller got in one tick, and what it sent."""

    laser: LaserData | None
    odom: OdometryData | None
    now: float
    command: tuple


def _as_tuple(cmd: Command) -> tuple:
    return (cmd.vx, cmd.vy, cmd.va, tuple(cmd.say))


class RecordingController:
    """A controller that keeps a copy of every tick's inputs and command; everything else is the wrapped one's."""

    def __init__(self, inner) -> None:
        self.inner = inner
        self.ticks: list[Tick] = []

    def tick(self, laser, odom, now):
        laser_in, odom_in = copy.deepcopy(laser), copy.deepcopy(odom)
        cmd = self.inner.tick(laser, odom, now)
        self.ticks.append(Tick(laser_in, odom_in, now, _as_tuple(cmd)))
        return cmd

    def __getattr__(self, name):
        return getattr(self.inner, name)


@dataclass
class Replay:
    """One replay: per-tick thread CPU and wall times [ms], the stages' CPU time [ms] summed, and the first
    tick whose command differs from the run's (None: none did)."""

    cpu_ms: list[float] = field(default_factory=list)
    wall_ms: list[float] = field(default_factory=list)
    stage_cpu_ms: dict[str, float] = field(default_factory=dict)
    first_difference: int | None = None


def reference_ms(n_scans: int = 100) -> float:
    """The machine's speed now: the median thread-CPU time [ms] of :func:`extract_features` over the same
    ``n_scans`` scans of generated escape rooms (:func:`pico_cli.perception_bench.sample_scans`, seed 0)."""
    from pico_bt.perception.config import PerceptionConfig
    from pico_bt.perception.pipeline import extract_features
    from pico_cli.perception_bench import sample_scans

    cfg = PerceptionConfig()
    scans = sample_scans(n_scans, 0)
    times = []
    for scan in scans:
        c0 = time.thread_time()
        extract_features(scan, cfg)
        times.append(1e3 * (time.thread_time() - c0))
    return float(np.median(times))


def record(task: str, world, seed: int, configs: Configs, strategy: str = "default") -> tuple[list[Tick], dict]:
    """Run ``task`` once in ``world`` (None: the built-in one); the ticks it recorded and the run's report."""
    from pico_cli.run import RunRequest, run_task

    made: list[RecordingController] = []

    def recording(controller):
        made.append(RecordingController(controller))
        return made[-1]

    with tempfile.TemporaryDirectory(prefix="pico-bench-controller-") as out:
        report = run_task(RunRequest(task=task, configs=configs, world=world, seed=seed, strategy=strategy,
                                     out_dir=Path(out) / "run", pictures=False, wrap_controller=recording))
    return made[0].ticks, report


def replay(ticks: list[Tick], task: str, configs: Configs, hint, strategy: str = "default") -> Replay:
    """Feed ``ticks`` into a fresh controller of ``task`` and time every tick."""
    with tempfile.TemporaryDirectory(prefix="pico-bench-controller-") as out:
        options = {"map_dir": out, "hint": hint} if task == "hospital" else {}
        controller = trees.build_controller(task, strategy, configs.controller, **options)
        result = Replay()
        if hasattr(controller, "stage_cpu_ms"):
            controller.stage_cpu_ms = result.stage_cpu_ms
        try:
            for k, t in enumerate(ticks):
                laser, odom = copy.deepcopy(t.laser), copy.deepcopy(t.odom)
                c0, w0 = time.thread_time(), time.perf_counter()
                cmd = controller.tick(laser, odom, t.now)
                result.cpu_ms.append(1e3 * (time.thread_time() - c0))
                result.wall_ms.append(1e3 * (time.perf_counter() - w0))
                if result.first_difference is None and _as_tuple(cmd) != t.command:
                    result.first_difference = k
        finally:
            close = getattr(controller, "close", None)
            if callable(close):
                close()
    return result


def bench_controller(task: str, world_path: str | None, seed: int, rounds: int, config: str | None,
                     strategy: str = "default") -> dict:
    """Record one run, replay it ``rounds`` times; the figures of every round."""
    from pico_cli.run import resolve_world

    configs = load_configs(config)
    world = resolve_world(task, world_path, configs.sim.limits)
    ticks, report = record(task, world, seed, configs, strategy)
    ref_before = reference_ms()
    rounds_out = []
    for _ in range(rounds):
        r = replay(ticks, task, configs, world.hint if task == "hospital" else None, strategy)
        n = len(r.cpu_ms)
        rounds_out.append({"cpu_ms": {**percentiles(r.cpu_ms), "p90": round(float(np.percentile(r.cpu_ms, 90)), 3),
                                      "mean": round(float(np.mean(r.cpu_ms)), 3)},
                           "wall_ms": percentiles(r.wall_ms),
                           "stage_cpu_ms_per_tick": {k: round(v / n, 3) for k, v in r.stage_cpu_ms.items()},
                           "first_difference": r.first_difference})
    ref = 0.5 * (ref_before + reference_ms())
    for r in rounds_out:
        r["p99_in_references"] = round(r["cpu_ms"]["p99"] / ref, 2)
    return {"task": task, "world": world.name, "seed": seed, "strategy": strategy, "ticks": len(ticks),
            "reference_ms": round(ref, 3),
            "run": {"outcome": report["outcome"], "sim_time_s": report["sim_time_s"],
                    "tick_cpu_ms": report["tick_cpu_ms"]},
            "rounds": rounds_out}


def print_bench(b: dict, stream=None) -> None:
    stream = stream if stream is not None else sys.stdout
    run = b["run"]
    print(f"controller, {b['task']} in {b['world']} (seed {b['seed']}, strategy {b['strategy']}): {b['ticks']} ticks "
          f"recorded in a run that {run['outcome']} after {run['sim_time_s']:.1f} s simulated "
          f"(tick CPU p50 {run['tick_cpu_ms']['p50']:.2f} ms, p99 {run['tick_cpu_ms']['p99']:.2f} ms in the run)",
          file=stream)
    print(f"machine reference (perception of 100 fixed scans, median, before and after the replays): "
          f"{b['reference_ms']:.3f} ms", file=stream)
    for i, r in enumerate(b["rounds"], 1):
        c, w = r["cpu_ms"], r["wall_ms"]
        same = ("the run's commands, tick for tick" if r["first_difference"] is None
                else f"DIFFERS from the run from tick {r['first_difference']}")
        print(f"replay {i}: thread CPU p50 {c['p50']:.2f} ms, p90 {c['p90']:.2f}, p99 {c['p99']:.2f}, "
              f"max {c['max']:.2f}, mean {c['mean']:.2f} (wall p50 {w['p50']:.2f}, p99 {w['p99']:.2f}); "
              f"p99 = {r['p99_in_references']:.2f} references; {same}",
              file=stream)
        stages = r["stage_cpu_ms_per_tick"]
        if stages:
            order = [k for k in STAGES if k in stages] + [k for k in stages if k not in STAGES]
            print("  mean per tick, thread CPU: " + ", ".join(f"{k} {stages[k]:.2f} ms" for k in order),
                  file=stream)


def main(args) -> int:
    b = bench_controller(args.task, args.world, args.seed, args.rounds, args.config,
                         (args.strategy or ["default"])[0])
    print_bench(b)
    return 0 if all(r["first_difference"] is None for r in b["rounds"]) else 1
