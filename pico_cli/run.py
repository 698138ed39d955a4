"""``pico run``: one task in one world, scored by the simulator, with report.json and run.png."""
from __future__ import annotations

import json
import math
import os
import shutil
import sys
import time
import traceback
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any, Callable

import numpy as np

import trees
from pico_bt.common.errors import UserError
from pico_bt.robot.loop import Command, LoopStats, RunEnd, run_loop
from pico_bt.worldmodel import WorldModel
from pico_cli.configs import Configs
from sim.builtin import builtin_world_path
from sim.config import WorldLimits
from sim.render import VideoRecorder, caption, render_run
from sim.simulator import Simulator
from sim.world import Pose, World, default_start, load_world, start_problem


@dataclass
class RunRequest:
    """Everything one run needs; what ``pico run``'s options say."""

    task: str
    configs: Configs
    world: str | Path | World | None = None  # a path, a World, or None for the built-in world
    seed: int = 0
    strategy: str = "default"
    out_dir: Path | None = None
    video: bool = False
    log: bool = False                        # also write run.mcap and run.bag/ (pico_cli.attach)
    live: tuple[str, int] | None = None      # serve the run to Foxglove on (host, port) (pico_cli.live)
    realtime: bool = False
    start: Pose | None = None
    hint: str | dict | None = None           # hospital: what the search is told (None: the world's hint)
    map_file: Path | None = None             # hospital, second program: the saved map to start from
    start_parked: bool = False               # ... starting at its parked pose (else at its origin)
    stand_at: Pose | None = None             # ... where the robot truly stands (None: where the map says)
    pictures: bool = True
    notes: list[str] = field(default_factory=list)
    # benchmarks: wraps the controller the run drives (pico_cli.bench_controller records its inputs so)
    wrap_controller: Callable[[Any], Any] | None = None


def resolve_world(task: str, world: str | Path | World | None, limits: WorldLimits | None = None) -> World:
    """The world given (a World or a file), or the task's built-in world."""
    if isinstance(world, World):
        return world
    path = Path(world) if world is not None else builtin_world_path(task)
    return load_world(path, limits=limits)


def fresh_run_dir(task: str, root: Path = Path("runs")) -> Path:
    """A folder name under ``runs/`` not taken yet, after the task and the time.

    It is made only once the run has started (:func:`run_task`), so a refused
    world or config leaves nothing behind.
    """
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    for i in range(1000):
        d = root / f"{task}-{stamp}" if i == 0 else root / f"{task}-{stamp}-{i}"
        if not d.exists():
            return d
    raise UserError(f"{root}: cannot find a fresh run folder name")


def run_task(req: RunRequest, keep_ticks: bool = False) -> dict:
    """Run ``req`` in the simulator to its outcome and return the report (also written to ``out_dir``).

    ``keep_ticks`` adds the raw tick times under ``_tick_ms`` (for pooled benchmark percentiles).
    """
    world = resolve_world(req.task, req.world, req.configs.sim.limits)
    notes = list(req.notes)
    start = req.start or world.start
    if req.start is not None:
        problem = start_problem(world, req.start)
        if problem:
            raise UserError(f"--start: {problem}")
    start = start_or_default(world, start, req.configs, notes)
    notes += world_notes(req.task, world)
    origin = start                       # where the controller's frame lies in the world (pictures, scores)
    options: dict = {}
    prior = None
    if req.task == "hospital":
        hint = req.hint if req.hint is not None else world.hint     # handed over, never read by the controller
        options = {"map_dir": req.out_dir, "hint": hint}
        if req.map_file is not None:
            prior, start, map_start = second_program_start(req, world, origin)
            options.update(prior_map=prior, start_pose=map_start)
            notes.append(f"second program: {req.map_file} is the only memory; starting at "
                         f"{'its parked pose' if req.start_parked else 'its origin'}"
                         + ("" if req.stand_at is None else f", standing at ({start.x:.3f}, {start.y:.3f}, "
                                                             f"heading {start.a:.3f}) in the world"))
    elif req.map_file is not None or req.hint is not None:
        raise UserError("--map and --hint are options of the hospital task")
    controller = trees.build_controller(req.task, req.strategy, req.configs.controller, **options)
    if req.wrap_controller is not None:
        controller = req.wrap_controller(controller)
    sim = Simulator(world, req.configs.sim, seed=req.seed, task=req.task, start=start,
                    realtime=req.realtime, parked=prior is not None)
    out = req.out_dir
    created = False
    if out is not None:
        check_out_dir(out, output_names(req))
        created = not out.exists()
        out.mkdir(parents=True, exist_ok=True)
    try:
        return _run_and_write(req, world, controller, sim, origin, notes, prior, out, keep_ticks)
    except (OSError, UserError):
        if created:                      # refused or failed to write: leave no half-written run folder
            shutil.rmtree(out, ignore_errors=True)
        raise


