"""Furnished hospitals: the empty style draws the worlds it always drew, the furnished style adds furniture and
doors at the hallway's corners over their whole ranges, every world stays legal, and check_hospital catches each
way furniture can break a hospital."""
from __future__ import annotations

import hashlib
import json
import re

import numpy as np
import pytest

from sim.generate import CheckConfig, HospitalRules, check_hospital, generate_hospital
from sim.generate.hospital import DoorSpec, RectRoom, build_hospital
from sim.geometry import point_segment_distance, points_in_polygon, polygon_edges
from sim.world import Pose, load_world, save_world, world_to_dict

RULES = HospitalRules()
FAST = CheckConfig(cell_m=0.1, leak_clearance_m=0.08)   # as in test_hospital_generator: still a proof
SEEDS = range(100)

# sha256 (first 16 hex digits) of world_to_dict(generate_hospital(seed)) with floats rounded to 9 digits,
# taken on the generator before the furnished style existed (commit cff3f85).
EMPTY_WORLD_HASHES = {0: "997bff341d56437c", 1: "ee6107710867ce1a", 2: "753518ceb136d933", 3: "7370e09294df1e72",
                      7: "072758e8d5e4a3ea", 31: "854f524e33332225", 56: "da0a78af287b220d", 99: "c0771591bbeab294"}


def _digest(world) -> str:
    def rounded(o):
        if isinstance(o, float):
            return round(o, 9)
        if isinstance(o, dict):
            return {k: rounded(v) for k, v in o.items()}
        if isinstance(o, list):
            return [rounded(v) for v in o]
        return o
    return hashlib.sha256(json.dumps(rounded(world_to_dict(world)), sort_keys=True).encode()).hexdigest()[:16]


@pytest.fixture(scope="module")
def furnished():
    return {s: generate_hospital(s, furnished=True) for s in SEEDS}


def _room_of(world, polygon) -> str:
    c = np.asarray(polygon).mean(axis=0)
    return next(r.name for r in world.rooms if points_in_polygon(c, r.polygon)[0])


def _walls_touched(world, polygon, tol: float = 1e-6) -> int:
    """How many walls a cabinet stands against: walls along which one of its edges lies (both ends on it)."""
    walls = world.segments[:world.n_walls]
    count = 0
    for w in walls:
        for e in polygon_edges(polygon):
            d = point_segment_distance(e[[0, 2]], e[[1, 3]], w[0], w[1], w[2], w[3])
            if np.all(d <= tol):
                count += 1
                break
    return count


def _sides(polygon) -> np.ndarray:
    return np.hypot(*(np.roll(polygon, -1, axis=0) - polygon).T)


# --------------------------------------------------------------------------- the empty style is unchanged


def test_the_empty_generator_draws_the_worlds_it_drew_before_the_furnished_style_seed_for_seed():
    assert {s: _digest(generate_hospital(s)) for s in EMPTY_WORLD_HASHES} == EMPTY_WORLD_HASHES
    assert {s: _digest(generate_hospital(s, furnished=False)) for s in (0, 1)} == \
        {s: EMPTY_WORLD_HASHES[s] for s in (0, 1)}


@pytest.mark.slow
def test_furnished_worlds_differ_from_the_empty_ones_and_have_furniture(furnished):
    assert all(_digest(furnished[s]) != EMPTY_WORLD_HASHES[s] for s in (0, 1, 2, 3))
    assert all(not generate_hospital(s).cabinets for s in (0, 1, 2, 3))
    assert sum(len(w.cabinets) > 0 for w in furnished.values()) == len(furnished)
    assert furnished[0].name == "hospital-furnished-seed0"
    again = generate_hospital(5, furnished=True)
    assert world_to_dict(again) == world_to_dict(furnished[5])        # a pure function of the seed


# --------------------------------------------------------------------------- every furnished world is legal


