"""``pico sim serve TASK``: this simulator as a ROS 2 robot, scored as ``pico run`` scores a run.

It serves PICO in the world on the topics of ``[robot.ros2]``
(:class:`sim.serve.SimServer`) until the run ends (finished, bumped, stalled,
timed out, or SIGINT/SIGTERM: ``interrupted``), then writes ``report.json``
and ``run.png`` into the output folder and exits with ``pico run``'s codes.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path

from pico_bt.common.errors import UserError
from pico_bt.robot.io import Beliefs, Command
from pico_bt.robot.loop import RunEnd, TickRecord
from pico_cli.configs import Configs
from pico_cli.run import (
    check_out_dir,
    json_safe,
    parked_start,
    resolve_world,
    start_or_default,
    world_notes,
    write_report,
)
from pico_cli.signals import PendingStop, stop_on_signals
from sim.render import caption, render_run
from sim.world import Pose, World, start_problem


@dataclass
class ServeRequest:
    """What ``pico sim serve``'s options say."""

    task: str
    configs: Configs
    world: str | Path | World | None = None
    seed: int = 0
    out_dir: Path | None = None
    start: Pose | None = None
    parked: bool = False                     # hospital, a second program: parked, the object in place
    log: bool = False                        # also write run.mcap and run.bag/ of what the robot published and heard
    live: tuple[str, int] | None = None      # serve the run to Foxglove on (host, port) (pico_cli.live)
    domain: int | None = None                # the DDS domain (None: [robot.ros2] domain_id)
    pictures: bool = True
    notes: list[str] = field(default_factory=list)


def serve(req: ServeRequest, stream=None) -> dict:
    """Serve the run of ``req`` over DDS until it ends; return the report (also written to ``out_dir``)."""
    from sim.serve import INTERRUPTED, SimServer
    from sim.simulator import Simulator

    stream = stream if stream is not None else sys.stdout
    world = resolve_world(req.task, req.world, req.configs.sim.limits)
    notes = list(req.notes)
    if req.parked and req.task != "hospital":
        raise UserError("--parked is an option of the hospital task")
    start = req.start or world.start
    if req.parked and req.start is not None:         # parked: the footprint on the wall it touched
        start = parked_start(world, req.configs.sim, req.start)
        if start is None:
            raise UserError(f"--start: ({req.start.x:.2f}, {req.start.y:.2f}) is not free in this world, "
                            "even 2 cm forward")
    elif req.start is not None and (problem := start_problem(world, req.start)):
        raise UserError(f"--start: {problem}")
    start = start_or_default(world, start, req.configs, notes)
    notes += world_notes(req.task, world)
    if req.parked:
        notes.append(f"second program: the robot starts parked at ({start.x:.3f}, {start.y:.3f}, heading "
                     f"{start.a:.3f}), the object in place")
    out = req.out_dir
    if out is not None:
        check_out_dir(out, ["report.json", "run.png"] if req.pictures else ["report.json"])
    sim = Simulator(world, req.configs.sim, seed=req.seed, task=req.task, start=start, parked=req.parked)
    request_stop = PendingStop()

    with stop_on_signals(request_stop):    # from before the link exists until the report is written
        observers, files = served_observers(req, sim, start, out, stream)
        server = SimServer(sim, req.configs.robot.ros2, req.configs.sim.serve, domain=req.domain, stream=stream,
                           on_publish=RobotSide(observers) if observers else None)
        request_stop.attach(server)
        t = server.topics
        print(f"serving {req.task} in {world.name} (seed {req.seed}) on DDS domain {server.domain}: scans on "
              f"{t['laser']}, odometry on {t['odometry']}, {t['clock']} at speed {req.configs.sim.serve.speed:g}; "
              f"commands from {t['cmd_vel']}, speech from {t['speak']}", file=stream, flush=True)
        try:
            if server.wait_for_reader():
                server.run()
            else:
                sim.end(INTERRUPTED)
        except BaseException:
            for observer in observers:
                observer.close()
            raise
        finally:
            server.close()
        report = _served_report(req, world, sim, server, notes, start, out, files)
        for observer in observers:
            observer.on_end(RunEnd(sim.time_s, None, report))
        if out is not None:
            write_report(out, report)
    return report


