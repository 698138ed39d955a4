"""Short whole runs: the controller in the simulator, noise and drift on, as a user runs it.

The 100-room sweep is a benchmark (``pico bench escape-room``); these are a few rooms.
"""
from __future__ import annotations

import pytest

from pico_cli.configs import load_configs
from pico_cli.run import RunRequest, run_task
from sim.generate import generate_escape_room
from sim.lowerbound import escape_lower_bound


def run(world, seed: int, strategy: str = "default") -> dict:
    return run_task(RunRequest(task="escape-room", configs=load_configs(None), world=world, seed=seed,
                               strategy=strategy, out_dir=None))


@pytest.mark.slow
def test_default_strategy_escapes_the_builtin_room_without_touching_a_wall():
    report = run(None, seed=0)
    assert report["outcome"] == "finished" and report["bumps"] == 0, report
    assert report["max_standstill_s"] < 10.0
    assert report["pose_error_m"] < 0.2 and report["pose_error_rad"] < 0.1      # it knows where it is


@pytest.mark.slow
@pytest.mark.parametrize("seed", [7, 42])
def test_default_strategy_escapes_generated_rooms_near_the_lower_bound(seed):
    world = generate_escape_room(seed)
    report = run(world, seed=seed)
    assert report["outcome"] == "finished" and report["bumps"] == 0, report
    assert report["sim_time_s"] < 2.0 * escape_lower_bound(world), report


@pytest.mark.slow
def test_seed_strategy_runs_to_an_outcome_and_the_report_says_which():
    """The 2018 wall follower is a baseline: it may bump (that is what we measure), never crash."""
    report = run(generate_escape_room(3), seed=3, strategy="seed")
    assert report["outcome"] in {"finished", "bumped", "stalled", "timeout"}
    assert report["success"] == (report["outcome"] == "finished")
    assert report["ticks"] > 0


@pytest.mark.slow
def test_the_same_seed_gives_the_same_run_and_another_seed_another():
    world = generate_escape_room(11)
    first, again, other = run(world, seed=11), run(world, seed=11), run(world, seed=12)
    keys = ("outcome", "sim_time_s", "path_length_m", "ticks", "max_standstill_s", "pose_error_m",
            "odometry_error_m")
    assert [first[k] for k in keys] == [again[k] for k in keys]
    # another seed draws other wheel gains and laser noise (the path itself may well coincide:
    # the controller drives at its caps most of the way)
    assert first["odometry_error_m"] != other["odometry_error_m"]
    assert first["pose_error_m"] != other["pose_error_m"]


@pytest.mark.slow
def test_a_dead_end_niche_is_rejected_and_the_real_exit_taken():
    """The robot faces a 0.8 m niche that ends after 1 m; the exit corridor is in the top wall."""
    import numpy as np

    from sim.world import Pose, World
    walls = np.array([
        [0, 0, 5, 0], [0, 0, 0, 4],
        [5, 0, 5, 1.6], [5, 2.4, 5, 4],                      # right wall with the niche's mouth
        [5, 1.6, 6, 1.6], [5, 2.4, 6, 2.4], [6, 1.6, 6, 2.4],  # the niche, closed
        [0, 4, 1, 4], [2, 4, 5, 4],                          # top wall with the exit
        [1, 4, 1, 9], [2, 4, 2, 9],                          # the corridor, open at y = 9
    ], float)
    world = World(name="niche", segments=walls, n_walls=len(walls), task="escape-room",
                  start=Pose(3.5, 2.0, 0.0), finish=np.array([[1.0, 7.5], [2.0, 7.5]]))
    report = run(world, seed=0)
    assert report["outcome"] == "finished" and report["bumps"] == 0, report


def rect(w: float, h: float):
    import numpy as np
    return np.array([[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]])


@pytest.mark.slow
@pytest.mark.parametrize("exit_centre_m", [0.45, 4.0 - 0.45], ids=["flush with the first corner", "with the second"])
def test_an_exit_flush_with_a_room_corner_is_found_and_taken(exit_centre_m):
    """The corridor's wall carries a room wall on: there is no second post in line (it timed out every time)."""
    from sim.generate import build_escape_room
    from sim.world import Pose
    world = build_escape_room(rect(5.0, 4.0), exit_wall=1, exit_centre_m=exit_centre_m, width_m=0.9,
                              skew_rad=(0.0, 0.0), finish_depth_m=3.5, corridor_length_m=5.0,
                              start=Pose(1.5, 2.0, 0.5), name="corner-exit")
    report = run(world, seed=1)
    assert report["outcome"] == "finished" and report["bumps"] == 0, report
    assert report["sim_time_s"] < 2.0 * escape_lower_bound(world), report


@pytest.mark.slow
def test_a_finish_line_10_m_down_the_corridor_is_reached_without_a_distance_to_stop_at():
    """The rules say only 'more than 3 m': the robot drove 7 m and stopped (stalled at 52 s every time)."""
    from sim.generate import build_escape_room
    from sim.world import Pose
    world = build_escape_room(rect(5.0, 4.0), exit_wall=1, exit_centre_m=2.0, width_m=1.0, skew_rad=(0.0, 0.0),
                              finish_depth_m=10.0, corridor_length_m=11.5, start=Pose(1.5, 2.0, 0.5),
                              name="far-finish")
    report = run(world, seed=0)
    assert report["outcome"] == "finished" and report["bumps"] == 0, report


@pytest.mark.slow
def test_a_start_0_3_m_from_a_wall_facing_it_in_a_2_m_room_escapes():
    from sim.generate import build_escape_room
    from sim.world import Pose
    world = build_escape_room(rect(2.0, 2.0), exit_wall=1, exit_centre_m=1.0, width_m=0.6, skew_rad=(0.0, 0.0),
                              finish_depth_m=3.5, corridor_length_m=5.0, start=Pose(0.3, 1.0, 3.1), name="tiny")
    report = run(world, seed=0)
    assert report["outcome"] == "finished" and report["bumps"] == 0, report


@pytest.mark.slow
@pytest.mark.parametrize("bend_deg", [30.0, 45.0])
def test_a_corridor_that_turns_after_a_metre_is_followed_as_it_is_seen(bend_deg, tmp_path):
    """Beyond the 2018 rules (their corridor is straight), but a follower of the walls in view does not care:
    with a remembered axis a 30 degree turn took 160-220 s or timed out."""
    import json
    import math

    from sim.world import load_world
    u = (math.cos(math.radians(bend_deg)), math.sin(math.radians(bend_deg)))
    a, b = (5.0, 1.5), (5.0, 2.5)                   # the bend, 1 m into a 1 m corridor off a 4 x 4 m room

    def on(p, s):
        return [p[0] + s * u[0], p[1] + s * u[1]]
    pts = [(0, 0), (4, 0), (4, 1.5), a, on(a, 7.0), (4, 2.5), b, on(b, 7.0), (4, 4), (0, 4)]
    path = tmp_path / "bent.json"
    path.write_text(json.dumps({
        "name": f"bent-{bend_deg:.0f}", "task": "escape-room", "points": [{"x": x, "y": y} for x, y in pts],
        "walls": [[0, 1], [1, 2], [2, 3], [3, 4], [5, 6], [6, 7], [5, 8], [8, 9], [9, 0]],
        "start": {"x": 1.0, "y": 1.0, "a": 0.5}, "finish": [on(a, 5.0), on(b, 5.0)]}))
    report = run(load_world(path), seed=2)
    assert report["outcome"] == "finished" and report["bumps"] == 0, report
    assert report["sim_time_s"] < 40.0, report