@pytest.mark.slow
def test_every_furnished_hospital_keeps_the_rules_with_its_furniture(furnished):
    problems = {s: p for s, w in furnished.items() if (p := check_hospital(w, config=FAST))}
    assert problems == {}


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_fine_grid_agrees_on_furnished_hospitals(furnished, seed):
    assert check_hospital(furnished[seed]) == []


@pytest.mark.slow
def test_a_furnished_hospital_saved_and_loaded_back_is_still_legal_and_has_its_cabinets(tmp_path, furnished):
    back = load_world(save_world(furnished[3], tmp_path / "h.json"))
    assert len(back.cabinets) == len(furnished[3].cabinets)
    np.testing.assert_array_equal(back.segments, furnished[3].segments)
    assert check_hospital(back, config=FAST) == []


# --------------------------------------------------------------------------- over the whole ranges


@pytest.mark.slow
def test_pieces_span_0_3_to_1_2_m_and_0_to_4_stand_in_a_room_with_some_in_the_hallway(furnished):
    sides = np.concatenate([_sides(c) for w in furnished.values() for c in w.cabinets])
    lo, hi = RULES.furniture_side_m
    assert lo * 0.99 <= sides.min() < lo + 0.05 and hi - 0.05 < sides.max() <= hi * 1.01   # the warp: < 1 %
    per_room, in_hallway = [], []
    for w in furnished.values():
        homes = [_room_of(w, c) for c in w.cabinets]
        per_room += [homes.count(r.name) for r in w.rooms if r.name != "hallway"]
        in_hallway.append(homes.count("hallway"))
    assert set(per_room) == set(range(RULES.furniture_per_room[0], RULES.furniture_per_room[1] + 1))
    assert set(in_hallway) <= {0, 1, 2} and in_hallway.count(0) < 0.2 * len(in_hallway) and 2 in in_hallway


@pytest.mark.slow
def test_pieces_stand_in_corners_against_walls_beside_doors_and_free(furnished):
    touching = {0: 0, 1: 0, 2: 0}
    beside_door = 0
    for w in furnished.values():
        posts = np.vstack([d.segment for d in w.doors])
        for c in w.cabinets:
            k = _walls_touched(w, c)
            touching[k] += 1
            near_post = np.min(np.hypot(*(posts[:, None, :] - c[None]).reshape(-1, 2).T))
            beside_door += k == 1 and near_post <= RULES.furniture_door_side_m + 1e-6
    assert min(touching.values()) >= 20                      # free-standing, against a wall, in a corner
    assert beside_door >= 10


@pytest.mark.slow
def test_pieces_leave_the_hallway_passable_and_the_parking_wall_clear(furnished):
    for w in furnished.values():
        hall = next(r.polygon for r in w.rooms if r.name == "hallway")
        for c in w.cabinets:
            if points_in_polygon(c.mean(axis=0), hall)[0]:
                assert np.min(point_segment_distance(c[:, 0], c[:, 1], *w.parking_wall.reshape(4))) >= \
                    RULES.furniture_parking_clear_m - 0.02, w.name


@pytest.mark.slow
def test_doors_at_the_parking_walls_the_L_s_inner_and_the_far_ends_corners_flush_or_a_tenth_off(furnished):
    kinds, offsets = set(), []
    for w in furnished.values():
        listed = re.search(r"corner doors: (.*)$", w.description).group(1)
        kinds |= set(listed.split(", ")) - {"none"}
        hall = next(r.polygon for r in w.rooms if r.name == "hallway")
        for d in w.doors:
            if "hallway" in d.rooms:
                offsets.append(float(np.min(np.hypot(*(d.segment[:, None, :] - hall[None]).reshape(-1, 2).T))))
    assert kinds == {"parking", "inner", "far"}
    offsets = np.array(offsets)
    corner = offsets[offsets <= RULES.corner_door_offset_m[1] + 1e-6]
    assert np.sum(corner <= 1e-9) >= 10 and corner.max() > 0.08 and np.sum(corner > 1e-9) >= 10
    assert not np.any((offsets > RULES.corner_door_offset_m[1] + 1e-6) & (offsets < RULES.door_jamb_m - 1e-6))