class RobotSide:
    """The served robot's side of the run for the loop's observers (the logs, the live view): each step that put
    a scan or odometry on the wire is a :class:`~pico_bt.robot.loop.TickRecord` of what the robot published, the
    command it holds and the words it heard. The robot's own frame ``base_link`` is where its odometry says (as a
    ROS robot's ``odom -> base_link`` is), never what a controller believed (the server knows none)."""

    def __init__(self, observers: list) -> None:
        self.observers = observers
        self._odom = None

    def __call__(self, t_s: float, laser, odom, holding: tuple[float, float, float], said: list[str]) -> None:
        if odom is not None:
            self._odom = odom
        o = self._odom
        pose = (0.0, 0.0, 0.0) if o is None else (o.x, o.y, o.a)
        record = TickRecord(t_s, laser, odom, Command(*holding, say=list(said)),
                            Beliefs(pose=pose, odometry_pose=pose, state="served"), 0.0)
        for observer in self.observers:
            observer.on_tick(record)


def served_observers(req: ServeRequest, sim, start: Pose, out: Path | None, stream) -> tuple[list, dict[str, str]]:
    """The logs (``--log``: run.mcap and run.bag/ with the ground truth) and the live view (``--live``) of a
    served run, and the files they write."""
    from pico_cli.bags import BagWriter
    from pico_cli.runlog import GroundTruth, open_run_log
    from sim.laser import beam_angles

    cfg = req.configs.sim
    truth = GroundTruth(sim.world, start, cfg.footprint, lambda: sim.true_pose, lambda: sim.segments)
    observers, files = [], {}
    if req.log and out is not None:
        out.mkdir(parents=True, exist_ok=True)
        observers.append(open_run_log(out / "run.mcap", cfg.render.log_scene_hz, beam_angles=beam_angles(cfg.laser),
                                      truth=truth))
        observers.append(BagWriter(out / "run.bag", record_reads=True, truth=truth,
                                   scan_time_s=1.0 / cfg.laser.rate_hz))
        files.update(log=str(out / "run.mcap"), bag=str(out / "run.bag"))
    if req.live is not None:
        from pico_cli.live import LiveView
        host, port = req.live
        live = LiveView(host, port, cfg.render.log_scene_hz, beam_angles=beam_angles(cfg.laser), truth=truth)
        observers.append(live)
        files["live"] = f"ws://{host}:{live.port}"
        print(f"live: serving the run on ws://{host}:{live.port} (Foxglove: Open connection, Foxglove WebSocket)",
              file=stream, flush=True)
    return observers, files


def _served_report(req: ServeRequest, world: World, sim, server, notes: list[str], start: Pose,
                   out: Path | None, files: dict[str, str]) -> dict:
    """The served run's report.json (the simulator's score and the server's fields) and run.png."""
    report = {"task": req.task, "world": world.name, "seed": req.seed}
    report.update(sim.report_fields())
    report.update(server.report_fields())
    if notes:
        report["notes"] = notes
    report = json_safe(report)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        if req.pictures:
            render_run(world, sim.path, sim.true_pose, None, out / "run.png", caption(report), start=start,
                       footprint=req.configs.sim.footprint)
            report["picture"] = str(out / "run.png")
        report.update({k: v for k, v in files.items() if k != "live"})
    return report


def print_serve_summary(report: dict, out_dir: Path | None, stream=None) -> None:
    """The lines a user reads when the served run has ended."""
    stream = stream if stream is not None else sys.stdout
    for note in report.get("notes", []):
        print(f"note: {note}", file=stream)
    m = report["messages"]
    print(f"{report['task']} in {report['world']} (seed {report['seed']}), served over ROS 2: {report['outcome']} "
          f"after {report['sim_time_s']:.1f} s simulated, {report['path_length_m']:.1f} m driven, "
          f"{report['bumps']} bump{'' if report['bumps'] == 1 else 's'}", file=stream)
    print(f"sent {m['laser']['sent']} scans, {m['odometry']['sent']} odometry, {m['clock']['sent']} clock; received "
          f"{m['cmd_vel']['received']} Twists, {m['speak']['received']} words; wall time {report['wall_time_s']:.1f} s "
          f"({report['realtime_factor']}x real time, largest lag {report['lag_max_s']:.2f} s)", file=stream)
    if report.get("task") == "hospital":
        yes = {True: "yes", False: "no", None: "-"}
        print(f"explored {yes[report.get('explored')]}, parked {yes[report.get('parked')]}, "
              f"object found {yes[report.get('object_found')]}", file=stream)
    if out_dir is not None:
        print(f"wrote {out_dir / 'report.json'}" + (f", {report['picture']}" if "picture" in report else "")
              + (f", {report['log']}" if "log" in report else "") + (f", {report['bag']}" if "bag" in report else ""),
              file=stream)
