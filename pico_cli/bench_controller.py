"""``pico bench controller``: the controller's own tick time, away from the simulator.

One run of the task in the simulator records every tick's inputs (the scan
and the odometry the controller read, and the time); those inputs are then
fed, tick by tick, into fresh controllers built as the run built its own,
``--rounds`` times. Each replayed tick is timed with the thread's CPU time
(:func:`time.thread_time`: the controller's work, not the simulator's nor
other processes') and by the wall clock, and the time goes to its stages
(:attr:`pico_bt.controller.TreeController.stage_cpu_ms`): the world model
(odometry and the EKF, the scan placed in the model, the openings tracked),
perception, the task's monitoring, the decision (tree, planning machine,
skills) and control (drive law, guard, limiter).

The controller decides from its inputs alone, so every replay must send the
commands the run sent, tick for tick: the benchmark checks that and says
where a replay first differs (a controller that read a clock or a random
generator of its own would).

A recording can be kept (``--save-recording F.npz``: every tick's inputs and
the command the run sent) and replayed later (``--recording F.npz``) into the
controller of another commit: the way to show that a change of code left
every command as it was.

This machine's speed changes by the hour, by more than a code change does,
so the benchmark also times a fixed piece of work before and after the
replays (:func:`reference_ms`: a frozen mix of array programs and small
loops, independent of the controller's code) and reports each round's p99 as
a multiple of it, a figure that compares across hours; and perception's own
median time on 100 fixed scans (:func:`perception_ms`, the reference until
2026-12-22), in ms and in references.
"""
from __future__ import annotations

import copy
import json
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import trees
from pico_bt.common.errors import UserError
from pico_bt.controller import STAGES
from pico_bt.robot.io import Command, LaserData, OdometryData
from pico_bt.robot.loop import percentiles
from pico_cli.configs import Configs, load_configs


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


def save_recording(path: Path, ticks: list[Tick], meta: dict) -> None:
    """Write ``ticks`` to ``path`` (.npz): scans as one float32 array with per-tick offsets, odometry, the clock,
    the commands and ``meta`` (task, world, seed, strategy, hint) as JSON. Plain arrays, so a recording outlives
    the classes that made it."""
    n = len(ticks)
    has_laser = np.array([t.laser is not None for t in ticks])
    has_odom = np.array([t.odom is not None for t in ticks])
    lasers = [t.laser for t in ticks if t.laser is not None]
    lengths = np.array([len(s.ranges) for s in lasers], np.int64)
    laser_fields = np.array([[s.range_min, s.range_max, s.angle_min, s.angle_max, s.angle_increment, s.timestamp]
                             for s in lasers], float).reshape(-1, 6)
    ranges = np.concatenate([np.asarray(s.ranges, np.float32) for s in lasers]) if lasers else np.zeros(0, np.float32)
    odom = np.array([[o.x, o.y, o.a, o.timestamp] for o in (t.odom for t in ticks) if o is not None],
                    float).reshape(-1, 4)
    commands = np.array([t.command[:3] for t in ticks], float).reshape(n, 3)
    said = [list(t.command[3]) for t in ticks]
    np.savez_compressed(path, has_laser=has_laser, has_odom=has_odom, laser_lengths=lengths,
                        laser_fields=laser_fields, ranges=ranges, odom=odom,
                        now=np.array([t.now for t in ticks], float), commands=commands,
                        said=np.array(json.dumps(said)), meta=np.array(json.dumps(meta)))


