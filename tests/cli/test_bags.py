"""Recordings in and out: run.bag (a ROS 2 bag) written by a run, read back with rosbags, and replayed open loop
through a fresh controller, which must send the run's commands tick for tick; ROS 1 and sqlite3 bags; bad bags.

The robot of the main scenario carries the real PICO laser of 2019 (sim/presets/pico2019.toml: 1081 beams over
+-2.356 rad, 0.023-60 m, 40 Hz, five beams seeing the robot at about 0.11 m), so the bag holds two scans for
every tick of the 20 Hz loop and the replay must hand each tick the newest.
"""
from __future__ import annotations

import csv
import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from paths import REPO
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

import trees
from pico_bt.robot.loop import LoopStats, RunEnd, run_loop
from pico_cli.bags import (BagWriter, PublishedMessages, _FolderPath, custom_data, read_bag)
from pico_cli.configs import load_configs
from pico_cli.main import main
from pico_cli.run import RunRequest, run_task
from sim.builtin import builtin_world_path
from sim.simulator import Simulator
from sim.world import load_world

PRESET = REPO / "sim" / "presets" / "pico2019.toml"
JAZZY = get_typestore(Stores.ROS2_JAZZY)


def _configs(time_limit_s: float):
    configs = load_configs(PRESET)
    configs.sim = replace(configs.sim, rules=replace(configs.sim.rules, time_limit_escape_s=time_limit_s))
    return configs


@pytest.fixture(scope="module")
def run_2019(tmp_path_factory):
    """The built-in escape room with the 2019 laser, 8 s of it (Scan, then on to the exit), pico run --log."""
    out = tmp_path_factory.mktemp("run2019")
    report = run_task(RunRequest(task="escape-room", configs=_configs(8.0), out_dir=out, log=True, pictures=False))
    return out, report


def _bag_messages(bag: Path) -> dict[str, list]:
    """Every message of a ROS 2 bag folder by topic: (record time [ns], deserialised message)."""
    out: dict[str, list] = {}
    with AnyReader([_FolderPath(bag)]) as reader:
        for conn, t, raw in reader.messages():
            out.setdefault(conn.topic, []).append((t, reader.deserialize(raw, conn.msgtype)))
    return out


@pytest.mark.slow
def test_run_bag_holds_every_scan_of_the_2019_laser_in_standard_ros2_types(run_2019):
    out, report = run_2019
    bag = out / "run.bag"
    assert report["bag"] == str(bag) and (bag / "metadata.yaml").exists()
    with AnyReader([_FolderPath(bag)]) as reader:
        types = {name: info.msgtype for name, info in reader.topics.items()}
    assert types == {"/pico/laser": "sensor_msgs/msg/LaserScan", "/pico/odom": "nav_msgs/msg/Odometry",
                     "/pico/cmd_vel": "geometry_msgs/msg/Twist", "/pico/speak": "std_msgs/msg/String",
                     "/pico/state": "std_msgs/msg/String", "/tf": "tf2_msgs/msg/TFMessage"}
    m = _bag_messages(bag)
    scans = m["/pico/laser"]
    first = scans[0][1]
    assert len(first.ranges) == 1081 and first.angle_min == pytest.approx(-2.356, abs=1e-3)
    assert first.angle_increment == pytest.approx(0.0043633, abs=1e-7) and first.angle_max == pytest.approx(2.356, abs=1e-3)
    assert (first.range_min, first.range_max) == pytest.approx((0.023, 60.0)) and first.scan_time == pytest.approx(0.025)
    assert np.all((first.ranges[:5] > 0.099) & (first.ranges[:5] < 0.121))       # the robot itself, at one end
    assert np.all(first.ranges[5:] > 0.2)
    # every published scan, 40 Hz on the sim clock (not the 20 Hz the loop reads), each stamped when it was taken
    times = np.array([t for t, _ in scans])
    assert np.allclose(np.diff(times), 25_000_000, atol=1)
    assert len(scans) == round(report["sim_time_s"] / 0.025)           # 0 s, 0.025 s, ... to the step the run ended in
    assert all(t == msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec for t, msg in scans)
    assert len(m["/pico/cmd_vel"]) == report["ticks"] and len(m["/tf"]) == report["ticks"] + 1
    assert [msg.data for _t, msg in m["/pico/state"]][:2] == ["Scan", "Go_To_Exit"]
    frames = {(tf.header.frame_id, tf.child_frame_id) for _t, msg in m["/tf"] for tf in msg.transforms}
    assert frames == {("odom", "base_link"), ("odom", "odometry"), ("world", "odom"), ("world", "truth")}


