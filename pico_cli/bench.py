"""``pico bench``: sweeps of generated worlds on Dask (:mod:`pico_cli.sweep`), and speed benchmarks.

``pico bench escape-room --seeds 0:100`` runs every strategy asked for on the
same generated rooms (sensor noise and odometry drift on, as by default) and
prints, per strategy, the outcomes, the times, the median ratio of the time
taken to the lower bound (the shortest collision-free path for the footprint
at 0.5 m/s, :mod:`sim.lowerbound`) and the controller's tick time.

Each task of the sweep is one :class:`Job` (a strategy and a seed, a few
bytes); the validated configurations go to every worker once; the room is
generated on the worker from its seed.

``pico bench escape-room --faults`` is the fault campaign: every class of
``sim/presets/fault_classes.toml`` (:mod:`pico_cli.faults`) on the same rooms
and seeds, the default strategy unless ``--strategy`` says otherwise; per
class the outcomes, the bumps and the median time ratio.
"""
from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pico_bt.errors import UserError
from pico_cli.configs import Configs, load_configs
from pico_cli.sweep import pooled_ticks, run_sweep, workers_of

OUTCOMES = ("finished", "bumped", "stalled", "timeout", "error")


@dataclass(frozen=True)
class Job:
    """One task of a sweep: a strategy in the room generated from ``seed``."""

    strategy: str
    seed: int
    out: str | None = None      # folder for this run's report and picture, on the worker's disk
    fault: str = ""             # fault campaign: the class this run is in ("" outside a campaign)


def run_one(job: Job, configs: Configs) -> dict:
    """One generated escape room, one strategy; returns the report plus the raw tick times (``_tick_ms``)."""
    from pico_cli.run import RunRequest, run_task
    from sim.generate import generate_escape_room
    from sim.lowerbound import escape_lower_bound

    world = generate_escape_room(job.seed)
    out = Path(job.out) / f"{job.strategy}-seed{job.seed:04d}" if job.out else None
    req = RunRequest(task="escape-room", configs=configs, world=world, seed=job.seed,
                     strategy=job.strategy, out_dir=out, pictures=out is not None)
    report = run_task(req, keep_ticks=True)
    report["lower_bound_s"] = escape_lower_bound(world, configs.sim.footprint.radius_m,
                                                 configs.sim.base.max_v_m_s)
    return report


def run_fault_one(job: Job, configs_by_fault: dict[str, Configs]) -> dict:
    """One run of the fault campaign: :func:`run_one` with the configurations of the job's fault class."""
    report = run_one(job, configs_by_fault[job.fault])
    report["fault"] = job.fault
    return report


def _median(reports: list[dict], key: str) -> float | None:
    """Median of ``key`` over the reports that have it (None if none do)."""
    v = [r[key] for r in reports if key in r]
    return round(float(np.median(v)), 3) if v else None


def summarise(reports: list[dict]) -> dict:
    """Outcome counts, times, time ratios and pooled tick percentiles of one strategy's runs."""
    counts = {k: sum(r["outcome"] == k for r in reports) for k in OUTCOMES}
    fin = [r for r in reports if r["outcome"] == "finished"]
    times = np.array([r["sim_time_s"] for r in fin])
    ratios = np.array([r["sim_time_s"] / r["lower_bound_s"] for r in fin
                       if np.isfinite(r["lower_bound_s"]) and r["lower_bound_s"] > 0])
    return {
        "runs": len(reports),
        **counts,
        "bumps_total": int(sum(r["bumps"] for r in reports)),
        "median_time_s": round(float(np.median(times)), 1) if len(times) else None,
        "worst_time_s": round(float(times.max()), 1) if len(times) else None,
        "median_time_ratio": round(float(np.median(ratios)), 2) if len(ratios) else None,
        "worst_time_ratio": round(float(ratios.max()), 2) if len(ratios) else None,
        "median_pose_error_m": _median(reports, "pose_error_m"),
        "median_odometry_error_m": _median(reports, "odometry_error_m"),
        **pooled_ticks(reports),
        "failed_seeds": sorted(r["seed"] for r in reports if r["outcome"] != "finished"),
    }


def print_table(summaries: dict[str, dict], seeds: range, stream=None) -> None:
    stream = stream if stream is not None else sys.stdout
    cols = ["runs", *OUTCOMES, "median_time_s", "worst_time_s", "median_time_ratio", "tick_p50_ms", "tick_p99_ms",
            "tick_cpu_p50_ms", "tick_cpu_p99_ms"]
    heads = ["runs", "finished", "bumped", "stalled", "timeout", "error", "median s", "worst s",
             "median ratio", "tick p50 ms", "tick p99 ms", "cpu p50 ms", "cpu p99 ms"]
    print(f"escape-room, generated seeds {seeds.start}:{seeds.stop}", file=stream)
    print(f"{'strategy':10s} " + " ".join(f"{h:>12s}" for h in heads), file=stream)
    for name, s in summaries.items():
        cells = ["-" if s[c] is None else str(s[c]) for c in cols]
        print(f"{name:10s} " + " ".join(f"{c:>12s}" for c in cells), file=stream)
    for name, s in summaries.items():
        if s["median_pose_error_m"] is not None:
            odo = s["median_odometry_error_m"]
            print(f"{name}: final pose error, median {s['median_pose_error_m']} m"
                  + (f" (raw odometry: {odo} m)" if odo is not None else ""), file=stream)
    for name, s in summaries.items():
        failed = s["failed_seeds"]
        if failed:
            shown = ", ".join(map(str, failed[:12])) + (f", ... ({len(failed)} in all)" if len(failed) > 12 else "")
            print(f"{name}: not finished on seeds {shown}", file=stream)


