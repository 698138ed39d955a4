"""Furniture is not architecture: a cabinet seen all round is a closed box, and a gap beside it is no door."""
from __future__ import annotations

import numpy as np
from hospital_scenes import Harness, tiny_hospital

from pico_bt.tasks.hospital.model import Door
from pico_bt.tasks.hospital.monitoring.furniture import building_walls, closed_boxes, door_test, no_door_reason

#: a 0.6 x 0.6 m cabinet standing free in room 1 of the tiny hospital (room 1: x 1.5..4.5, y -3..0)
CABINET = np.array([[2.7, -2.1], [3.3, -2.1], [3.3, -1.5], [2.7, -1.5]])


def furnished(cabinet: np.ndarray = CABINET):
    world = tiny_hospital(object_xy=(4.0, -2.6))
    edges = np.hstack([cabinet, np.roll(cabinet, -1, axis=0)])
    world.segments = np.vstack([world.segments, edges])
    world.n_walls = len(world.segments)
    return world


def seen_from(world, points) -> Harness:
    h = Harness(world)
    h.turn((world.start.x, world.start.y))
    for xy in points:
        h.turn(xy, steps=40)
    return h


def to_start(h: Harness, xy) -> np.ndarray:
    x, y, _ = h.to_start((xy[0], xy[1], 0.0))
    return np.array([x, y])


ALL_ROUND = [(3.0, -0.4), (1.9, -1.8), (3.0, -2.7), (4.1, -1.8)]     # in front of, beside and behind it


def test_a_cabinet_seen_all_round_is_one_closed_box_where_it_stands():
    h = seen_from(furnished(), ALL_ROUND)
    boxes = closed_boxes(h.hm.grid, h.cfg.hospital, h.hm.walls.walls())
    assert len(boxes.outlines) == 1
    centre = boxes.outlines[0].mean(axis=0)
    assert np.linalg.norm(centre - to_start(h, CABINET.mean(axis=0))) < 0.1
    sides = np.linalg.norm(np.diff(np.vstack([boxes.outlines[0], boxes.outlines[0][:1]]), axis=0), axis=1)
    assert np.all(np.abs(sides - 0.6) < 0.15)
    # its faces are no walls of the building; the room's walls are
    walls = h.hm.walls.walls()
    kept = building_walls(walls, boxes, h.hm.grid)
    assert 0 < len(kept) < len(walls)


def test_a_cabinet_seen_from_the_front_only_is_not_yet_a_box_nor_is_an_empty_room():
    front = seen_from(furnished(), [(3.0, -0.4)])
    assert closed_boxes(front.hm.grid, front.cfg.hospital, front.hm.walls.walls()).outlines == []
    empty = seen_from(tiny_hospital(), ALL_ROUND)
    assert closed_boxes(empty.hm.grid, empty.cfg.hospital, empty.hm.walls.walls()).outlines == []


def _door(h: Harness, a, b, into) -> Door:
    a, b = to_start(h, a), to_start(h, b)
    t = (b - a) / np.linalg.norm(b - a)
    normal = np.array([-t[1], t[0]])
    mid = 0.5 * (a + b)
    if np.dot(to_start(h, into) - mid, normal) < 0:
        normal = -normal
    return Door(99, a, b, normal, 0)


def test_the_gap_between_a_free_standing_cabinet_and_a_wall_is_no_door_but_the_rooms_door_is_one():
    h = seen_from(furnished(), ALL_ROUND)
    cfg = h.cfg.hospital
    boxes = closed_boxes(h.hm.grid, cfg, h.hm.walls.walls())
    t = door_test(h.hm.grid, boxes, building_walls(h.hm.walls.walls(), boxes, h.hm.grid), h.cfg.safety.footprint_radius_m, cfg)
    gap = _door(h, (2.7, -1.8), (1.5, -1.8), (2.1, -2.5))          # cabinet's west face to room 1's west wall
    assert "meet round it" in no_door_reason(gap, t, cfg)
    door = _door(h, (2.6, 0.0), (3.4, 0.0), (3.0, -0.6))           # the hallway's door into room 1
    assert no_door_reason(door, t, cfg) == ""


def test_the_pocket_between_a_cabinet_and_the_corner_it_stands_near_is_no_door():
    """A cabinet against room 1's south wall, 0.6 m from its west wall: the pocket beside it has door width, but
    it is no room (the robot hardly fits in it, and with the cabinet erased it is part of the room)."""
    cabinet = np.array([[2.1, -3.0], [2.7, -3.0], [2.7, -2.5], [2.1, -2.5]])
    h = seen_from(furnished(cabinet), [(2.4, -1.5), (1.8, -1.9), (3.3, -2.6), (1.8, -2.7)])
    cfg = h.cfg.hospital
    boxes = closed_boxes(h.hm.grid, cfg, h.hm.walls.walls())
    assert len(boxes.outlines) == 1
    t = door_test(h.hm.grid, boxes, building_walls(h.hm.walls.walls(), boxes, h.hm.grid),
                  h.cfg.safety.footprint_radius_m, cfg)
    pocket = _door(h, (2.1, -2.5), (1.5, -2.5), (1.8, -2.8))
    assert no_door_reason(pocket, t, cfg) != ""                     # a niche, or a part of the room
    door = _door(h, (2.6, 0.0), (3.4, 0.0), (3.0, -0.6))
    assert no_door_reason(door, t, cfg) == ""
