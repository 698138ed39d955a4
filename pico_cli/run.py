"""``pico run``: one task in one world, scored by the simulator, with report.json and run.png."""
from __future__ import annotations

import json
import math
import sys
import time
import traceback
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

import trees
from pico_bt.errors import UserError
from pico_bt.loop import Command, LoopStats, run_loop
from pico_cli.configs import Configs
from sim.builtin import builtin_world_path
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
    realtime: bool = False
    start: Pose | None = None
    pictures: bool = True
    notes: list[str] = field(default_factory=list)


def resolve_world(task: str, world: str | Path | World | None) -> World:
    """The world given (a World or a file), or the task's built-in world."""
    if isinstance(world, World):
        return world
    path = Path(world) if world is not None else builtin_world_path(task)
    return load_world(path)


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
    """Run ``req`` to its outcome and return the report (also written to ``out_dir``).

    ``keep_ticks`` adds the raw tick times under ``_tick_ms`` (for pooled benchmark percentiles).
    """
    world = resolve_world(req.task, req.world)
    notes = list(req.notes)
    start = req.start or world.start
    if req.start is not None:
        problem = start_problem(world, req.start)
        if problem:
            raise UserError(f"--start: {problem}")
    if start is None:
        start = default_start(world, req.configs.sim.footprint.radius_m)
        notes.append(f"world has no start pose: starting at the most open enclosed point "
                         f"({start.x:.2f}, {start.y:.2f}, heading {start.a:.2f})")
    if world.unknown_keys:
        notes.append(f"world keys not used (not part of the format): {', '.join(world.unknown_keys)}")
    if req.task == "escape-room" and world.finish is None:
        notes.append("world has no finish line: the escape room cannot be finished in it")
    controller = trees.build_controller(req.task, req.strategy, req.configs.controller)
    sim = Simulator(world, req.configs.sim, seed=req.seed, task=req.task, start=start,
                    realtime=req.realtime)
    out = req.out_dir
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    recorder = None
    if req.video and out is not None:
        recorder = VideoRecorder(out / "run.mp4", world, req.configs.sim.render.video_fps,
                                 req.configs.sim.footprint, start)
    next_frame_s = 0.0

    def after_tick(_cmd: Command) -> None:
        """A video frame whenever 1 / fps of simulated time has passed."""
        nonlocal next_frame_s
        if sim.time_s + 1e-9 < next_frame_s:
            return
        next_frame_s = sim.time_s + 1.0 / recorder.fps
        beliefs = controller.beliefs()
        recorder.frame_from_sim(sim, beliefs, f"t = {sim.time_s:6.1f} s  {beliefs.state}")

    wall0 = time.perf_counter()
    stats = LoopStats()
    try:
        rate_hz = getattr(controller, "rate_hz", req.configs.controller.loop.rate_hz)
        run_loop(sim, controller, rate_hz, after_tick if recorder is not None else None, stats)
    except Exception:  # a controller bug: keep its traceback, score the run as an error
        traceback.print_exc()
        sim.end("error")
    finally:
        close = getattr(controller, "close", None)
        if callable(close):
            close()
    wall = time.perf_counter() - wall0
    if recorder is not None:
        recorder.close()

    report = {"task": req.task, "world": world.name, "seed": req.seed, "strategy": req.strategy}
    report.update(sim.report_fields())
    report["ticks"] = len(stats.tick_ms)
    report["tick_ms"] = stats.summary()
    report["wall_time_s"] = round(wall, 3)
    report["realtime_factor"] = round(report["sim_time_s"] / wall, 1) if wall > 0 else None
    report.update(pose_errors(sim, controller.beliefs()))
    if notes:
        report["notes"] = notes
    if out is not None:
        if req.pictures:
            render_run(world, sim.path, sim.true_pose, controller.beliefs(), out / "run.png", caption(report),
                       start=start, footprint=req.configs.sim.footprint)
            report["picture"] = str(out / "run.png")
        if recorder is not None:
            report["video"] = str(out / "run.mp4")
        (out / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    if keep_ticks:
        report["_tick_ms"] = list(stats.tick_ms)
    return report


def pose_errors(sim: Simulator, beliefs) -> dict:
    """How far the controller's final pose belief and its raw odometry are from the truth (scoring only).

    Both are in the start frame; placed in the world through the true start
    pose, ``e = |p_true - p|`` [m] and the wrapped heading difference [rad].
    """
    truth = sim.true_pose
    out = {}
    for key, pose in (("pose_error", beliefs.pose), ("odometry_error", beliefs.odometry_pose)):
        if pose is None:
            continue
        x, y, a = sim.odometry_in_world(tuple(pose))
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
    t = report["tick_ms"]
    print(f"controller tick p50 {t['p50']:.2f} ms, p99 {t['p99']:.2f} ms, max {t['max']:.2f} ms over "
          f"{report['ticks']} ticks; wall time {report['wall_time_s']:.1f} s "
          f"({report.get('realtime_factor')}x real time)", file=stream)
    for when, text in report.get("spoken_at", []):
        print(f"  said at {when:.1f} s: {text}", file=stream)
    if out_dir is not None:
        print(f"wrote {out_dir / 'report.json'}" + (f", {report['picture']}" if "picture" in report else "")
              + (f", {report['video']}" if "video" in report else ""), file=stream)
