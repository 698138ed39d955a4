"""``pico bench hospital``: the whole hospital mission on generated hospitals (and the built-in one).

Per world, two runs:

1. the mission in one go: explore, map, park ("I am parked!", the map
   saved), then find the object;
2. a second program: the map the first run saved as its only memory,
   believing it stands at the saved parked pose and standing where the
   first run truly parked, the pose error at parking and all (``pico run
   hospital --map ... --start-parked --stand-at X,Y,A``, ``X,Y,A`` the first
   report's ``parked_pose``), finding the object alone.

Printed: explored every room and parked, bumps, stalls, timeouts, the time
to parked (median, worst), the map's precision and recall (medians), object
found and the time to it, the whole mission, its time as a ratio to the
world's lower bound (``lower_bound_s`` per world: the shortest tour of the
footprint into every room, to the parking wall and within reach of the
object at full speed, :func:`sim.lowerbound.hospital_lower_bound`; the
median over the missions done of ``sim_time_s / lower_bound_s``), the second
program, and the controller's tick time (pooled over the first runs). Sensor noise and
odometry drift are on, as by default. The worlds run on Dask
(:mod:`pico_cli.sweep`): one task per world, the configurations shipped once.

``pico bench hospital --faults`` is the fault campaign of the escape room
(:mod:`pico_cli.faults`) in hospitals: every class on the same worlds, the
mission only (no second program); per class the missions done, the runs
with a bump, the other outcomes and the median mission time, with its ratio
to the median of the class without faults.

``--out DIR`` keeps both runs' files of every world under ``DIR/seedNNNN``
(``mission/``, ``second/``: report.json, run.png, the saved map and its
picture), brought back from the workers; ``--report DIR`` writes a page to
look at (:mod:`pico_cli.sweep_report`).
"""
from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pico_bt.common.errors import UserError
from pico_cli.bench import OUTCOMES
from pico_cli.configs import Configs, load_configs
from pico_cli.sweep import (FILES_KEY, RunFiles, check_outputs, landing, pooled_ticks, run_sweep, scratch_folder,
                            workers_of)
from pico_cli.sweep_report import (Page, ReportConfig, ShownRun, Table, box_figure, histogram_figure,
                                   outcome_figure, slowest, write_report)

#: the seed number standing for the built-in hospital in job lists and tables
BUILTIN = -1


@dataclass(frozen=True)
class HospitalJob:
    """One task of the sweep: both runs in one world."""

    seed: int                 # generated world's seed, or BUILTIN
    files: str | None = None  # where both runs' files go, relative to the sweep's output folder on the machine
    #                           running the sweep (None: the runs keep no file)
    second: bool = True
    fault: str = ""           # fault campaign: the class this run is in ("" outside a campaign)
    furnished: bool = False   # the generated world in the furnished style (furniture, doors at corners)


def world_folder(seed: int, fault: str = "") -> str:
    """The folder of a world's runs under the sweep's output: ``[CLASS/]seedNNNN`` or ``[CLASS/]builtin``."""
    name = "builtin" if seed == BUILTIN else f"seed{seed:04d}"
    return f"{fault}/{name}" if fault else name


def _spoken_at(report: dict, phrase: str) -> float | None:
    for t, text in report.get("spoken_at", []):
        if text == phrase:
            return float(t)
    return None


def lower_bound_s(world, configs: Configs) -> float | None:
    """The world's hospital lower bound [s] for this robot (footprint radius, top speed, the scorer's reach);
    None when the world has none (no tour, or no object to reach)."""
    from pico_bt.common.errors import WorldError
    from sim.lowerbound import hospital_lower_bound
    sim = configs.sim
    try:
        bound = hospital_lower_bound(world, sim.footprint.radius_m, sim.base.max_v_m_s,
                                     sim.rules.object_found_distance_m)
    except WorldError:
        return None
    return round(bound, 3) if np.isfinite(bound) else None


