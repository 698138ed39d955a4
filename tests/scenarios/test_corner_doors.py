"""Doors at the hallway's corners, told from an L's bend and from furniture by the map (issue 21).

Scenarios in the harness (the monitoring fed with the PICO laser's scans of small hospitals built with the
simulator's own builder), and the pure tests of an opening's ends on walls drawn by hand.
"""
from __future__ import annotations

import numpy as np
import pytest
from hospital_scenes import Harness

from pico_bt.config import ControllerConfig
from pico_bt.tasks.hospital.config import HospitalConfig
from pico_bt.tasks.hospital.model import HALLWAY
from pico_bt.tasks.hospital.monitoring.corners import corner_door
from pico_bt.tasks.hospital.monitoring.posts import edge_wall, opening_ends, solid_corner, solid_post
from sim.generate import DoorSpec, RectRoom, build_hospital
from sim.generate.hospital import PlanPolygon
from sim.world import Pose

PARKING = np.array([[0.0, 0.0], [0.0, 1.4]])


def _box(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])


def parking_corner_door():
    """A 6 x 1.4 m hallway; room 1 (3 x 3 m) below it, its 0.8 m door flush with the parking wall's corner (the
    parking wall runs on as the room's west wall)."""
    hallway = RectRoom("hallway", 0.0, 0.0, 6.0, 1.4)
    room = RectRoom("room 1", 0.0, -3.0, 3.0, 0.0)
    door = DoorSpec(("hallway", "room 1"), False, 0.0, 0.0, 0.8)
    return build_hospital([hallway, room], [door], Pose(0.6, 0.7, 0.0), PARKING, _box(2.0, -2.0, 2.3, -1.7),
                          name="parking-corner-door")


def l_hallway(corner_door: bool):
    """An L hallway: the first leg x 0..6, y 0..1.4, the second leg x 4.6..6, y 1.4..6. Room 1 (x 1.5..4.6,
    y 1.4..4.4) lies in the L's inner corner; its 0.9 m door is flush with that corner in the second leg's inner
    wall (``corner_door``), or in the middle of the first leg's wall."""
    hallway = PlanPolygon("hallway", ((0.0, 0.0), (6.0, 0.0), (6.0, 6.0), (4.6, 6.0), (4.6, 1.4), (0.0, 1.4)))
    room = RectRoom("room 1", 1.5, 1.4, 4.6, 4.4)
    door = DoorSpec(("hallway", "room 1"), True, 4.6, 1.4, 2.3) if corner_door else \
        DoorSpec(("hallway", "room 1"), False, 1.4, 2.6, 3.5)
    return build_hospital([hallway, room], [door], Pose(0.6, 0.7, 0.0), PARKING, _box(2.5, 3.0, 2.8, 3.3),
                          name="l-hallway")


def hallway_cabinet():
    """A 7 x 1.4 m hallway with a 0.6 x 0.5 m cabinet against its lower wall at x 3..3.6: its side face, carried
    on across the hallway, meets the upper wall 0.9 m away; room 1 below the hallway beyond it."""
    hallway = RectRoom("hallway", 0.0, 0.0, 7.0, 1.4)
    room = RectRoom("room 1", 4.0, -3.0, 7.0, 0.0)
    door = DoorSpec(("hallway", "room 1"), False, 0.0, 5.0, 5.8)
    return build_hospital([hallway, room], [door], Pose(0.6, 0.7, 0.0), PARKING, _box(5.5, -2.0, 5.8, -1.7),
                          name="hallway-cabinet", cabinets=[_box(3.0, 0.0, 3.6, 0.5)])


