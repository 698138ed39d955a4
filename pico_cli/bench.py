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

``--out DIR`` keeps every run's report.json and run.png under DIR (brought
back from the workers, :class:`pico_cli.sweep.RunFiles`) with the sweep's
summary.json; ``--report DIR`` writes a page to look at
(:mod:`pico_cli.sweep_report`): the table, the distributions of times and
time ratios, the outcomes per fault class, and the pictures of every failed
run and of the slowest ones. Both are checked before any work is submitted.
"""
from __future__ import annotations

import json
import math
import sys
import time
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pico_bt.common.errors import UserError
from pico_cli.configs import Configs, load_configs
from pico_cli.sweep import (FILES_KEY, RunFiles, check_outputs, landing, pooled_ticks, run_sweep, scratch_folder,
                            workers_of)
from pico_cli.sweep_report import (Page, ReportConfig, ShownRun, Table, box_figure, histogram_figure,
                                   outcome_figure, slowest, write_report)

OUTCOMES = ("finished", "bumped", "stalled", "timeout", "error")

#: the columns of the sweep's table (summary key, head), printed and on the report page
TABLE_COLUMNS = (("runs", "runs"), *((k, k) for k in OUTCOMES), ("median_time_s", "median s"),
                 ("worst_time_s", "worst s"), ("median_time_ratio", "median ratio"), ("tick_p50_ms", "tick p50 ms"),
                 ("tick_p99_ms", "tick p99 ms"), ("tick_cpu_p50_ms", "cpu p50 ms"), ("tick_cpu_p99_ms", "cpu p99 ms"))

#: the columns of the fault campaign's table (summary key, head)
FAULT_COLUMNS = (("runs", "runs"), ("finished", "finished"), ("bumps_total", "bumps"), ("bumped", "bumped"),
                 ("stalled", "stalled"), ("timeout", "timeout"), ("error", "error"),
                 ("median_time_ratio", "median ratio"), ("worst_time_ratio", "worst ratio"),
                 ("median_time_s", "median s"))


@dataclass(frozen=True)
class Job:
    """One task of a sweep: a strategy in the room generated from ``seed``."""

    strategy: str
    seed: int
    files: str | None = None    # where this run's report and picture go, relative to the sweep's output
    #                             folder on the machine running the sweep (None: the run writes no file)
    fault: str = ""             # fault campaign: the class this run is in ("" outside a campaign)


def run_folder(job: Job) -> str:
    """The folder of a job's files under the sweep's output: ``[CLASS/]STRATEGY-seedNNNN``."""
    name = f"{job.strategy}-seed{job.seed:04d}"
    return f"{job.fault}/{name}" if job.fault else name


def run_one(job: Job, configs: Configs) -> dict:
    """One generated escape room, one strategy; returns the report plus the raw tick times (``_tick_ms``)
    and, when the job keeps files, the run's files (:class:`RunFiles`, written in a scratch folder here)."""
    from pico_cli.run import RunRequest, run_task
    from sim.generate import generate_escape_room
    from sim.lowerbound import escape_lower_bound

    world = generate_escape_room(job.seed)
    with scratch_folder() if job.files else nullcontext(None) as scratch:
        out = scratch / "run" if scratch is not None else None
        req = RunRequest(task="escape-room", configs=configs, world=world, seed=job.seed,
                         strategy=job.strategy, out_dir=out, pictures=out is not None)
        report = run_task(req, keep_ticks=True)
        report["lower_bound_s"] = escape_lower_bound(world, configs.sim.footprint.radius_m,
                                                     configs.sim.base.max_v_m_s)
        if out is not None:
            report[FILES_KEY] = RunFiles.gather(job.files, out)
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


def time_ratio(report: dict) -> float | None:
    """A finished run's time over its room's lower bound; None for a run not finished or without a bound."""
    bound = report.get("lower_bound_s")
    if report["outcome"] != "finished" or bound is None or not math.isfinite(bound) or bound <= 0:
        return None
    return report["sim_time_s"] / bound