def run_hospital_job(job: HospitalJob, configs: Configs) -> dict:
    """Both runs of one world; a compact record of what they achieved, and, when the job keeps files, both
    runs' files (:class:`RunFiles`: written in a scratch folder here, where the second run reads the map)."""
    from pico_cli.run import RunRequest, run_task
    from sim.builtin import builtin_world_path
    from sim.generate import generate_hospital
    from sim.world import Pose, load_world

    world = None if job.seed == BUILTIN else generate_hospital(job.seed, furnished=job.furnished)
    bound = lower_bound_s(world if world is not None else load_world(builtin_world_path("hospital")), configs)
    pictures = job.files is not None
    with scratch_folder() as root:
        first = run_task(RunRequest(task="hospital", configs=configs, world=world, seed=max(job.seed, 0),
                                    out_dir=root / "mission", pictures=pictures), keep_ticks=True)
        rec = {"seed": job.seed, "world": first["world"], "outcome": first["outcome"], "bumps": first["bumps"],
               "explored": first["explored"], "parked": first["parked"], "object_found": first["object_found"],
               "mission": first["outcome"] == "finished" and first["explored"] and first["parked"]
               and first["object_found"], "sim_time_s": first["sim_time_s"],
               "parked_s": _spoken_at(first, "I am parked!"), "found_s": _spoken_at(first, "I found the object!"),
               "map_precision": first.get("map_precision"), "map_recall": first.get("map_recall"),
               "rooms": len(first.get("rooms_visited", [])), "lower_bound_s": bound,
               "_tick_ms": first.pop("_tick_ms", []), "_tick_cpu_ms": first.pop("_tick_cpu_ms", [])}
        map_file = root / "mission" / "HospitalRoom.json"
        rec["second"] = None
        if job.second and first["parked"] and map_file.exists():     # a map saved without parking has no
            # parked pose for the second program to start from: the mission failed, nothing to search from
            try:
                second = run_task(RunRequest(task="hospital", configs=configs, world=world, seed=max(job.seed, 0),
                                             out_dir=root / "second", pictures=pictures,
                                             map_file=map_file, start_parked=True,
                                             stand_at=Pose(*first["parked_pose"])))
            except UserError as exc:     # the saved parked pose lies in a wall: the first run's map is off
                rec["second"] = {"outcome": f"not started: {exc}", "bumps": 0, "found": False, "found_s": None,
                                 "sim_time_s": None}
            else:
                rec["second"] = {"outcome": second["outcome"], "bumps": second["bumps"],
                                 "found": second["object_found"],
                                 "found_s": _spoken_at(second, "I found the object!"),
                                 "sim_time_s": second["sim_time_s"]}
        if job.files is not None:
            rec[FILES_KEY] = RunFiles.gather(job.files, root)
        return rec


def run_hospital_fault_job(job: HospitalJob, configs_by_fault: dict[str, Configs]) -> dict:
    """One world of the fault campaign: :func:`run_hospital_job` with the configurations of the job's class."""
    rec = run_hospital_job(job, configs_by_fault[job.fault])
    rec["fault"] = job.fault
    return rec


def _median(values: list) -> float | None:
    v = [x for x in values if x is not None]
    return round(float(np.median(v)), 3) if v else None


