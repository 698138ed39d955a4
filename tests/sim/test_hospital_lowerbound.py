"""Scenarios for the hospital's lower bound (sim/lowerbound.py): the shortest tour of the disc into every room,
to the parking wall and within reach of the object, at full speed."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from pico_bt.common.errors import WorldError
from sim.generate import generate_hospital
from sim.generate.hospital import DoorSpec, RectRoom, build_hospital
from sim.geometry import clearance, distance_to_polygon, polygon_edges
from sim.lowerbound import LowerBoundConfig, hospital_lower_bound, shortest_hospital_tour
from sim.world import Pose

R = 0.2
REACH = 0.8
FINE = LowerBoundConfig(points_per_end=128)       # the m-gons within 0.4 mm of the circles per bend


def _box(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=np.float64)


def rooms_in_a_line():
    """A 9 x 2 m hallway (parking wall x = 0), room A beyond its far end through a door on x = 9,
    y in [0.3, 1.7], room C behind A through a door on x = 12 (same span), the object in C at
    (13.35, 0.85)-(13.65, 1.15); start (0.9, 1) on the centre line."""
    rooms = [RectRoom("hallway", 0, 0, 9, 2), RectRoom("room A", 9, -0.5, 12, 2.5),
             RectRoom("room C", 12, -0.5, 15, 2.5)]
    doors = [DoorSpec(("hallway", "room A"), True, 9.0, 0.3, 1.7), DoorSpec(("room A", "room C"), True, 12.0, 0.3, 1.7)]
    return build_hospital(rooms, doors, Pose(0.9, 1.0, 0.0), np.array([[0.0, 0.0], [0.0, 2.0]]),
                          _box(13.35, 0.85, 13.65, 1.15))


def side_door_world():
    """A 6 x 2 m hallway, room B below it through a door on y = 0, x in [3, 4.5]; start (0.9, 1); the object
    stands in the hallway at (0.5, 0.9)-(0.7, 1.1), within reach of the parking wall's lower end."""
    rooms = [RectRoom("hallway", 0, 0, 6, 2), RectRoom("room B", 2, -3, 5, 0)]
    doors = [DoorSpec(("hallway", "room B"), False, 0.0, 3.0, 4.5)]
    return build_hospital(rooms, doors, Pose(0.9, 1.0, 0.0), np.array([[0.0, 0.0], [0.0, 2.0]]),
                          _box(0.5, 0.9, 0.7, 1.1))


def test_rooms_in_a_line_the_tour_drives_straight_through_both_back_to_the_parking_wall_and_in_again():
    # start -> C's door (through A's) 12 - 0.9; back to the parking touch line x = r: 12 - r; in again to r
    # short of... within reach of the object's near face x = 13.35: 13.35 - 0.8 - r. All on y = 1.
    tour = shortest_hospital_tour(rooms_in_a_line(), R, REACH)
    expected = (12.0 - 0.9) + (12.0 - R) + (13.35 - REACH - R)
    assert tour.length_m == pytest.approx(expected, abs=1e-5)
    assert tour.rooms == ("room A", "room C")
    np.testing.assert_allclose(tour.parking_xy, [R, 1.0], atol=1e-5)
    np.testing.assert_allclose(tour.reach_xy, [13.35 - REACH, 1.0], atol=1e-5)
    assert hospital_lower_bound(rooms_in_a_line()) == pytest.approx(expected / 0.5, abs=1e-4)


