"""The ROS 2 robot interface over real DDS on loopback, against a fake robot: stamps and the robot's clock, late,
stale and absent sensors, a robot that goes silent, Ctrl-C at any moment, and topic settings that do not fit."""
from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from dataclasses import replace

import numpy as np
import pytest

from ros2_robot import FakeRobot, dds_env, fresh_domain  # noqa: E402  (skips without cyclonedds)

from pico_bt.robot.ros2.bridge import Ros2Robot  # noqa: E402
from pico_bt.robot.ros2.config import Ros2Config, domain_id  # noqa: E402
from pico_cli import main as cli  # noqa: E402
from pico_cli.configs import load_configs  # noqa: E402
from pico_cli.robot_run import RobotRunRequest, run_on_robot  # noqa: E402

#: every test here talks DDS in real time (seconds of waiting each)
pytestmark = pytest.mark.slow

ZERO = (0.0, 0.0, 0.0)


@pytest.fixture
def link():
    """A fake robot and a bridge on a fresh domain; both closed after the test, whatever happens."""
    made = []

    def make(cfg: Ros2Config | None = None, clock: bool = False) -> tuple[FakeRobot, Ros2Robot]:
        domain = fresh_domain()
        robot = FakeRobot(domain, clock=clock)
        made.append(robot)
        bridge = Ros2Robot(cfg or Ros2Config(first_message_wall_s=5.0), domain=domain)
        made.append(bridge)
        robot.wait_matched()
        return robot, bridge

    yield make
    for thing in reversed(made):
        thing.close()


def _until(condition, timeout_s: float = 5.0) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(0.01)
    return False


def test_on_the_robots_clock_stamps_and_the_interface_time_are_the_robots_time(link):
    robot, bridge = link(clock=True)
    robot.publish(5.0, stamp_age_s=0.2, odometry_age_s=0.3)      # a scan 0.2 s old, odometry 0.3 s old
    bridge.wait_for_robot()
    assert bridge.now() == 0.0                                   # the robot's time at the start is our zero
    laser, odom = bridge.read_laser_data(), bridge.read_odometry_data()
    assert laser.timestamp == pytest.approx(-0.2, abs=1e-9)
    assert odom.timestamp == pytest.approx(-0.3, abs=1e-9)       # late odometry keeps its own stamp
    assert bridge.read_laser_data() is None and bridge.read_odometry_data() is None   # each message once
    robot.publish(6.5, laser=False, odometry=False)
    assert _until(lambda: bridge.now() == pytest.approx(1.5, abs=1e-9))
    assert bridge.report_fields()["clock"] == "robot /clock"


def test_the_loop_sleeps_on_the_robots_clock_when_it_runs_five_times_faster(link):
    robot, bridge = link(clock=True)
    robot.start(rate_hz=100.0, speed=5.0)
    bridge.wait_for_robot()
    t0 = bridge.now()
    bridge.clock.sleep(2.0)
    assert bridge.now() >= t0 + 2.0
    assert bridge.ok()


def test_without_a_clock_stamps_are_this_computers_time_on_the_interface_clock(link):
    robot, bridge = link(Ros2Config(use_clock="never", first_message_wall_s=5.0))
    robot.publish(stamp_age_s=0.25)
    bridge.wait_for_robot()
    laser = bridge.read_laser_data()
    assert bridge.now() - laser.timestamp == pytest.approx(0.25, abs=0.1)
    assert bridge.report_fields()["clock"] == "wall"


def test_a_clock_topic_that_says_nothing_is_no_clock_after_the_grace(link):
    robot, bridge = link(Ros2Config(clock_grace_wall_s=0.3, first_message_wall_s=5.0), clock=True)
    robot.clock = False                              # its /clock writer is there, and silent; stamps: wall time
    robot.publish()
    bridge.wait_for_robot()
    assert bridge.report_fields()["clock"] == "wall"
    assert bridge.now() - bridge.read_laser_data().timestamp == pytest.approx(0.0, abs=0.5)