def summarise(records: list[dict]) -> dict:
    """Counts, medians and pooled tick percentiles over the records of :func:`run_hospital_job`."""
    seconds = [r["second"] for r in records if r["second"] is not None]
    explored_parked = [r for r in records if r["explored"] and r["parked"]]
    parked = [r["parked_s"] for r in records if r["parked_s"] is not None]
    return {
        "worlds": len(records),
        "explored_and_parked": len(explored_parked),
        "explored": sum(r["explored"] for r in records),
        "parked": sum(r["parked"] for r in records),
        "bumped_runs": sum(r["bumps"] > 0 for r in records),
        "stalled": sum(r["outcome"] == "stalled" for r in records),
        "timeout": sum(r["outcome"] == "timeout" for r in records),
        "error": sum(r["outcome"] == "error" for r in records),
        "median_parked_s": _median(parked),
        "worst_parked_s": round(max(parked), 1) if parked else None,
        "median_map_precision": _median([r["map_precision"] for r in records]),
        "median_map_recall": _median([r["map_recall"] for r in records]),
        "object_found": sum(r["object_found"] for r in records),
        "median_found_s": _median([r["found_s"] for r in records]),
        "mission_no_bumps": sum(r["mission"] and r["bumps"] == 0 for r in records),
        "median_mission_s": _median([r["sim_time_s"] for r in records if r["mission"]]),
        "median_lower_bound_s": _median([r.get("lower_bound_s") for r in records]),
        "median_ratio": _median([r["sim_time_s"] / r["lower_bound_s"] for r in records
                                 if r["mission"] and r.get("lower_bound_s")]),
        "second_runs": len(seconds),
        "second_found": sum(s["found"] for s in seconds),
        "second_bumped": sum(s["bumps"] > 0 for s in seconds),
        "median_second_found_s": _median([s["found_s"] for s in seconds]),
        **pooled_ticks(records),
        "not_explored_parked": [r["seed"] for r in records if not (r["explored"] and r["parked"])],
        "mission_failed": [r["seed"] for r in records if not (r["mission"] and r["bumps"] == 0)],
        "second_failed": [r["seed"] for r in records if r["second"] is not None and not r["second"]["found"]],
    }


def _seeds_text(seeds: list[int]) -> str:
    shown = ["built-in" if s == BUILTIN else str(s) for s in seeds[:15]]
    return ", ".join(shown) + (f", ... ({len(seeds)} in all)" if len(seeds) > 15 else "")


def summary_rows(s: dict) -> list[tuple[str, object]]:
    """The summary's lines (what, value), printed and on the report page."""
    n = s["worlds"]
    return [
        ("explored every room and parked", f"{s['explored_and_parked']}/{n}"),
        ("runs with a bump", s["bumped_runs"]), ("stalled", s["stalled"]), ("timeout", s["timeout"]),
        ("controller errors", s["error"]),
        ("time to parked, median / worst [s]", f"{s['median_parked_s']} / {s['worst_parked_s']}"),
        ("map precision / recall, median", f"{s['median_map_precision']} / {s['median_map_recall']}"),
        ("object found (same run)", f"{s['object_found']}/{n}"),
        ("time to found, median [s]", s["median_found_s"]),
        ("whole mission, no bump", f"{s['mission_no_bumps']}/{n}"),
        ("whole mission time, median [s]", s["median_mission_s"]),
        ("lower bound, median [s]", s["median_lower_bound_s"]),
        ("whole mission / lower bound, median ratio", s["median_ratio"]),
        ("second program (--map, parked start): found", f"{s['second_found']}/{s['second_runs']}"),
        ("second program: time to found, median [s]", s["median_second_found_s"]),
        ("tick p50 / p99 [ms], wall clock", f"{s['tick_p50_ms']} / {s['tick_p99_ms']}"),
        ("tick p50 / p99 [ms], thread CPU", f"{s['tick_cpu_p50_ms']} / {s['tick_cpu_p99_ms']}"),
    ]


#: the seed lists of a summary, in words
FAILED_LISTS = (("not_explored_parked", "not explored and parked"), ("mission_failed", "mission not done"),
                ("second_failed", "second program did not find it"))


def print_summary(s: dict, label: str, stream=None) -> None:
    stream = stream if stream is not None else sys.stdout
    print(f"hospital, {label}: {s['worlds']} worlds", file=stream)
    rows = summary_rows(s)
    width = max(len(k) for k, _ in rows)
    for k, v in rows:
        print(f"  {k:{width}s}  {v}", file=stream)
    for key, what in FAILED_LISTS:
        if s[key]:
            print(f"  {what}: {_seeds_text(s[key])}", file=stream)