def start_or_default(world: World, start: Pose | None, configs: Configs, notes: list[str]) -> Pose:
    """``start``, or for a world without one the most open enclosed point (with a note saying so)."""
    if start is None:
        start = default_start(world, configs.sim.footprint.radius_m, limits=configs.sim.limits)
        notes.append(f"world has no start pose: starting at the most open enclosed point "
                     f"({start.x:.2f}, {start.y:.2f}, heading {start.a:.2f})")
    return start


def world_notes(task: str, world: World) -> list[str]:
    """What the report should say about a world that loads but cannot give the task its whole run."""
    notes = []
    if world.unknown_keys:
        notes.append(f"world keys not used (not part of the format): {', '.join(world.unknown_keys)}")
    if task == "escape-room" and world.finish is None:
        notes.append("world has no finish line: the escape room cannot be finished in it")
    if task == "hospital" and world.object_polygon is None:
        notes.append("world has no object: the hospital can be explored and parked in, not finished")
    return notes


def output_names(req: RunRequest) -> list[str]:
    """The files a run writes into its folder."""
    names = ["report.json"]
    if req.pictures:
        names.append("run.png")
    if req.video:
        names.append("run.mp4")
    if req.task == "hospital":
        from pico_bt.tasks.hospital.mapfile.save import MAP_FILE, MAP_PICTURE
        names += [MAP_FILE, MAP_PICTURE]
    return names


def check_out_dir(out: Path, names: list[str]) -> None:
    """Refuse, before anything is written, an output folder that cannot take the run's files.

    ``out`` must be a folder or not exist yet (its nearest existing parent a
    writable folder); none of ``names`` in it may be a folder.
    """
    if out.exists() and not out.is_dir():
        raise UserError(f"--out: {out} exists and is not a folder")
    for name in names:
        if (out / name).is_dir():
            raise UserError(f"--out: {out / name} is a folder: the run cannot write its {name} there")
    parent = out
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise UserError(f"--out: {parent} is a file, not a folder: cannot make {out} in it")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise UserError(f"--out: cannot write into {parent}")


@dataclass
class Driven:
    """What running the controller's loop gave: tick times, wall time [s], and its beliefs at the end (None:
    the controller could not say, a bug)."""

    stats: LoopStats
    wall_s: float
    beliefs: Any


def drive(io, controller, rate_hz: float, after_tick: Callable[[Command], None] | None,
          on_error: Callable[[], None], notes: list[str], observers=()) -> Driven:
    """Run the loop on ``io`` until it ends, then close the controller and ask its beliefs.

    The stage a simulated run and a robot run share; ``observers`` see every tick (the logs, the live view:
    :class:`pico_bt.robot.loop.TickObserver`). A controller that raises
    in the loop, in ``close()`` or in ``beliefs()`` is a bug: its traceback goes
    to stderr, ``on_error()`` marks the run, a note says where; the run's
    outputs are still written. The loop's last command is a stop either way.
    """
    wall0 = time.perf_counter()
    stats = LoopStats()
    try:
        run_loop(io, controller, rate_hz, after_tick, stats, observers)
    except Exception:  # a controller bug: keep its traceback, mark the run
        traceback.print_exc()
        on_error()
    finally:
        close = getattr(controller, "close", None)
        if callable(close):
            _after_loop(close, on_error, notes, "the controller's close()")
    wall = time.perf_counter() - wall0
    beliefs = _after_loop(controller.beliefs, on_error, notes, "the controller's beliefs()")
    return Driven(stats, wall, beliefs)


def loop_rate_hz(controller, configs: Configs) -> float:
    """The controller's own tick rate (the seed strategy has one), else the configured ``loop.rate_hz``."""
    return getattr(controller, "rate_hz", configs.controller.loop.rate_hz)