def test_the_object_stands_clear_of_every_piece(furnished):
    for w in furnished.values():
        edges = polygon_edges(w.object_polygon)
        for c in w.cabinets:
            d = min(np.min(point_segment_distance(c[:, :1], c[:, 1:], edges[:, 0], edges[:, 1], edges[:, 2],
                                                  edges[:, 3])), 10.0)
            assert d >= RULES.furniture_gap_m - 0.02, w.name


# --------------------------------------------------------------------------- the check catches furniture that breaks a hospital


def _box(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=np.float64)


def _hospital(*cabinets: tuple[float, float, float, float]):
    """test_hospital_generator's hand-built hospital (a 9 x 1.5 m hallway on y in [0, 1.5], parking wall on
    x = 0; room 1 [0, 3] x [-3, 0] with its hallway door on x in [1, 1.9]; room 2 beside it, only through
    room 1, the object at (5, -2.3)-(5.3, -2); rooms 3 and 4 above), with these cabinets."""
    rooms = [RectRoom("hallway", 0.0, 0.0, 9.0, 1.5), RectRoom("room 1", 0.0, -3.0, 3.0, 0.0),
             RectRoom("room 2", 3.0, -3.0, 6.5, 0.0), RectRoom("room 3", 2.0, 1.5, 5.5, 4.5),
             RectRoom("room 4", 5.5, 1.5, 9.0, 4.5)]
    doors = [DoorSpec(("hallway", "room 1"), False, 0.0, 1.0, 1.9),
             DoorSpec(("room 1", "room 2"), True, 3.0, -2.2, -1.3),
             DoorSpec(("hallway", "room 3"), False, 1.5, 3.0, 4.0),
             DoorSpec(("hallway", "room 4"), False, 1.5, 6.5, 7.4)]
    return build_hospital(rooms, doors, Pose(0.7, 0.75, 0.0), np.array([[0.0, 0.0], [0.0, 1.5]]),
                          _box(5.0, -2.3, 5.3, -2.0), cabinets=[_box(*c) for c in cabinets])


def test_cabinets_in_corners_and_against_walls_are_legal_on_both_grids():
    w = _hospital((0.0, -3.0, 0.5, -2.5), (8.5, 4.0, 9.0, 4.5), (3.5, 4.1, 4.7, 4.5), (4.0, -0.4, 4.5, 0.0))
    assert check_hospital(w, config=FAST) == [] and check_hospital(w) == []


def test_a_cabinet_just_inside_a_door_blocks_the_rooms_behind_it():
    problems = check_hospital(_hospital((1.2, -0.4, 1.7, -0.1)), config=FAST)
    assert any("hallway-room 1: the robot cannot pass" in p for p in problems)
    assert any("room 2 cannot be reached" in p for p in problems)


def test_a_cabinet_in_a_doorway_is_reported_as_blocking_it_and_reaching_out_of_its_room():
    problems = check_hospital(_hospital((1.3, -0.2, 1.6, 0.2)), config=FAST)
    assert any("hallway-room 1 is blocked by a wall or cabinet" in p for p in problems)
    assert any("cabinet 0" in p for p in problems)


def test_a_cabinet_that_cuts_off_part_of_a_room_is_reported():
    # across room 3 ([2, 5.5] x [1.5, 4.5]) but for a 0.3 m slot: the room's top 0.7 m is out of reach
    problems = check_hospital(_hospital((2.0, 3.5, 5.2, 3.8)))
    assert any(re.search(r"m2 of room 3 cannot be reached by the robot \(cut off\)", p) for p in problems)
    assert not any("room 3 cannot be reached by the robot" == p for p in problems)     # the room itself is


def test_a_cabinet_across_the_hallway_cuts_off_its_far_end():
    problems = check_hospital(_hospital((7.8, 0.0, 8.2, 1.5)))
    assert any(re.search(r"m2 of hallway cannot be reached", p) for p in problems)


