"""The fault campaign's classes: they all load, and each one changes what the simulator produces.

Plus the three simulator faults made for the campaign (scan bursts, laser
blackout, odometry jump), each seen doing what it says. Simulated time only.
"""
from __future__ import annotations

import io

import numpy as np
import pytest

from pico_bt.common.errors import ConfigError
from pico_bt.common.params import apply_overrides
from pico_cli.configs import load_configs
from pico_cli.faults import FaultClass, configs_for, load_fault_classes
from sim.config import SimConfig
from sim.simulator import Simulator
from sim.world import Pose, World

STEP = SimConfig().base.physics_step_s


def room() -> World:
    segs = np.array([[0, 0, 6, 0], [6, 0, 6, 4], [6, 4, 0, 4], [0, 4, 0, 0]], float)
    return World(name="room", segments=segs, n_walls=4, task="escape-room", start=Pose(1.5, 2.0, 0.0))


def trace(sim_cfg: SimConfig, seconds: float = 14.0, seed: int = 0) -> dict:
    """Everything a controller would see, and where the robot went, under a fixed command stream
    (forward, then a turn, then sideways), read every physics step."""
    sim = Simulator(room(), sim_cfg, seed, "escape-room")
    scans, odoms, poses = [], [], []
    for k in range(int(round(seconds / STEP))):
        t = k * STEP
        cmd = (0.2, 0.0, 0.0) if t % 6 < 2 else (0.0, 0.0, 0.6) if t % 6 < 4 else (0.0, -0.1, 0.0)
        sim.send_base_reference(*cmd)
        sim.clock.sleep(STEP)
        scan, odom = sim.read_laser_data(), sim.read_odometry_data()
        if scan is not None:
            scans.append((round(sim.time_s, 6), scan.timestamp, scan.ranges.copy()))
        if odom is not None:
            odoms.append((round(sim.time_s, 6), odom.timestamp, odom.x, odom.y, odom.a))
        p = sim.true_pose
        poses.append((p.x, p.y, p.a))
    return {"scans": scans, "odoms": odoms, "poses": poses}


def same(a: dict, b: dict) -> bool:
    if len(a["scans"]) != len(b["scans"]) or a["odoms"] != b["odoms"] or a["poses"] != b["poses"]:
        return False
    return all(x[:2] == y[:2] and np.array_equal(x[2], y[2], equal_nan=True) for x, y in zip(a["scans"], b["scans"]))


def test_every_fault_class_loads_has_a_severity_in_words_and_valid_settings():
    classes = load_fault_classes()
    names = [c.name for c in classes]
    assert len(names) == len(set(names)) and names[0] == "none"
    assert {"scan-bursts", "nan-spikes", "self-hits", "odometry-slip", "odometry-jump", "scan-latency",
            "command-latency", "laser-blackout"} <= set(names)
    base = load_configs(None)
    for c in classes:
        assert len(c.what) > 20
        assert configs_for(base, c).controller is base.controller       # the controller is never touched


def test_a_class_with_a_setting_that_does_not_exist_is_refused_in_one_line():
    with pytest.raises(ConfigError, match="typo: .*sim.faults.nan_prb"):
        configs_for(load_configs(None), FaultClass("typo", "a misspelt setting", {"faults": {"nan_prb": 0.1}}))


@pytest.mark.slow
def test_each_fault_class_changes_what_the_simulator_produces():
    """Seed 1: the random faults (a burst, the one-off faults' times) all happen within the 14 s."""
    base = load_configs(None)
    classes = load_fault_classes()
    reference = trace(configs_for(base, classes[0]).sim, seed=1)
    assert same(reference, trace(configs_for(base, classes[0]).sim, seed=1))      # the trace is deterministic
    unchanged = [c.name for c in classes[1:] if same(reference, trace(configs_for(base, c).sim, seed=1))]
    assert not unchanged


def test_a_scan_burst_leaves_a_second_without_scans():
    t = trace(apply_overrides(SimConfig(), {"faults": {"burst_rate_hz": 0.5, "burst_s": 1.0}}, "sim"), 10.0)
    stamps = np.array([s[1] for s in t["scans"]])
    gaps = np.diff(stamps)
    assert gaps.max() == pytest.approx(1.0 + 1.0 / 30.0, abs=STEP + 1e-9)
    assert (gaps > 0.5).sum() >= 2                                            # several bursts in 10 s at 0.5 /s


def test_a_laser_blackout_is_two_seconds_of_scans_that_read_nothing():
    t = trace(apply_overrides(SimConfig(), {"faults": {"blackout_s": 2.0}}, "sim"), 14.0)
    dark = [s[1] for s in t["scans"] if np.isnan(s[2]).all()]
    assert len(dark) == pytest.approx(60, abs=1)                               # 2 s at 30 Hz
    assert dark[-1] - dark[0] == pytest.approx(2.0, abs=0.05)
    assert 1.0 <= dark[0] <= 10.0


def test_an_odometry_jump_moves_the_odometry_once_by_its_size():
    cfg = apply_overrides(SimConfig(), {"faults": {"odom_jump_m": 0.2}, "odometry": {"gain_spread": 0.0}}, "sim")
    sim = Simulator(room(), cfg, 0, "escape-room")
    xy = []
    for _ in range(int(round(12.0 / STEP))):                                  # standing still
        sim.clock.sleep(STEP)
        xy.append(sim.odometry.pose[:2])
    steps = np.hypot(*np.diff(np.asarray(xy), axis=0).T)
    assert (steps > 1e-9).sum() == 1 and steps.max() == pytest.approx(0.2)
    assert sim.true_pose == Pose(1.5, 2.0, 0.0)                               # the robot itself did not move


def test_the_campaign_table_has_one_row_per_class_and_says_each_fault_in_words():
    from pico_cli.bench import print_fault_table, summarise
    classes = load_fault_classes()

    def report(seed: int, outcome: str, bumps: int = 0) -> dict:
        return {"seed": seed, "outcome": outcome, "bumps": bumps, "sim_time_s": 20.0 + seed,
                "lower_bound_s": 10.0, "_tick_ms": [1.0, 2.0]}
    summaries = {(c.name, "default"): summarise([report(0, "finished"), report(1, "finished")]) for c in classes}
    summaries[("command-latency", "default")] = summarise([report(0, "finished"), report(1, "bumped", 1)])
    out = io.StringIO()
    print_fault_table(classes, summaries, range(0, 2), out)
    lines = out.getvalue().splitlines()
    rows = {line.split()[0]: line.split()[1:] for line in lines[2:2 + len(classes)]}
    assert list(rows) == [c.name for c in classes]
    assert rows["none"][:3] == ["2", "2", "0"] and rows["none"][7] == "2.05"        # runs, finished, bumps; ratio
    assert rows["command-latency"][:3] == ["2", "1", "1"]
    assert any("command-latency (default): not finished on seeds 1" in line for line in lines)
    assert all(any(line.strip() == f"{c.name}: {c.what}" for line in lines) for c in classes)