def bench_escape_room(seeds: range, strategies: list[str], jobs: int, config: str | None,
                      out: Path | None, scheduler: str | None = None) -> dict[str, dict]:
    """Run every (strategy, seed) on Dask (``jobs`` local workers, or the cluster at ``scheduler``);
    the per-strategy summaries."""
    import trees
    for s in strategies:
        trees.strategy_module("escape-room", s)  # a bad name is a usage error, before any work
    configs = load_configs(config)
    work = [Job(s, seed, str(out) if out else None) for s in strategies for seed in seeds]
    reports: dict[str, list[dict]] = {s: [] for s in strategies}
    t0 = time.perf_counter()
    for rep in run_sweep(run_one, configs, work, jobs, scheduler):
        reports[rep["strategy"]].append(rep)
    summaries = {s: summarise(sorted(reports[s], key=lambda r: r["seed"])) for s in strategies}
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "summary.json").write_text(json.dumps(
            {"seeds": [seeds.start, seeds.stop], "wall_time_s": round(time.perf_counter() - t0, 1),
             "workers": workers_of(jobs, scheduler), "strategies": summaries}, indent=2) + "\n")
    return summaries


def bench_faults(seeds: range, strategies: list[str], jobs: int, config: str | None, out: Path | None,
                 scheduler: str | None = None) -> tuple[list, dict[tuple[str, str], dict]]:
    """The fault campaign on Dask: every (class, strategy, seed); the classes and the summary of each
    (class, strategy)."""
    import trees
    from pico_cli.faults import configs_for, load_fault_classes
    for s in strategies:
        trees.strategy_module("escape-room", s)
    base = load_configs(config)
    classes = load_fault_classes()
    configs = {c.name: configs_for(base, c) for c in classes}
    # world by world, every class of a world together: a campaign cut short has all classes on the same worlds
    work = [Job(s, seed, str(out / c.name) if out else None, c.name)
            for seed in seeds for c in classes for s in strategies]
    reports: dict[tuple[str, str], list[dict]] = {(c.name, s): [] for c in classes for s in strategies}
    t0 = time.perf_counter()
    for rep in run_sweep(run_fault_one, configs, work, jobs, scheduler):
        reports[(rep["fault"], rep["strategy"])].append(rep)
    summaries = {k: summarise(sorted(v, key=lambda r: r["seed"])) for k, v in reports.items()}
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "summary.json").write_text(json.dumps(
            {"seeds": [seeds.start, seeds.stop], "wall_time_s": round(time.perf_counter() - t0, 1),
             "workers": workers_of(jobs, scheduler),
             "classes": [{"name": c.name, "what": c.what, "sim": c.sim,
                          "strategies": {s: summaries[(c.name, s)] for s in strategies}} for c in classes]},
            indent=2) + "\n")
    return classes, summaries


def print_fault_table(classes: list, summaries: dict[tuple[str, str], dict], seeds: range, stream=None) -> None:
    """One row per (class, strategy): runs, finished, bumps, other outcomes, time ratios; then each class's
    fault in words and the seeds not finished."""
    stream = stream if stream is not None else sys.stdout
    cols = ["runs", "finished", "bumps_total", "bumped", "stalled", "timeout", "error",
            "median_time_ratio", "worst_time_ratio", "median_time_s"]
    heads = ["runs", "finished", "bumps", "bumped", "stalled", "timeout", "error", "median ratio", "worst ratio",
             "median s"]
    width = max(len(f"{c} ({s})") for c, s in summaries)
    print(f"escape-room fault campaign, generated seeds {seeds.start}:{seeds.stop}", file=stream)
    print(f"{'class':{width}s} " + " ".join(f"{h:>12s}" for h in heads), file=stream)
    strategies = sorted({s for _c, s in summaries})
    for c in classes:
        for s in strategies:
            row = summaries[(c.name, s)]
            name = c.name if len(strategies) == 1 else f"{c.name} ({s})"
            cells = ["-" if row[k] is None else str(row[k]) for k in cols]
            print(f"{name:{width}s} " + " ".join(f"{x:>12s}" for x in cells), file=stream)
    print("classes:", file=stream)
    for c in classes:
        print(f"  {c.name}: {c.what}", file=stream)
    for (name, s), row in summaries.items():
        failed = row["failed_seeds"]
        if failed:
            shown = ", ".join(map(str, failed[:12])) + (f", ... ({len(failed)} in all)" if len(failed) > 12 else "")
            print(f"{name} ({s}): not finished on seeds {shown}", file=stream)


def main(args) -> int:
    if getattr(args, "furnished", False) and args.what != "hospital":
        raise UserError("pico bench: --furnished is for the hospital")
    if args.what == "sim":
        from sim import bench as sim_bench
        sim_bench.main()
        return 0
    if args.what == "perception":
        from pico_cli import perception_bench
        perception_bench.main()
        return 0
    if args.what == "hospital":
        from pico_cli import bench_hospital
        return bench_hospital.main(args)
    if args.what == "controller":
        from pico_cli import bench_controller
        return bench_controller.main(args)
    t0 = time.perf_counter()
    if getattr(args, "faults", False):
        classes, summaries = bench_faults(args.seeds, args.strategy or ["default"], args.jobs, args.config,
                                          args.out, args.scheduler)
        print_fault_table(classes, summaries, args.seeds)
        print(f"{sum(s['runs'] for s in summaries.values())} runs in {time.perf_counter() - t0:.0f} s wall time")
        return 0
    strategies = args.strategy or ["default", "seed"]
    summaries = bench_escape_room(args.seeds, strategies, args.jobs, args.config, args.out, args.scheduler)
    print_table(summaries, args.seeds)
    print(f"{sum(s['runs'] for s in summaries.values())} runs in {time.perf_counter() - t0:.0f} s wall time")
    return 0