@pytest.mark.slow
def test_replaying_run_bag_sends_the_runs_commands_tick_for_tick(run_2019, tmp_path, capsys):
    out, report = run_2019
    code = main(["replay", str(out / "run.bag"), "--out", str(tmp_path / "replay"), "--video", str(tmp_path / "r.mp4")])
    printed = capsys.readouterr().out
    assert code == 0, printed
    summary = json.loads((tmp_path / "replay" / "replay.json").read_text())
    assert summary["task"] == "escape-room" and summary["ticks"] == report["ticks"]
    c = summary["recorded_commands"]
    assert c["compared"] == c["same"] == report["ticks"], c
    assert f"{report['ticks']} of {report['ticks']} ticks the same" in printed
    # independently of the replay's own comparison: the commands of ticks.csv against the bag's, in order
    with open(tmp_path / "replay" / "ticks.csv") as f:
        rows = list(csv.DictReader(f))
    sent = [(msg.linear.x, msg.linear.y, msg.angular.z) for _t, msg in _bag_messages(out / "run.bag")["/pico/cmd_vel"]]
    replayed = [(float(r["vx_m_s"]), float(r["vy_m_s"]), float(r["va_rad_s"])) for r in rows]
    assert len(replayed) == len(sent)
    assert np.max(np.abs(np.array(replayed) - np.array(sent))) < 1e-6
    assert max(abs(a) for a, _b, _c in sent) > 0.3                            # it drove: the check meant something
    # each tick got the newest of the two scans since the last: the one stamped at the tick's own time
    stamps = [float(r["laser_stamp_s"]) for r in rows]
    assert np.allclose(stamps, [float(r["t_s"]) for r in rows], atol=1e-9)
    for name in ("replay.png", "timeline.png"):
        assert (tmp_path / "replay" / name).stat().st_size > 10_000
    states = [s for _t, s in summary["states"]]
    assert states[:2] == ["Scan", "Go_To_Exit"]
    import cv2
    video = cv2.VideoCapture(str(tmp_path / "r.mp4"))
    assert int(video.get(cv2.CAP_PROP_FRAME_COUNT)) == math.ceil(report["ticks"] / 2)   # 10 frames/s, 20 ticks/s


@pytest.mark.slow
def test_a_replay_that_skipped_to_the_oldest_scan_would_be_caught(run_2019):
    """The tick-for-tick check is a real check: the same bag, each tick handed the oldest scan since the last
    (not the newest, as emc::IO would), does not give the run's commands."""
    from pico_cli import openloop

    out, _report = run_2019
    rec = read_bag(out / "run.bag")

    def oldest(rec, rate_hz):
        i = j = 0
        for t in openloop.tick_times_ns(rec, rate_hz):
            laser = odom = None
            if i < len(rec.lasers) and rec.lasers[i][0] <= t:
                laser = rec.lasers[i][1]
            while i < len(rec.lasers) and rec.lasers[i][0] <= t:
                i += 1
            while j < len(rec.odoms) and rec.odoms[j][0] <= t:
                odom = rec.odoms[j][1]
                j += 1
            yield int(t), laser, odom

    config = load_configs(PRESET).controller
    good = openloop.run_open_loop(rec, trees.build_controller("escape-room", "default", config), 20.0)
    assert openloop.compare_commands(good.ticks, rec.commands, 20.0)["first_different_tick"] is None
    bad = openloop.run_open_loop(rec, trees.build_controller("escape-room", "default", config), 20.0, pace=oldest)
    assert openloop.compare_commands(bad.ticks, rec.commands, 20.0)["first_different_tick"] is not None