def test_a_side_door_is_entered_around_its_post_and_the_parking_wall_left_over_the_post_again():
    """By hand: from the start S, the tangent to the disc of radius r around the door's first post c = (3, 0),
    over it and down its far side to the door's first free point (3 + r, 0) (the door line meets the disc
    there, square to it); back over the post to its top (3, r) and straight to the parking line at
    (r, r); the object is within reach there (0 more)."""
    s, c = np.array([0.9, 1.0]), np.array([3.0, 0.0])
    d = float(np.hypot(*(s - c)))
    tangent_angle = math.atan2(*(s - c)[::-1]) - math.acos(R / d)        # where the tangent from S touches
    leg_in = math.sqrt(d * d - R * R) + R * tangent_angle                 # ... then the arc down to angle 0
    leg_out = R * math.pi / 2.0 + (3.0 - R)                               # arc to the top, straight to x = r
    tour = shortest_hospital_tour(side_door_world(), R, REACH, FINE)
    assert tour.length_m == pytest.approx(leg_in + leg_out, abs=2e-3)
    assert tour.length_m >= leg_in + leg_out - 1e-6                       # a real path: never below the optimum
    coarse = shortest_hospital_tour(side_door_world(), R, REACH)          # the default m = 32: 6 mm per bend
    assert leg_in + leg_out - 1e-6 <= coarse.length_m <= leg_in + leg_out + 4 * 0.0062


@pytest.mark.slow
def test_the_order_of_the_rooms_is_chosen_not_taken_from_the_world_file():
    world = generate_hospital(3)
    shuffled = dataclasses.replace(world, rooms=world.rooms[::-1])
    a, b = shortest_hospital_tour(world, R, REACH), shortest_hospital_tour(shuffled, R, REACH)
    assert a.length_m == pytest.approx(b.length_m, abs=1e-9)
    assert list(a.rooms) != [r.name for r in world.rooms if r.name != "hallway"]     # not the listed order


def _sampled(path: np.ndarray, step: float = 0.01) -> np.ndarray:
    pts = [path[:1]]
    for a, b in zip(path[:-1], path[1:]):
        k = max(2, int(np.ceil(np.hypot(*(b - a)) / step)) + 1)
        pts.append(a + np.linspace(0.0, 1.0, k)[1:, None] * (b - a))
    return np.vstack(pts)


@pytest.mark.slow
@pytest.mark.parametrize("furnished", [False, True])
def test_the_tour_is_a_real_path_into_every_room_to_the_parking_wall_and_to_the_object(furnished):
    world = generate_hospital(1, furnished=furnished)
    tour = shortest_hospital_tour(world, R, REACH)
    assert math.isfinite(tour.length_m)
    assert tour.length_m == pytest.approx(float(np.hypot(*np.diff(tour.path, axis=0).T).sum()), abs=1e-6)
    park = int(np.flatnonzero(np.all(tour.path == tour.parking_xy, axis=1))[0])
    before, after = _sampled(tour.path[:park + 1]), _sampled(tour.path[park:])
    assert clearance(before, world.segments).min() >= R - 1e-6                      # walls and furniture
    assert clearance(after, np.vstack([world.segments, polygon_edges(world.object_polygon)])).min() >= R - 1e-6
    for room in world.rooms:                                                         # entered before parking
        assert clearance(before, polygon_edges(room.polygon)).min() <= 1e-5, room.name
    wall = world.parking_wall.reshape(1, 4)
    assert clearance(tour.parking_xy, wall)[0] == pytest.approx(R, abs=1e-5)
    assert distance_to_polygon(world.object_polygon, *tour.path[-1]) <= REACH + 1e-6
    assert sorted(tour.rooms) == sorted(r.name for r in world.rooms if r.name != "hallway")


def test_furniture_only_lengthens_the_tour_of_the_same_building():
    empty = generate_hospital(1)
    furnished = dataclasses.replace(empty, segments=np.vstack([empty.segments, polygon_edges(
        _box(3.0, 0.3, 3.6, 0.9))]), cabinets=[_box(3.0, 0.3, 3.6, 0.9)])    # a box in the hallway's way
    assert hospital_lower_bound(furnished) > hospital_lower_bound(empty)


