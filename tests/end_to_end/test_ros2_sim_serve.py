"""pico sim serve: the simulator as a ROS 2 robot over real DDS on loopback, scored as pico run scores it;
and the two processes, sim serve and pico run --robot ros2, through a whole task."""
from __future__ import annotations

import io
import json
import signal
import subprocess
import sys
import threading
import time
from dataclasses import replace

import pytest

from ros2_robot import CommandListener, FakeController, dds_env, fresh_domain  # noqa: E402  (skips without DDS)
from hospital_scenes import tiny_hospital  # noqa: E402

from pico_cli.configs import load_configs  # noqa: E402
from sim.config import ServeConfig  # noqa: E402
from sim.serve import SimServer  # noqa: E402
from sim.simulator import Simulator  # noqa: E402
from sim.world import load_world, save_world  # noqa: E402

#: every test here runs the served simulator over DDS in real time
pytestmark = pytest.mark.slow

ROOM = {"name": "open-room", "task": "escape-room",
        "points": [{"x": -3, "y": -3}, {"x": 3, "y": -3}, {"x": 3, "y": 3}, {"x": -3, "y": 3}],
        "walls": [[0, 1], [1, 2], [2, 3], [3, 0]], "start": {"x": -1.0, "y": 0.0, "a": 0.0}}


@pytest.fixture
def open_room(tmp_path):
    path = tmp_path / "open-room.json"
    path.write_text(json.dumps(ROOM))
    return path


def _serve_process(domain: int, out, *args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "pico_cli.main", "sim", "serve", *args, "--out", str(out)],
                            env=dds_env(domain), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _finish(proc: subprocess.Popen, timeout_s: float) -> tuple[str, str]:
    try:
        return proc.communicate(timeout=timeout_s)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_the_served_robot_holds_the_last_twist_and_hears_what_is_said(open_room):
    domain = fresh_domain()
    configs = load_configs(None)
    sim = Simulator(load_world(open_room), configs.sim, seed=0, task="escape-room")
    said = io.StringIO()
    server = SimServer(sim, configs.robot.ros2, ServeConfig(speed=4.0), domain=domain, stream=said)
    ctl = FakeController(domain)
    runner = threading.Thread(target=lambda: server.wait_for_reader() and server.run(), daemon=True)
    try:
        runner.start()
        assert ctl.wait_for_scans(3)
        ctl.send(0.2, 0.0, 0.0)                 # one command, then nothing: it holds, as on PICO
        ctl.say("hello there")
        time.sleep(1.0)                          # 4 s of simulated time
        server.request_stop("interrupted")
        runner.join(timeout=10)
    finally:
        ctl.close()
        server.close()
    xs = [x for x, _y, _a, _t in ctl.odometry]
    assert xs[-1] - xs[0] > 0.4                 # about 0.2 m/s for most of 4 s, on the one Twist
    assert "said at" in said.getvalue() and "hello there" in said.getvalue()
    assert sim.spoken and sim.spoken[0][1] == "hello there"
    assert sim.outcome == "interrupted"
    fields = server.report_fields()
    assert fields["messages"]["cmd_vel"]["received"] == 1 and fields["messages"]["laser"]["sent"] > 10


def test_stamps_on_the_wire_are_the_simulated_time_and_clock_carries_it(open_room):
    domain = fresh_domain()
    configs = load_configs(None)
    sim = Simulator(load_world(open_room), configs.sim, seed=0, task="escape-room")
    server = SimServer(sim, configs.robot.ros2, ServeConfig(speed=5.0), domain=domain,
                       stream=io.StringIO())
    ctl = FakeController(domain)
    runner = threading.Thread(target=lambda: server.wait_for_reader() and server.run(), daemon=True)
    try:
        runner.start()
        assert ctl.wait_for_scans(60)
        server.request_stop("interrupted")
        runner.join(timeout=10)
    finally:
        ctl.close()
        server.close()
    stamps = [t for *_p, t in ctl.odometry]
    steps = [(b - a) / 1e9 for a, b in zip(stamps, stamps[1:])]
    # odometry at 30 Hz of simulated time, whatever the speed: 1/30 s apart in whole physics steps (1/120 s)
    assert all(abs(d * 120 - round(d * 120)) < 1e-6 and 0.0 < d <= 0.05 for d in steps)
    assert sum(steps) / len(steps) == pytest.approx(1 / 30, rel=0.05)