def controller_fields(controller, driven: Driven) -> dict:
    """The controller's part of a report, in a simulated run and on a robot alike: tick count and times, the
    loop's wall time, and what it refused of its sensors."""
    fields = {"ticks": len(driven.stats.tick_ms), "tick_ms": driven.stats.summary(),
              "tick_cpu_ms": driven.stats.cpu_summary(), "wall_time_s": round(driven.wall_s, 3)}
    wm = getattr(controller, "world_model", None)
    if isinstance(wm, WorldModel):     # what the controller refused of its sensors (the seed's has no such count)
        fields["sensor_faults"] = {"scans_unusable": wm.faulty_scans, "odometry_ignored": wm.faulty_odometry,
                                   "odometry_jumps": wm.odom_jumps}
    return fields


def write_report(out: Path, report: dict) -> None:
    """``out/report.json``: strict JSON (no NaN), indented."""
    (out / "report.json").write_text(json.dumps(report, indent=2, allow_nan=False) + "\n")


@dataclass
class _Observers:
    """A simulated run's observers of the loop: the video's tick hook and the logs and live view attached
    (:func:`pico_cli.attach.attach`: the IO the loop reads through, the observers, the files they write)."""

    after_tick: Callable[[Command], None] | None
    recorder: VideoRecorder | None
    attached: Any


def _observers(req: RunRequest, world: World, controller, sim: Simulator, origin: Pose, out: Path | None) -> _Observers:
    """The video recorder, the logs and the live view a simulated run asked for."""
    from pico_cli.attach import attach

    recorder = None
    if req.video and out is not None:
        recorder = VideoRecorder(out / "run.mp4", world, req.configs.sim.render.video_fps,
                                 req.configs.sim.footprint, origin)
    attached = attach(req, sim, controller, origin, out)
    next_frame_s = 0.0

    def after_tick(cmd: Command) -> None:
        """A video frame whenever 1 / fps of simulated time has passed."""
        nonlocal next_frame_s
        if sim.time_s + 1e-9 < next_frame_s:
            return
        next_frame_s = sim.time_s + 1.0 / recorder.fps
        beliefs = controller.beliefs()
        recorder.frame_from_sim(sim, beliefs, f"t = {sim.time_s:6.1f} s  {beliefs.state}")

    return _Observers(after_tick if recorder is not None else None, recorder, attached)


def _run_and_write(req: RunRequest, world: World, controller, sim: Simulator, origin: Pose, notes: list[str],
                   prior, out: Path | None, keep_ticks: bool) -> dict:
    """Run the loop to the outcome, score it, then write report.json (and the pictures) into ``out``.
    However the run ends (an interrupt, a file that cannot be written), its logs are closed."""
    obs = _observers(req, world, controller, sim, origin, out)

    def on_error() -> None:
        sim.end("error")

    try:
        driven = drive(obs.attached.io, controller, loop_rate_hz(controller, req.configs), obs.after_tick, on_error,
                       notes, obs.attached.observers)
        hospital = {}
        if req.task == "hospital":
            hospital = _after_loop(lambda: hospital_fields(controller, world, origin, out), on_error, notes,
                                   "scoring the controller's saved map") or dict(NO_MAP)
            hospital["second_program"] = prior is not None
        if obs.recorder is not None:
            obs.recorder.close()
        report = _sim_report(req, world, controller, sim, origin, driven, hospital, notes)
        _write_sim_outputs(req, world, sim, origin, out, report, driven.beliefs, obs)
        if keep_ticks:
            report["_tick_ms"] = list(driven.stats.tick_ms)
            report["_tick_cpu_ms"] = list(driven.stats.tick_cpu_ms)
        return report
    except BaseException:
        obs.attached.abandon()
        raise


def _sim_report(req: RunRequest, world: World, controller, sim: Simulator, origin: Pose, driven: Driven,
                hospital: dict, notes: list[str]) -> dict:
    """A simulated run's report.json: the simulator's score, the controller's fields, the pose errors."""
    report = {"task": req.task, "world": world.name, "seed": req.seed, "strategy": req.strategy}
    report.update(sim.report_fields())
    fields = controller_fields(controller, driven)
    faults = fields.pop("sensor_faults", None)
    report.update(fields)
    wall = driven.wall_s
    report["realtime_factor"] = round(report["sim_time_s"] / wall, 1) if wall > 0 else None
    report.update(pose_errors(sim, driven.beliefs, origin))
    if faults is not None:
        report["sensor_faults"] = faults
    report.update(hospital)
    if notes:
        report["notes"] = notes
    return json_safe(report)