def test_cabinets_in_front_of_the_parking_wall_are_reported():
    slot = check_hospital(_hospital((0.0, 0.0, 0.1, 0.6), (0.0, 0.9, 0.1, 1.5)))    # a 0.3 m slot between them
    assert slot == ["the robot cannot get to the parking wall"]


def test_an_object_touching_a_cabinet_is_reported():
    problems = check_hospital(_hospital((5.3, -2.3, 5.6, -2.0)), config=FAST)
    assert "the object stands in or touches cabinet 0" in problems


def test_a_cabinet_straddling_a_wall_is_reported():
    problems = check_hospital(_hospital((2.7, -1.0, 3.1, -0.5)), config=FAST)
    assert "cabinet 0 reaches out of room 1" in problems


# --------------------------------------------------------------------------- the command line


def test_pico_worlds_generate_furnished_writes_the_furnished_world(tmp_path, capsys):
    from pico_cli.main import main
    out = tmp_path / "f.json"
    assert main(["worlds", "generate", "hospital", "--seed", "4", "--furnished", "--out", str(out)]) == 0
    assert world_to_dict(load_world(out)) == world_to_dict(load_world(save_world(
        generate_hospital(4, furnished=True), tmp_path / "direct.json")))
    assert main(["worlds", "generate", "hospital", "--seed", "4", "--out", str(out)]) == 0
    assert not load_world(out).cabinets
    capsys.readouterr()
    assert main(["worlds", "generate", "escape-room", "--furnished"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "--furnished" in err


@pytest.mark.slow
def test_pico_bench_hospital_furnished_hands_the_furnished_world_to_each_worker(tmp_path, monkeypatch, capsys):
    import pico_cli.run
    from pico_cli import bench_hospital
    from pico_cli.configs import load_configs
    from pico_cli.main import main

    worlds = []

    def fake_run_task(req, keep_ticks=False):
        worlds.append(req.world)
        return {"world": req.world.name, "outcome": "stalled", "bumps": 0, "explored": False, "parked": False,
                "object_found": False, "sim_time_s": 30.0, "spoken_at": [], "rooms_visited": ["hallway"]}

    monkeypatch.setattr(pico_cli.run, "run_task", fake_run_task)
    rec = bench_hospital.run_hospital_job(bench_hospital.HospitalJob(2, second=False, furnished=True),
                                          load_configs(None))
    assert rec["world"] == "hospital-furnished-seed2"
    assert world_to_dict(worlds[0]) == world_to_dict(generate_hospital(2, furnished=True))
    jobs = []
    monkeypatch.setattr(bench_hospital, "run_sweep", lambda fn, configs, work, jobs_, scheduler, **_: jobs.extend(work)
                        or [])
    monkeypatch.setattr(bench_hospital, "summarise", lambda records: {"worlds": len(records)})
    monkeypatch.setattr(bench_hospital, "print_summary", lambda s, label: print(label))
    assert main(["bench", "hospital", "--seeds", "3:5", "--furnished", "--jobs", "1"]) == 0
    assert [(j.seed, j.furnished) for j in jobs] == [(-1, True), (3, True), (4, True)]
    assert "generated furnished seeds 3:5" in capsys.readouterr().out
    assert main(["bench", "escape-room", "--seeds", "0:1", "--furnished"]) == 2
    assert "--furnished is for the hospital" in capsys.readouterr().err


# about 0.4 s, kept in the quick subset: the only test of sim/generate/survey.py
def test_the_survey_counts_legal_worlds_and_the_furniture_of_both_styles():
    from sim.generate.survey import FAST as SURVEY_FAST, survey
    empty, furnished = survey(range(0, 4), False, SURVEY_FAST), survey(range(0, 4), True, SURVEY_FAST)
    assert empty == {"worlds": 4, "legal": 4, "problems": {}}
    assert furnished["legal"] == 4 and sum(furnished["pieces"].values()) == sum(
        len(generate_hospital(s, furnished=True).cabinets) for s in range(4))
    assert sum(furnished["pieces_per_room"].values()) == sum(len(generate_hospital(s).rooms) - 1 for s in range(4))
