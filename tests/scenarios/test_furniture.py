"""Furniture is not architecture: a cabinet seen all round is a closed box, and a gap beside it is no door."""
from __future__ import annotations

import numpy as np
import pytest
from hospital_scenes import Harness, tiny_hospital

from pico_bt.mapping.config import MappingConfig
from pico_bt.mapping.grid import OccupancyGrid
from pico_bt.mapping.walls import WallMap
from pico_bt.tasks.hospital.config import HospitalConfig
from pico_bt.tasks.hospital.model import Door, HospitalModel
from pico_bt.tasks.hospital.monitoring.doors import cuts_room, reattribute_doors, update_doors
from pico_bt.tasks.hospital.monitoring.furniture import (
    building_walls,
    closed_boxes,
    door_test,
    hidden_walls,
    no_door_reason,
)
from pico_bt.tasks.hospital.monitoring.posts import wall_across
from pico_bt.tasks.hospital.monitoring.rooms import room_region
from pico_bt.worldmodel.openings import ExitCandidate

#: a 0.6 x 0.6 m cabinet standing free in room 1 of the tiny hospital (room 1: x 1.5..4.5, y -3..0)
CABINET = np.array([[2.7, -2.1], [3.3, -2.1], [3.3, -1.5], [2.7, -1.5]])


def _rect(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    """An axis-aligned rectangle's corners (4, 2) [m], counter-clockwise."""
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])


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


@pytest.mark.slow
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


@pytest.mark.slow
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


@pytest.mark.slow
def test_the_gap_between_a_free_standing_cabinet_and_a_wall_is_no_door_but_the_rooms_door_is_one():
    h = seen_from(furnished(), ALL_ROUND)
    cfg = h.cfg.hospital
    boxes = closed_boxes(h.hm.grid, cfg, h.hm.walls.walls())
    t = door_test(h.hm.grid, boxes, building_walls(h.hm.walls.walls(), boxes, h.hm.grid),
                  h.cfg.safety.footprint_radius_m, cfg)
    gap = _door(h, (2.7, -1.8), (1.5, -1.8), (2.1, -2.5))          # cabinet's west face to room 1's west wall
    assert "meet round it" in no_door_reason(gap, t, cfg)
    door = _door(h, (2.6, 0.0), (3.4, 0.0), (3.0, -0.6))           # the hallway's door into room 1
    assert no_door_reason(door, t, cfg) == ""


@pytest.mark.slow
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


def _in_room_1(cabinet: np.ndarray, looks=((3.0, -0.6), (3.0, -1.5)), **overrides) -> Harness:
    """The harness with the robot in room 1 of the tiny hospital (furnished with ``cabinet``), looking round from
    ``looks`` (world points: inside its door, its middle)."""
    from pico_bt.config import ControllerConfig
    cfg = ControllerConfig()
    for k, v in overrides.items():
        setattr(cfg.hospital, k, v)
    world = furnished(cabinet)
    h = Harness(world, cfg, one_post=True)
    h.turn((world.start.x, world.start.y))
    room = h.hm.add_room(to_start(h, (3.0, -0.6)), None)
    h.hm.current_room = room.ident
    for xy in looks:
        h.turn(xy)
    return h


@pytest.mark.slow
@pytest.mark.parametrize("rule", [True, False])
def test_the_gap_between_a_cabinet_in_a_corner_and_the_rooms_far_wall_is_no_door_of_the_room(rule):
    """A 1.6 x 0.6 m cabinet in room 1's south-west corner: its north face, carried on east past its corner, meets
    the room's east wall 1.4 m away (one post: the cabinet's corner; a wall that goes on: the east wall), and its
    east face runs from that corner into the far side. With the rule (``solid_post_no_door``) that is no door of
    the room; without it (and without the closed-box tests) it was one. The east face shows from east of it
    only (where the robot goes to pass the gap)."""
    cabinet = np.array([[1.5, -3.0], [3.1, -3.0], [3.1, -2.4], [1.5, -2.4]])
    h = _in_room_1(cabinet, looks=((3.0, -0.6), (3.0, -1.5), (3.9, -1.6)), solid_post_no_door=rule, furniture=False)
    inside = [d for d in h.hm.doors if d.room_from != 0]
    assert (not inside) is rule


