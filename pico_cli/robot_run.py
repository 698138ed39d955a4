"""``pico run TASK --robot ros2``: the same controller on a ROS 2 robot, over DDS.

The stages are those of a simulated run (:mod:`pico_cli.run`): build the
controller, run the loop (:func:`pico_cli.run.drive`), write the report; the
robot is a :class:`pico_bt.robot.ros2.bridge.Ros2Robot` instead of the
simulator, and nothing scores the run. The report says what the controller
knows (contracts.md): the outcome it concluded, the words it said, its
planning states with their times on the robot's clock, tick times, message
counts and rates, the latency from a scan's stamp to the command it produced;
for the hospital the saved map (``HospitalRoom.json``), so a second program
can start from it on the robot too.

A run ends on the first of: the task's final planning state, ``--duration``
seconds of the robot's clock, Ctrl-C or SIGTERM, the robot going silent, or a
controller error; the last message sent is a zero Twist in every case.

Outcomes: ``finished`` (the final state, and in the hospital the object
found), ``gave_up`` (the hospital's final state without the object),
``duration``, ``interrupted``, ``robot_silent``, ``no_messages`` (nothing came
before ``first_message_wall_s``), ``error`` (the controller raised).

Where the run log attaches (``run.mcap``, ``run.bag``, ``--live``): the tick
hook :class:`RunWatch` sees every command after it is sent and the
controller's beliefs on demand; a log writer observes the loop there, and the
scans and odometry through an IO wrapper around the robot, as
:class:`pico_cli.runlog.LoggedIO` does around the simulator.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import trees
from pico_bt.common.errors import UserError
from pico_bt.robot.loop import Command, RunEnd
from pico_cli.configs import Configs
from pico_cli.run import Driven, check_out_dir, controller_fields, drive, json_safe, loop_rate_hz, write_report
from pico_cli.signals import PendingStop, stop_on_signals

#: the planning machines' final state (fsm.escape and fsm.hospital both end in it)
FINAL_STATE = "Finished"
FINISHED, GAVE_UP, DURATION, ROBOT_SILENT, NO_MESSAGES, ERROR = (
    "finished", "gave_up", "duration", "robot_silent", "no_messages", "error")


@dataclass
class RobotRunRequest:
    """Everything one robot run needs; what ``pico run --robot ros2``'s options say."""

    task: str
    configs: Configs
    strategy: str = "default"
    out_dir: Path | None = None
    duration_s: float | None = None          # end after this long on the robot's clock (None: no limit)
    hint: str | dict | None = None           # hospital: what the search is told (None: search.hint)
    map_file: Path | None = None             # hospital, second program: the saved map to start from
    start_parked: bool = False               # ... at its parked pose (else at its origin)
    domain: int | None = None                # the DDS domain (None: [robot.ros2] domain_id)
    notes: list[str] = field(default_factory=list)
    progress: Any = None                     # where the words said go as they are said (None: stdout)
    log: bool = False                        # also write run.mcap and run.bag/ of what the controller read and did
    live: tuple[str, int] | None = None      # serve the run to Foxglove on (host, port) (pico_cli.live)


def planning_state(controller) -> str:
    """The controller's planning state now ('' if it has none): the planning's output of a tree controller, the
    seed strategy's own state."""
    plan = getattr(controller, "plan", None)
    if plan is not None:
        return str(plan.state)
    wm = getattr(controller, "world_model", None)
    return str(getattr(wm, "state", "") or "")


class RunWatch:
    """The tick hook of a robot run: the planning states with their times, speech on stdout, the run's end on
    the final state or after ``duration_s`` of the robot's clock."""

    def __init__(self, controller, robot, duration_s: float | None, stream=None) -> None:
        self.controller, self.robot, self.duration_s = controller, robot, duration_s
        self.stream = stream if stream is not None else sys.stdout
        self.states: list[list] = []

    def __call__(self, cmd: Command) -> None:
        now = self.robot.now()
        state = planning_state(self.controller)
        if not self.states or self.states[-1][1] != state:
            self.states.append([round(now, 3), state])
        for text in cmd.say:
            print(f"  said at {now:.1f} s: {text}", file=self.stream, flush=True)
        if state == FINAL_STATE:
            self.robot.request_stop(FINISHED)
        elif self.duration_s is not None and now >= self.duration_s:
            self.robot.request_stop(DURATION)