def load_recording(path: Path) -> tuple[list[Tick], dict]:
    """The ticks and the meta of a recording written by :func:`save_recording`; a file that is not one is a
    :class:`~pico_bt.common.errors.UserError`."""
    try:
        z = np.load(path)
    except (OSError, ValueError) as exc:
        raise UserError(f"{path}: not a recording of pico bench controller ({type(exc).__name__})") from None
    if not isinstance(z, np.lib.npyio.NpzFile) or "commands" not in z.files:
        raise UserError(f"{path}: not a recording of pico bench controller")
    with z:
        has_laser, has_odom = z["has_laser"], z["has_odom"]
        lengths, fields, ranges, odom = z["laser_lengths"], z["laser_fields"], z["ranges"], z["odom"]
        now, commands = z["now"], z["commands"]
        said, meta = json.loads(str(z["said"])), json.loads(str(z["meta"]))
    offsets = np.concatenate([[0], np.cumsum(lengths)])
    ticks: list[Tick] = []
    i_laser = i_odom = 0
    for k in range(len(now)):
        laser = odo = None
        if has_laser[k]:
            f = fields[i_laser]
            laser = LaserData(float(f[0]), float(f[1]), float(f[2]), float(f[3]), float(f[4]), float(f[5]),
                              ranges[offsets[i_laser]:offsets[i_laser + 1]].copy())
            i_laser += 1
        if has_odom[k]:
            o = odom[i_odom]
            odo = OdometryData(float(o[0]), float(o[1]), float(o[2]), float(o[3]))
            i_odom += 1
        ticks.append(Tick(laser, odo, float(now[k]), (*(float(v) for v in commands[k]), tuple(said[k]))))
    return ticks, meta


#: the fixed workload's inputs: ``_REFERENCE_PIECES`` pieces of ``_REFERENCE_SCANS`` scans of ``_REFERENCE_BEAMS``
#: "beams" each, from this seed (a piece took about what perception of one scan took when it was made, 2026-12-22,
#: so multiples of it read like the multiples of the reference before it)
_REFERENCE_PIECES, _REFERENCE_SCANS, _REFERENCE_BEAMS, _REFERENCE_SEED = 100, 4, 1000, 0


def _reference_scan(r: np.ndarray, phi: np.ndarray) -> float:
    """One scan of the fixed workload: the mix of a tick (array programs over a scan's 1000 beams, then
    a Python loop over a few tens of small arrays), on ranges ``r`` (N,) and angles ``phi`` (N,).

    Frozen: it is the yardstick the controller's time is divided by, so it must never change with the
    controller's code (an earlier yardstick, the perception of 100 scans, shrank with every optimisation
    of perception); do not optimise it, or every multiple measured before stops comparing.
    """
    valid = (r > 0.2) & (r < 9.9)
    x, y = np.where(valid, r * np.cos(phi), np.nan), np.where(valid, r * np.sin(phi), np.nan)
    idx = valid.nonzero()[0]
    last = np.maximum.accumulate(np.where(valid, np.arange(len(r)), -1))
    jump = np.abs(np.diff(r)) > 0.15 + 0.05 * np.minimum(r[1:], r[:-1])
    runs = np.concatenate([[0], np.cumsum(jump)])
    moments = np.cumsum(np.column_stack([valid, np.nan_to_num(x), np.nan_to_num(y)]), axis=0)
    order = np.argsort(np.hypot(x[idx], y[idx]), kind="stable")
    total = float(moments[-1, 1] + runs[-1] + last[-1] + order[0])
    for k in range(0, len(idx) - 40, 40):               # a few tens of small pieces, as a split or a tracker
        seg = idx[k:k + 40]
        d = np.abs(x[seg] * y[seg[-1]] - y[seg] * x[seg[-1]])
        total += float(np.arctan2(d.max(), d.sum() + 1.0))
    return total


def reference_ms() -> float:
    """The machine's speed now: the median thread-CPU time [ms] of one piece of a fixed workload
    (:func:`_reference_scan` on ``_REFERENCE_SCANS`` fixed random scans, ``_REFERENCE_PIECES`` pieces), independent of the
    controller's code."""
    rng = np.random.default_rng(_REFERENCE_SEED)
    phi = np.linspace(-2.0, 2.0, _REFERENCE_BEAMS)
    pieces = [[rng.uniform(0.0, 10.0, _REFERENCE_BEAMS) for _ in range(_REFERENCE_SCANS)]
              for _ in range(_REFERENCE_PIECES)]
    times = []
    for piece in pieces:
        c0 = time.thread_time()
        for r in piece:
            _reference_scan(r, phi)
        times.append(1e3 * (time.thread_time() - c0))
    return float(np.median(times))