@pytest.mark.slow
def test_a_door_that_leads_into_a_room_reached_another_way_is_no_door_and_the_robot_is_in_that_room():
    """The 2018 rules have no loops. An opening of room 1 just inside its door from the hallway (as the gap between
    a cabinet in a corner and a wall can be), passed towards the hallway, ends in the hallway: booked as a new
    room it would be the hallway twice. It is no door, and the robot is in the hallway."""
    from fsm.hospital import HospitalPlanning
    from pico_bt.navigation.planner import PathPlanner
    from pico_bt.tasks.hospital.model import HALLWAY

    h = seen_from(tiny_hospital(), [(3.0, -0.6), (3.0, -1.5)])
    hm = h.hm
    door = hm.doors[0]
    room = hm.add_room(door.exit(0.6), door.ident)
    door.room_to, door.door_in = room.ident, True
    hm.current_room = room.ident
    a, b = to_start(h, (2.6, -0.25)), to_start(h, (3.4, -0.25))
    fake = hm.add_door(a, b, np.array([0.0, 1.0]) @ np.eye(2), room.ident, None)
    fake.normal = door.normal * -1.0                          # from room 1 back towards the hallway
    p = HospitalPlanning(h.wm, hm, PathPlanner(hm.grid, h.cfg.navigation), h.cfg)
    p._passed(fake.ident, True)
    assert not hm.has_door(fake.ident) and hm.current_room == HALLWAY
    assert len(hm.rooms) == 2 and any("no loops" in text for _t, text in hm.log)


@pytest.mark.slow
def test_passing_a_door_stops_before_another_doors_line_behind_it():
    """The crossing's far point is pulled in before what lies behind the door: here another door's line 0.5 m past
    it (the gap beside a corner cabinet, with the room's own door right behind)."""
    from pico_bt.navigation.planner import PathPlanner
    from pico_bt.tasks.hospital.skills import SkillContext
    from pico_bt.tasks.hospital.skills.door import PassDoor, travel_direction

    h = seen_from(tiny_hospital(), [(3.0, -0.6), (3.0, -1.5)])
    hm, cfg = h.hm, h.cfg
    door = hm.doors[0]                                        # the hallway's door into room 1, normal into room 1
    behind = hm.add_door(door.a + 0.5 * door.normal, door.b + 0.5 * door.normal, door.normal, 0, None)
    ctx = SkillContext(h.wm, hm, PathPlanner(hm.grid, cfg.navigation), cfg)
    skill = PassDoor(door.ident, True)
    assert abs(skill.free_depth(ctx, door, travel_direction(door, True)) - 0.5) < 0.06
    hm.doors.remove(behind)
    hm.rooms[0].doors.remove(behind.ident)
    assert skill.free_depth(ctx, door, travel_direction(door, True)) > cfg.hospital.exit_offset_m


def test_merging_a_room_through_a_door_that_was_none_leaves_no_door_behind():

    hm = HospitalModel(OccupancyGrid(MappingConfig()), WallMap(MappingConfig()))
    hm.add_room(np.zeros(2), None)
    d0 = hm.add_door(np.array([1.0, 0.0]), np.array([2.0, 0.0]), np.array([0.0, -1.0]), 0, None)
    a = hm.add_room(np.array([1.5, -1.0]), d0.ident)
    d0.room_to = a.ident
    d1 = hm.add_door(np.array([1.0, -2.0]), np.array([2.0, -2.0]), np.array([0.0, -1.0]), a.ident, None)
    b = hm.add_room(np.array([1.5, -3.0]), d1.ident)
    d1.room_to = b.ident
    d2 = hm.add_door(np.array([3.0, -3.0]), np.array([3.0, -4.0]), np.array([1.0, 0.0]), b.ident, None)
    hm.merge_through(d1.ident, "a cabinet's gap")
    assert sorted(a.doors) == [d0.ident, d2.ident] and hm.door(d2.ident).room_from == a.ident
    assert [d.ident for d in hm.doors_of(a.ident)] == [d0.ident, d2.ident]
    assert b.merged_into == a.ident and b.doors == []


def test_a_door_seen_from_along_the_hallway_only_is_no_niche_nor_a_way_round():
    """The built-in hospital in its first 0.6 s: its far door is seen from the start along the hallway, nothing
    behind it is known yet. The test of its far side must start on its far side (the open cell nearest its exit
    point lay before the door, and the door was dropped at 0.6 s: "its two sides meet round it")."""
    from sim.builtin import builtin_world_path
    from sim.world import load_world

    world = load_world(builtin_world_path("hospital-2018"))
    h = Harness(world)
    for a in np.linspace(0.0, 0.62, 13):
        h.see((world.start.x, world.start.y, float(a)))
    cfg = h.cfg.hospital
    boxes = closed_boxes(h.hm.grid, cfg, h.hm.walls.walls())
    t = door_test(h.hm.grid, boxes, building_walls(h.hm.walls.walls(), boxes, h.hm.grid),
                  h.cfg.safety.footprint_radius_m, cfg)
    door = _door(h, (6.07, 1.5), (7.02, 1.5), (6.5, 2.1))
    assert no_door_reason(door, t, cfg) == ""