def test_stamps_set_to_arrival_ignore_a_robot_clock_that_is_an_hour_off(link):
    robot, bridge = link(Ros2Config(use_clock="never", stamps="arrival", first_message_wall_s=5.0))
    robot.publish(stamp_age_s=3600.0)
    bridge.wait_for_robot()
    assert abs(bridge.now() - bridge.read_laser_data().timestamp) < 0.5


def test_fresh_sensors_let_the_command_through_and_stale_ones_send_a_zero_twist_instead(link):
    robot, bridge = link(Ros2Config(stale_s=0.5, first_message_wall_s=5.0), clock=True)
    robot.publish(5.0, odometry_age_s=0.3)             # odometry late by its stamp, but it just arrived
    bridge.wait_for_robot()
    bridge.send_base_reference(0.2, 0.0, 0.1)
    robot.publish(5.6, laser=False, odometry=False)    # the robot's time moves on, no sensor for 0.6 s
    assert _until(lambda: bridge.now() == pytest.approx(0.6, abs=1e-9))
    bridge.send_base_reference(0.2, 0.0, 0.1)
    assert robot.wait_for_twists(3)
    assert robot.twists()[:3] == [ZERO, (0.2, 0.0, 0.1), ZERO]   # first the stand-still, then through, then held
    assert bridge.commands_zeroed == 1


def test_a_robot_without_odometry_gets_one_line_naming_what_is_missing_and_what_is_there(capsys, tmp_path):
    domain = fresh_domain()
    robot = FakeRobot(domain)
    try:
        robot.start(odometry=False)
        configs = load_configs(None)
        configs.robot.ros2 = replace(configs.robot.ros2, first_message_wall_s=2.0)
        report = run_on_robot(RobotRunRequest(task="escape-room", configs=configs, out_dir=tmp_path / "run",
                                              domain=domain))
        assert robot.wait_for_twists(2)
    finally:
        robot.close()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nothing on /pico/odom (nav_msgs/msg/Odometry)" in err[0]
    assert "/pico/laser (sensor_msgs/msg/LaserScan)" in err[0].split("published:")[1]
    assert report["outcome"] == "no_messages" and report["success"] is False
    assert json.loads((tmp_path / "run" / "report.json").read_text())["outcome"] == "no_messages"
    assert robot.twists()[-1] == ZERO and set(robot.twists()) == {ZERO}


def test_a_robot_that_stops_publishing_mid_run_is_stopped_and_the_run_ends(tmp_path):
    domain = fresh_domain()
    robot = FakeRobot(domain)
    try:
        robot.start(for_s=3.0)
        configs = load_configs(None)
        configs.robot.ros2 = replace(configs.robot.ros2, silence_wall_s=1.5, stale_s=0.5)
        report = run_on_robot(RobotRunRequest(task="escape-room", configs=configs, out_dir=tmp_path / "run",
                                              domain=domain))
        time.sleep(0.2)
    finally:
        robot.close()
    with robot._lock:
        twists = list(robot.received.twists)
    moving = [c for _w, c in twists if c != ZERO]
    after = [c for w, c in twists if w > robot.stopped_at + 0.8]   # the guard's 0.5 s, and delivery
    assert moving, "the controller never asked to move: the test shows nothing"
    assert after and set(after) == {ZERO}
    assert report["outcome"] == "robot_silent" and "/pico/laser" in report["notes"][-1]
    assert report["messages"]["laser"]["received"] > 0