def far_corner_door_cabinet():
    """A 6 x 1.4 m hallway; room 1 (x 3..6, y 1.4..4.4) above its far end, its 0.6 m door flush with the far end
    (the end wall runs on as the room's east wall); a 0.6 x 0.55 m cabinet against the hallway's upper wall
    0.4 m before the door's post."""
    hallway = RectRoom("hallway", 0.0, 0.0, 6.0, 1.4)
    room = RectRoom("room 1", 3.0, 1.4, 6.0, 4.4)
    door = DoorSpec(("hallway", "room 1"), False, 1.4, 5.4, 6.0)
    return build_hospital([hallway, room], [door], Pose(0.6, 0.7, 0.0), PARKING, _box(4.0, 3.0, 4.3, 3.3),
                          name="far-corner-door-cabinet", cabinets=[_box(4.4, 0.85, 5.0, 1.4)])


def harness(world, **overrides) -> Harness:
    cfg = ControllerConfig()
    for k, v in overrides.items():
        setattr(cfg.hospital, k, v)
    return Harness(world, cfg, one_post=True)


def doors_world(h: Harness) -> list[np.ndarray]:
    """The doors of the hospital model as (2, 2) post pairs in the world frame."""
    x0, y0, a0 = h.start
    c, s = np.cos(a0), np.sin(a0)
    rot = np.array([[c, -s], [s, c]])
    return [np.array([rot @ d.a + (x0, y0), rot @ d.b + (x0, y0)]) for d in h.hm.doors]


def is_door(h: Harness, p: tuple[float, float], q: tuple[float, float], tol: float = 0.2) -> bool:
    want = np.array([p, q])
    return any(min(np.abs(d - want).max(), np.abs(d[::-1] - want).max()) <= tol for d in doors_world(h))


@pytest.mark.slow
def test_a_look_asked_through_an_opening_that_has_become_a_door_is_taken_back():
    """An opening undecided a while is to be looked through; once it is a door (or no door) the look is no longer
    wanted, and one left behind was offered to the hallway's exploration for ever: furnished seed 14 looked
    through a door's opening some 700 times, 0.4 s each, until the mission's end, and never saw room 3."""
    h = harness(parking_corner_door())
    h.turn((0.6, 0.7))
    h.turn((0.45, 0.6))
    d = h.hm.doors[0]
    h.hm.corner_looks[d.opening] = (np.array([0.4, 0.0]), np.array([0.4, -1.0]))   # asked before it was a door
    ident = d.opening
    for _ in range(3):                                   # the monitoring looks at the doors every third scan
        h.see((0.45, 0.6, -1.0))
    assert ident not in h.hm.corner_looks


@pytest.mark.slow
@pytest.mark.parametrize("rule", [True, False])
def test_a_door_flush_with_the_parking_walls_corner_becomes_a_door_of_the_hallway_once_the_room_behind_is_seen(rule):
    """From the start the robot looks through the opening at the parking wall's corner: the parking wall runs on
    past it, so it has one post; behind the post the room's floor runs on under the hallway's wall. With the rule
    (``hallway_corner_doors``) it is a door of the hallway; without it the hallway refuses it, as before."""
    h = harness(parking_corner_door(), hallway_corner_doors=rule)
    h.turn((0.6, 0.7))
    h.turn((0.45, 0.6))
    assert is_door(h, (0.0, 0.0), (0.8, 0.0)) is rule
    assert bool(h.hm.corner_doors) is rule
    if rule:
        d = h.hm.doors[0]
        assert d.room_from == HALLWAY and d.normal @ np.array([0.0, -1.0]) > 0.9     # from the hallway into the room


def walked_up_the_first_leg(world) -> Harness:
    """The robot looks round at the start, drives up the first leg of the L looking ahead, and looks round at
    the bend."""
    h = harness(world)
    h.turn((0.6, 0.7))
    for x in np.linspace(0.6, 4.2, 10):
        h.see((float(x), 0.7, 0.0))
    h.turn((5.3, 0.7))
    return h