def _write_sim_outputs(req: RunRequest, world: World, sim: Simulator, origin: Pose, out: Path | None, report: dict,
                       beliefs, obs: _Observers) -> None:
    """run.png, the video's and the logs' names in the report, the logs' last records, report.json."""
    if out is not None:
        if req.pictures:
            render_run(world, sim.path, sim.true_pose, beliefs, out / "run.png", caption(report),
                       start=origin, footprint=req.configs.sim.footprint)
            report["picture"] = str(out / "run.png")
        if obs.recorder is not None:
            report["video"] = str(out / "run.mp4")
        report.update({k: v for k, v in obs.attached.files.items() if k != "live"})
    obs.attached.end(RunEnd(sim.time_s, beliefs, report))
    if out is not None:
        write_report(out, report)


def _after_loop(call, on_error: Callable[[], None], notes: list[str], what: str):
    """``call()`` once the loop has ended; if it raises (a controller bug: its beliefs, closing it, scoring
    the map it saved), its traceback, ``on_error()``, a note, and None.

    In a simulated run ``on_error`` scores the run an error unless it had
    already ended otherwise (a finish or a bump stands: the simulator decided
    it); either way the report, the pictures and the log are still written,
    without what ``call`` would give.
    """
    try:
        return call()
    except Exception:
        traceback.print_exc()
        on_error()
        notes.append(f"{what} raised after the run (traceback on stderr)")
        return None


def json_safe(value):
    """``value`` with every non-finite float (NaN, +-inf) replaced by None, recursively.

    JSON has no NaN or Infinity (contracts.md: a field without a value is
    ``null``); Python's ``json`` would write them and break every strict reader.
    """
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


NO_MAP = {"map_file": None, "map_precision": None, "map_recall": None}    # no saved map to name or score


def hospital_fields(controller, world: World, start: Pose, out: Path | None) -> dict:
    """The hospital's own report fields: the saved map's file and its score against the world (scoring only).

    ``map_file`` is relative to the run folder; ``map_precision``/``map_recall``
    score the map the controller saved on parking (:func:`sim.mapscore.score_map`),
    null when it saved none or the world has no walls to score against.
    """
    from pico_bt.tasks.hospital.mapfile.save import MAP_FILE
    from sim.mapscore import score_map

    saved = getattr(controller, "saved_map", None)
    fields = dict(NO_MAP)
    if out is not None and (out / MAP_FILE).exists():
        fields["map_file"] = MAP_FILE
    if saved is not None and len(world.segments):
        pts = np.array([[p["x"], p["y"]] for p in saved["points"]]).reshape(-1, 2)
        walls = np.array([[*pts[i], *pts[j]] for i, j in saved["walls"]]).reshape(-1, 4)
        precision, recall = score_map(walls, world, start)
        fields["map_precision"] = None if precision is None else round(precision, 4)
        fields["map_recall"] = None if recall is None else round(recall, 4)
    log = getattr(controller, "planning_log", None)
    if log is not None:
        fields["planning_log"] = [[t, text] for t, text in log]
    return fields


def second_program_start(req: RunRequest, world: World, origin: Pose) -> tuple:
    """(saved map, world start pose, start pose in the map's frame) of a second program.

    The map is in the start frame of the run that saved it, whose start pose
    in the world is ``origin`` (the world's, or ``--start``). Started parked,
    the robot believes it stands at that run's parked pose; it truly stands
    at ``req.stand_at`` (where the first run really parked, its report's
    ``parked_pose``) or, not given, where the belief puts it, ``origin (+)
    parked``. Either is moved forward out of the wall by the few millimetres
    it may lie in it.
    """
    from pico_bt.tasks.hospital.mapfile.save import MapError, load_saved_map
    from sim.base import compose_pose

    try:
        prior = load_saved_map(req.map_file)
    except MapError as exc:
        raise UserError(f"--map: {exc}") from None
    map_start = np.zeros(3)
    if req.start_parked:
        if prior.parked_pose is None:
            raise UserError(f"--start-parked: {req.map_file} has no parked_pose (the run that saved it did not park)")
        map_start = prior.parked_pose.copy()
    if req.stand_at is not None:
        x, y, a = req.stand_at.x, req.stand_at.y, req.stand_at.a
    else:
        x, y, a = compose_pose((origin.x, origin.y, origin.a), tuple(map_start))
    free = parked_start(world, req.configs.sim, Pose(x, y, a))
    if free is not None:
        return prior, free, map_start
    what = "--stand-at" if req.stand_at is not None else f"--map: the pose {req.map_file} starts from,"
    raise UserError(f"{what} ({x:.2f}, {y:.2f}) is not free in this world")