def _record(bag: Path, seconds: float, **writer) -> list[tuple[float, float, float]]:
    """The built-in escape room (PICO 2018's laser) for ``seconds``, every published message into a bag; the
    commands sent."""
    configs = load_configs(None)
    configs.sim = replace(configs.sim, rules=replace(configs.sim.rules, time_limit_escape_s=seconds))
    world = load_world(builtin_world_path("escape-room"))
    sim = Simulator(world, configs.sim, seed=3, task="escape-room")
    ctl = trees.build_controller("escape-room", "default", configs.controller)
    w = BagWriter(bag, record_reads=False, custom=custom_data("escape-room", "default", configs.controller), **writer)
    io = PublishedMessages(sim, configs.sim.base.physics_step_s, [w])
    sent = []

    class Sent:
        def on_tick(self, r):
            sent.append((r.command.vx, r.command.vy, r.command.va))

        def on_end(self, end):
            pass

    run_loop(io, ctl, 20.0, None, LoopStats(), [w, Sent()])
    w.on_end(RunEnd(sim.time_s, ctl.beliefs()))
    ctl.close()
    return sent


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["ros1", "sqlite3"])
def test_a_ros1_bag_and_a_sqlite3_bag_replay_to_the_same_commands(kind, tmp_path, capsys):
    bag = tmp_path / ("run.bag" if kind == "ros1" else "run_sqlite")
    sent = _record(bag, 3.0, **({"ros1": True} if kind == "ros1" else {"storage": "sqlite3"}))
    assert bag.is_file() == (kind == "ros1")
    args = ["replay", str(bag), "--out", str(tmp_path / "out")] + (["--task", "escape-room"] if kind == "ros1" else [])
    assert main(args) == 0
    summary = json.loads((tmp_path / "out" / "replay.json").read_text())
    assert summary["kind"] == ("ROS 1 bag" if kind == "ros1" else "ROS 2 bag, sqlite3 storage")
    c = summary["recorded_commands"]
    assert summary["ticks"] == len(sent) == c["compared"] == c["same"], c
    assert capsys.readouterr().err == ""


# --- bad bags: one line, exit 2 --------------------------------------------------------------------------------

def _laser(n: int = 360, angle_min: float = -1.5, angle_max: float = 1.5, t_ns: int = 0, increment=None):
    T = JAZZY.types
    return T["sensor_msgs/msg/LaserScan"](
        header=T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9),
                                        frame_id="laser"),
        angle_min=angle_min, angle_max=angle_max,
        angle_increment=(angle_max - angle_min) / (n - 1) if increment is None else increment,
        time_increment=0.0, scan_time=0.025, range_min=0.02, range_max=10.0,
        ranges=np.full(n, 2.0, np.float32), intensities=np.zeros(0, np.float32))


def _write(bag: Path, topics: dict[str, list], storage=StoragePlugin.MCAP) -> Path:
    """A ROS 2 bag of ``topics``: name -> list of (record time [ns], message)."""
    with Writer(bag, version=9, storage_plugin=storage) as w:
        for topic, msgs in topics.items():
            conn = w.add_connection(topic, msgs[0][1].__msgtype__, typestore=JAZZY)
            for t, msg in msgs:
                w.write(conn, t, JAZZY.serialize_cdr(msg, msg.__msgtype__))
    return bag


def _one_line_exit_2(path, capsys, *extra) -> str:
    code = main(["replay", str(path), *extra])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    return err


@pytest.mark.slow
def test_a_bag_cut_short_is_refused_in_one_line(tmp_path, capsys):
    whole = tmp_path / "whole.bag"
    _record(whole, 1.0, ros1=True)
    cut = tmp_path / "cut.bag"
    data = whole.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    assert "not a readable bag" in _one_line_exit_2(cut, capsys)
    folder = _write(tmp_path / "r2", {"/scan": [(k * 25_000_000, _laser(t_ns=k * 25_000_000)) for k in range(40)]})
    mcap = next(folder.glob("*.mcap"))
    mcap.write_bytes(mcap.read_bytes()[:3000])
    assert "not a readable bag" in _one_line_exit_2(folder, capsys)


def test_a_bag_of_unknown_storage_is_refused_in_one_line(tmp_path, capsys):
    folder = _write(tmp_path / "r2", {"/scan": [(0, _laser())]})
    meta = folder / "metadata.yaml"
    meta.write_text(meta.read_text().replace("storage_identifier: mcap", "storage_identifier: zarr"))
    assert "not a readable bag" in _one_line_exit_2(folder, capsys)
    other = tmp_path / "notes.txt"
    other.write_text("not a bag")
    assert "not a bag" in _one_line_exit_2(tmp_path / "notes.txt", capsys, "--laser", "/scan")


def test_a_bag_without_a_laser_topic_names_what_it_has(tmp_path, capsys):
    T = JAZZY.types
    folder = _write(tmp_path / "r2", {"/chatter": [(0, T["std_msgs/msg/String"](data="hello"))]})
    err = _one_line_exit_2(folder, capsys)
    assert "no LaserScan topic" in err and "/chatter (std_msgs/msg/String)" in err


