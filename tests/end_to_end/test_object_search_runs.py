"""The second program in the simulator: a saved map as the only memory, a hint that is wrong, a door the map
lists that is now shut. The search always ends."""
from __future__ import annotations

import json

import pytest
from hospital_scenes import saved_map_by_looking, two_room_hospital

from pico_cli.configs import load_configs
from pico_cli.run import RunRequest, run_task


def second_program(tmp_path, world, hint, seed: int = 1, rounds: int | None = None,
                   cross_timeout_s: float | None = None, standstill_limit_s: float | None = None) -> dict:
    path = tmp_path / "HospitalRoom.json"
    path.write_text(json.dumps(saved_map_by_looking(two_room_hospital())))
    configs = load_configs(None)
    if rounds is not None:
        configs.controller.search.rounds = rounds
    if cross_timeout_s is not None:
        configs.controller.hospital.cross_timeout_s = cross_timeout_s
    if standstill_limit_s is not None:
        configs.sim.rules.standstill_limit_s = standstill_limit_s
    return run_task(RunRequest(task="hospital", configs=configs, world=world, seed=seed, out_dir=tmp_path,
                               map_file=path, start_parked=True, hint=hint, pictures=False))


@pytest.mark.slow
def test_a_hint_naming_the_wrong_room_costs_a_look_there_then_the_other_room_holds_the_object(tmp_path):
    r = second_program(tmp_path, two_room_hospital(object_room=2), hint="room 1")
    log = [text for _t, text in r["planning_log"]]
    assert log[1].startswith("search room 1: hint: room 'room 1'")
    assert "room 1 searched: no object" in log or any("object seen" in t and "room 2" in t for t in log)
    assert r["object_found"] and r["outcome"] == "finished" and r["bumps"] == 0


@pytest.mark.slow
def test_a_door_the_map_lists_but_that_is_now_shut_ends_the_search_it_does_not_loop(tmp_path):
    """The shut door is found only by a crossing that does not get through: here it gives up after 8 s, not 20 s,
    and the robot standing still is a stall after 10 s, not 30 s. The search does the same, in the same order
    (two tries at room 2, skipped, room 1, the hallway, the end), only sooner."""
    r = second_program(tmp_path, two_room_hospital(object_room=2, closed_door=2), hint="most-doors-from-hallway",
                       rounds=1, cross_timeout_s=8.0, standstill_limit_s=10.0)
    log = [text for _t, text in r["planning_log"]]
    assert any("cannot get into room 2" in t for t in log)
    assert any("search ended" in t for t in log)
    assert not r["object_found"] and r["bumps"] == 0
    assert r["outcome"] == "stalled" and r["sim_time_s"] < 400      # it stopped looking, and stood still
