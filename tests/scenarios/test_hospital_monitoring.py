"""Door and room monitoring on real scans of small hospitals: doors with hysteresis, rooms explored when seen
all round, the seed's corner hypothesis, openings that are no doors."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hospital_scenes import Harness, nested_hospital, tiny_hospital

from pico_bt.tasks.hospital.model import HALLWAY
from pico_bt.tasks.hospital.monitoring.doors import update_doors
from pico_bt.tasks.hospital.monitoring.monitor import HospitalMonitor
from pico_bt.tasks.hospital.monitoring.rooms import room_confirmed, room_explored
from pico_bt.worldmodel.openings import ExitCandidate
from sim.generate import DoorSpec, RectRoom, build_hospital
from sim.world import Pose


@pytest.mark.slow
def test_a_door_seen_from_the_hallway_becomes_a_door_of_the_hallway_facing_into_its_room():
    h = Harness(tiny_hospital(), rng=np.random.default_rng(3))
    h.turn((0.5, 0.7))
    for x in np.linspace(0.5, 2.5, 12):
        h.see((x, 0.7, 0.0))
    assert len(h.hm.doors) == 1
    d = h.hm.doors[0]
    # the world's door is x 2.6 .. 3.4 on y = 0; the start frame is the world moved by (-0.5, -0.7)
    posts = sorted([d.a, d.b], key=lambda p: p[0])
    assert np.allclose(posts[0], [2.1, -0.7], atol=0.08) and np.allclose(posts[1], [2.9, -0.7], atol=0.08)
    assert d.room_from == HALLWAY and d.room_to is None and not d.door_in
    assert np.allclose(d.normal, [0.0, -1.0], atol=0.1)     # into the room, away from the hallway
    assert d.entry(0.45)[1] > -0.7 > d.exit(0.6)[1]         # entry point in the hallway, exit point in the room


def test_one_glimpse_of_an_opening_makes_no_door():
    h = Harness(tiny_hospital())
    h.see((0.5, 0.7, -0.3))
    assert h.hm.doors == []


@pytest.mark.slow
def test_an_opening_seen_through_another_door_is_not_a_door_of_this_room():
    h = Harness(nested_hospital())
    h.turn((0.5, 0.7))
    region = h.monitor.region
    # an opening of room 1 (world x = 4 between rooms 1 and 2), as the world model would track it
    far = ExitCandidate(99, np.array([3.5, -2.7]), np.array([3.5, -1.8]), np.array([1.0, 0.0]), hits=9,
                        confirmed=True)
    near = ExitCandidate(98, np.array([1.5, -0.7]), np.array([2.4, -0.7]), np.array([0.0, -1.0]), hits=9,
                         confirmed=True)
    before = len(h.hm.doors)
    made = update_doors(h.hm, [far], region, h.hm.grid, h.cfg.hospital, {})
    assert made == [] and len(h.hm.doors) == before
    made = update_doors(h.hm, [near], region, h.hm.grid, h.cfg.hospital, {})
    assert len(made) == 1 or any(np.linalg.norm(d.midpoint - near.midpoint) < 0.3 for d in h.hm.doors)


@pytest.mark.slow
def test_the_bend_of_an_l_hallway_is_no_door():
    legs = [RectRoom("hallway", 0.0, 0.0, 5.0, 1.3)]
    leg2 = RectRoom("room 1", 3.7, -4.0, 5.0, 0.0)          # the second leg (named a room only to build it)
    world = build_hospital(legs + [leg2], [DoorSpec(("hallway", "room 1"), False, 0.0, 3.7, 5.0)],
                           Pose(0.5, 0.65, 0.0), np.array([[0.0, 0.0], [0.0, 1.3]]),
                           np.array([[4.2, -3.5], [4.5, -3.5], [4.5, -3.2], [4.2, -3.2]]))
    h = Harness(world)
    for x in np.linspace(0.5, 3.0, 20):
        h.see((x, 0.65, -0.4))
    h.turn((3.0, 0.65))
    assert h.hm.doors == []


@pytest.mark.slow
def test_a_room_is_explored_once_seen_all_round_and_not_before():
    h = Harness(tiny_hospital())
    h.turn((0.5, 0.7))
    for x in np.linspace(0.5, 3.0, 12):
        h.see((x, 0.7, 0.0))
    door = h.hm.doors[0]
    room = h.hm.add_room(door.exit(0.6), door.ident)
    door.room_to, door.door_in = room.ident, True
    h.hm.current_room = room.ident
    h.see((3.0, -0.6, -math.pi / 2))
    room.looked = True                                       # as if the look were done: what is left unseen shows
    h.see((3.0, -0.6, -math.pi / 2))
    assert room.frontiers and not room_explored(room)
    h.turn((3.0, -0.6), a0=-math.pi / 2, steps=80)
    assert room.frontiers == [] and room_explored(room)
    assert room_confirmed(room, h.cfg.hospital, h.cfg.mapping)   # at least three inward corners


@pytest.mark.slow
def test_the_hallway_is_explored_when_its_end_has_been_seen_and_a_far_end_left_unseen_is_a_frontier():
    h = Harness(tiny_hospital())
    hall = h.hm.room(HALLWAY)
    hall.looked = True
    for _ in range(2 * HospitalMonitor.PHASES):            # a cell is free after a few scans agree
        h.see((0.5, 0.7, math.pi))                          # looking at the parking wall only
    assert hall.frontiers and not hall.explored
    h.turn((0.5, 0.7))
    for x in np.linspace(0.5, 4.0, 15):
        h.see((x, 0.7, 0.0))
    h.turn((4.0, 0.7))
    assert hall.frontiers == []


@pytest.mark.slow
def test_a_wall_worn_to_free_cells_does_not_join_a_rooms_region_to_the_next_unless_told_to_leave_it_open():
    # grazing beams can wear a thin wall's cells to free ones (seen where two rooms' walls meet at a corner):
    # then the room's region, and with it the room new doors are booked to, ran on into the room beyond
    from hospital_scenes import mapped_by_looking, two_room_hospital

    for sealed in (True, False):
        h = mapped_by_looking(two_room_hospital())
        h.cfg.hospital.seal_regions_with_walls = sealed
        grid = h.hm.grid
        ys = np.arange(-2.7, -2.2, grid.cell / 2)           # the wall between room 1 and room 2 (start frame x = 3)
        for x in np.arange(2.9, 3.1, grid.cell / 2):
            rc = grid.index(np.column_stack([np.full_like(ys, x), ys]))
            grid.logodds[rc[:, 0], rc[:, 1]] = -grid.cfg.clamp_logodds
        h.hm.current_room = next(r.ident for r in h.hm.rooms if r.name == "room 1")
        h.monitor._room()
        x_max = h.monitor.region.bounds_xy(grid)[1][0]
        assert (x_max < 3.2) if sealed else (x_max > 3.5), (sealed, x_max)


@pytest.mark.slow
def test_an_opening_confirmed_with_one_post_from_a_room_is_no_door_nor_barrier_of_the_hallway():
    # with room_door_one_post, one-post openings are tracked while the robot is in a room; seen from there
    # through its door, the bend of an L hallway is one. Back in the hallway it must not become a door of
    # the hallway, nor cut the hallway's region as an opening not yet a door
    from pico_bt.tasks.hospital.barriers import opening_barriers
    from pico_bt.worldmodel.config import WorldModelConfig
    from pico_bt.worldmodel.openings import track_gaps

    cfg = WorldModelConfig()
    a, b, n = np.array([[4.0, -0.6]]), np.array([[4.0, 0.6]]), np.array([[1.0, 0.0]])    # across the hallway
    cands, nid = [], 0
    for _ in range(cfg.confirm_hits):                           # seen with one post only
        cands, nid = track_gaps(cands, a, b, n, np.zeros(3), cfg, nid, two_posts=np.array([False]))
    c = cands[0]
    c.ident = 999                                               # not the opening of a door the harness made
    assert c.confirmed and not c.two_posts_confirmed and c.two_post_hits == 0
    h = Harness(nested_hospital())
    h.turn((0.5, 0.7))
    h.hm.current_room = HALLWAY
    before = len(h.hm.doors)
    assert update_doors(h.hm, [c], h.monitor.region, h.hm.grid, h.cfg.hospital, {}) == []
    assert len(h.hm.doors) == before and len(opening_barriers(h.hm, [c], h.cfg.hospital)) == 0
    for _ in range(cfg.confirm_hits):                           # seen with both posts as often: it counts
        cands, nid = track_gaps(cands, a, b, n, np.zeros(3), cfg, nid, two_posts=np.array([True]))
    assert cands[0].two_posts_confirmed and len(opening_barriers(h.hm, [cands[0]], h.cfg.hospital)) == 1
    assert len(update_doors(h.hm, [cands[0]], h.monitor.region, h.hm.grid, h.cfg.hospital, {})) == 1
