"""Any laser the message describes: 360 to 1500 beams over +-1.5 to +-2.35 rad.

The beam count, angle range and step come from each message (the count and
range decide: ``step = (angle_max - angle_min) / (count - 1)``), never from
the controller's configuration; PICO 2018's message (1000 beams from -2 to
1.996 rad, angle_increment 4/999) reads as its true 0.004 rad step by that
rule. Each geometry gets a perception scene, and the extremes a whole run.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scenes import laser_from, room_with_exit

from pico_bt.config import ControllerConfig
from pico_bt.perception.config import PerceptionConfig
from pico_bt.perception.pipeline import extract_features
from pico_bt.perception.scan import beam_step, geometry_problem
from pico_bt.robot.io import LaserData, OdometryData
from pico_bt.worldmodel import ExitCandidate, candidate_visible
from pico_bt.worldmodel.config import WorldModelConfig
from pico_cli.configs import Configs, check_fit
from pico_cli.run import RunRequest, run_task
from sim.config import SimConfig
from sim.generate import generate_escape_room

#: (beams, half field of view [rad]): the extremes of the range asked for, PICO's own, a 720-beam laser
#: over +-2 rad (the one that bumped when the configured 0.004 rad step was used) and a Hokuyo-like 1081
GEOMETRIES = [(360, 1.5), (360, 2.35), (720, 2.0), (1000, 2.0), (1081, 2.35), (1500, 1.5), (1500, 2.35)]
CFG = PerceptionConfig()


def scan(segments, pose, n: int, half: float, rng=None) -> LaserData:
    """A correctly reported scan of ``n`` beams over ``[-half, half]`` (PICO's own when n = 1000, half = 2)."""
    if (n, half) == (1000, 2.0):
        return laser_from(segments, pose, rng)                     # -2 .. 1.996, increment says 4/999
    return laser_from(segments, pose, rng, n_beams=n, angle_min_rad=-half, step_rad=2.0 * half / (n - 1))


def test_pico_2018_message_reads_as_its_true_step_by_count_and_range():
    msg = laser_from(room_with_exit().segments, (0.0, 0.0, 0.0))
    assert msg.angle_increment == pytest.approx(4 / 999)           # what PICO reports
    assert beam_step(msg, CFG) == pytest.approx(0.004, abs=1e-12)  # what its beams are
    assert beam_step(msg, replace(CFG, beam_step_rule="increment")) == pytest.approx(4 / 999)
    assert beam_step(msg, replace(CFG, beam_step_rule="fixed", beam_step_rad=0.005)) == 0.005


@pytest.mark.parametrize("n, half", GEOMETRIES)
def test_a_room_is_seen_right_with_every_laser(n, half):
    """Room corners within 5 cm, the 1 m exit within 10 cm of its width, whatever the laser."""
    scene = room_with_exit(width_m=1.0, room_w=5.0, room_h=4.0)
    pose = (0.3, -0.2, 0.15)                                          # the exit about 2.2 m ahead
    msg = scan(scene.segments, pose, n, half, np.random.default_rng(n))
    assert geometry_problem(msg, CFG) is None
    f = extract_features(msg, CFG)
    assert f.points.angles[0] == pytest.approx(msg.angle_min) and f.points.angles[-1] == pytest.approx(msg.angle_max)
    c, s = math.cos(pose[2]), math.sin(pose[2])
    rel = scene.corners - np.array(pose[:2])
    corners = np.column_stack([c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1]])
    in_view = np.abs(np.arctan2(corners[:, 1], corners[:, 0])) < half - 0.15
    assert in_view.any()
    for corner in corners[in_view]:
        assert np.min(np.linalg.norm(f.nodes.xy - corner, axis=1)) < 0.05, (corner, f.nodes.xy)
    assert np.any(np.abs(f.gaps.width - 1.0) < 0.1), f.gaps.width


@pytest.mark.slow
@pytest.mark.parametrize("field, value", [("angle_max", math.nan), ("angle_max", -3.0), ("angle_min", math.inf)])
def test_a_message_whose_beams_cannot_be_placed_is_a_sensor_fault_and_the_robot_stops(field, value):
    import trees
    scene = room_with_exit()
    ctrl = trees.build_controller("escape-room", "default", ControllerConfig())
    for k in range(40):                                               # 2 s at 20 Hz
        msg = laser_from(scene.segments, (0.0, 0.0, 0.0), timestamp=0.05 * k)
        setattr(msg, field, value)
        cmd = ctrl.tick(msg, OdometryData(0.0, 0.0, 0.0, 0.05 * k), 0.05 * k)
        assert math.hypot(cmd.vx, cmd.vy) == 0.0
    assert "geometry" in ctrl.world_model.sensor_fault or "spans" in ctrl.world_model.sensor_fault


def test_a_narrow_laser_does_not_expect_to_see_an_opening_beside_it():
    """An exit 1.7 rad to the left is out of a +-1.5 rad laser's view: not seeing it there is not a miss."""
    cand = ExitCandidate(ident=0, a=np.array([0.3, 2.0]), b=np.array([-0.3, 2.0]), inward=np.array([0.0, 1.0]))
    pose = np.array([0.0, 0.0, 0.1])
    cfg = WorldModelConfig()
    assert candidate_visible(cand, pose, cfg, fov_half_rad=2.0)
    assert not candidate_visible(cand, pose, cfg, fov_half_rad=1.5)


@pytest.mark.slow
@pytest.mark.parametrize("n, half", [(360, 1.5), (360, 2.35), (720, 2.0), (1500, 1.5)])
def test_the_robot_escapes_with_every_laser_without_a_bump(n, half):
    step = 2.0 * half / (n - 1)
    sim = SimConfig()
    sim = replace(sim, laser=replace(sim.laser, n_beams=n, angle_min_rad=-half, beam_step_rad=step,
                                     reported_increment_rad=step))
    configs = Configs(sim, ControllerConfig())
    assert check_fit(sim, configs.controller) is None
    world = generate_escape_room(1) if (n, half) == (720, 2.0) else None
    report = run_task(RunRequest(task="escape-room", configs=configs, world=world, seed=n, out_dir=None))
    assert report["outcome"] == "finished" and report["bumps"] == 0, report