def test_after_the_end_the_robot_stands_publishing_and_what_comes_in_counts_for_nothing(open_room):
    domain = fresh_domain()
    configs = load_configs(None)
    sim_cfg = replace(configs.sim, rules=replace(configs.sim.rules, time_limit_escape_s=2.0))
    sim = Simulator(load_world(open_room), sim_cfg, seed=0, task="escape-room")
    server = SimServer(sim, configs.robot.ros2, ServeConfig(speed=4.0, linger_wall_s=1.0), domain=domain,
                       stream=io.StringIO())
    ctl = FakeController(domain)
    runner = threading.Thread(target=lambda: server.wait_for_reader() and server.run(), daemon=True)
    try:
        runner.start()
        assert ctl.wait_for_scans(3)
        while sim.outcome is None:               # 2 s of simulated time: half a second of wall time
            time.sleep(0.01)
        ctl.send(0.3, 0.0, 0.0)
        ctl.say("I found the object!")
        runner.join(timeout=10)
    finally:
        ctl.close()
        server.close()
    assert sim.outcome == "timeout" and sim.spoken == []
    end_ns = server._stamp_ns(sim.time_s)
    after = [(x, y, t) for x, y, _a, t in ctl.odometry if t > end_ns]
    assert len(after) > 10                        # about 4 s of simulated time at 30 Hz, sent after the end
    assert len({(x, y) for x, y, _t in after}) == 1   # standing: the Twist after the end moved nothing
    assert server.report_fields()["messages"]["odometry"]["sent_after_end"] >= len(after)   # best effort: sent >= heard


def test_a_robot_left_standing_is_scored_stalled_with_report_and_picture(tmp_path, open_room):
    domain = fresh_domain()
    proc = _serve_process(domain, tmp_path / "served", "--world", str(open_room), "--speed", "25")
    ctl = FakeController(domain)                # a controller that listens and never commands
    try:
        out, err = _finish(proc, 60)
    finally:
        ctl.close()
    assert proc.returncode == 1, err
    report = json.loads((tmp_path / "served" / "report.json").read_text())
    assert report["outcome"] == "stalled" and report["sim_time_s"] == pytest.approx(30.0, abs=0.1)
    assert report["bumps"] == 0 and report["speed"] == 25.0
    assert (tmp_path / "served" / "run.png").stat().st_size > 0
    assert "served over ROS 2: stalled" in out


def test_sigterm_ends_the_served_run_with_its_report(tmp_path, open_room):
    domain = fresh_domain()
    proc = _serve_process(domain, tmp_path / "served", "--world", str(open_room))
    ctl = FakeController(domain)
    try:
        assert ctl.wait_for_scans(5)
        proc.send_signal(signal.SIGTERM)
        _out, err = _finish(proc, 30)
    finally:
        ctl.close()
    assert proc.returncode == 1 and "Traceback" not in err
    report = json.loads((tmp_path / "served" / "report.json").read_text())
    assert report["outcome"] == "interrupted" and report["success"] is False
    assert (tmp_path / "served" / "run.png").exists()