@pytest.mark.slow
def test_the_bend_of_an_l_hallway_is_no_door_from_its_first_leg_nor_from_the_bend():
    h = walked_up_the_first_leg(l_hallway(corner_door=False))
    assert not h.hm.corner_doors
    assert not is_door(h, (4.6, 1.4), (6.0, 1.4), tol=0.35)
    assert is_door(h, (2.6, 1.4), (3.5, 1.4))            # the room's own door, two posts, as before


@pytest.mark.slow
def test_a_door_at_the_l_hallways_inner_corner_is_a_door_and_the_bend_beside_it_is_not():
    """The door's post is the end of the second leg's inner wall; from the bend the robot sees room 1's floor
    running on behind that wall. The bend's opening, whose post is the inner corner, has that wall on the
    perpendicular through its post (beyond the door): it stays no door."""
    h = walked_up_the_first_leg(l_hallway(corner_door=True))
    h.turn((5.3, 1.6))
    assert is_door(h, (4.6, 1.4), (4.6, 2.3))
    assert not is_door(h, (4.6, 1.4), (6.0, 1.4), tol=0.35)


@pytest.mark.slow
def test_a_cabinet_against_the_hallway_wall_makes_no_door_across_the_hallway():
    """The cabinet's side face ends at its corner, and carried on across the hallway it meets the opposite wall:
    one post, a wall that goes on, the floor running on behind the post. But the post's wall has the cabinet,
    not free space, before it."""
    h = harness(hallway_cabinet())
    h.turn((0.6, 0.7))
    for x in np.linspace(0.6, 4.5, 12):
        h.see((float(x), 0.9, 0.0))
    h.turn((4.5, 0.9))
    assert not h.hm.corner_doors
    assert not any(np.ptp(d[:, 1]) > 0.5 for d in doors_world(h))       # nothing across the hallway
    assert is_door(h, (5.0, 0.0), (5.8, 0.0))


@pytest.mark.slow
def test_a_corner_door_found_with_the_robot_beyond_it_puts_the_robot_in_the_room_behind():
    """The hallway's exploration runs on through the undecided opening into the room; seen from there it is a
    door, and the robot is booked in the room behind it (through that door), not in the hallway."""
    h = harness(parking_corner_door(), corner_view_m=0.6)
    h.see((0.6, 0.7, -1.2))                               # the room not seen yet
    h.hm.corner_looked.append(np.zeros(2))              # (no look asked for: the robot is on its way)
    for y in np.linspace(0.7, -1.0, 8):
        h.see((0.4, float(y), -1.57))
    h.turn((0.4, -1.0))
    assert h.hm.corner_doors
    room = h.hm.room(h.hm.current_room)
    assert h.hm.current_room != HALLWAY and h.hm.door(room.parent_door).door_in
    assert any("with the robot beyond it" in text for _t, text in h.hm.log)


# --- the ends of an opening, on walls drawn by hand (start frame, metres) -----------------------------------

def test_a_wall_end_is_a_post_and_a_wall_that_goes_on_across_the_line_is_not():
    cfg = HospitalConfig()
    walls = np.array([[0.8, 2.0, 3.0, 2.0],          # the room's wall, from the door's post on
                      [0.0, 0.0, 0.0, 4.0]])         # the side wall, running on across the door's line
    ends = opening_ends(walls, np.array([0.0, 2.0]), np.array([0.8, 2.0]), cfg)
    assert ends.post == (False, True) and ends.one_post == 1
    two = opening_ends(np.vstack([walls, [[-2.0, 2.0, 0.0, 2.0]]]), np.array([0.0, 2.0]), np.array([0.8, 2.0]), cfg)
    assert two.one_post is None