def parked_start(world: World, sim_config, pose: Pose) -> Pose | None:
    """Where a robot parked at ``pose`` (its footprint on the wall it touched) can start: ``pose`` moved
    forward, out of the wall, by the fewest millimetres (at most 2 cm) that free it; None if none does."""
    x, y, a = pose.x, pose.y, pose.a
    for step in range(21):                                  # at most 2 cm forward, in 1 mm steps
        cand = Pose(x + 0.001 * step * math.cos(a), y + 0.001 * step * math.sin(a), a)
        if start_problem(world, cand) is None and Simulator.start_is_free(world, sim_config, cand):
            return cand
    return None


def pose_errors(sim: Simulator, beliefs, origin: Pose) -> dict:
    """How far the controller's final pose belief and its raw odometry are from the truth (scoring only).

    Both are in the controller's frame, placed in the world through ``origin``
    (where that frame lies: the true start pose, or for a second program the
    start of the run that saved its map), ``e = |p_true - p|`` [m] and the
    wrapped heading difference [rad].
    """
    from sim.base import compose_pose

    truth = sim.true_pose
    out = {}
    if beliefs is None:                  # the controller could not say (a bug): no value, never a guess
        return {"pose_error_m": None, "pose_error_rad": None}
    for key, pose in (("pose_error", beliefs.pose), ("odometry_error", beliefs.odometry_pose)):
        if pose is None:
            continue
        if not all(math.isfinite(float(v)) for v in pose):     # no value: null in the report, never NaN
            out[f"{key}_m"] = out[f"{key}_rad"] = None
            continue
        x, y, a = compose_pose((origin.x, origin.y, origin.a), tuple(pose))
        out[f"{key}_m"] = round(math.hypot(truth.x - x, truth.y - y), 4)
        out[f"{key}_rad"] = round(abs(math.remainder(truth.a - a, 2 * math.pi)), 4)
    return out


def print_summary(report: dict, out_dir: Path | None, stream=None) -> None:
    """The few lines a user reads after a run (on ``stream``, default: the current stdout)."""
    stream = stream if stream is not None else sys.stdout
    for note in report.get("notes", []):
        print(f"note: {note}", file=stream)
    print(f"{report['task']} in {report['world']} (seed {report['seed']}, strategy {report['strategy']}): "
          f"{report['outcome']} after {report['sim_time_s']:.1f} s simulated, "
          f"{report['path_length_m']:.1f} m driven, {report['bumps']} bump{'' if report['bumps'] == 1 else 's'}",
          file=stream)
    t, c = report["tick_ms"], report.get("tick_cpu_ms", {})
    cpu = f" (CPU p50 {c['p50']:.2f} ms, p99 {c['p99']:.2f} ms)" if c else ""
    print(f"controller tick p50 {t['p50']:.2f} ms, p99 {t['p99']:.2f} ms, max {t['max']:.2f} ms{cpu} over "
          f"{report['ticks']} ticks; wall time {report['wall_time_s']:.1f} s "
          f"({report.get('realtime_factor')}x real time)", file=stream)
    for when, text in report.get("spoken_at", []):
        print(f"  said at {when:.1f} s: {text}", file=stream)
    if report.get("task") == "hospital":
        yes = {True: "yes", False: "no", None: "-"}
        if report.get("second_program"):       # starts parked with the map: exploring and parking are not its tasks
            line = (f"object found {yes[report.get('object_found')]} (a second program: it starts parked "
                    f"and explores nothing; the report's explored and parked are scored all the same)")
        else:
            line = (f"explored {yes[report.get('explored')]}, parked {yes[report.get('parked')]}, "
                    f"object found {yes[report.get('object_found')]}")
        if report.get("map_file"):
            line += f"; map {report['map_file']} and map.png"
            if report.get("map_precision") is not None:
                line += f" (precision {report['map_precision']:.2f}, recall {report['map_recall']:.2f})"
        print(line, file=stream)
    if out_dir is not None:
        print(f"wrote {out_dir / 'report.json'}" + (f", {report['picture']}" if "picture" in report else "")
              + (f", {report['video']}" if "video" in report else "")
              + (f", {report['log']}" if "log" in report else "")
              + (f", {report['bag']}" if "bag" in report else ""), file=stream)
