"""The object search: the hint's rule on door trees of several shapes, what the map does not explain, the
stop point, and a second program that has a saved map as its only memory."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hospital_scenes import Harness, tiny_hospital
from paths import DATA
from scenes import laser_from

from pico_bt.config import ControllerConfig
from pico_bt.mapping.grid import OccupancyGrid
from pico_bt.mapping.walls import WallMap
from pico_bt.tasks.hospital.mapfile.save import map_dict, reference_of, saved_map_from_dict
from pico_bt.tasks.hospital.model import HospitalModel
from pico_bt.tasks.hospital.search.objects import ObjectConfigView, ObjectTracker, object_sightings
from pico_bt.tasks.hospital.search.order import parse_hint, search_order
from pico_bt.tasks.hospital.search.skill import stand_off_point
from sim.geometry import distance_to_polygon, polygon_edges

CFG = ControllerConfig()


def tree_model(parents: dict[int, int | None], positions: dict[int, tuple[float, float]]) -> HospitalModel:
    """A hospital model with rooms ``0..n`` (0 the hallway), each entered by a door from its parent."""
    hm = HospitalModel(OccupancyGrid(CFG.mapping), WallMap(CFG.mapping))
    hm.add_room(np.array(positions[0], float), None)
    for r in sorted(k for k in parents if k != 0):
        p = parents[r]
        a = 0.5 * (np.array(positions[p]) + np.array(positions[r]))
        d = hm.add_door(a - [0.4, 0.0], a + [0.4, 0.0], np.array([0.0, 1.0]), p, None)
        room = hm.add_room(np.array(positions[r], float), d.ident)
        d.room_to = room.ident
    return hm


def test_the_hint_names_the_room_that_takes_the_most_doors_along_a_chain():
    hm = tree_model({0: None, 1: 0, 2: 1, 3: 2}, {0: (0, 0), 1: (0, 3), 2: (0, 6), 3: (0, 9)})
    order = search_order(hm, {"rule": "most-doors-from-hallway"}, 0)
    assert [r for r, _ in order] == [3, 2, 1]                # the deepest first, then the nearest next
    assert "3 doors from the hallway" in order[0][1]


def test_in_a_star_every_room_is_one_door_deep_and_the_tie_is_searched_nearest_first():
    hm = tree_model({0: None, 1: 0, 2: 0, 3: 0}, {0: (0, 0), 1: (5, 2), 2: (1, 2), 3: (3, 2)})
    order = search_order(hm, {"rule": "most-doors-from-hallway"}, 0)
    assert [r for r, _ in order] == [2, 3, 1]
    assert all("tied" in why for _r, why in order)


def test_two_rooms_tied_for_most_doors_both_come_before_the_rest():
    hm = tree_model({0: None, 1: 0, 2: 1, 3: 0, 4: 3, 5: 0},
                    {0: (0, 0), 1: (2, 2), 2: (2, 5), 3: (8, 2), 4: (8, 5), 5: (1, -3)})
    order = [r for r, _ in search_order(hm, "most-doors-from-hallway", 0)]
    assert set(order[:2]) == {2, 4} and order[0] == 2
    assert sorted(order) == [1, 2, 3, 4, 5]


def test_a_named_room_goes_first_and_no_hint_searches_the_nearest_room_first():
    hm = tree_model({0: None, 1: 0, 2: 0}, {0: (0, 0), 1: (1, 2), 2: (6, 2)})
    assert [r for r, _ in search_order(hm, "room:room 2", 0)] == [2, 1]
    assert [r for r, _ in search_order(hm, {"room": "room 2"}, 0)] == [2, 1]
    assert [r for r, _ in search_order(hm, None, 0)] == [1, 2]
    assert [r for r, _ in search_order(hm, "room 9", 0)] == [1, 2]   # a name the map lacks: no room first
    with pytest.raises(ValueError):
        parse_hint({"rule": "biggest-room"})


def test_the_hallways_far_end_is_searched_last_and_only_when_asked_and_mapped():
    hm = tree_model({0: None, 1: 0, 2: 0}, {0: (0, 0), 1: (1, 2), 2: (6, 2)})
    assert [r for r, _ in search_order(hm, None, 0, hallway_end=True)] == [1, 2]     # no far end mapped
    hm.hallway_end = np.array([9.0, -2.0])
    order = search_order(hm, "room:room 2", 0, hallway_end=True)
    assert [r for r, _ in order] == [2, 1, 0] and "far end" in order[-1][1]
    assert [r for r, _ in search_order(hm, "room:room 2", 0)] == [2, 1]


@pytest.mark.slow
def test_a_saved_maps_hallway_end_comes_back_and_a_broken_one_is_refused(tiny_map):
    from pico_bt.tasks.hospital.mapfile.save import MapError
    _h, data, _ref = tiny_map
    saved = saved_map_from_dict(dict(data, hallway_end={"x": 4.5, "y": -1.25}))
    assert np.allclose(saved.hallway_end, [4.5, -1.25])
    assert saved_map_from_dict({k: v for k, v in data.items() if k != "hallway_end"}).hallway_end is None
    for bad in ({"x": "far"}, {"x": float("nan"), "y": 0.0}):
        with pytest.raises(MapError, match="hallway_end|not a saved"):
            saved_map_from_dict(dict(data, hallway_end=bad))


@pytest.fixture(scope="module")
def tiny_map():
    """The tiny hospital mapped (hallway and room 1), its saved map and the reference built from it."""
    h = Harness(tiny_hospital())
    h.turn((0.5, 0.7))
    for x in np.linspace(0.5, 3.0, 15):
        h.see((x, 0.7, 0.0))
    door = h.hm.doors[0]
    room = h.hm.add_room(door.exit(0.6), door.ident)
    door.room_to, door.door_in = room.ident, True
    h.hm.current_room = room.ident
    h.turn((3.0, -1.0), steps=80)
    data = map_dict(h.hm, h.wm, h.cfg)
    return h, data, reference_of(saved_map_from_dict(data), h.cfg.mapping.cell_m)


def view(sc=CFG.search) -> ObjectConfigView:
    return ObjectConfigView(sc.tolerance_m, sc.gap_m, sc.min_points, sc.min_size_m, sc.max_size_m,
                            sc.door_clearance_m)


def scan_points_in_start_frame(h: Harness, segments: np.ndarray, pose) -> np.ndarray:
    from pico_bt.perception.pipeline import extract_features
    f = extract_features(laser_from(segments, pose), h.cfg.perception)
    sx, sy, sa = h.to_start(pose)
    c, s = math.cos(sa), math.sin(sa)
    return f.points.xy[f.points.valid] @ np.array([[c, -s], [s, c]]).T + [sx, sy]


@pytest.mark.slow
def test_the_map_explains_the_room_as_it_was_mapped(tiny_map):
    h, _data, ref = tiny_map
    pts = scan_points_in_start_frame(h, h.world.segments, (3.0, -1.0, -1.0))
    assert object_sightings(pts, ref, view()) == []


@pytest.mark.slow
def test_a_box_placed_after_the_map_was_saved_is_an_object_in_its_room_with_a_stop_point_close_to_it(tiny_map):
    h, _data, ref = tiny_map
    box = h.world.object_polygon                              # (3, -2) in the world, 0.3 m a side
    walls = np.vstack([h.world.segments, polygon_edges(box)])
    pose = (3.0, -0.6, -math.pi / 2)
    tracker = ObjectTracker(CFG.search.associate_m, CFG.search.confirm_hits, CFG.search.drop_misses,
                            CFG.search.view_range_m)
    sx, sy, sa = h.to_start(pose)
    for _ in range(CFG.search.confirm_hits):
        groups = object_sightings(scan_points_in_start_frame(h, walls, pose), ref, view())
        assert len(groups) == 1
        tracker.update(groups, np.array([sx, sy, sa]), CFG.safety.fov_half_rad)
    best = tracker.best()
    assert best is not None and best.confirmed
    centre_world = box.mean(axis=0)
    assert np.linalg.norm(best.xy + [0.5, 0.7] - centre_world) < 0.2     # start frame: the world moved by (-0.5, -0.7)
    stop = stand_off_point(best, np.array([sx, sy]), CFG.search.stand_off_m) + [0.5, 0.7]
    d = distance_to_polygon(box, float(stop[0]), float(stop[1]))
    assert 0.3 < d < 0.8                                   # clear of it, and within the rules' 0.8 m


def test_the_surface_driven_up_to_is_the_objects_own_not_what_its_sighting_runs_on_into():
    """A group of unexplained points: the object's face (x 3.0 to 3.3 at y = 0) running on, past a gap too small to
    break the group, into 0.6 m of something the map lacks nearer the robot (x 3.45 to 4.05): the near point stays on
    the object, within the association radius of its centre."""
    sc = CFG.search
    tracker = ObjectTracker(sc.associate_m, sc.confirm_hits, sc.drop_misses, sc.view_range_m)
    face = np.column_stack([np.linspace(3.0, 3.3, 7), np.zeros(7)])
    tail = np.column_stack([np.linspace(3.4, 4.0, 13), np.zeros(13)])
    robot = np.array([5.0, 0.5, math.pi])
    for _ in range(sc.confirm_hits):
        tracker.update([face], robot, CFG.safety.fov_half_rad)
    tracker.update([np.vstack([face, tail])], robot, CFG.safety.fov_half_rad)
    best = tracker.best()
    assert best is not None and best.hits == sc.confirm_hits + 1
    assert np.linalg.norm(best.near - best.xy) <= sc.associate_m
    assert best.near[0] < 3.4 + sc.associate_m          # not the tail's end nearest the robot (4.0, 0)


@pytest.mark.slow
def test_a_sighting_seen_once_is_no_object(tiny_map):
    h, _data, ref = tiny_map
    walls = np.vstack([h.world.segments, polygon_edges(h.world.object_polygon)])
    pose = (3.0, -0.6, -math.pi / 2)
    tracker = ObjectTracker(CFG.search.associate_m, CFG.search.confirm_hits, CFG.search.drop_misses,
                            CFG.search.view_range_m)
    tracker.update(object_sightings(scan_points_in_start_frame(h, walls, pose), ref, view()),
                   np.array(h.to_start(pose)), CFG.safety.fov_half_rad)
    assert tracker.best() is None


@pytest.mark.slow
def test_a_second_program_starts_from_the_saved_map_alone_and_goes_straight_to_the_search(tiny_map, tmp_path):
    import json

    from pico_bt.tasks.hospital.mapfile.save import load_saved_map
    from trees.hospital import build_controller

    h, data, _ref = tiny_map
    data = dict(data, parked_pose={"x": 0.3, "y": 0.0, "a": 0.0})
    path = tmp_path / "HospitalRoom.json"
    path.write_text(json.dumps(data))
    saved = load_saved_map(path)
    ctl = build_controller(ControllerConfig(), prior_map=saved, start_pose=saved.parked_pose,
                           hint={"rule": "most-doors-from-hallway"})
    try:
        hm = ctl.hospital
        assert [r.name for r in hm.rooms] == ["hallway", "room 1"] and hm.parking.parked
        assert hm.current_room == 0 and hm.reference is not None
        assert len(hm.walls.walls()) == len(data["walls"])
        assert np.allclose(ctl.world_model.origin, [0.3, 0.0, 0.0])
        assert np.allclose(hm.hallway_end, [data["hallway_end"][k] for k in "xy"])
        from scenes import laser_from as scan_of

        from pico_bt.robot.io import OdometryData
        world_pose = (0.5 + 0.3, 0.7, 0.0)                       # the parked pose, in the world
        cmd = ctl.tick(scan_of(h.world.segments, world_pose), OdometryData(0.0, 0.0, 0.0, 0.0), 0.0)
        assert ctl.plan.state == "Object_Detection"
        assert np.allclose(ctl.world_model.pose, [0.3, 0.0, 0.0], atol=0.05)
        assert any("hint most-doors-from-hallway" in text for _t, text in ctl.planning_log)
        assert math.isfinite(cmd.vx)
    finally:
        ctl.close()


def test_a_second_program_parked_just_outside_every_saved_outline_starts_in_the_nearest_room():
    """Found by the fault campaign's laser blackout (generated seed 56, `--seeds 40:100`): the blackout
    during the first look round left the hallway's saved outline 3 cm short of the parking wall, so the
    parked pose lay in no outline; the second program started in no room and crashed on its second scan."""

    from pico_bt.tasks.hospital.mapfile.save import load_saved_map
    from pico_bt.tasks.hospital.model import HALLWAY
    from trees.hospital import HospitalController

    prior = load_saved_map(DATA / "parked-outside-outline.json")
    ctrl = HospitalController(ControllerConfig(), prior_map=prior, start_pose=prior.parked_pose)
    hm = ctrl.hospital
    assert hm.room_at(prior.parked_pose[:2]) is None
    assert hm.current_room == HALLWAY
    inside = hm.rooms[2].centre
    assert hm.nearest_room(inside) == hm.room_at(inside) == 2
