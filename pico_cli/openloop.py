"""``pico replay BAG``: a recording through a fresh controller, open loop (its commands computed, not sent).

Pacing. The controller ticks at its loop's rate (20 Hz) on the bag's clock:
tick ``k`` is at ``t_k = k / rate`` after the bag's first message (of any
topic), up to its last scan, odometry or command. Each tick gets, as
emc::IO would give it, the newest scan and the newest odometry whose record
time (when the robot's interface received it) is at or before ``t_k`` and
after the previous tick, or None when nothing new arrived; older messages
of the same period are skipped, as on the robot (the 2019 laser's 40 Hz
against 20 Hz: every other scan). A message's own timestamp is its header
stamp, on the same clock. Times are whole nanoseconds from the first
message, so a bag this project wrote gives each tick the very messages the
run's tick read.

A bag without odometry runs perception and the world model on the scans with
the pose held at the start (an odometry message at (0, 0, 0) each tick), and
says so.

What it writes into the output folder: ``replay.png`` (the believed path,
the scans placed at the believed poses, the last beliefs), ``timeline.png``
(the planning state, the commands and the tick time over the recording),
``ticks.csv`` (every tick: time, the stamps of the messages it got, the
command, speech, state, tick time, believed pose), ``replay.json`` (the
summary) and, with ``--video``, a video of the beliefs and scans. Where the
bag holds the commands the robot was sent (a Twist topic), each tick's
command is compared with the one recorded at the same time.
"""
from __future__ import annotations

import csv
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

import numpy as np

import trees
from pico_bt.config import ControllerConfig
from pico_bt.common.errors import ConfigError, UserError
from pico_bt.robot.io import Beliefs, LaserData, OdometryData
from pico_bt.robot.loop import percentiles
from pico_cli import bags
from pico_cli.bags import Recording, read_bag

#: a replayed command equals a recorded one within this much [m/s, rad/s]: a bag holds a scan's angles as
#: float32 and times in whole nanoseconds, which moves a command by up to about 1e-6 (the built-in hospital's
#: 3595 ticks: 1.4e-6 at most)
SAME_COMMAND_TOL = 1e-5
#: scans drawn in the picture, at most (evenly through the recording)
PICTURE_SCANS = 200


@dataclass
class ReplayTick:
    """One open-loop tick: its time [s], the stamps [s] of the messages it got (None: nothing new), the command
    [m/s, m/s, rad/s], speech, the planning state, the tick's compute time [ms] and the believed pose
    (odometry frame)."""

    t_s: float
    laser_stamp_s: float | None
    odom_stamp_s: float | None
    command: tuple[float, float, float]
    say: list[str]
    state: str
    tick_ms: float
    pose: tuple[float, float, float]


@dataclass
class OpenLoopRun:
    """The ticks of an open-loop replay, the last beliefs, the scans drawn and the video frames."""

    ticks: list[ReplayTick] = field(default_factory=list)
    beliefs: Beliefs | None = None
    scan_points: list[np.ndarray] = field(default_factory=list)        # (N, 2) each, odometry frame
    frames: list[tuple[float, Beliefs, LaserData | None]] = field(default_factory=list)