@pytest.mark.slow
def test_a_bag_with_two_laser_topics_asks_which(tmp_path, capsys):
    scans = [(k * 50_000_000, _laser(t_ns=k * 50_000_000)) for k in range(20)]
    folder = _write(tmp_path / "r2", {"/front/scan": scans, "/rear/scan": scans})
    err = _one_line_exit_2(folder, capsys)
    assert "2 LaserScan topics (/front/scan, /rear/scan)" in err and "--laser" in err
    assert main(["replay", str(folder), "--laser", "/rear/scan", "--out", str(tmp_path / "out")]) == 0
    assert "/no/such" in _one_line_exit_2(folder, capsys, "--laser", "/no/such")


def test_a_scan_whose_ranges_do_not_fit_its_angles_is_refused(tmp_path, capsys):
    good = [(k * 50_000_000, _laser(t_ns=k * 50_000_000)) for k in range(5)]
    bad = _laser(n=300, t_ns=250_000_000)
    bad.angle_increment = 3.0 / 359                       # says 360 beams, holds 300
    folder = _write(tmp_path / "r2", {"/scan": good + [(250_000_000, bad)]})
    err = _one_line_exit_2(folder, capsys)
    assert "300 ranges" in err and "360 beams" in err and "0.250 s" in err


def test_pico_2018s_own_scan_one_beam_off_its_increment_is_not_refused(tmp_path):
    """1000 beams 0.004 rad apart from -2 rad reported with increment 4/999: the angles say 999 beams."""
    scans = [(k * 50_000_000, _laser(n=1000, angle_min=-2.0, angle_max=1.996, t_ns=k * 50_000_000,
                                     increment=4 / 999)) for k in range(10)]
    rec = read_bag(_write(tmp_path / "r2", {"/pico/laser": scans}))
    assert len(rec.lasers) == 10 and len(rec.lasers[0][1].ranges) == 1000


@pytest.mark.slow
def test_a_bag_with_scans_only_runs_with_the_pose_held_and_says_so(tmp_path, capsys):
    """A 4 x 3 m room seen from its middle for 2 s: no odometry in the bag."""
    from scenes import laser_from, room_with_exit
    scene = room_with_exit()
    scans = []
    for k in range(80):                                    # 40 Hz
        msg = laser_from(scene.segments, (0.0, 0.0, 0.0), np.random.default_rng(k), timestamp=k * 0.025)
        scan = _laser(n=len(msg.ranges), angle_min=msg.angle_min, angle_max=msg.angle_max,
                      t_ns=k * 25_000_000, increment=msg.angle_increment)
        scan.ranges = np.asarray(msg.ranges, np.float32)
        scan.range_min, scan.range_max = msg.range_min, msg.range_max
        scans.append((k * 25_000_000, scan))
    folder = _write(tmp_path / "r2", {"/pico/laser": scans})
    assert main(["replay", str(folder), "--out", str(tmp_path / "out")]) == 0
    printed = capsys.readouterr().out
    assert "no odometry" in printed and "pose held" in printed
    summary = json.loads((tmp_path / "out" / "replay.json").read_text())
    assert summary["odom_topic"] is None and summary["ticks"] == 40 and summary["ticks_with_scan"] == 40
    with open(tmp_path / "out" / "ticks.csv") as f:
        rows = list(csv.DictReader(f))
    assert all(float(r["odom_stamp_s"]) == float(r["t_s"]) for r in rows)    # still odometry, every tick
    assert all(math.hypot(float(r["x_m"]), float(r["y_m"])) < 0.01 for r in rows)   # only the filter's nudges
    assert "escape-room controller" in summary["notes"][0]


@pytest.mark.slow
def test_writing_the_bag_leaves_the_run_as_it_was(run_2019):
    """Seeing every published message on the way to the loop changes nothing the robot does."""
    _out, logged = run_2019
    plain = run_task(RunRequest(task="escape-room", configs=_configs(8.0), out_dir=None, pictures=False))
    clock = {"tick_ms", "tick_cpu_ms", "wall_time_s", "realtime_factor", "log", "bag"}
    assert {k: v for k, v in plain.items() if k not in clock} == {k: v for k, v in logged.items() if k not in clock}