@pytest.mark.slow
def test_a_sighting_across_a_wall_the_map_holds_neither_moves_a_door_nor_makes_one():
    """Seen from far along the hallway, the wall beside a door (and a cabinet's shadow on it) left a gap in the
    scan from the door's post to the cabinet's corner, 1.4 m wide: its sightings moved the door's post there,
    and the robot later drove into that wall (furnished seed 35). The merged walls hold the wall: the sighting
    counts for nothing."""
    h = Harness(tiny_hospital(), rng=np.random.default_rng(3))
    h.turn((0.5, 0.7))
    for x in np.linspace(0.5, 2.5, 12):
        h.see((x, 0.7, 0.0))
    d = h.hm.doors[0]
    before = np.array([d.a, d.b])
    right = max(d.a, d.b, key=lambda p: p[0])
    left = min(d.a, d.b, key=lambda p: p[0])
    across = ExitCandidate(77, left.copy(), right + np.array([0.6, 0.0]), d.normal.copy(), hits=40, confirmed=True)
    walls = h.hm.walls.walls()
    cfg = h.cfg.hospital
    assert wall_across(walls, across.a, across.b, cfg) > cfg.door_line_wall_m
    assert wall_across(walls, d.a, d.b, cfg) == 0.0                       # the door's own line is open
    made = update_doors(h.hm, [across], h.monitor.region, h.hm.grid, cfg, {}, walls)
    assert made == [] and len(h.hm.doors) == 1
    assert np.allclose(np.array([d.a, d.b]), before)
    made = update_doors(h.hm, [across], h.monitor.region, h.hm.grid, cfg, {})   # without the walls: it would
    assert np.abs(np.array([d.a, d.b]) - before).max() > 0.05


def test_a_door_passed_from_what_turned_out_a_room_of_its_own_is_rebooked_to_that_room():
    """A door at the hallway's corner decided late (with the robot beyond it) cuts off what had been the
    hallway's far side as a room; the door the robot had passed from there into a room behind leads from that
    room, or the way there crosses a door no route names (furnished seed 37: "no path" to that room in the
    search)."""

    cfg = HospitalConfig()
    grid = OccupancyGrid(MappingConfig())
    # the hallway x 0..6, y 0..1.4; room A x -3..0, y -1..3, through a door at the hallway's end (x = 0,
    # y 0.3..1.1); room B above room A, y 3..5, through a door x -2..-1 on y = 3
    walls = np.array([[0, 0, 6, 0], [6, 0, 6, 1.4], [6, 1.4, 0, 1.4], [0, 1.4, 0, 3], [0, 0, 0, -1],
                      [0, -1, -3, -1], [-3, -1, -3, 3], [-3, 3, -2, 3], [-1, 3, 0, 3], [-3, 3, -3, 5],
                      [-3, 5, 0, 5], [0, 5, 0, 3], [0, 0.0, 0, 0.3], [0, 1.1, 0, 1.4]], float)
    grid.paint([_rect(0, 0, 6, 1.4), _rect(-3, -1, 0, 3), _rect(-3, 3, 0, 5)], walls)
    hm = HospitalModel(grid, WallMap(MappingConfig()))
    hm.add_room(np.array([3.0, 0.7]), None)                                   # the hallway
    up = hm.add_door(np.array([-2.0, 3.0]), np.array([-1.0, 3.0]), np.array([0.0, 1.0]), 0, None)
    b = hm.add_room(np.array([-1.5, 4.0]), up.ident)                          # passed from "the hallway"
    up.room_to, up.door_in, up.door_out = b.ident, True, True
    corner = hm.add_door(np.array([0.0, 1.1]), np.array([0.0, 0.3]), np.array([-1.0, 0.0]), 0, None)
    a = hm.add_room(np.array([-1.5, 1.0]), corner.ident)
    corner.room_to, corner.door_in = a.ident, True
    hm.current_room = a.ident
    assert b.depth == 1
    barriers = np.vstack([hm.barriers(0.0), walls])
    region = room_region(grid, a.seed, barriers)
    moved = reattribute_doors(hm, region, grid, cfg, barriers)
    assert moved == [up] and up.room_from == a.ident and up.ident in a.doors and up.ident not in hm.room(0).doors
    assert b.depth == 2 and hm.route(0, b.ident) == [(corner.ident, a.ident), (up.ident, b.ident)]
    assert reattribute_doors(hm, region, grid, cfg, barriers) == []           # once
    hm.current_room = b.ident                       # from room B, the door into it is never booked to room B
    assert reattribute_doors(hm, room_region(grid, b.seed, barriers), grid, cfg, barriers) == []