def test_a_cabinets_corner_is_a_solid_corner_and_a_thin_walls_end_is_not():
    """The gap from a corner cabinet's corner to the room's far wall has one post, the cabinet's corner, with the
    cabinet's side face running from it into the far side; a door flush with a room's corner has a thin wall's
    end for its post."""
    cfg = HospitalConfig()
    cabinet = np.array([[0.0, 0.5, 0.5, 0.5], [0.5, 0.5, 0.5, 0.0]])       # top and east faces of (0..0.5)^2
    room = np.array([[0.0, 0.0, 0.0, 3.0], [2.0, 0.0, 2.0, 3.0], [0.0, 0.0, 2.0, 0.0]])
    walls = np.vstack([cabinet, room])
    a, b = np.array([0.5, 0.5]), np.array([2.0, 0.5])
    south = np.array([0.0, -1.0])                       # seen from the room above: the far side is the strip
    assert solid_corner(walls, a, np.array([-1.0, 0.0]), south, cfg)
    assert solid_post(walls, a, b, south, cfg)
    door_wall = np.array([[0.8, 2.0, 3.0, 2.0], [0.0, 0.0, 0.0, 4.0]])
    assert not solid_post(door_wall, np.array([0.0, 2.0]), np.array([0.8, 2.0]), np.array([0.0, 1.0]), cfg)


@pytest.mark.slow
def test_the_second_legs_inner_wall_carried_back_across_the_first_leg_is_no_door_once_the_room_behind_it_is_seen():
    """Room 1's door is in the second leg's inner wall. From the second leg the line of that wall, carried back
    across the first leg, is a one-post opening (its post the inner corner) with the first leg's far side behind
    it; once the robot, at room 1's door, has seen the room's floor behind the hallway's wall by the post, every
    sign of a door at a corner holds but one: that floor is no part of the hallway's region. Empty seeds 6 and 25
    took the line for a door, cut the hallway there and never found the way back to park."""
    hallway = PlanPolygon("hallway", ((0.0, 0.0), (6.0, 0.0), (6.0, 6.0), (4.6, 6.0), (4.6, 1.4), (0.0, 1.4)))
    room = RectRoom("room 1", 1.5, 1.4, 4.6, 4.4)
    door = DoorSpec(("hallway", "room 1"), True, 4.6, 3.0, 3.9)
    world = build_hospital([hallway, room], [door], Pose(0.6, 0.7, 0.0), PARKING, _box(2.5, 3.0, 2.8, 3.3),
                           name="l-hallway-second-leg-door")
    h = walked_up_the_first_leg(world)
    for y in np.linspace(0.9, 3.45, 8):
        h.see((5.3, float(y), np.pi / 2))
    for x in np.linspace(5.0, 4.3, 5):                  # through the door, looking into the room's near corner
        h.see((float(x), 3.45, -2.2))
    h.turn((4.3, 3.45), a0=-2.6, turn_rad=1.2, steps=12)
    for y in np.linspace(3.45, 2.0, 5):                 # back down the second leg, looking at the bend
        h.see((5.3, float(y), -1.9))
    h.turn((5.3, 2.0), a0=-3.0, turn_rad=1.6, steps=16)
    assert not is_door(h, (4.6, 1.4), (4.6, 0.0), tol=0.35)
    assert not h.hm.corner_doors


@pytest.mark.slow
def test_a_door_at_the_far_ends_corner_with_a_cabinet_against_the_wall_beside_its_post_is_a_door():
    """Room 1's 0.6 m door is flush with the hallway's far end (its east wall runs on as the room's); a 0.6 m
    cabinet stands against the hallway's wall 0.4 m before the door's post. The post's own wall is that 0.4 m,
    as short as a cabinet's face, but the same line runs on beyond the cabinet as the hallway's wall. Furnished
    seeds 17, 29 and 40 left such a room unseen: "its post's wall is short", for ever."""
    h = harness(far_corner_door_cabinet())
    h.turn((0.6, 0.7))
    for x in np.linspace(0.6, 5.0, 12):
        h.see((float(x), 0.45, 0.0))
    h.turn((5.1, 0.5), a0=0.0, turn_rad=np.pi, steps=30)
    h.turn((5.4, 0.6), a0=0.5, turn_rad=1.5, steps=15)
    c = next(c for c in h.wm.candidates if c.confirmed and abs(c.midpoint[0] - 5.1) < 0.2)   # the door's opening
    assert h.hm.corner_looks[c.ident]           # seen past the cabinet, undecided for want of a view behind the post
    h.turn((5.65, 1.0), a0=1.6, turn_rad=1.0, steps=10)  # the second look, from before its middle
    assert is_door(h, (5.4, 1.4), (6.0, 1.4))