def perception_ms(n_scans: int = 100) -> float:
    """The median thread-CPU time [ms] of :func:`extract_features` over the same ``n_scans`` scans of generated
    escape rooms (:func:`pico_cli.perception_bench.sample_scans`, seed 0): the reference of the benchmark
    until 2026-12-22, kept as a figure of its own (perception's speed against the reference)."""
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
                     strategy: str = "default", save_to: Path | None = None,
                     recording: Path | None = None) -> dict:
    """Record one run (or load ``recording``), replay it ``rounds`` times; the figures of every round.
    ``save_to``: keep the recording there for a later ``recording=``."""
    from pico_cli.run import resolve_world

    configs = load_configs(config)
    if recording is not None:
        ticks, meta = load_recording(recording)
        task, strategy, hint = meta["task"], meta["strategy"], meta["hint"]
        world_name, seed, run = meta["world"], meta["seed"], meta["run"]
    else:
        world = resolve_world(task, world_path, configs.sim.limits)
        ticks, report = record(task, world, seed, configs, strategy)
        hint, world_name = (world.hint if task == "hospital" else None), world.name
        run = {"outcome": report["outcome"], "sim_time_s": report["sim_time_s"], "tick_cpu_ms": report["tick_cpu_ms"]}
        if save_to is not None:
            save_recording(save_to, ticks, {"task": task, "world": world_name, "seed": seed, "strategy": strategy,
                                            "hint": hint, "run": run})
    ref_before = reference_ms()
    perception = perception_ms()
    rounds_out = []
    for _ in range(rounds):
        r = replay(ticks, task, configs, hint, strategy)
        n = len(r.cpu_ms)
        rounds_out.append({"cpu_ms": {**percentiles(r.cpu_ms), "p90": round(float(np.percentile(r.cpu_ms, 90)), 3),
                                      "mean": round(float(np.mean(r.cpu_ms)), 3)},
                           "wall_ms": percentiles(r.wall_ms),
                           "stage_cpu_ms_per_tick": {k: round(v / n, 3) for k, v in r.stage_cpu_ms.items()},
                           "first_difference": r.first_difference})
    ref = 0.5 * (ref_before + reference_ms())
    for r in rounds_out:
        r["p99_in_references"] = round(r["cpu_ms"]["p99"] / ref, 2)
    return {"task": task, "world": world_name, "seed": seed, "strategy": strategy, "ticks": len(ticks),
            "reference_ms": round(ref, 3), "perception_ms": round(perception, 3),
            "perception_in_references": round(perception / ref, 2), "recording": str(recording) if recording is not None else None,
            "run": run, "rounds": rounds_out}


def print_bench(b: dict, stream=None) -> None:
    stream = stream if stream is not None else sys.stdout
    run = b["run"]
    source = f"loaded from {b['recording']}, recorded" if b.get("recording") else "recorded"
    print(f"controller, {b['task']} in {b['world']} (seed {b['seed']}, strategy {b['strategy']}): {b['ticks']} ticks "
          f"{source} in a run that {run['outcome']} after {run['sim_time_s']:.1f} s simulated "
          f"(tick CPU p50 {run['tick_cpu_ms']['p50']:.2f} ms, p99 {run['tick_cpu_ms']['p99']:.2f} ms in the run)",
          file=stream)
    print(f"machine reference (a fixed workload, median piece, before and after the replays): "
          f"{b['reference_ms']:.3f} ms; perception of 100 fixed scans, median: {b['perception_ms']:.3f} ms "
          f"= {b['perception_in_references']:.2f} references", file=stream)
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
                         (args.strategy or ["default"])[0], save_to=args.save_recording, recording=args.recording)
    print_bench(b)
    return 0 if all(r["first_difference"] is None for r in b["rounds"]) else 1