def controller_options(req: RobotRunRequest) -> dict:
    """The task's own options for the controller: the hospital's map folder, hint and prior map."""
    if req.task != "hospital":
        if req.map_file is not None or req.hint is not None:
            raise UserError("--map and --hint are options of the hospital task")
        return {}
    options: dict[str, Any] = {"map_dir": req.out_dir, "hint": req.hint}
    if req.map_file is not None:
        from pico_bt.tasks.hospital.mapfile.save import MapError, load_saved_map
        try:
            prior = load_saved_map(req.map_file)
        except MapError as exc:
            raise UserError(f"--map: {exc}") from None
        start = np.zeros(3)
        if req.start_parked:
            if prior.parked_pose is None:
                raise UserError(f"--start-parked: {req.map_file} has no parked_pose "
                                "(the run that saved it did not park)")
            start = prior.parked_pose.copy()
        options.update(prior_map=prior, start_pose=start)
        req.notes.append(f"second program: {req.map_file} is the only memory; starting at "
                         f"{'its parked pose' if req.start_parked else 'its origin'}")
    return options


def run_on_robot(req: RobotRunRequest) -> dict:
    """Run ``req`` on the ROS 2 robot until it ends and return the report (also written to ``out_dir``).

    Ctrl-C and SIGTERM are requests to stop from before the robot link exists
    until the report is written, so an interrupt at any moment ends the run
    the same way: zero Twist, report.
    """
    from pico_bt.robot.ros2.bridge import RobotSilent, Ros2Robot
    from pico_bt.robot.ros2.config import domain_id

    domain = req.domain if req.domain is not None else domain_id(req.configs.robot.ros2)   # a bad one: refused now
    options = controller_options(req)
    out = req.out_dir
    if out is not None:
        check_out_dir(out, robot_output_names(req.task))
    request_stop = PendingStop()

    with stop_on_signals(request_stop):
        controller = trees.build_controller(req.task, req.strategy, req.configs.controller, **options)
        if out is not None:
            out.mkdir(parents=True, exist_ok=True)
        robot = Ros2Robot(req.configs.robot.ros2, domain=domain)
        request_stop.attach(robot)
        watch = RunWatch(controller, robot, req.duration_s, req.progress)
        errors: list[str] = []
        observers, files = robot_observers(req, controller)
        try:
            driven = _drive_robot(req, controller, robot, watch, errors, RobotSilent, observers)
            report = robot_report(req, controller, robot, watch, driven, errors, req.notes)
            report.update({k: v for k, v in files.items() if k != "live"})
            for observer in observers:
                observer.on_end(RunEnd(report["robot_time_s"], driven.beliefs if driven is not None else None,
                                       report))
        except BaseException:
            for observer in observers:
                close = getattr(observer, "close", None)
                if callable(close):
                    close()
            raise
        if out is not None:
            write_report(out, report)
    return report


def robot_observers(req: RobotRunRequest, controller, stream=None) -> tuple[list, dict[str, str]]:
    """The logs and the live view a robot run asked for, observing its loop, and the files they write.

    On a robot there is no ground truth: ``run.mcap`` holds what the controller read and believed (scans drawn
    as their messages say), ``run.bag/`` the scans and odometry it read and the commands it sent, stamped on
    the robot's clock, as :mod:`pico_cli.attach` writes them for a simulated run."""
    from pico_cli.bags import BagWriter, custom_data
    from pico_cli.runlog import open_run_log, tree_status

    observers, files = [], {}
    hz = req.configs.sim.render.log_scene_hz

    def status() -> str | None:
        return tree_status(controller)
    out = req.out_dir
    if req.log and out is not None:
        observers.append(open_run_log(out / "run.mcap", hz, tree_status=status))
        observers.append(BagWriter(out / "run.bag", record_reads=True,
                                   custom=custom_data(req.task, req.strategy, req.configs.controller, req.hint)))
        files.update(log=str(out / "run.mcap"), bag=str(out / "run.bag"))
    if req.live is not None:
        from pico_cli.live import LiveView
        host, port = req.live
        live = LiveView(host, port, hz, tree_status=status)
        observers.append(live)
        files["live"] = f"ws://{host}:{live.port}"
        print(f"live: serving the run on ws://{host}:{live.port} (Foxglove: Open connection, Foxglove WebSocket)",
              file=stream if stream is not None else sys.stderr, flush=True)
    return observers, files


def _drive_robot(req: RobotRunRequest, controller, robot, watch: RunWatch, errors: list[str],
                 silent: type[Exception], observers=()) -> Driven | None:
    """Wait for the robot, run the loop on it, close the link (a zero Twist last) however it ends."""
    def on_error() -> None:
        errors.append(ERROR)

    try:
        try:
            robot.wait_for_robot()
        except silent as exc:
            print(f"pico: {exc}", file=sys.stderr)
            robot.request_stop(NO_MESSAGES)
        if robot.stop_reason is None:
            return drive(robot, controller, loop_rate_hz(controller, req.configs), watch, on_error, req.notes,
                         observers)
        if callable(getattr(controller, "close", None)):
            controller.close()
        return None
    finally:
        robot.close()