@pytest.mark.slow
def test_the_gap_beside_a_cabinet_whose_far_face_is_unseen_is_looked_through_and_the_door_behind_it_found():
    """The hallway of the test above, the robot coming no nearer than 0.3 m short of the cabinet's far face: the
    gap from the cabinet's face to the end wall has one post, the cabinet's corner, whose wall (the cabinet's
    face) is short and behind which nothing is seen. Undecided for want of a view, it is looked through; the
    look finds the cabinet's far face and the door beyond it. Furnished seeds 19 and 29 never looked behind
    such a post, and never saw the room."""
    h = harness(far_corner_door_cabinet())
    h.turn((0.6, 0.7))
    for x in np.linspace(0.6, 4.7, 12):
        h.see((float(x), 0.45, 0.0))
    h.turn((4.7, 0.45), a0=-0.6, turn_rad=1.4, steps=15)
    looks = {k: v for k, v in h.hm.corner_looks.items()
             if any(c.ident == k and c.midpoint[1] + 0.7 < 1.2 for c in h.wm.candidates)}   # the cabinet's gap
    assert looks
    x0, y0, _ = h.start
    for _ in range(4):               # the looks asked, as the hallway's exploration takes them, nearest first
        if is_door(h, (5.4, 1.4), (6.0, 1.4)) or not h.hm.corner_looks:
            break
        view, face = min(h.hm.corner_looks.values(), key=lambda vf: float(np.hypot(*(vf[0] - (4.1, -0.25)))))
        at = (float(view[0] + x0), float(view[1] + y0))
        h.turn(at, a0=float(np.arctan2(*(face - view)[::-1])) - 0.8, turn_rad=1.6, steps=16)
        for _ in range(9):           # standing there a moment: the verdict must hold three checks in a row
            h.see((*at, float(np.arctan2(*(face - view)[::-1]))))
    assert is_door(h, (5.4, 1.4), (6.0, 1.4))


@pytest.mark.slow
def test_the_verdict_on_the_bend_names_the_second_legs_inner_wall():
    h = walked_up_the_first_leg(l_hallway(corner_door=False))
    walls = h.hm.walls.walls()
    bends = [c for c in h.wm.candidates if c.confirmed and not c.two_posts_confirmed]
    assert bends
    for c in bends:
        none = np.zeros((0, 4))
        v = corner_door(h.hm.grid, h.hm.room(HALLWAY).seed, c, walls, none, none, h.cfg.hospital)
        assert v.normal is None


@pytest.mark.slow
def test_the_bend_beside_a_door_at_the_inner_corner_is_told_by_the_wall_beyond_the_door():
    """Even were the door's own opening not tracked (so not in the way), the bend's opening sees room 1's floor
    behind its post through the door; the second leg's inner wall, on the perpendicular through the post beyond
    the door, says it is a bend."""
    h = walked_up_the_first_leg(l_hallway(corner_door=True))
    h.turn((5.3, 1.6))
    _x0, y0, _ = h.start
    bend = [c for c in h.wm.candidates if c.confirmed and abs(c.midpoint[1] + y0 - 1.4) < 0.2]
    assert bend
    v = corner_door(h.hm.grid, h.hm.room(HALLWAY).seed, bend[0], h.hm.walls.walls(), np.zeros((0, 4)),
                    np.zeros((0, 4)), h.cfg.hospital)
    assert v.normal is None and "bounds the far side" in v.why