def summarise(reports: list[dict]) -> dict:
    """Outcome counts, times, time ratios and pooled tick percentiles of one strategy's runs."""
    counts = {k: sum(r["outcome"] == k for r in reports) for k in OUTCOMES}
    fin = [r for r in reports if r["outcome"] == "finished"]
    times = np.array([r["sim_time_s"] for r in fin])
    ratios = np.array([x for x in map(time_ratio, fin) if x is not None])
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
    cols = [k for k, _ in TABLE_COLUMNS]
    heads = [h for _, h in TABLE_COLUMNS]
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


def _jobs(strategies: list[str], seeds: range, keep_files: bool, classes: list | None = None) -> list[Job]:
    """The sweep's jobs; a campaign's world by world, every class of a world together (a campaign cut short
    has all classes on the same worlds)."""
    work = ([Job(s, seed, fault=c.name) for seed in seeds for c in classes for s in strategies] if classes
            else [Job(s, seed) for s in strategies for seed in seeds])
    if keep_files:
        work = [Job(j.strategy, j.seed, run_folder(j), j.fault) for j in work]
    return work


def bench_escape_room(seeds: range, strategies: list[str], jobs: int, config: str | None,
                      out: Path | None, scheduler: str | None = None, report: Path | None = None,
                      report_config: ReportConfig = ReportConfig()) -> dict[str, dict]:
    """Run every (strategy, seed) on Dask (``jobs`` local workers, or the cluster at ``scheduler``);
    the per-strategy summaries. The runs' files land under ``out``; ``report`` gets the page."""
    import trees
    for s in strategies:
        trees.strategy_module("escape-room", s)  # a bad name is a usage error, before any work
    configs = load_configs(config)
    work = _jobs(strategies, seeds, out is not None or report is not None)
    check_outputs(out, report, [j.files for j in work])
    reports: dict[str, list[dict]] = {s: [] for s in strategies}
    t0 = time.perf_counter()
    with landing(out, report) as land:
        for rep in run_sweep(run_one, configs, work, jobs, scheduler, land_in=land):
            reports[rep["strategy"]].append(rep)
        for s in strategies:
            reports[s].sort(key=lambda r: r["seed"])
        summaries = {s: summarise(reports[s]) for s in strategies}
        summary = {"seeds": [seeds.start, seeds.stop], "wall_time_s": round(time.perf_counter() - t0, 1),
                   "workers": workers_of(jobs, scheduler), "strategies": summaries}
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
            (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        if report is not None:
            write_report(escape_page(summary, reports, land, report_config), report, report_config)
    return summaries


def bench_faults(seeds: range, strategies: list[str], jobs: int, config: str | None, out: Path | None,
                 scheduler: str | None = None, report: Path | None = None,
                 report_config: ReportConfig = ReportConfig()) -> tuple[list, dict[tuple[str, str], dict]]:
    """The fault campaign on Dask: every (class, strategy, seed); the classes and the summary of each
    (class, strategy). The runs' files land under ``out/CLASS``; ``report`` gets the page."""
    import trees
    from pico_cli.faults import configs_for, load_fault_classes
    for s in strategies:
        trees.strategy_module("escape-room", s)
    base = load_configs(config)
    classes = load_fault_classes()
    configs = {c.name: configs_for(base, c) for c in classes}
    work = _jobs(strategies, seeds, out is not None or report is not None, classes)
    check_outputs(out, report, [j.files for j in work])
    reports: dict[tuple[str, str], list[dict]] = {(c.name, s): [] for c in classes for s in strategies}
    t0 = time.perf_counter()
    with landing(out, report) as land:
        for rep in run_sweep(run_fault_one, configs, work, jobs, scheduler, land_in=land):
            reports[(rep["fault"], rep["strategy"])].append(rep)
        for v in reports.values():
            v.sort(key=lambda r: r["seed"])
        summaries = {k: summarise(v) for k, v in reports.items()}
        summary = {"seeds": [seeds.start, seeds.stop], "wall_time_s": round(time.perf_counter() - t0, 1),
                   "workers": workers_of(jobs, scheduler),
                   "classes": [{"name": c.name, "what": c.what, "sim": c.sim,
                                "strategies": {s: summaries[(c.name, s)] for s in strategies}} for c in classes]}
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
            (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        if report is not None:
            write_report(fault_page(summary, classes, reports, land, report_config), report, report_config)
    return classes, summaries


def _shown(group: str, r: dict, why: str, land: Path | None) -> ShownRun:
    folder = land / r["folder"] if land is not None and r.get("folder") else None
    return ShownRun(group, f"seed {r['seed']}", r["outcome"], r["sim_time_s"], why, folder, r.get("folder", ""))


def _runs_to_show(groups: dict[str, list[dict]], strategy_of: dict[str, str], land: Path | None,
                  n_slowest: int) -> list[ShownRun]:
    """Every run not finished, by group; then each strategy's ``n_slowest`` finished runs over its groups."""
    shown = [_shown(g, r, "failed", land) for g, recs in groups.items() for r in recs if r["outcome"] != "finished"]
    for s in dict.fromkeys(strategy_of.values()):
        fin = [(g, r) for g, recs in groups.items() if strategy_of[g] == s for r in recs
               if r["outcome"] == "finished"]
        group_of = {id(r): g for g, r in fin}
        shown += [_shown(group_of[id(r)], r, "slowest", land) for r in slowest([r for _, r in fin], n_slowest)]
    return shown


def _about(summary: dict, runs: int, what: str) -> list[str]:
    return [f"{runs} runs: {what}, generated seeds {summary['seeds'][0]}:{summary['seeds'][1]} (sensor noise "
            f"and odometry drift on); workers: {summary['workers']}; {summary['wall_time_s']} s wall time.",
            "Times are simulated seconds to the finish; a time ratio is a finished run's time over its room's "
            "lower bound (the shortest collision-free path for the footprint at full speed)."]


def escape_page(summary: dict, reports: dict[str, list[dict]], land: Path | None, cfg: ReportConfig) -> Page:
    """The report page of an escape-room sweep: the strategies' table, times and time ratios, the runs to see."""
    summaries = summary["strategies"]
    fin = {s: [r for r in recs if r["outcome"] == "finished"] for s, recs in reports.items()}
    figures = [("times", "Time to the finish of the finished runs",
                histogram_figure({s: [r["sim_time_s"] for r in v] for s, v in fin.items()}, "simulated time [s]",
                                 cfg)),
               ("time-ratios", "Time ratio (time / lower bound) of the finished runs",
                histogram_figure({s: [x for x in map(time_ratio, v) if x is not None] for s, v in fin.items()},
                                 "time / lower bound", cfg))]
    return Page(
        title=f"pico bench escape-room, seeds {summary['seeds'][0]}:{summary['seeds'][1]}",
        about=_about(summary, sum(s["runs"] for s in summaries.values()), f"strategies {', '.join(summaries)}"),
        tables=[Table("Per strategy", ["strategy", *(h for _, h in TABLE_COLUMNS)],
                      [[s, *(row[k] for k, _ in TABLE_COLUMNS)] for s, row in summaries.items()])],
        figures=[(stem, title, fig) for stem, title, fig in figures if fig is not None],
        runs=_runs_to_show({f"strategy {s}": v for s, v in reports.items()}, {f"strategy {s}": s for s in reports},
                           land, cfg.slowest_runs),
        summary=summary)


def fault_page(summary: dict, classes: list, reports: dict[tuple[str, str], list[dict]], land: Path | None,
               cfg: ReportConfig) -> Page:
    """The report page of an escape-room fault campaign: per class the table row, the outcomes, the times
    and time ratios; the runs to see."""
    strategies = list(dict.fromkeys(s for _c, s in reports))

    def name(c: str, s: str) -> str:
        return c if len(strategies) == 1 else f"{c} ({s})"
    groups = {name(c.name, s): reports[(c.name, s)] for c in classes for s in strategies}
    strategy_of = {name(c.name, s): s for c in classes for s in strategies}
    fin = {g: [r for r in recs if r["outcome"] == "finished"] for g, recs in groups.items()}
    counts = {g: {k: sum(r["outcome"] == k for r in recs) for k in OUTCOMES} for g, recs in groups.items()}
    figures = [("outcomes", "Outcomes per fault class", outcome_figure(counts, OUTCOMES, cfg)),
               ("times", "Time to the finish per fault class (finished runs)",
                box_figure({g: [r["sim_time_s"] for r in v] for g, v in fin.items()}, "simulated time [s]", cfg)),
               ("time-ratios", "Time ratio per fault class (finished runs)",
                box_figure({g: [x for x in map(time_ratio, v) if x is not None] for g, v in fin.items()},
                           "time / lower bound", cfg))]
    rows = [[name(c["name"], s), *(row[k] for k, _ in FAULT_COLUMNS)]
            for c in summary["classes"] for s, row in c["strategies"].items()]
    return Page(
        title=f"pico bench escape-room --faults, seeds {summary['seeds'][0]}:{summary['seeds'][1]}",
        about=_about(summary, sum(len(v) for v in reports.values()),
                     f"{len(classes)} fault classes, strategies {', '.join(strategies)}"),
        tables=[Table("Per fault class", ["class", *(h for _, h in FAULT_COLUMNS)], rows)],
        figures=[(stem, title, fig) for stem, title, fig in figures if fig is not None],
        runs=_runs_to_show(groups, strategy_of, land, cfg.slowest_runs),
        notes=[f"{c.name}: {c.what}" for c in classes],
        summary=summary)


def print_fault_table(classes: list, summaries: dict[tuple[str, str], dict], seeds: range, stream=None) -> None:
    """One row per (class, strategy): runs, finished, bumps, other outcomes, time ratios; then each class's
    fault in words and the seeds not finished."""
    stream = stream if stream is not None else sys.stdout
    cols = [k for k, _ in FAULT_COLUMNS]
    heads = [h for _, h in FAULT_COLUMNS]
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
    if args.report is not None and args.what not in ("escape-room", "hospital"):
        raise UserError(f"pico bench {args.what}: --report is an option of the escape-room and hospital sweeps")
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
        code = bench_hospital.main(args)
        report_written(args)
        return code
    if args.what == "controller":
        from pico_cli import bench_controller
        return bench_controller.main(args)
    t0 = time.perf_counter()
    if getattr(args, "faults", False):
        classes, summaries = bench_faults(args.seeds, args.strategy or ["default"], args.jobs, args.config,
                                          args.out, args.scheduler, args.report)
        print_fault_table(classes, summaries, args.seeds)
        print(f"{sum(s['runs'] for s in summaries.values())} runs in {time.perf_counter() - t0:.0f} s wall time")
        report_written(args)
        return 0
    strategies = args.strategy or ["default", "seed"]
    summaries = bench_escape_room(args.seeds, strategies, args.jobs, args.config, args.out, args.scheduler,
                                  args.report)
    print_table(summaries, args.seeds)
    print(f"{sum(s['runs'] for s in summaries.values())} runs in {time.perf_counter() - t0:.0f} s wall time")
    report_written(args)
    return 0


def report_written(args) -> None:
    """Say where the sweep's files are, when it kept any."""
    if args.out is not None:
        print(f"runs and summary: {args.out}")
    if args.report is not None:
        print(f"report: {args.report / 'index.html'}")