def robot_output_names(task: str) -> list[str]:
    """The files a robot run writes into its folder: report.json, and the hospital's saved map."""
    names = ["report.json"]
    if task == "hospital":
        from pico_bt.tasks.hospital.mapfile.save import MAP_FILE, MAP_PICTURE
        names += [MAP_FILE, MAP_PICTURE]
    return names


def outcome_of(controller, robot, errors: list[str]) -> str:
    """What the controller concluded, or why the run ended before it could."""
    if errors:
        return ERROR
    reason = robot.stop_reason
    if reason == FINISHED:
        hospital = getattr(controller, "hospital", None)
        if hospital is not None and not getattr(hospital, "object_found", False):
            return GAVE_UP
        return FINISHED
    return reason or "closed"


def robot_report(req: RobotRunRequest, controller, robot, watch: RunWatch, driven: Driven | None,
                 errors: list[str], notes: list[str]) -> dict:
    """A robot run's report.json: what the controller knows and what the interface saw; no ground truth."""
    outcome = outcome_of(controller, robot, errors)
    bridge = robot.report_fields()
    report: dict[str, Any] = {"task": req.task, "robot": "ros2", "strategy": req.strategy, "outcome": outcome,
                              "success": outcome == FINISHED, "robot_time_s": bridge.pop("robot_time_s")}
    if robot.silent_topic is not None:
        notes.append(f"the robot went silent: nothing on {robot.silent_topic} for "
                     f"{req.configs.robot.ros2.silence_wall_s:g} s")
    report["spoken"] = [text for _t, text in robot.spoken]
    report["spoken_at"] = [[round(t, 3), text] for t, text in robot.spoken]
    report["planning_states"] = watch.states
    if driven is not None:
        report.update(controller_fields(controller, driven))
        wall = driven.wall_s
        report["realtime_factor"] = round(report["robot_time_s"] / wall, 2) if wall > 0 else None
    report.update(bridge)
    beliefs = driven.beliefs if driven is not None else None
    if beliefs is not None:
        report["pose_belief"] = [round(float(v), 4) for v in beliefs.pose]
        if beliefs.odometry_pose is not None:
            report["odometry_pose"] = [round(float(v), 4) for v in beliefs.odometry_pose]
    if req.task == "hospital":
        report.update(hospital_beliefs(controller, req))
    if notes:
        report["notes"] = notes
    return json_safe(report)


def hospital_beliefs(controller, req: RobotRunRequest) -> dict:
    """The hospital's own fields on a robot: the saved map's file, the planning log, and what the controller
    believes of parking and the object (no score: nothing on a robot knows the truth)."""
    from pico_bt.tasks.hospital.mapfile.save import MAP_FILE

    out = req.out_dir
    fields: dict[str, Any] = {"map_file": MAP_FILE if out is not None and (out / MAP_FILE).exists() else None,
                              "second_program": req.map_file is not None}
    hm = getattr(controller, "hospital", None)
    if hm is not None:
        parked = hm.parking.parked_pose
        fields["believed"] = {"parked_pose": None if parked is None else [round(float(v), 4) for v in parked],
                              "object_found": bool(hm.object_found),
                              "rooms": [r.name for r in hm.rooms]}
    log = getattr(controller, "planning_log", None)
    if log is not None:
        fields["planning_log"] = [[t, text] for t, text in log]
    return fields


def print_robot_summary(report: dict, out_dir: Path | None, stream=None) -> None:
    """The few lines a user reads after a robot run."""
    stream = stream if stream is not None else sys.stdout
    for note in report.get("notes", []):
        print(f"note: {note}", file=stream)
    m = report.get("messages", {})
    print(f"{report['task']} on ROS 2 (domain {report.get('domain_id')}, {report.get('clock')} clock): "
          f"{report['outcome']} after {report['robot_time_s']:.1f} s of the robot's time", file=stream)
    if "tick_ms" in report:
        t = report["tick_ms"]
        print(f"controller tick p50 {t['p50']:.2f} ms, p99 {t['p99']:.2f} ms over {report['ticks']} ticks; "
              f"wall time {report['wall_time_s']:.1f} s", file=stream)
    rates = ", ".join(f"{role} {m[role]['received']} ({m[role]['rate_hz']} Hz)"
                      for role in ("laser", "odometry", "clock") if role in m and m[role]["received"])
    if rates:
        print(f"received {rates}; sent {m['cmd_vel']['sent']} Twists "
              f"({m['cmd_vel']['zeroed_while_stale']} zeroed while the sensors were stale)", file=stream)
    lat = report.get("scan_to_command_ms")
    if lat:
        print(f"scan stamp to command p50 {lat['p50']:.1f} ms, p99 {lat['p99']:.1f} ms", file=stream)
    if report.get("map_file"):
        print(f"map {report['map_file']} and map.png", file=stream)
    if out_dir is not None:
        print(f"wrote {out_dir / 'report.json'}", file=stream)