def test_an_edge_wall_lies_on_the_perpendicular_through_a_bends_inner_corner_not_through_a_doors_post():
    cfg = HospitalConfig()
    inner = np.array([[4.6, 2.3, 4.6, 6.0], [0.0, 1.4, 4.6, 1.4]])      # second leg's inner wall, beyond a door
    assert edge_wall(inner, np.array([4.6, 1.4]), np.array([-1.0, 0.0]), np.array([0.0, 1.0]), cfg)
    room = np.array([[0.8, 0.0, 3.0, 0.0], [0.0, 0.0, 0.0, -3.0], [0.0, -3.0, 3.0, -3.0]])
    assert not edge_wall(room, np.array([0.8, 0.0]), np.array([1.0, 0.0]), np.array([0.0, -1.0]), cfg)


@pytest.mark.slow
def test_a_door_at_the_parking_walls_corner_with_a_cabinet_by_its_post_in_the_room_is_still_a_door():
    """A 0.6 x 0.6 m cabinet stands in room 1 against the hallway's wall, 5 cm from the door's post: a short face
    runs from the post into the room, as at a bend's inner corner or a cabinet's corner. But the post's wall is
    the hallway's (long), the face is short, and the room's floor runs on behind the cabinet."""
    hallway = RectRoom("hallway", 0.0, 0.0, 6.0, 1.4)
    room = RectRoom("room 1", 0.0, -3.0, 3.0, 0.0)
    door = DoorSpec(("hallway", "room 1"), False, 0.0, 0.0, 0.8)
    world = build_hospital([hallway, room], [door], Pose(0.6, 0.7, 0.0), PARKING, _box(2.0, -2.0, 2.3, -1.7),
                           name="parking-corner-door-cabinet", cabinets=[_box(0.85, -0.6, 1.45, 0.0)])
    h = harness(world)
    h.turn((0.6, 0.7))
    h.turn((0.3, 0.6))
    assert is_door(h, (0.0, 0.0), (0.8, 0.0))
    d = h.hm.doors[0]
    assert d.corner
    # tracked by another opening since (its ident changes as the tracker re-finds it), it is still the map's
    # corner door, whose post was weighed with the cabinet by it: furnished seed 4 dropped it 1.5 s after it
    # was found, as "the corner of something solid", and never saw the room behind it
    d.opening = 999
    assert h.monitor._post_reason(d, h.hm.walls.walls()) == ""
    for _ in range(3):
        h.see((0.3, 0.6, -1.2))
    assert is_door(h, (0.0, 0.0), (0.8, 0.0))


@pytest.mark.slow
def test_a_small_cabinet_in_the_hallway_seen_from_the_start_only_is_no_corner_door_yet():
    """From the start the robot sees the cabinet's face towards it and hardly its top: the gap from its corner to
    the wall across looks like a door at a corner (one post, a wall across its line, the hallway's floor
    running on behind the post). The post's own wall (the cabinet's face) is short, and behind the post the map
    has seen no free space: undecided, not a door (furnished seed 53 took it for one at 0.8 s, and the rest of
    the hallway for a room)."""
    hallway = RectRoom("hallway", 0.0, 0.0, 7.0, 1.4)
    room = RectRoom("room 1", 4.5, -3.0, 7.0, 0.0)
    door = DoorSpec(("hallway", "room 1"), False, 0.0, 5.2, 6.0)
    world = build_hospital([hallway, room], [door], Pose(0.6, 0.7, 0.0), PARKING, _box(5.5, -2.0, 5.8, -1.7),
                           name="hallway-small-cabinet", cabinets=[_box(3.0, 0.0, 3.4, 0.35)])
    h = harness(world)
    h.turn((0.6, 0.7))
    h.turn((0.6, 0.9))
    assert not h.hm.corner_doors
    assert not any(np.ptp(d[:, 1]) > 0.5 for d in doors_world(h))       # nothing across the hallway
