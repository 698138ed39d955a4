"""The whole hospital mission in the simulator, on the smallest hospital: explore, map, park, find the object;
then a second program that has only the saved map."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hospital_scenes import tiny_hospital

from pico_bt.common.errors import UserError
from pico_cli.configs import load_configs
from pico_cli.run import RunRequest, run_task
from sim.geometry import distances_to_segments
from sim.mapscore import score_map
from sim.world import Pose, load_world


@pytest.fixture(scope="module")
def mission(tmp_path_factory):
    out = tmp_path_factory.mktemp("mission")
    report = run_task(RunRequest(task="hospital", configs=load_configs(None), world=tiny_hospital(), seed=4,
                                 out_dir=out))
    return out, report


@pytest.mark.slow
def test_the_mission_explores_parks_and_finds_the_object_without_touching_a_wall(mission):
    _out, r = mission
    assert r["outcome"] == "finished" and r["success"]
    assert r["bumps"] == 0
    assert r["explored"] and r["rooms_visited"] == ["hallway", "room 1"]
    assert r["parked"] and r["object_found"]
    said = [text for _t, text in r["spoken_at"]]
    assert said == ["I am parked!", "I found the object!"]
    assert r["map_file"] == "HospitalRoom.json"
    assert r["map_precision"] >= 0.9 and r["map_recall"] >= 0.8


@pytest.mark.slow
def test_the_saved_map_loads_as_a_world_and_scores_as_the_report_says(mission):
    out, r = mission
    saved = load_world(out / "HospitalRoom.json")
    world = tiny_hospital()
    precision, recall = score_map(saved.segments[:saved.n_walls], world, world.start)
    assert precision == pytest.approx(r["map_precision"], abs=1e-3)
    assert recall == pytest.approx(r["map_recall"], abs=1e-3)
    assert (out / "map.png").stat().st_size > 0
    assert json.loads((out / "report.json").read_text())["parked"] is True


@pytest.mark.slow
def test_a_second_program_with_only_the_saved_map_finds_the_object_from_the_parked_pose(mission, tmp_path):
    out, _r = mission
    r = run_task(RunRequest(task="hospital", configs=load_configs(None), world=tiny_hospital(), seed=5,
                            out_dir=tmp_path, map_file=out / "HospitalRoom.json", start_parked=True))
    assert r["second_program"] and r["outcome"] == "finished"
    assert r["object_found"] and r["bumps"] == 0
    assert [text for _t, text in r["spoken_at"]] == ["I found the object!"]


@pytest.mark.slow
def test_a_second_program_standing_where_the_mission_truly_parked_finds_the_object(mission, tmp_path):
    """The benchmark's second program: the robot stands where the first run really parked (its report's
    parked_pose, next to the parking wall) while believing the saved parked pose."""
    out, first = mission
    world = tiny_hospital()
    x, y, a = first["parked_pose"]
    assert distances_to_segments(np.asarray(world.parking_wall, float).reshape(1, 4), x, y)[0] < 0.5
    r = run_task(RunRequest(task="hospital", configs=load_configs(None), world=world, seed=6, out_dir=tmp_path,
                            map_file=out / "HospitalRoom.json", start_parked=True, stand_at=Pose(x, y, a)))
    sx, sy, sa = r["parked_pose"]                      # a second program is parked where it starts
    assert math.hypot(sx - x, sy - y) <= 0.021 and sa == pytest.approx(a, abs=1e-4)
    assert any(f"standing at ({sx:.3f}, {sy:.3f}" in note for note in r["notes"])
    assert r["outcome"] == "finished" and r["object_found"] and r["bumps"] == 0


@pytest.mark.slow
def test_a_second_program_told_to_stand_in_a_wall_is_refused_before_it_runs(mission, tmp_path):
    out, _first = mission
    world = tiny_hospital()
    (x1, y1), (x2, y2) = np.asarray(world.parking_wall, float)
    with pytest.raises(UserError, match=r"^--stand-at \(.*\) is not free in this world$"):
        run_task(RunRequest(task="hospital", configs=load_configs(None), world=world, out_dir=tmp_path / "run",
                            map_file=out / "HospitalRoom.json", start_parked=True,
                            stand_at=Pose((x1 + x2) / 2, (y1 + y2) / 2, 0.0)))
    assert not (tmp_path / "run").exists()
