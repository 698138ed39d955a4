"""``pico``: run tasks in the simulator or on a ROS 2 robot, make and draw worlds, write diagrams, benchmark.

Exit status: 0 success, 1 a run that did not succeed, 2 bad input or usage
(one line on stderr, no traceback).
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from pico_bt.common.errors import UserError

TASK_NAMES = ("escape-room", "hospital")


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors and exit status 2."""

    def error(self, message: str) -> None:  # noqa: D401 - argparse API
        raise UserError(f"{self.prog}: {message}")


def _seed_range(text: str) -> range:
    """``A:B`` (B exclusive) or a single ``N``."""
    try:
        if ":" in text:
            a, b = text.split(":", 1)
            r = range(int(a), int(b))
        else:
            r = range(int(text), int(text) + 1)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected A:B or N, got {text!r}") from None
    if r.start < 0:
        raise argparse.ArgumentTypeError(f"seeds are non-negative, got {text!r}")
    if len(r) == 0:
        raise argparse.ArgumentTypeError(f"empty seed range {text!r}")
    return r


def _pose(text: str):
    """``X,Y,A`` [m, m, rad]: finite, within the world format's bounds (|x|, |y| <= 10 km, |a| <= 100 rad)."""
    from sim.world import MAX_COORD_M, MAX_HEADING_RAD, Pose
    try:
        x, y, a = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y,A in metres and radians, got {text!r}") from None
    if not all(math.isfinite(v) for v in (x, y, a)):
        raise argparse.ArgumentTypeError(f"expected finite X,Y,A in metres and radians, got {text!r}")
    if max(abs(x), abs(y)) > MAX_COORD_M or abs(a) > MAX_HEADING_RAD:
        raise argparse.ArgumentTypeError(f"{text!r} is out of range (|X|, |Y| at most {MAX_COORD_M:g} m, "
                                         f"|A| at most {MAX_HEADING_RAD:g} rad)")
    return Pose(x, y, a)


def _nonneg_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative number, got {v}")
    return v


def _pos_int(text: str) -> int:
    v = _nonneg_int(text)
    if v == 0:
        raise argparse.ArgumentTypeError("expected a positive number, got 0")
    return v


def _port(text: str) -> int:
    v = _nonneg_int(text)
    if v > 65535:
        raise argparse.ArgumentTypeError(f"a port is at most 65535, got {v}")
    return v