def test_a_world_without_an_object_or_a_parking_wall_is_refused_and_the_bench_records_no_bound():
    from pico_cli.bench_hospital import lower_bound_s
    from pico_cli.configs import load_configs
    world = rooms_in_a_line()
    with pytest.raises(WorldError, match="object"):
        hospital_lower_bound(dataclasses.replace(world, object_polygon=None))
    with pytest.raises(WorldError, match="parking_wall"):
        hospital_lower_bound(dataclasses.replace(world, parking_wall=None))
    assert lower_bound_s(dataclasses.replace(world, object_polygon=None), load_configs(None)) is None
    assert lower_bound_s(world, load_configs(None)) == pytest.approx(
        ((12.0 - 0.9) + (12.0 - R) + (13.35 - REACH - R)) / 0.5, abs=1e-3)


def test_a_door_the_disc_cannot_pass_leaves_no_tour():
    rooms = [RectRoom("hallway", 0, 0, 9, 2), RectRoom("room A", 9, -0.5, 12, 2.5)]
    doors = [DoorSpec(("hallway", "room A"), True, 9.0, 0.9, 1.2)]                     # 0.3 m: narrower than 2 r
    world = build_hospital(rooms, doors, Pose(0.9, 1.0, 0.0), np.array([[0.0, 0.0], [0.0, 2.0]]),
                           _box(10.35, 0.85, 10.65, 1.15))
    assert hospital_lower_bound(world) == math.inf


@pytest.mark.slow
def test_the_bound_is_below_every_finished_mission_and_the_bench_reports_the_ratio():
    """Generated hospital 30 (3 rooms, the quickest mission of seeds 0 to 49), the mission only, as pico bench
    hospital runs it; with one record the median ratio is that record's (summarise's median is the same code for
    the whole sweep's records)."""
    from pico_cli.bench_hospital import HospitalJob, run_hospital_job, summarise
    from pico_cli.configs import load_configs
    configs = load_configs(None)
    records = [run_hospital_job(HospitalJob(seed, second=False), configs) for seed in (30,)]
    finished = [r for r in records if r["mission"]]
    assert finished                                                   # the claim is about finished runs
    for r in records:
        assert r["lower_bound_s"] == pytest.approx(hospital_lower_bound(generate_hospital(r["seed"])), abs=1e-3)
    assert all(r["lower_bound_s"] < r["sim_time_s"] for r in finished)
    summary = summarise(records)
    ratios = sorted(r["sim_time_s"] / r["lower_bound_s"] for r in finished)
    assert summary["median_ratio"] == pytest.approx(float(np.median(ratios)), abs=1e-3) and summary["median_ratio"] > 1.0


def test_pico_worlds_render_tour_draws_the_shortest_tour_and_prints_its_time(tmp_path, capsys):
    from pico_cli.main import main
    from sim.world import save_world
    world_file = save_world(rooms_in_a_line(), tmp_path / "line.json")
    plain, toured = tmp_path / "plain.png", tmp_path / "tour.png"
    assert main(["worlds", "render", str(world_file), "--out", str(plain)]) == 0
    assert main(["worlds", "render", str(world_file), "--tour", "--out", str(toured)]) == 0
    out = capsys.readouterr().out
    assert "lower bound: 35.25 m, 70.5 s at 0.5 m/s; rooms room A, room C" in out
    import cv2
    a, b = cv2.imread(str(plain)), cv2.imread(str(toured))
    assert a.shape == b.shape and np.count_nonzero(np.any(a != b, axis=2)) > 1000       # the tour is drawn
    escape = tmp_path / "escape.json"
    escape.write_text('{"task": "escape-room", "points": [{"x": 0, "y": 0}, {"x": 4, "y": 0}, {"x": 4, "y": 3}], '
                      '"walls": [[0, 1], [1, 2], [2, 0]], "start": {"x": 2.5, "y": 0.8, "a": 0}}')
    assert main(["worlds", "render", str(escape), "--tour"]) == 2
    assert "--tour is for a hospital" in capsys.readouterr().err