def _robot_run_process(domain: int, out, config=None) -> subprocess.Popen:
    args = [sys.executable, "-m", "pico_cli.main", "run", "escape-room", "--robot", "ros2", "--out", str(out)]
    if config is not None:
        args += ["--config", str(config)]
    return subprocess.Popen(args, env=dds_env(domain), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.mark.parametrize("signum, delay_s, robot_speaks", [
    pytest.param(signal.SIGINT, None, False, id="SIGINT-waiting-for-the-robot"),
    pytest.param(signal.SIGINT, 0.0, True, id="SIGINT-as-the-loop-starts"),
    pytest.param(signal.SIGINT, 0.37, True, id="SIGINT-after-0.37s"),
    pytest.param(signal.SIGINT, 1.21, True, id="SIGINT-after-1.21s"),
    pytest.param(signal.SIGTERM, 0.83, True, id="SIGTERM-after-0.83s"),
])
def test_an_interrupt_at_any_moment_ends_the_run_with_a_zero_twist_last(tmp_path, signum, delay_s, robot_speaks):
    domain = fresh_domain()
    robot = FakeRobot(domain)
    proc = None
    try:
        if robot_speaks:
            robot.start()
        proc = _robot_run_process(domain, tmp_path / "run")
        assert robot.wait_for_twists(1 if delay_s is None else 2), "the bridge never spoke"
        if delay_s:
            time.sleep(delay_s)
        proc.send_signal(signum)
        _out, err = proc.communicate(timeout=30)
        time.sleep(0.2)
    finally:
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.wait()
        robot.close()
    assert proc.returncode == 1 and "Traceback" not in err, f"exit {proc.returncode}: {err}"
    assert robot.twists()[-1] == ZERO
    report = json.loads((tmp_path / "run" / "report.json").read_text())
    assert report["outcome"] == "interrupted"


@pytest.mark.parametrize("delay_s", [0.2, 1.0, 2.5])
def test_an_interrupt_while_the_program_starts_sends_nothing_or_a_zero_twist_last(tmp_path, delay_s):
    """Before the link exists nothing can be sent (Python's own Ctrl-C ends the program); once it exists the run
    ends as any interrupted run does."""
    domain = fresh_domain()
    robot = FakeRobot(domain)
    robot.start()
    proc = None
    try:
        proc = _robot_run_process(domain, tmp_path / "run")
        time.sleep(delay_s)
        proc.send_signal(signal.SIGINT)
        _out, err = proc.communicate(timeout=30)
        time.sleep(0.3)
    finally:
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.wait()
        robot.close()
    if proc.returncode in (130, -signal.SIGINT):  # interrupted before the link (even in Python's own start-up,
        assert robot.twists() == []               # before pico's code runs: its traceback): nothing was sent
    else:
        assert proc.returncode == 1 and "Traceback" not in err, f"exit {proc.returncode}: {err}"
        assert robot.twists()[-1] == ZERO
        assert json.loads((tmp_path / "run" / "report.json").read_text())["outcome"] == "interrupted"


@pytest.mark.parametrize("table, words", [
    ('laser_topic = "/pico//laser"', "laser_topic"),
    ('laser_topic = "/2018/laser"', "starts with a digit"),
    ('cmd_vel_topic = "~/cmd_vel"', "substitutions"),
    ('lazer_topic = "/scan"', "unknown setting"),
    ('odometry_topic = "/pico/laser"', "share one topic"),
    ('namespace = "pico"', "absolute"),
    ('use_clock = "sometimes"', "not one of"),
])
def test_topic_settings_that_do_not_fit_are_one_line_and_exit_status_2(tmp_path, capsys, table, words):
    cfg = tmp_path / "robot.toml"
    cfg.write_text(f"[robot.ros2]\n{table}\n")
    assert cli.main(["run", "escape-room", "--robot", "ros2", "--config", str(cfg), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0]
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("argv, words", [
    (["--preset", "turtle"], "no preset 'turtle' (known: course-ros2, generic, pico-2018)"),
    (["--world", "x.json"], "--world is an option of a simulated run"),
    (["--seed", "3"], "--seed is an option of a simulated run"),
    (["--start-parked"], "--start-parked needs --map"),
])
def test_options_a_robot_run_cannot_take_are_one_line_and_exit_status_2(tmp_path, capsys, argv, words):
    assert cli.main(["run", "escape-room", "--robot", "ros2", "--out", str(tmp_path / "r"), *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0]


def test_a_ros_domain_id_that_is_no_domain_is_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", "pico")
    assert cli.main(["run", "escape-room", "--robot", "ros2", "--out", str(tmp_path / "r")]) == 2
    assert "ROS_DOMAIN_ID='pico'" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()
    assert domain_id(Ros2Config(), {"ROS_DOMAIN_ID": "42"}) == 42 and domain_id(Ros2Config(), {}) == 0
    assert domain_id(Ros2Config(domain_id=7), {"ROS_DOMAIN_ID": "42"}) == 7


@pytest.mark.parametrize("preset, topics", [
    ("course-ros2", {"laser": "/scan", "odometry": "/odometry/filtered", "cmd_vel": "/cmd_vel", "speak": "/speak"}),
    ("generic", {"laser": "/scan", "odometry": "/odom", "cmd_vel": "/cmd_vel", "speak": "/speak"}),
    ("pico-2018", {"laser": "/pico/laser", "odometry": "/pico/odom", "cmd_vel": "/pico/cmd_vel",
                   "speak": "/pico/speak"}),
])
def test_the_shipped_presets_name_their_robots_topics_and_a_config_file_still_wins(tmp_path, preset, topics):
    from pico_bt.robot.ros2.names import resolve
    cfg = load_configs(None, preset).robot.ros2
    assert {r: resolve(n, cfg.namespace) for r, n in cfg.topics().items() if r in topics} == topics
    mine = tmp_path / "mine.toml"
    mine.write_text('[robot.ros2]\nnamespace = "/pico"\n')
    if preset == "course-ros2":                      # relative names move with the namespace
        assert resolve(load_configs(mine, preset).robot.ros2.laser_topic, "/pico") == "/pico/scan"


def test_a_laser_mounted_upside_down_reaches_the_controller_mirrored(link):
    robot, bridge = link(Ros2Config(laser_upside_down=True, first_message_wall_s=5.0))
    robot.publish()
    bridge.wait_for_robot()
    laser = bridge.read_laser_data()
    np.testing.assert_array_equal(laser.ranges, np.asarray(robot.scan.ranges, np.float32)[::-1])
    assert laser.angle_min == pytest.approx(-robot.scan.angle_max, abs=1e-6)


def test_a_controller_that_raises_on_the_robot_is_an_error_with_the_robot_stopped(tmp_path, monkeypatch, capsys):
    import pico_cli.robot_run as robot_run
    build = robot_run.trees.build_controller

    def breaking(*args, **kwargs):
        controller = build(*args, **kwargs)
        ticks = {"n": 0}
        tick = controller.tick

        def tick_then_raise(*a):
            ticks["n"] += 1
            if ticks["n"] > 10:
                raise RuntimeError("a bug in the controller")
            return tick(*a)
        controller.tick = tick_then_raise
        return controller

    monkeypatch.setattr(robot_run.trees, "build_controller", breaking)
    domain = fresh_domain()
    robot = FakeRobot(domain)
    try:
        robot.start()
        report = run_on_robot(RobotRunRequest(task="escape-room", configs=load_configs(None),
                                              out_dir=tmp_path / "run", domain=domain))
        time.sleep(0.2)
    finally:
        robot.close()
    assert report["outcome"] == "error" and report["ticks"] == 10
    assert "RuntimeError: a bug in the controller" in capsys.readouterr().err   # a bug keeps its traceback
    assert robot.twists()[-1] == ZERO


def test_every_robot_setting_has_a_unit_and_a_meaning():
    from pico_bt.common.params import check_all_documented
    from pico_bt.robot.config import RobotConfig
    assert check_all_documented(RobotConfig()) == []
