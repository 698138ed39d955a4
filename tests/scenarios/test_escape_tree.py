"""The escape-room tree in the controller: watchdogs, safety guard, recovery, and driving scenarios."""
from __future__ import annotations

import numpy as np
import pytest
from scenes import corridor, laser_from, odom, room_with_exit, stamped

from pico_bt.config import ControllerConfig, load_controller_config
from pico_bt.worldmodel import ExitCandidate
from trees.escape import build_controller

DT = 0.05


def test_without_any_scan_the_robot_does_not_move():
    ctl = build_controller(ControllerConfig())
    for k in range(10):
        cmd = ctl.tick(None, odom(t=k * DT), k * DT)
        assert (cmd.vx, cmd.vy, cmd.va) == (0.0, 0.0, 0.0)


def test_stale_scan_stops_the_robot_that_was_scanning():
    scene = room_with_exit()
    ctl = build_controller(ControllerConfig())
    laser = laser_from(scene.segments, (-1.0, 0.0, np.pi))          # facing away from the exit
    moving = None
    for k in range(10):
        moving = ctl.tick(stamped(laser, k * DT), odom(-1.0, 0.0, np.pi, k * DT), k * DT)
    assert abs(moving.va) > 0.3                                         # Scan: rotating
    t = 10 * DT
    for k in range(40):                                                 # the laser goes quiet
        t += DT
        cmd = ctl.tick(None, odom(-1.0, 0.0, np.pi, t), t)
    assert (cmd.vx, cmd.vy, cmd.va) == (0.0, 0.0, 0.0)
    assert "stale" in ctl.root.children[0].feedback_message


def test_sparse_scan_is_a_sensor_fault_and_stops():
    scene = room_with_exit()
    ctl = build_controller(ControllerConfig())
    good = laser_from(scene.segments, (-1.0, 0.0, np.pi))
    for k in range(5):
        ctl.tick(stamped(good, k * DT), odom(t=k * DT), k * DT)
    sparse = laser_from(scene.segments, (-1.0, 0.0, np.pi))
    sparse.ranges[20:] = np.nan                                            # almost every beam lost (NaN: no information)
    t = 5 * DT
    for k in range(40):
        t += DT
        cmd = ctl.tick(stamped(sparse, t), odom(t=t), t)
    assert ctl.world_model.sensor_fault and (cmd.vx, cmd.vy, cmd.va) == (0.0, 0.0, 0.0)


def drive_in(scene, pose, ticks, cfg=None):
    """Tick a controller on scans of ``scene`` from a fixed true ``pose`` (odometry = pose)."""
    ctl = build_controller(cfg or ControllerConfig())
    rng = np.random.default_rng(0)
    cmd = None
    for k in range(ticks):
        laser = laser_from(scene.segments, pose, rng)
        cmd = ctl.tick(stamped(laser, k * DT), odom(*pose, k * DT), k * DT)
    return ctl, cmd


def test_robot_in_the_room_sees_the_exit_ahead_and_drives_to_its_entry_point():
    scene = room_with_exit(width_m=1.0, exit_side="east")             # exit at x = 2.5, y in [-0.5, 0.5]
    ctl, cmd = drive_in(scene, (0.0, 0.6, 0.0), 20)
    wm = ctl.world_model
    assert ctl.plan.state == "Go_To_Exit"
    ex = wm.exit()
    assert np.allclose(ex.midpoint, [2.5, 0.0], atol=0.1) and ex.inward[0] > 0.95
    assert np.allclose(ctl.plan.drive.target, [2.5 - ctl.config.escape.entry_offset_m, 0.0], atol=0.1)
    assert cmd.vx > 0.2 and cmd.vy < 0                                 # forward, and to the right


def test_in_the_corridor_drives_forward_and_centres_sideways():
    scene = corridor(width_m=0.8, length_m=8.0, closed_start=False)   # walls at y = +-0.4
    pose = (2.0, -0.12, 0.0)                                            # off-centre to the right
    ctl = build_controller(ControllerConfig())
    wm = ctl.world_model
    wm.candidates = [ExitCandidate(0, np.array([0.0, -0.4]), np.array([0.0, 0.4]), np.array([1.0, 0.0]),
                                   hits=10, confirmed=True)]
    cmd = None
    rng = np.random.default_rng(0)
    for k in range(30):
        cmd = ctl.tick(stamped(laser_from(scene.segments, pose, rng), k * DT), odom(*pose, k * DT), k * DT)
    assert ctl.plan.state == "Traverse_Corridor"
    assert cmd.vx > 0.4                                                 # mostly forward, near the cap
    assert 0.05 < cmd.vy <= ctl.config.motion.max_centring_m_s + 0.05   # centring to the left
    assert 0.0 <= cmd.va < 0.3          # at most a gentle turn towards the centre line ahead (left)


def test_safety_guard_has_the_last_word_against_a_wall_ahead():
    scene = room_with_exit(width_m=1.0, exit_side="east")
    pose = (-2.5 + 0.3, 0.0, np.pi)                                     # 0.3 m from the west wall, facing it
    cfg = load_controller_config({"escape": {"entry_offset_m": 0.0}})
    ctl = build_controller(cfg)
    wm = ctl.world_model
    # a (wrong) exit straight through the wall ahead: the planner would drive into it
    wm.candidates = [ExitCandidate(0, np.array([-2.5, -0.5]), np.array([-2.5, 0.5]), np.array([-1.0, 0.0]),
                                   hits=100, confirmed=True)]
    cfg_drop = ctl.config.worldmodel.drop_misses
    rng = np.random.default_rng(0)
    for k in range(20):
        wm.candidates[0].misses = -cfg_drop                              # keep the wrong belief alive
        cmd = ctl.tick(stamped(laser_from(scene.segments, pose, rng), k * DT), odom(*pose, k * DT), k * DT)
        assert cmd.vx < 0.1
    assert ctl.control.verdict.action in ("stopped", "slowed", "back off")


@pytest.mark.slow
def test_standing_still_triggers_the_backup_recovery():
    cfg = load_controller_config({"watchdog": {"standstill_window_s": 1.0}, "escape": {"scan_rotate_rad_s": 0.05}})
    scene = room_with_exit()
    ctl = build_controller(cfg)
    pose = (0.0, 0.0, np.pi)
    rng = np.random.default_rng(0)
    seen = set()
    for k in range(60):                                                # odometry says: not moving at all
        ctl.tick(stamped(laser_from(scene.segments, pose, rng), k * DT), odom(*pose, k * DT), k * DT)
        seen.add(ctl.root.children[1].current_child.name if ctl.root.children[1].current_child else "")
    assert "BackUp" in seen