def test_two_processes_finish_the_escape_room_with_no_bump(tmp_path):
    """pico sim serve and pico run --robot ros2, each its own process, through the built-in escape room at
    three times real time (the controller follows /clock); the robot run's --log is a bag pico replay reads."""
    domain = fresh_domain()
    quick = tmp_path / "quick.toml"
    quick.write_text("[robot.ros2]\nsilence_wall_s = 1.0\n")
    listener = CommandListener(domain)
    server = _serve_process(domain, tmp_path / "served", "escape-room", "--speed", "3", "--log")
    robot = subprocess.Popen([sys.executable, "-m", "pico_cli.main", "run", "escape-room", "--robot", "ros2",
                              "--config", str(quick), "--out", str(tmp_path / "robot"), "--log"],
                             env=dds_env(domain), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        served_out, served_err = _finish(server, 120)
        robot_out, robot_err = _finish(robot, 60)
        time.sleep(0.2)
    finally:
        listener.close()
    served = json.loads((tmp_path / "served" / "report.json").read_text())
    driven = json.loads((tmp_path / "robot" / "report.json").read_text())
    assert server.returncode == 0, served_err
    assert served["outcome"] == "finished" and served["bumps"] == 0
    assert served["messages"]["cmd_vel"]["received"] > 100
    assert driven["outcome"] == "robot_silent" and robot.returncode == 1, robot_err   # the served run ended
    assert driven["clock"] == "robot /clock"
    assert [s for _t, s in driven["planning_states"]][-1] == "Traverse_Corridor"
    assert driven["messages"]["laser"]["rate_hz"] == pytest.approx(30.0, rel=0.1)     # 30 Hz of simulated time
    assert driven["scan_to_command_ms"]["p50"] > 0
    assert listener.twists and listener.twists[-1] == (0.0, 0.0, 0.0)
    assert driven["bag"].endswith("run.bag") and (tmp_path / "robot" / "run.mcap").exists()
    replayed = subprocess.run([sys.executable, "-m", "pico_cli.main", "replay", driven["bag"],
                               "--out", str(tmp_path / "replay")], capture_output=True, text=True, timeout=120)
    assert replayed.returncode == 0, replayed.stderr
    assert "scans on /pico/laser" in replayed.stdout and (tmp_path / "replay" / "replay.png").exists()
    # the served robot's own log: every scan it published, on simulated time
    assert served["bag"].endswith("run.bag") and (tmp_path / "served" / "run.mcap").exists()
    robot_side = subprocess.run([sys.executable, "-m", "pico_cli.main", "replay", served["bag"],
                                 "--out", str(tmp_path / "replay-served")], capture_output=True, text=True, timeout=120)
    assert robot_side.returncode == 0, robot_side.stderr
    assert f"{served['messages']['laser']['sent']} scans on /pico/laser" in robot_side.stdout


@pytest.mark.slow
def test_two_processes_do_the_whole_hospital_and_its_second_program_from_the_saved_map(tmp_path):
    """Explore, park, map, find the object over DDS; then a second pair of processes: the robot served parked
    where the first run truly parked, the controller starting from the map the first robot run saved. In the
    tiny hospital (a hallway, one room), whose mission takes about a minute of simulated time: what goes over
    the wire is the same in every hospital, and the built-in one would take three."""
    world = save_world(tiny_hospital(), tmp_path / "tiny-hospital.json")

    def pair(name: str, serve_args: list[str], run_args: list[str]) -> tuple[dict, dict]:
        domain = fresh_domain()
        server = _serve_process(domain, tmp_path / f"{name}-served", "hospital", "--world", str(world),
                                "--speed", "3", *serve_args)
        robot = subprocess.Popen([sys.executable, "-m", "pico_cli.main", "run", "hospital", "--robot", "ros2",
                                  *run_args, "--out", str(tmp_path / f"{name}-robot")],
                                 env=dds_env(domain), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        _finish(server, 600)
        _out, err = _finish(robot, 60)
        assert server.returncode == 0 and robot.returncode == 0, err
        return (json.loads((tmp_path / f"{name}-served" / "report.json").read_text()),
                json.loads((tmp_path / f"{name}-robot" / "report.json").read_text()))

    served, driven = pair("first", [], [])
    assert served["explored"] and served["parked"] and served["object_found"] and served["bumps"] == 0
    assert driven["outcome"] == "finished" and driven["spoken"] == ["I am parked!", "I found the object!"]
    assert driven["map_file"] == "HospitalRoom.json" and driven["believed"]["object_found"]
    parked = ",".join(str(v) for v in served["parked_pose"])
    saved = tmp_path / "first-robot" / "HospitalRoom.json"
    served2, driven2 = pair("second", ["--start", parked, "--parked"], ["--map", str(saved), "--start-parked"])
    assert served2["outcome"] == "finished" and served2["object_found"] and served2["bumps"] == 0
    assert driven2["outcome"] == "finished" and driven2["second_program"] is True