def bench_hospital(seeds: range, jobs: int, config: str | None, out: Path | None, builtin: bool = True,
                   second: bool = True, scheduler: str | None = None, report: Path | None = None,
                   report_config: ReportConfig = ReportConfig(), furnished: bool = False) -> dict:
    """Run every world on Dask (``jobs`` local workers, or the cluster at ``scheduler``); the summary.
    The runs' files land under ``out``; ``report`` gets the page. ``furnished``: the generated worlds in the
    furnished style (the built-in one stays as it is)."""
    configs = load_configs(config)
    ids = ([BUILTIN] if builtin else []) + list(seeds)
    keep = out is not None or report is not None
    work = [HospitalJob(s, world_folder(s) if keep else None, second, furnished=furnished) for s in ids]
    check_outputs(out, report, [j.files for j in work])
    t0 = time.perf_counter()
    with landing(out, report) as land:
        records = sorted(run_sweep(run_hospital_job, configs, work, jobs, scheduler, land_in=land),
                         key=lambda r: r["seed"])
        summary = summarise(records)
        whole = {"seeds": [seeds.start, seeds.stop], "builtin": builtin, "furnished": furnished,
                 "workers": workers_of(jobs, scheduler), "wall_time_s": round(time.perf_counter() - t0, 1),
                 "summary": summary, "worlds": records}
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
            (out / "summary.json").write_text(json.dumps(whole, indent=2) + "\n")
        if report is not None:
            write_report(hospital_page(whole, land, report_config), report, report_config)
    return summary


def bench_hospital_faults(seeds: range, jobs: int, config: str | None, out: Path | None, builtin: bool = True,
                          scheduler: str | None = None, report: Path | None = None,
                          report_config: ReportConfig = ReportConfig(),
                          furnished: bool = False) -> tuple[list, dict[str, dict]]:
    """The fault campaign in hospitals on Dask (the mission only); the classes and each class's summary.
    The runs' files land under ``out/CLASS``; ``report`` gets the page."""
    from pico_cli.faults import configs_for, load_fault_classes
    base = load_configs(config)
    classes = load_fault_classes()
    configs = {c.name: configs_for(base, c) for c in classes}
    ids = ([BUILTIN] if builtin else []) + list(seeds)
    keep = out is not None or report is not None
    # world by world, every class of a world together: a campaign cut short has all classes on the same worlds
    work = [HospitalJob(s, world_folder(s, c.name) if keep else None, False, c.name, furnished)
            for s in ids for c in classes]
    check_outputs(out, report, [j.files for j in work])
    records: dict[str, list[dict]] = {c.name: [] for c in classes}
    t0 = time.perf_counter()
    with landing(out, report) as land:
        for rec in run_sweep(run_hospital_fault_job, configs, work, jobs, scheduler, land_in=land):
            records[rec["fault"]].append(rec)
        for recs in records.values():
            recs.sort(key=lambda r: r["seed"])
        summaries = {name: summarise(recs) for name, recs in records.items()}
        whole = {"seeds": [seeds.start, seeds.stop], "builtin": builtin, "workers": workers_of(jobs, scheduler),
                 "wall_time_s": round(time.perf_counter() - t0, 1),
                 "classes": [{"name": c.name, "what": c.what, "sim": c.sim, "summary": summaries[c.name]}
                             for c in classes]}
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
            (out / "summary.json").write_text(json.dumps(whole, indent=2) + "\n")
        if report is not None:
            write_report(hospital_fault_page(whole, classes, records, land, report_config), report, report_config)
    return classes, summaries


def _world_label(seed: int) -> str:
    return "built-in" if seed == BUILTIN else f"seed {seed}"


def _mission_failed(rec: dict) -> bool:
    return not (rec["mission"] and rec["bumps"] == 0)


def _folder(land: Path | None, rec: dict, run: str) -> Path | None:
    return land / rec["folder"] / run if land is not None and rec.get("folder") else None