def _pos_float(text: str) -> float:
    """A finite number above 0 (seconds, a speed)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"expected a finite number above 0, got {text!r}")
    return v


def _version() -> str:
    """The installed package's version (``pico --version``)."""
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("pico-bt")
    except PackageNotFoundError:
        return "unknown (not installed)"


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="pico", description=__doc__.splitlines()[0].replace("``", ""))
    p.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    r = sub.add_parser("run", help="run a task in a world and score it, or on a ROS 2 robot",
                       description="Run a task in a world and score it; writes report.json and run.png (run.mp4 "
                       "with --video, run.mcap with --log). With --robot ros2: run the same controller on a ROS 2 "
                       "robot over DDS (topics: [robot.ros2] or --preset); report.json says what the controller "
                       "knows, nothing is scored.")
    r.add_argument("task", nargs="?", choices=TASK_NAMES,
                   help="escape-room or hospital; may be left out when the --world file names its task")
    r.add_argument("--robot", choices=("sim", "ros2"), default="sim",
                   help="sim: this project's simulator, in this process (default); ros2: a ROS 2 robot or "
                        "simulator over DDS (e.g. pico sim serve in another process)")
    r.add_argument("--duration", type=_pos_float, metavar="S",
                   help="--robot ros2: end the run after S seconds of the robot's clock")
    r.add_argument("--preset", metavar="NAME", help="topic preset of [robot.ros2], applied before --config: "
                   "pico-2018 (the defaults), course-ros2, generic")
    r.add_argument("--world", metavar="FILE",
                   help="world file (JSON world, EMC map or heightmap); default: the task's built-in world")
    r.add_argument("--seed", type=_nonneg_int, default=None, help="fixes every random draw (default 0)")
    r.add_argument("--strategy", default="default", help="controller strategy: default or seed (the 2018 wall follower)")
    r.add_argument("--out", type=Path, metavar="DIR", help="output folder (default: a fresh folder under runs/)")
    r.add_argument("--config", metavar="TOML", help="TOML file overriding [sim] and [controller] settings")
    r.add_argument("--start", type=_pose, metavar="X,Y,A",
                   help="start pose overriding the world's: x [m], y [m], heading [rad] in the world frame")
    r.add_argument("--video", action="store_true", help="also write run.mp4 (frames at sim.render.video_fps [Hz])")
    r.add_argument("--log", action="store_true", help="also write run.mcap (scans, frames, beliefs, states and "
                   "commands in Foxglove's schemas, through its SDK) and run.bag/ (a ROS 2 bag: every scan and "
                   "odometry message, the commands, speech, states and frames in standard ROS 2 types), both "
                   "stamped in simulated time [ns]")
    r.add_argument("--live", action="store_true", help="serve the run to the Foxglove app over its WebSocket "
                   "protocol (ws://HOST:PORT, the run.mcap channels) and pace it to the wall clock")
    r.add_argument("--port", type=_port, default=8765, metavar="P", help="with --live: the port (default 8765; "
                   "0: any free one, printed)")
    r.add_argument("--host", default="127.0.0.1", metavar="HOST", help="with --live: the address to listen on "
                   "(default 127.0.0.1; 0.0.0.0: every interface)")
    r.add_argument("--realtime", action="store_true",
                   help="pace the simulation to the wall clock (1 s simulated per 1 s of wall time)")
    r.add_argument("--json", action="store_true", help="print the report as JSON instead of a summary")
    r.add_argument("--hint", help="hospital: what the object search is told: most-doors-from-hallway or a room name "
                   "of the saved map (default: the world's hint, handed over as this option)")
    r.add_argument("--map", type=Path, metavar="FILE", help="hospital, a second program: start from this saved map "
                   "(HospitalRoom.json) as the only memory and search for the object")
    r.add_argument("--start-parked", action="store_true", help="with --map: start at the map's parked pose "
                   "(else at its origin, the start of the run that saved it)")
    r.add_argument("--stand-at", type=_pose, metavar="X,Y,A", help="with --map: where the robot truly stands in "
                   "the world, e.g. the first run's report's parked_pose (default: where the map's start pose "
                   "lies); the controller still believes it stands at the map's pose")

    sm = sub.add_parser("sim", help="the simulator as a ROS 2 robot", description="The simulator on its own.")
    smsub = sm.add_subparsers(dest="sim_command", required=True, parser_class=_Parser)
    sv = smsub.add_parser("serve", help="serve a task's world as a ROS 2 robot over DDS, scored as pico run scores it",
                          description="Serve PICO in a world as a ROS 2 robot over DDS: scans, odometry and /clock "
                          "out on the [robot.ros2] topics, Twist and speech in; the run is scored as pico run "
                          "scores it and ends finished, bumped, stalled, timed out or on SIGINT/SIGTERM; then "
                          "report.json and run.png, and pico run's exit codes.")
    sv.add_argument("task", nargs="?", choices=TASK_NAMES,
                    help="escape-room or hospital; may be left out when the --world file names its task")
    sv.add_argument("--world", metavar="FILE", help="world file; default: the task's built-in world")
    sv.add_argument("--seed", type=_nonneg_int, default=0, help="fixes every random draw (default 0)")
    sv.add_argument("--out", type=Path, metavar="DIR", help="output folder (default: a fresh folder under runs/)")
    sv.add_argument("--config", metavar="TOML", help="TOML file overriding [sim] and [robot] settings")
    sv.add_argument("--preset", metavar="NAME", help="topic preset of [robot.ros2] (see pico run --preset)")
    sv.add_argument("--start", type=_pose, metavar="X,Y,A",
                    help="start pose overriding the world's: x [m], y [m], heading [rad] in the world frame")
    sv.add_argument("--speed", type=_pos_float, metavar="X", help="simulated seconds per wall-clock second "
                    "(default sim.serve.speed, 1); /clock carries the simulated time")
    sv.add_argument("--parked", action="store_true", help="hospital, a second program: the robot starts parked at "
                    "--start (the first run's parked_pose), the object in place")
    sv.add_argument("--log", action="store_true", help="also write run.mcap and run.bag/: the scans and odometry "
                    "published, the commands and words heard, the ground truth (pico replay reads the bag)")
    sv.add_argument("--live", action="store_true", help="serve the run to the Foxglove app over its WebSocket "
                    "protocol as it goes")
    sv.add_argument("--port", type=_port, default=8765, metavar="P", help="with --live: the port (default 8765; "
                    "0: any free one)")
    sv.add_argument("--host", default="127.0.0.1", metavar="HOST", help="with --live: the address to listen on "
                    "(default 127.0.0.1)")
    sv.add_argument("--json", action="store_true", help="print the report as JSON instead of a summary")

    w = sub.add_parser("worlds", help="list, generate and draw worlds", description="List, generate and draw worlds.")
    wsub = w.add_subparsers(dest="worlds_command", required=True, parser_class=_Parser)
    wsub.add_parser("list", help="the built-in worlds", description="The built-in worlds: name, task, what it is.")
    g = wsub.add_parser("generate", help="a seeded world following the 2018 rules",
                        description="A seeded world following the 2018 rules (lengths in metres).")
    g.add_argument("task", choices=TASK_NAMES, help="the task the world is for")
    g.add_argument("--seed", type=_nonneg_int, default=0, help="the generator's seed (default 0)")
    g.add_argument("--furnished", action="store_true", help="hospital: the furnished style: furniture in the "
                   "rooms and the hallway, doors at the hallway's corners (a furnished seed is its own building)")
    g.add_argument("--out", type=Path, metavar="FILE", help="JSON file to write (default: print it)")
    d = wsub.add_parser("render", help="draw a world file to PNG", description="Draw a world file to PNG "
                        "(scale chosen from the world's extent, at most 120 px per metre).")
    d.add_argument("file", help="the world file")
    d.add_argument("--out", type=Path, metavar="PNG", help="PNG to write (default: FILE with .png)")
    d.add_argument("--tour", action="store_true", help="hospital: also draw the lower bound's shortest tour (into "
                   "every room, to the parking wall, within reach of the object; PICO's 0.2 m disc at 0.5 m/s) "
                   "and give its length and time")

    dg = sub.add_parser("diagrams", help="write the task trees and planning machines as SVG/PNG/Mermaid",
                        description="Write the task trees and planning machines as SVG, PNG, dot and Mermaid.")
    dg.add_argument("--out", type=Path, default=Path("diagrams"), metavar="DIR",
                    help="folder to write them into (default: diagrams)")

    b = sub.add_parser("bench", help="benchmarks: escape-room and hospital sweeps (on Dask), simulator, "
                       "perception and controller speed", description="Benchmarks. escape-room and hospital sweep "
                       "generated worlds on Dask: a local cluster of --jobs single-threaded worker processes, or an "
                       "existing cluster at --scheduler (its workers need pico-bt installed). Times are in seconds of "
                       "simulated time; tick times in milliseconds, of wall time and of the control loop thread's CPU "
                       "time (with as many workers as cores, the wall time also counts the other workers' turns). "
                       "controller records one run of --task and replays its inputs into fresh controllers, timing "
                       "each tick and its stages by thread CPU time.")
    b.add_argument("what", choices=("escape-room", "hospital", "sim", "perception", "controller"),
                   help="what to measure")
    b.add_argument("--seeds", type=_seed_range, default=range(0, 100), metavar="A:B",
                   help="generated worlds A:B, B excluded, or one seed N (default 0:100)")
    b.add_argument("--strategy", action="append", help="escape-room: strategy to run (repeatable; default: "
                   "default and seed)")
    where = b.add_mutually_exclusive_group()
    where.add_argument("--jobs", type=_nonneg_int, default=0, metavar="N",
                       help="worker processes of a local Dask cluster, one thread each (default 0: all cores)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="run on an existing Dask cluster, e.g. tcp://10.0.0.5:8786, instead of a local one")
    b.add_argument("--config", metavar="TOML", help="TOML file overriding settings")
    b.add_argument("--faults", action="store_true",
                   help="escape-room, hospital: the fault campaign: every fault class of "
                        "sim/presets/fault_classes.toml on the same seeds (escape-room: the default strategy "
                        "unless --strategy is given); per class finished, bumps, median time ratio")
    b.add_argument("--furnished", action="store_true", help="hospital: generated worlds in the furnished style "
                   "(pico worlds generate hospital --furnished); the built-in world stays as it is")
    b.add_argument("--out", type=Path, metavar="DIR", help="escape-room, hospital: folder for every run's report "
                   "and picture and the summary JSON, on this machine (a cluster's workers send them back)")
    b.add_argument("--report", type=Path, metavar="DIR", help="escape-room, hospital: write DIR/index.html, a page "
                   "to look at: the summary table, plots of the times (and time ratios, outcomes per fault class) "
                   "and the pictures of every failed run and of the slowest, each linked to its report; "
                   "self-contained (relative links), so DIR can be zipped or served")
    b.add_argument("--task", choices=("escape-room", "hospital"), default="hospital",
                   help="controller: the task whose run is recorded and replayed (default hospital)")
    b.add_argument("--world", metavar="FILE", help="controller: the world of that run (default: the task's "
                   "built-in world)")
    b.add_argument("--seed", type=_nonneg_int, default=0, metavar="N", help="controller: the run's seed (default 0)")
    b.add_argument("--rounds", type=_pos_int, default=2, metavar="R",
                   help="controller: replays of the recorded run into fresh controllers (default 2)")
    rec = b.add_mutually_exclusive_group()
    rec.add_argument("--save-recording", type=Path, metavar="F.npz",
                     help="controller: keep the recorded run (inputs and commands) in F.npz")
    rec.add_argument("--recording", type=Path, metavar="F.npz",
                     help="controller: replay this recording (from --save-recording, maybe of another commit) "
                          "instead of recording a run; --task, --world, --seed and --strategy come from it")

    m = sub.add_parser("map", help="saved maps: score one against the true world",
                       description="Saved maps: score one against the true world.")
    msub = m.add_subparsers(dest="map_command", required=True, parser_class=_Parser)
    ms = msub.add_parser("score", help="precision and recall of a saved map's walls against a world's",
                         description="Precision and recall of a saved map's walls against a world's "
                         "(a wall counts within a tolerance in metres).")
    ms.add_argument("map", help="the saved map (HospitalRoom.json)")
    ms.add_argument("--world", required=True, metavar="FILE", help="the true world the map was made in")
    ms.add_argument("--start", type=_pose, metavar="X,Y,A", help="the true start pose of the run that made it: "
                    "x [m], y [m], heading [rad] (default: the world's)")
    ms.add_argument("--json", action="store_true", help="print the scores as JSON")

    rp = sub.add_parser("replay", help="a recording (ROS 1 or ROS 2 bag) through the controller open loop, or "
                        "a run redrawn from its run.mcap", description="A ROS 1 .bag or a ROS 2 bag folder (MCAP or "
                        "sqlite3 storage) goes through a fresh controller open loop, at the loop's rate on the bag's "
                        "clock, each tick getting the newest scan and odometry recorded since the last; its "
                        "commands are computed and logged, not sent. Writes replay.png (what the robot believed), "
                        "timeline.png (planning state, commands, tick time), ticks.csv and replay.json into --out. "
                        "A run.mcap (pico run --log) is redrawn from the log alone as run.png was.")
    rp.add_argument("log", type=Path, metavar="LOG_OR_BAG", help="a bag (.bag file, ROS 2 bag folder or a file in "
                    "one) or a run.mcap")
    rp.add_argument("--png", type=Path, metavar="PNG", help="picture to write (default: a bag's in --out as "
                    "replay.png; a log's beside it, run.mcap -> run-replay.png)")
    rp.add_argument("--video", type=Path, metavar="MP4", help="also write a video (a log: one frame per scene "
                    "update; a bag: 10 frames per second of the bag's clock)")
    rp.add_argument("--out", type=Path, metavar="DIR", help="bag: the folder for the replay's files (default: "
                    "BAG-replay beside the bag)")
    rp.add_argument("--laser", metavar="TOPIC", help="bag: the LaserScan topic (default: the only one)")
    rp.add_argument("--odom", metavar="TOPIC", help="bag: the Odometry topic (default: the only one; none: the "
                    "pose is held still)")
    rp.add_argument("--cmd", metavar="TOPIC", help="bag: the Twist topic of the commands recorded, to compare "
                    "with (default: the only one)")
    rp.add_argument("--task", choices=TASK_NAMES, help="bag: the controller's task (default: the one the bag "
                    "names, else escape-room)")
    rp.add_argument("--strategy", help="bag: the controller strategy (default: the bag's, else default)")
    rp.add_argument("--config", metavar="TOML", help="bag: TOML file of [controller] settings (default: the ones "
                    "the bag was recorded with, if it says, else the defaults)")

    c = sub.add_parser("config", help="print every setting with its unit and default",
                       description="Print every setting, its value, its unit and what it means.")
    c.add_argument("--config", metavar="TOML", help="TOML file to apply first")
    c.add_argument("--preset", metavar="NAME", help="topic preset of [robot.ros2] to apply before --config")
    return p


def main(argv: list[str] | None = None) -> int:
    for stream in (sys.stdout, sys.stderr):    # a name that is not UTF-8 (a file name's stray byte) prints escaped
        reconfigure = getattr(stream, "reconfigure", None)
        if callable(reconfigure):
            reconfigure(errors="backslashreplace")
    try:
        args = build_parser().parse_args(argv)
        return _dispatch(args)
    except UserError as exc:
        print(f"pico: {exc}" if not str(exc).startswith("pico") else str(exc), file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader of our output went away (e.g. `| head`): nothing to say
        return 141
    except OSError as exc:  # an output path that cannot be written: the user's to fix
        where = exc.filename if exc.filename is not None else "output"
        print(f"pico: {where}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("pico: interrupted", file=sys.stderr)
        return 130


def _dispatch(args: argparse.Namespace) -> int:
    if args.command == "run":
        return _cmd_robot_run(args) if args.robot == "ros2" else _cmd_run(args)
    if args.command == "sim":
        return _cmd_sim_serve(args)
    if args.command == "worlds":
        return _cmd_worlds(args)
    if args.command == "diagrams":
        from pico_cli.diagrams import write_diagrams
        for path in write_diagrams(args.out):
            print(path)
        return 0
    if args.command == "bench":
        from pico_cli import bench
        return bench.main(args)
    if args.command == "config":
        return _cmd_config(args)
    if args.command == "replay":
        from pico_cli import replay
        return replay.main(args)
    if args.command == "map":
        return _cmd_map(args)
    raise AssertionError(args.command)


def _cmd_run(args: argparse.Namespace) -> int:
    import json

    from pico_cli.configs import load_configs
    from pico_cli.run import RunRequest, fresh_run_dir, print_summary, run_task

    if args.duration is not None:
        raise UserError("pico run: --duration is an option of --robot ros2 (a simulated run ends by its rules)")
    configs = load_configs(args.config, args.preset)
    if args.seed is None:
        args.seed = 0
    if args.task is None:
        from sim.world import load_world
        if args.world is None:
            raise UserError("pico run: name a task (escape-room or hospital) or a --world file that names one")
        args.task = load_world(args.world, limits=configs.sim.limits).task
        if args.task is None:
            raise UserError(f"pico run: {args.world} names no task: name one (escape-room or hospital)")
    for flag, given in (("--start-parked", args.start_parked), ("--stand-at", args.stand_at is not None)):
        if given and args.map is None:
            raise UserError(f"pico run: {flag} needs --map")
    for flag, default, value in (("--port", 8765, args.port), ("--host", "127.0.0.1", args.host)):
        if value != default and not args.live:
            raise UserError(f"pico run: {flag} needs --live")
    out = args.out if args.out is not None else fresh_run_dir(args.task)
    req = RunRequest(task=args.task, configs=configs, world=args.world, seed=args.seed,
                     strategy=args.strategy, out_dir=out, video=args.video, log=args.log,
                     realtime=args.realtime or args.live, start=args.start, hint=args.hint, map_file=args.map,
                     start_parked=args.start_parked, stand_at=args.stand_at,
                     live=(args.host, args.port) if args.live else None)
    report = run_task(req)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print_summary(report, out)
    return 0 if report["success"] else 1


#: pico run's options that only a simulated run has (they would be ignored on a robot)
SIM_ONLY = (("--world", "world"), ("--seed", "seed"), ("--start", "start"), ("--video", "video"),
            ("--realtime", "realtime"), ("--stand-at", "stand_at"))


def _cmd_robot_run(args: argparse.Namespace) -> int:
    """``pico run TASK --robot ros2``: the controller on a ROS 2 robot (pico_cli.robot_run)."""
    import json

    from pico_cli.configs import load_configs
    from pico_cli.robot_run import RobotRunRequest, print_robot_summary, run_on_robot
    from pico_cli.run import fresh_run_dir

    for flag, key in SIM_ONLY:
        if getattr(args, key) not in (None, False):
            raise UserError(f"pico run: {flag} is an option of a simulated run, not of --robot ros2")
    if args.task is None:
        raise UserError("pico run: --robot ros2 needs a task: escape-room or hospital")
    if args.start_parked and args.map is None:
        raise UserError("pico run: --start-parked needs --map")
    configs = load_configs(args.config, args.preset)
    out = args.out if args.out is not None else fresh_run_dir(args.task)
    req = RobotRunRequest(task=args.task, configs=configs, strategy=args.strategy, out_dir=out,
                          duration_s=args.duration, hint=args.hint, map_file=args.map, start_parked=args.start_parked,
                          progress=sys.stderr if args.json else sys.stdout,     # --json: stdout holds only JSON
                          log=args.log, live=(args.host, args.port) if args.live else None)
    report = run_on_robot(req)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print_robot_summary(report, out)
    return 0 if report["success"] else 1


def _cmd_sim_serve(args: argparse.Namespace) -> int:
    """``pico sim serve TASK``: the simulator as a ROS 2 robot (pico_cli.serve)."""
    import dataclasses
    import json

    from pico_cli.configs import load_configs
    from pico_cli.run import fresh_run_dir
    from pico_cli.serve import ServeRequest, print_serve_summary, serve

    configs = load_configs(args.config, args.preset)
    if args.speed is not None:
        from pico_bt.common.params import apply_overrides
        configs = dataclasses.replace(configs, sim=apply_overrides(configs.sim, {"serve": {"speed": args.speed}},
                                                                   "sim"))
    if args.task is None:
        from sim.world import load_world
        if args.world is None:
            raise UserError("pico sim serve: name a task (escape-room or hospital) or a --world file that names one")
        args.task = load_world(args.world, limits=configs.sim.limits).task
        if args.task is None:
            raise UserError(f"pico sim serve: {args.world} names no task: name one (escape-room or hospital)")
    out = args.out if args.out is not None else fresh_run_dir(args.task)
    for flag, default, value in (("--port", 8765, args.port), ("--host", "127.0.0.1", args.host)):
        if value != default and not args.live:
            raise UserError(f"pico sim serve: {flag} needs --live")
    report = serve(ServeRequest(task=args.task, configs=configs, world=args.world, seed=args.seed, out_dir=out,
                                start=args.start, parked=args.parked, log=args.log,
                                live=(args.host, args.port) if args.live else None),
                   stream=sys.stderr if args.json else sys.stdout)                # --json: stdout holds only JSON
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print_serve_summary(report, out)
    return 0 if report["success"] else 1


def _cmd_worlds(args: argparse.Namespace) -> int:
    from sim import builtin
    from sim.world import load_world, save_world, world_to_dict

    if args.worlds_command == "list":
        for name, task, description in builtin.list_builtin():
            print(f"{name:20s} {task:12s} {description}")
        return 0
    if args.worlds_command == "generate":
        from sim.generate import generate_escape_room, generate_hospital
        if args.furnished and args.task != "hospital":
            raise UserError("pico worlds generate: --furnished is for the hospital")
        world = generate_escape_room(args.seed) if args.task == "escape-room" else \
            generate_hospital(args.seed, furnished=args.furnished)
        if args.out is None:
            import json
            print(json.dumps(world_to_dict(world), indent=1))
        else:
            save_world(world, args.out)
            print(args.out)
        return 0
    if args.worlds_command == "render":
        from sim.render import render_world_png
        world = load_world(args.file)
        out = args.out if args.out is not None else Path(args.file).with_suffix(".png")
        tour, caption = None, ""
        if args.tour:
            from sim.config import SimConfig
            from sim.lowerbound import shortest_hospital_tour
            sim = SimConfig()
            if world.task != "hospital":
                raise UserError(f"pico worlds render: --tour is for a hospital; {args.file} is not one")
            found = shortest_hospital_tour(world, sim.footprint.radius_m, sim.rules.object_found_distance_m)
            tour = found.path
            caption = (f"lower bound: {found.length_m:.2f} m, {found.length_m / sim.base.max_v_m_s:.1f} s at "
                       f"{sim.base.max_v_m_s} m/s; rooms {', '.join(found.rooms)}")
            print(caption)
        render_world_png(world, out, tour, caption)
        print(out)
        return 0
    raise AssertionError(args.worlds_command)


def _cmd_map(args: argparse.Namespace) -> int:
    """``pico map score MAP --world TRUE``: the map's precision and recall (contracts.md)."""
    import json

    from sim.mapscore import TOLERANCE_M, score_map
    from sim.world import load_world

    world = load_world(args.world)
    start = args.start or world.start
    if start is None:
        raise UserError(f"pico map score: {args.world} has no start pose: give --start X,Y,A")
    saved = load_world(args.map)
    precision, recall = score_map(saved.segments[:saved.n_walls], world, start)
    result = {"map": str(args.map), "world": world.name, "tolerance_m": TOLERANCE_M,
              "map_precision": None if precision is None else round(precision, 4),
              "map_recall": None if recall is None else round(recall, 4)}
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        shown = {k: "-" if v is None else f"{v:.3f}" for k, v in result.items() if k.startswith("map_")}
        print(f"{args.map} in {world.name}: precision {shown['map_precision']}, recall {shown['map_recall']} "
              f"(walls within {TOLERANCE_M} m)")
    return 0


def _cmd_config(args: argparse.Namespace) -> int:
    from pico_bt.common.params import describe
    from pico_cli.configs import load_configs

    configs = load_configs(args.config, args.preset)
    for top, obj in (("sim", configs.sim), ("controller", configs.controller), ("robot", configs.robot)):
        for path, value, unit, doc in describe(obj, top):
            shown = f"{value:.6g}" if isinstance(value, float) else str(value)
            print(f"{path:48s} {shown:>14s} {unit:8s} {doc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