def test_an_opening_with_a_door_passed_from_the_room_beyond_it_cuts_the_room_and_is_no_door():
    """The gap between a cabinet against the hallway's wall and the wall across, confirmed by the scan with a post
    on both sides, was a door of the hallway (furnished seeds 49, 53): the hallway's doors passed beyond it say
    that what it cuts off is the hallway itself. An opening of a room that holds no passed door is left alone."""

    cfg = HospitalConfig()
    grid = OccupancyGrid(MappingConfig())
    walls = np.array([[0, 0, 4.5, 0], [5.3, 0, 6, 0], [6, 0, 6, 1.4], [6, 1.4, 0, 1.4], [0, 1.4, 0, 0],
                      [3.0, 0, 3.0, 0.35], [3.0, 0.35, 3.4, 0.35], [3.4, 0.35, 3.4, 0],          # the cabinet
                      [4.5, 0, 4.5, -3], [4.5, -3, 5.3, -3], [5.3, -3, 5.3, 0]], float)
    free = [_rect(0, 0, 3.0, 1.4), _rect(3.0, 0.35, 3.4, 1.4), _rect(3.4, 0, 6, 1.4), _rect(4.5, -3, 5.3, 0)]
    grid.paint(free, walls)
    hm = HospitalModel(grid, WallMap(MappingConfig()))
    hm.add_room(np.array([1.0, 0.7]), None)
    door = hm.add_door(np.array([4.5, 0.0]), np.array([5.3, 0.0]), np.array([0.0, -1.0]), 0, None)
    room = hm.add_room(np.array([4.9, -1.5]), door.ident)
    door.room_to, door.door_in, door.door_out = room.ident, True, True
    barriers = np.vstack([hm.barriers(0.0), walls])
    across = ExitCandidate(5, np.array([3.0, 0.35]), np.array([3.0, 1.4]), np.array([1.0, 0.0]), hits=20,
                           confirmed=True)
    assert cuts_room(hm, across, np.array([1.0, 0.0]), grid, cfg, barriers) is door
    door.door_in = False                                  # not passed: nothing says the far side is the hallway
    assert cuts_room(hm, across, np.array([1.0, 0.0]), grid, cfg, barriers) is None



@pytest.mark.parametrize("offset_m", [0.0, 0.01, 0.02, 0.03, 0.04])
def test_a_cabinet_beside_the_post_of_a_door_between_two_rooms_leaves_it_a_door(offset_m):
    """docs/worlds/hospital-cabinet-by-inner-door: a cabinet against room B's wall, 0.2 m beside the post of the
    door to room D. The stub of wall between them is too short to be a merged wall, and the wall behind the
    cabinet was never seen: only the piece that carries the wall on behind the box keeps the box's cells, erased
    as free, from joining room D to room B round the door. Where the wall's line fell in the cell next to the
    box's grown mask (here: 3 and 4 cm into a 5 cm cell), the piece's middle was off the box, no hidden wall was
    drawn, and the door was taken for none ("its two sides meet round it"; room D was never entered)."""
    x = 3.0 + offset_m                        # room D x - 2.5 .. x, room B x .. x + 3, both y 0 .. 3
    cabinet = [[x + 0.6, 1.7, x, 1.7], [x + 0.6, 1.7, x + 0.6, 2.3], [x + 0.6, 2.3, x, 2.3]]
    seen = np.array([[x, 0, x + 3, 0], [x, 3, x + 3, 3], [x + 3, 0, x + 3, 3], [x, 0, x, 0.7], [x, 2.3, x, 3],
                     [x - 2.5, 0, x, 0], [x - 2.5, 0, x - 2.5, 3], [x - 2.5, 3, x, 3]] + cabinet, float)
    stub = np.array([[x, 1.5, x, 1.7]])       # the wall between the door's post and the cabinet, 0.2 m
    cfg = HospitalConfig()
    grid = OccupancyGrid(MappingConfig())
    grid.paint([_rect(x, 0, x + 3, 1.7), _rect(x + 0.6, 1.7, x + 3, 2.3), _rect(x, 2.3, x + 3, 3),
                _rect(x - 2.5, 0, x, 3)], np.vstack([seen, stub]))
    boxes = closed_boxes(grid, cfg, seen)
    assert len(boxes.outlines) == 1
    hidden = hidden_walls(seen, boxes, grid, cfg.furniture_max_side_m, cfg.furniture_face_cells)
    assert len(hidden) == 1 and np.allclose(hidden[0, [0, 2]], x)
    assert sorted(hidden[0, [1, 3]]) == pytest.approx([1.7 - 0.1, 2.3 + 0.1])     # to the faces' reach
    t = door_test(grid, boxes, np.vstack([building_walls(seen, boxes, grid), hidden]), 0.2, cfg)
    door = Door(1, np.array([x, 0.7]), np.array([x, 1.5]), np.array([-1.0, 0.0]), 0)
    assert no_door_reason(door, t, cfg) == ""