def _shown(group: str, r: dict, run: str, why: str, land: Path | None) -> ShownRun:
    """The page's entry for one of a world's runs (``run``: mission or second)."""
    if run == "mission":
        outcome, time_s = r["outcome"], r["sim_time_s"]
    else:
        outcome, time_s = r["second"]["outcome"], r["second"].get("sim_time_s")
    return ShownRun(group, _world_label(r["seed"]), outcome, time_s, why, _folder(land, r, run),
                    f"{r['folder']}/{run}" if r.get("folder") else "")


def _runs_to_show(groups: dict[str, list[dict]], land: Path | None, n_slowest: int) -> list[ShownRun]:
    """Every mission not done (or done with a bump) and every second program that did not find the object,
    by group; then the ``n_slowest`` missions done over all groups."""
    shown = []
    for group, recs in groups.items():
        shown += [_shown(group, r, "mission", "mission failed", land) for r in recs if _mission_failed(r)]
        shown += [_shown(group, r, "second", "second program did not find it", land)
                  for r in recs if r["second"] is not None and not r["second"]["found"]]
    done = [(g, r) for g, recs in groups.items() for r in recs if not _mission_failed(r)]
    group_of = {id(r): g for g, r in done}
    shown += [_shown(group_of[id(r)], r, "mission", "slowest mission", land)
              for r in slowest([r for _, r in done], n_slowest)]
    return shown


def _about(whole: dict, what: str) -> list[str]:
    seeds = f"generated seeds {whole['seeds'][0]}:{whole['seeds'][1]}" + (" and the built-in world"
                                                                          if whole["builtin"] else "")
    return [f"{what}, {seeds} (sensor noise and odometry drift on); workers: {whole['workers']}; "
            f"{whole['wall_time_s']} s wall time.",
            "Times are simulated seconds from the start; the mission is explore, map, park ('I am parked!'), "
            "then find the object ('I found the object!')."]


def hospital_page(whole: dict, land: Path | None, cfg: ReportConfig) -> Page:
    """The report page of a hospital sweep: the summary, the times and map scores, the runs to see."""
    s, records = whole["summary"], whole["worlds"]
    seconds = [r["second"] for r in records if r["second"] is not None]
    figures = [("times", "Times of the mission's milestones",
                histogram_figure({"time to parked": [r["parked_s"] for r in records if r["parked_s"] is not None],
                                  "whole mission (done)": [r["sim_time_s"] for r in records if r["mission"]],
                                  "second program, time to found": [x["found_s"] for x in seconds
                                                                    if x["found_s"] is not None]},
                                 "simulated time [s]", cfg)),
               ("map-scores", "The saved maps' precision and recall",
                histogram_figure({k: [r[f"map_{k}"] for r in records if r[f"map_{k}"] is not None]
                                  for k in ("precision", "recall")}, "share of wall length within 0.15 m", cfg))]
    failed = [f"{what}: {', '.join(map(_world_label, s[key]))}" for key, what in FAILED_LISTS if s[key]]
    return Page(
        title=f"pico bench hospital, seeds {whole['seeds'][0]}:{whole['seeds'][1]}",
        about=_about(whole, f"{s['worlds']} worlds, the mission and the second program in each"),
        tables=[Table("The mission and the second program", ["", "value"], [[k, v] for k, v in summary_rows(s)])],
        figures=[(stem, title, fig) for stem, title, fig in figures if fig is not None],
        runs=_runs_to_show({"hospital": records}, land, cfg.slowest_runs), notes=failed, summary=whole)