def tick_times_ns(rec: Recording, rate_hz: float) -> np.ndarray:
    """``k / rate`` [ns] from the bag's first message up to its last scan, odometry or command."""
    last = max([rec.lasers[-1][0]] + [t for t, _ in rec.odoms[-1:]] + [t for t, _ in rec.commands[-1:]])
    period_ns = 1e9 / rate_hz
    return np.rint(np.arange(int(last // period_ns) + 1) * period_ns).astype(np.int64)


def paced(rec: Recording, rate_hz: float) -> Iterator[tuple[int, LaserData | None, OdometryData | None]]:
    """(tick time [ns], newest scan, newest odometry since the last tick) for each tick (see the module)."""
    i = j = 0
    for t in tick_times_ns(rec, rate_hz):
        laser = odom = None
        while i < len(rec.lasers) and rec.lasers[i][0] <= t:
            laser = rec.lasers[i][1]
            i += 1
        while j < len(rec.odoms) and rec.odoms[j][0] <= t:
            odom = rec.odoms[j][1]
            j += 1
        yield int(t), laser, odom


def run_open_loop(rec: Recording, controller, rate_hz: float, frame_hz: float | None = None,
                  pace=paced) -> OpenLoopRun:
    """Every tick of ``rec`` through ``controller`` (see the module); video frames at ``frame_hz`` if given.
    ``pace`` hands out each tick's messages (:func:`paced`)."""
    out = OpenLoopRun()
    every = max(1, len(rec.lasers) // PICTURE_SCANS)
    n_scans = 0
    next_frame = 0.0
    for t_ns, laser, odom in pace(rec, rate_hz):
        t = t_ns * 1e-9
        if rec.odom_topic is None:                   # scans only: the pose held where it started
            odom = OdometryData(0.0, 0.0, 0.0, t)
        t0 = time.perf_counter()
        cmd = controller.tick(laser, odom, t)
        tick_ms = (time.perf_counter() - t0) * 1e3
        b = controller.beliefs()
        pose = tuple(float(v) for v in b.pose)
        out.ticks.append(ReplayTick(t, None if laser is None else laser.timestamp,
                                    None if odom is None else odom.timestamp,
                                    (float(cmd.vx), float(cmd.vy), float(cmd.va)), list(cmd.say), b.state,
                                    tick_ms, pose))
        if laser is not None:
            if n_scans % every == 0:
                out.scan_points.append(scan_points(laser, pose))
            n_scans += 1
        if frame_hz is not None and t + 1e-9 >= next_frame:
            next_frame = t + 1.0 / frame_hz
            out.frames.append((t, b, laser))
        out.beliefs = b
    return out


def scan_points(laser: LaserData, pose: tuple[float, float, float]) -> np.ndarray:
    """The readings of a scan (finite, within its range limits) placed at ``pose``: ``p = (x, y) + r (cos(a + th),
    sin(a + th))`` with ``th`` the beam angle the message gives, in the odometry frame (N, 2) [m]."""
    r = np.asarray(laser.ranges, float)
    ok = np.isfinite(r) & (r >= laser.range_min) & (r <= laser.range_max)
    th = laser.angles()[ok] + pose[2]
    return np.column_stack([pose[0] + r[ok] * np.cos(th), pose[1] + r[ok] * np.sin(th)])


def compare_commands(ticks: list[ReplayTick], recorded: list[tuple[int, tuple[float, float, float]]],
                     rate_hz: float) -> dict:
    """Each tick's command against the recorded one nearest in time (within half a period): how many could be
    compared, how many agree within :data:`SAME_COMMAND_TOL`, the largest difference, the first that differs."""
    if not recorded:
        return {}
    times = np.array([t for t, _ in recorded], np.int64)
    values = np.array([v for _, v in recorded], float)
    half_ns = 0.5e9 / rate_hz
    compared = same = 0
    worst, first = 0.0, None
    for k, tick in enumerate(ticks):
        t_ns = round(tick.t_s * 1e9)
        i = int(np.searchsorted(times, t_ns))
        near = [c for c in (i - 1, i) if 0 <= c < len(times) and abs(times[c] - t_ns) <= half_ns]
        if not near:
            continue
        c = min(near, key=lambda c: abs(times[c] - t_ns))
        diff = float(np.max(np.abs(values[c] - np.asarray(tick.command))))
        compared += 1
        worst = max(worst, diff)
        if diff <= SAME_COMMAND_TOL:
            same += 1
        elif first is None:
            first = k
    return {"recorded": len(recorded), "compared": compared, "same": same, "tolerance": SAME_COMMAND_TOL,
            "max_difference": worst, "first_different_tick": first,
            "first_different_s": None if first is None else round(ticks[first].t_s, 9)}


# --- the command -------------------------------------------------------------------------------------------------

def controller_for(rec: Recording, args) -> tuple[str, str, ControllerConfig, dict, list[str]]:
    """(task, strategy, controller config, the task's options, notes): what the command line says, else what
    the bag's custom_data says (a bag this project wrote), else the escape room's default controller."""
    from pico_bt.common.params import apply_overrides
    from pico_cli.configs import load_configs

    notes = []
    task = args.task or rec.custom.get(bags.TASK_KEY)
    if task is None:
        task = "escape-room"
        notes.append("the bag names no task: replayed through the escape-room controller (--task to choose)")
    strategy = args.strategy or rec.custom.get(bags.STRATEGY_KEY) or "default"
    if args.config is not None:
        config = load_configs(args.config).controller
    elif bags.CONFIG_KEY in rec.custom:
        try:
            config = apply_overrides(ControllerConfig(), json.loads(rec.custom[bags.CONFIG_KEY]), "controller")
        except (ConfigError, ValueError) as exc:
            raise UserError(f"{rec.path}: its custom_data {bags.CONFIG_KEY} is not a controller configuration "
                            f"({exc})") from None
        notes.append("controller settings: the ones the bag was recorded with")
    else:
        config = ControllerConfig()
    options: dict = {}
    if task == "hospital":
        hint = json.loads(rec.custom[bags.HINT_KEY]) if bags.HINT_KEY in rec.custom else None
        options = {"map_dir": args.out_dir, "hint": hint}
    return task, strategy, config, options, notes


def default_out_dir(bag: Path) -> Path:
    """``BAG-replay`` beside the bag (``run.bag`` -> ``run.bag-replay``)."""
    return bag.parent / f"{bag.name}-replay"


def main(args) -> int:
    """``pico replay BAG``: read, replay, write the pictures and the summary; print where they are."""
    from pico_cli.configs import load_configs
    from sim.render import render_recording

    rec = read_bag(args.log, args.laser, args.odom, args.cmd)
    out = args.out if args.out is not None else default_out_dir(rec.path)
    if out.exists() and not out.is_dir():
        raise UserError(f"--out: {out} exists and is not a folder")
    args.out_dir = out
    task, strategy, config, options, notes = controller_for(rec, args)
    if rec.odom_topic is None:
        notes.append("the bag has no odometry: perception and the world model run on the scans with the pose "
                     "held at the start (0, 0, 0)")
    out.mkdir(parents=True, exist_ok=True)
    controller = trees.build_controller(task, strategy, config, **options)
    rate_hz = getattr(controller, "rate_hz", config.loop.rate_hz)
    frame_hz = load_configs(args.config).sim.render.video_fps if args.video is not None else None
    try:
        run = run_open_loop(rec, controller, rate_hz, frame_hz)
    finally:
        close = getattr(controller, "close", None)
        if callable(close):
            close()
    ticks = run.ticks
    summary = {
        "bag": str(rec.path), "kind": rec.kind, "laser_topic": rec.laser_topic, "odom_topic": rec.odom_topic,
        "cmd_topic": rec.cmd_topic, "task": task, "strategy": strategy, "rate_hz": rate_hz,
        "duration_s": round(ticks[-1].t_s, 3), "ticks": len(ticks), "scans": len(rec.lasers),
        "ticks_with_scan": sum(t.laser_stamp_s is not None for t in ticks), "odometry": len(rec.odoms),
        "tick_ms": percentiles([t.tick_ms for t in ticks]),
        "states": [[round(t.t_s, 3), t.state] for k, t in enumerate(ticks) if k == 0 or t.state != ticks[k - 1].state],
        "spoken": [[round(t.t_s, 3), s] for t in ticks for s in t.say],
        "recorded_commands": compare_commands(ticks, rec.commands, rate_hz),
        "notes": notes,
    }
    caption = f"{rec.path.name}: {task} open loop, {len(ticks)} ticks over {summary['duration_s']:.1f} s"
    picture = args.png if args.png is not None else out / "replay.png"
    render_recording(np.array([t.pose for t in ticks]), run.beliefs, run.scan_points, picture, caption)
    timeline = timeline_png([t.t_s for t in ticks], [t.state for t in ticks], np.array([t.command for t in ticks]),
                            [t.tick_ms for t in ticks], [t.laser_stamp_s is not None for t in ticks],
                            out / "timeline.png", caption)
    summary.update(picture=str(picture), timeline=str(timeline))
    if args.video is not None:
        from sim.render import recording_video
        summary["video"] = str(recording_video(run.frames, np.array([t.pose for t in ticks]), run.scan_points,
                                               args.video, frame_hz))
    write_ticks_csv(ticks, out / "ticks.csv")
    summary["ticks_csv"] = str(out / "ticks.csv")
    (out / "replay.json").write_text(json.dumps(_json_safe(summary), indent=2) + "\n")
    print_summary(summary)
    return 0


def timeline_png(t_s: list[float], states: list[str], commands: np.ndarray, tick_ms: list[float],
                 with_scan: list[bool], out_png: Path, title: str = "") -> Path:
    """The replay over time (matplotlib): the planning state, the commands [m/s, rad/s] and each tick's compute
    time [ms], ticks with a new scan apart from those without."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.asarray(t_s, float)
    names = list(dict.fromkeys(states))
    fig, (ax_s, ax_c, ax_t) = plt.subplots(3, 1, sharex=True, figsize=(10, 7),
                                           gridspec_kw={"height_ratios": [1.2, 1.5, 1.2]})
    ax_s.step(t, [names.index(s) for s in states], where="post", color="tab:purple")
    ax_s.set_yticks(range(len(names)), [n or "(none)" for n in names])
    ax_s.set_ylabel("planning state")
    commands = np.asarray(commands, float).reshape(-1, 3)
    for k, (label, colour) in enumerate((("vx [m/s]", "tab:blue"), ("vy [m/s]", "tab:orange"),
                                         ("va [rad/s]", "tab:green"))):
        ax_c.plot(t, commands[:, k], label=label, color=colour, linewidth=1)
    ax_c.set_ylabel("command")
    ax_c.legend(loc="upper right", fontsize=8)
    ms, scan = np.asarray(tick_ms, float), np.asarray(with_scan, bool)
    ax_t.plot(t[scan], ms[scan], ".", markersize=3, label="tick with a new scan")
    ax_t.plot(t[~scan], ms[~scan], ".", markersize=3, label="tick without")
    ax_t.set_ylabel("tick time [ms]")
    ax_t.set_xlabel("time on the bag's clock [s]")
    ax_t.legend(loc="upper right", fontsize=8)
    for ax in (ax_s, ax_c, ax_t):
        ax.grid(alpha=0.3)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    out_png = Path(out_png)
    fig.savefig(out_png, dpi=100)
    plt.close(fig)
    return out_png


def write_ticks_csv(ticks: list[ReplayTick], path: Path) -> None:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t_s", "laser_stamp_s", "odom_stamp_s", "vx_m_s", "vy_m_s", "va_rad_s", "say", "state",
                    "tick_ms", "x_m", "y_m", "a_rad"])
        for t in ticks:
            w.writerow([f"{t.t_s:.9f}", "" if t.laser_stamp_s is None else f"{t.laser_stamp_s:.9f}",
                        "" if t.odom_stamp_s is None else f"{t.odom_stamp_s:.9f}",
                        *(repr(v) for v in t.command), " | ".join(t.say), t.state, f"{t.tick_ms:.3f}",
                        *(f"{v:.6f}" for v in t.pose)])


def print_summary(s: dict, stream=None) -> None:
    for note in s["notes"]:
        print(f"note: {note}", file=stream)
    print(f"{s['bag']} ({s['kind']}): {s['scans']} scans on {s['laser_topic']}, {s['odometry']} odometry on "
          f"{s['odom_topic'] or '-'}; {s['ticks']} ticks at {s['rate_hz']:g} Hz over {s['duration_s']:.1f} s, "
          f"{s['ticks_with_scan']} with a new scan", file=stream)
    t = s["tick_ms"]
    states = [st for _t, st in s["states"]]
    shown = " -> ".join(states if len(states) <= 6 else [*states[:3], f"... ({len(states) - 5} more)", *states[-2:]])
    print(f"{s['task']} controller, open loop: tick p50 {t['p50']:.2f} ms, p99 {t['p99']:.2f} ms, max {t['max']:.2f} ms; "
          f"states: {shown}", file=stream)
    c = s["recorded_commands"]
    if c:
        print(f"commands against {s['cmd_topic']}: {c['same']} of {c['compared']} ticks the same "
              f"(largest difference {c['max_difference']:.3g})", file=stream)
    print("wrote " + ", ".join(s[k] for k in ("picture", "timeline", "ticks_csv") if k in s)
          + (f", {s['video']}" if "video" in s else ""), file=stream)


def _json_safe(value):
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
