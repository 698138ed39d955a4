"""The hand-made worlds of docs/worlds/: each loads, keeps the hospital rules (check_hospital) and is what its
description says."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from sim.generate import check_hospital
from sim.geometry import point_segment_distance, points_in_polygon
from sim.lowerbound import hospital_lower_bound
from sim.world import load_world

DOCS = Path(__file__).resolve().parents[2] / "docs" / "worlds"
FILES = sorted(DOCS.glob("*.json"))

# The first hand-made hospitals were made to try one door each, all their rooms off the hallway: the 2018 rule
# that some room is reached only through another, and the hint's one deepest room, do not hold in them. They stay
# as they are (the README's runs were measured on them); every other rule holds, and only these are allowed.
KNOWN = {
    "hospital-end-door": ["no room is reached only through another room",
                          "several rooms need the most doors: ['room A', 'room C', 'room B']"],
    "hospital-flush-doors": ["several rooms need the most doors: ['room 2', 'room 4']"],
    "hospital-hallway-flush-door": ["no room is reached only through another room",
                                    "several rooms need the most doors: ['room 1', 'room 3', 'room 2']"],
    "hospital-start-flush-door": ["no room is reached only through another room",
                                  "several rooms need the most doors: ['room 1', 'room 3', 'room 2']"],
}


def _world(name: str):
    return load_world(DOCS / f"{name}.json")


def test_there_are_the_hand_made_worlds():
    names = {f.stem for f in FILES}
    assert {"hospital-2019-cabinets", "hospital-2019", "hospital-six-rooms-cabinets",
            "hospital-rooms-off-rooms-furniture", "hospital-l-corner-doors", "hospital-corner-doors"} <= names
    assert set(KNOWN) <= names


@pytest.mark.slow
@pytest.mark.parametrize("path", FILES, ids=[f.stem for f in FILES])
def test_every_hand_made_world_loads_and_keeps_the_hospital_rules(path):
    world = load_world(path)
    assert world.task == "hospital" and world.doors and not world.unknown_keys
    assert check_hospital(world) == KNOWN.get(path.stem, [])
    assert math.isfinite(hospital_lower_bound(world))


@pytest.mark.parametrize("path", FILES, ids=[f.stem for f in FILES])
def test_every_hand_made_world_has_its_picture(path):
    assert path.with_suffix(".png").is_file()


def test_the_2019_floor_has_its_four_cabinets_in_room_corners_and_the_same_building_without_them():
    furnished, empty = _world("hospital-2019-cabinets"), _world("hospital-2019")
    np.testing.assert_array_equal(furnished.segments[:furnished.n_walls], empty.segments)
    assert not empty.cabinets and len(furnished.cabinets) == 4
    for cab in furnished.cabinets:
        assert np.allclose(np.ptp(cab, axis=0), 0.5)          # the course map's 0.5 m boxes
    walls = furnished.segments[:furnished.n_walls]
    for cab in furnished.cabinets:                              # two of its sides on walls: in a corner
        on = [np.all(point_segment_distance(cab[[k, (k + 1) % 4], 0], cab[[k, (k + 1) % 4], 1],
                                            *walls.T[:, :, None]) <= 1e-9, axis=1).any() for k in range(4)]
        assert sum(on) == 2


def test_six_rooms_seven_cabinets_one_free_standing_and_one_leaving_1_1_m_of_hallway():
    world = _world("hospital-six-rooms-cabinets")
    assert len(world.rooms) == 7 and len(world.cabinets) == 7
    walls = world.segments[:world.n_walls]
    free = [c for c in world.cabinets if np.all(point_segment_distance(c[:, :1], c[:, 1:], *walls.T) > 1.0)]
    assert len(free) == 1
    hall = next(r.polygon for r in world.rooms if r.name == "hallway")
    (in_hall,) = [c for c in world.cabinets if points_in_polygon(c.mean(axis=0), hall)[0]]
    assert hall[:, 1].max() - in_hall[:, 1].max() == pytest.approx(1.1)


def test_rooms_off_rooms_has_a_1_2_by_0_5_m_cabinet_in_front_of_a_door_inside_a_room():
    world = _world("hospital-rooms-off-rooms-furniture")
    door = next(d.segment for d in world.doors if set(d.rooms) == {"room 1", "room 2"})
    sizes = {tuple(sorted(np.round(np.ptp(c, axis=0), 6))): c for c in world.cabinets}
    cab = sizes[(0.5, 1.2)]
    span = np.sort(door[:, 1])
    assert cab[:, 1].min() < span[0] and cab[:, 1].max() > span[1]          # across the door's whole width
    assert 0.5 < cab[:, 0].min() - door[0, 0] < 1.0                          # inside room 2, in front of it


def test_the_L_hallways_doors_are_at_its_corners():
    l_world, c_world = _world("hospital-l-corner-doors"), _world("hospital-corner-doors")

    def corner_gaps(world):
        hall = next(r.polygon for r in world.rooms if r.name == "hallway")
        return sorted(round(float(np.min(np.hypot(*(d.segment[:, None, :] - hall[None]).reshape(-1, 2).T))), 6)
                      for d in world.doors if "hallway" in d.rooms)
    assert 0.1 in corner_gaps(l_world)                              # 0.1 m from the inner corner
    assert corner_gaps(c_world).count(0.0) == 2                     # flush: the inner and the far end's corner