def hospital_fault_page(whole: dict, classes: list, records: dict[str, list[dict]], land: Path | None,
                        cfg: ReportConfig) -> Page:
    """The report page of the hospital fault campaign: per class the table row, the outcomes, the mission
    times; the runs to see."""
    summaries = {c["name"]: c["summary"] for c in whole["classes"]}
    counts = {name: {k: sum(r["outcome"] == k for r in recs) for k in OUTCOMES} for name, recs in records.items()}
    figures = [("outcomes", "Outcomes per fault class", outcome_figure(counts, OUTCOMES, cfg,
                                                                       {"finished": "mission done"})),
               ("times", "Mission time per fault class (missions done)",
                box_figure({name: [r["sim_time_s"] for r in recs if not _mission_failed(r)]
                            for name, recs in records.items()}, "simulated time [s]", cfg))]
    return Page(
        title=f"pico bench hospital --faults, seeds {whole['seeds'][0]}:{whole['seeds'][1]}",
        about=_about(whole, f"{len(classes)} fault classes, the mission only (no second program)"),
        tables=[Table("Per fault class", FAULT_HEADS, fault_rows(classes, summaries))],
        figures=[(stem, title, fig) for stem, title, fig in figures if fig is not None],
        runs=_runs_to_show(records, land, cfg.slowest_runs),
        notes=[f"{c.name}: {c.what}" for c in classes], summary=whole)


#: the heads of the campaign's table, the class's name first
FAULT_HEADS = ["class", "worlds", "mission", "bumped", "stalled", "timeout", "error", "explored", "parked",
               "median s", "ratio"]


def fault_rows(classes: list, summaries: dict[str, dict]) -> list[list]:
    """One row per class under :data:`FAULT_HEADS`: mission done without a bump, runs with a bump, other
    outcomes, median mission time and its ratio to the first class's (the reference without faults)."""
    ref = summaries[classes[0].name]["median_mission_s"]
    rows = []
    for c in classes:
        s = summaries[c.name]
        med = s["median_mission_s"]
        ratio = round(med / ref, 2) if med is not None and ref else None
        rows.append([c.name, s["worlds"], s["mission_no_bumps"], s["bumped_runs"], s["stalled"], s["timeout"],
                     s["error"], s["explored"], s["parked"], None if med is None else round(med, 1), ratio])
    return rows


def print_fault_table(classes: list, summaries: dict[str, dict], label: str, stream=None) -> None:
    """The rows of :func:`fault_rows`, then each class in words and the worlds whose mission was not done."""
    stream = stream if stream is not None else sys.stdout
    width = max(len(c.name) for c in classes)
    print(f"hospital fault campaign, {label} (the mission; no second program)", file=stream)
    print(f"{'class':{width}s} " + " ".join(f"{h:>9s}" for h in FAULT_HEADS[1:]), file=stream)
    for name, *cells in fault_rows(classes, summaries):
        print(f"{name:{width}s} " + " ".join(f"{'-' if x is None else str(x):>9s}" for x in cells), file=stream)
    print("classes:", file=stream)
    for c in classes:
        print(f"  {c.name}: {c.what}", file=stream)
    for c in classes:
        if summaries[c.name]["mission_failed"]:
            print(f"{c.name}: mission not done on {_seeds_text(summaries[c.name]['mission_failed'])}", file=stream)


def main(args) -> int:
    t0 = time.perf_counter()
    furnished = getattr(args, "furnished", False)
    label = (f"generated{' furnished' if furnished else ''} seeds {args.seeds.start}:{args.seeds.stop} "
             "and the built-in world")
    if getattr(args, "faults", False):
        classes, summaries = bench_hospital_faults(args.seeds, args.jobs, args.config, args.out,
                                                   scheduler=args.scheduler, report=args.report, furnished=furnished)
        print_fault_table(classes, summaries, label)
        print(f"{sum(s['worlds'] for s in summaries.values())} missions in {time.perf_counter() - t0:.0f} s "
              "wall time")
        return 0
    s = bench_hospital(args.seeds, args.jobs, args.config, args.out, scheduler=args.scheduler, report=args.report,
                       furnished=furnished)
    print_summary(s, label)
    print(f"{s['worlds']} worlds in {time.perf_counter() - t0:.0f} s wall time")
    return 0
