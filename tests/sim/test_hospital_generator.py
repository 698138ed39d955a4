"""Generated hospitals: every seed keeps the 2018 rules, the seeds cover the rules' whole range, and
check_hospital catches each way a hospital can be broken."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sim.generate import CheckConfig, HospitalRules, check_hospital, generate_hospital
from sim.generate.hospital import DoorSpec, RectRoom, Warp, build_hospital, corner_turns_deg
from sim.geometry import point_segment_distance, points_in_polygon
from sim.world import Door, Pose, Room, load_world, save_world, world_to_dict

SEEDS = range(100)
# A coarse grid keeps 100 seeds fast (seeds 0-3000 all pass; too slow for the suite). It still proves
# what it claims: a cell is free only with clearance above the disc's radius plus cell / sqrt 2, and
# doors are proven by their swept paths.
FAST = CheckConfig(cell_m=0.1, leak_clearance_m=0.08)
RULES = HospitalRules()


@pytest.fixture(scope="module")
def worlds():
    return {s: generate_hospital(s) for s in SEEDS}


def _depths(world) -> dict[str, int]:
    """Doors from the hallway to each room (breadth first over the doors)."""
    depth, todo = {"hallway": 0}, ["hallway"]
    while todo:
        r = todo.pop(0)
        for d in world.doors:
            if r in d.rooms:
                q = d.rooms[1] if d.rooms[0] == r else d.rooms[0]
                if q not in depth:
                    depth[q] = depth[r] + 1
                    todo.append(q)
    return depth


def _hallway(world) -> np.ndarray:
    return next(r.polygon for r in world.rooms if r.name == "hallway")


def _width(segment) -> float:
    return float(np.linalg.norm(segment[1] - segment[0]))


# --------------------------------------------------------------------------- every seed is legal


@pytest.mark.slow
def test_every_generated_hospital_keeps_the_2018_rules(worlds):
    problems = {s: p for s, w in worlds.items() if (p := check_hospital(w, config=FAST))}
    assert problems == {}


@pytest.mark.slow
def test_the_fine_grid_agrees_on_an_L_hallway_and_a_three_door_chain(worlds):
    l_seed = next(s for s, w in worlds.items() if len(_hallway(w)) == 6)
    deep_seed = next(s for s, w in worlds.items() if max(_depths(w).values()) == 3)
    assert check_hospital(worlds[l_seed]) == [] and check_hospital(worlds[deep_seed]) == []


def test_a_seed_fixes_the_hospital_and_another_seed_changes_it():
    a, b, c = generate_hospital(11), generate_hospital(11), generate_hospital(12)
    assert world_to_dict(a) == world_to_dict(b)
    assert world_to_dict(a) != world_to_dict(c)


@pytest.mark.slow
def test_an_L_hospital_saved_and_loaded_back_is_still_legal(tmp_path, worlds):
    seed = next(s for s, w in worlds.items() if len(_hallway(w)) == 6)
    back = load_world(save_world(worlds[seed], tmp_path / "h.json"))
    assert check_hospital(back, config=FAST) == []


# --------------------------------------------------------------------------- the seeds cover the range


@pytest.mark.slow
def test_hospitals_have_3_to_6_rooms_and_straight_and_L_hallways(worlds):
    assert {len(w.rooms) - 1 for w in worlds.values()} == {3, 4, 5, 6}
    corners = [len(_hallway(w)) for w in worlds.values()]
    assert corners.count(6) >= 0.2 * len(corners) and corners.count(4) >= 0.2 * len(corners)


def test_doors_span_the_rules_0_5_to_1_5_m(worlds):
    widths = [_width(d.segment) for w in worlds.values() for d in w.doors]
    assert all(RULES.door_width_m[0] - 1e-9 <= x <= RULES.door_width_m[1] + 1e-9 for x in widths)
    assert min(widths) < 0.52 and max(widths) > 1.48


def test_rooms_open_off_rooms_up_to_three_doors_deep_with_one_deepest_room_holding_the_object(worlds):
    deepest = []
    for w in worlds.values():
        depth = _depths(w)
        most = max(depth.values())
        target = [r for r, k in depth.items() if k == most]
        assert len(target) == 1 and len(w.doors) == len(w.rooms) - 1         # a tree, one deepest room
        polygon = next(r.polygon for r in w.rooms if r.name == target[0])
        assert np.all(points_in_polygon(w.object_polygon, polygon))
        deepest.append(most)
    assert set(deepest) == {2, 3}                                            # hallway -> A -> B -> C occurs


def test_L_hallways_have_doors_off_both_legs(worlds):
    """Leg one's side walls are the hallway edges beside the parking wall; every other edge is leg two's."""
    for w in worlds.values():
        hall = _hallway(w)
        if len(hall) != 6:
            continue
        edges = [np.vstack([hall[k], hall[(k + 1) % 6]]) for k in range(6)]
        park = next(k for k, e in enumerate(edges)
                    if np.allclose(e, w.parking_wall) or np.allclose(e[::-1], w.parking_wall))
        first_leg = {(park - 1) % 6, (park + 1) % 6}
        legs = set()
        for d in w.doors:
            if "hallway" in d.rooms:
                mid = d.segment.mean(axis=0)
                k = int(np.argmin([point_segment_distance(*mid, *e[0], *e[1]) for e in edges]))
                legs.add(1 if k in first_leg else 2)
        assert legs == {1, 2}, w.name


def test_rooms_differ_in_size_and_a_straight_hallway_has_rooms_on_both_sides(worlds):
    sides = []
    for w in worlds.values():
        p0, p1 = w.parking_wall
        centres = [r.polygon.mean(axis=0) for r in w.rooms if r.name != "hallway"]
        offsets = [float(np.dot(c - (p0 + p1) / 2.0, (p1 - p0) / _width(w.parking_wall))) for c in centres]
        if len(_hallway(w)) == 4:                         # straight: rooms on both long walls
            assert min(offsets) < 0.0 < max(offsets), w.name
        sides += [np.linalg.norm(r.polygon[k + 1] - r.polygon[k])
                  for r in w.rooms if r.name != "hallway" for k in (0, 1)]
    assert min(sides) < 2.7 and max(sides) > 4.3 and np.std(sides) > 0.4


def test_walls_are_a_degree_or_two_crooked_and_corners_differ(worlds):
    off = [np.abs(np.abs(corner_turns_deg(r.polygon)) - 90.0) for w in worlds.values() for r in w.rooms]
    worst = [o.max() for o in off]
    assert max(worst) <= RULES.corner_crooked_max_deg
    assert np.median(worst) > 0.3 and max(worst) > 1.2
    one = np.concatenate([np.abs(np.abs(corner_turns_deg(r.polygon)) - 90.0) for r in worlds[0].rooms])
    assert np.ptp(one) > 0.01                             # not one shear everywhere: corners differ


def test_the_start_is_within_a_metre_of_the_parking_wall_with_some_heading_error(worlds):
    errors = []
    for w in worlds.values():
        p0, p1 = w.parking_wall
        u = (p1 - p0) / _width(w.parking_wall)
        s = np.array([w.start.x, w.start.y])
        assert float(np.dot(s - p0, [u[1], -u[0]])) <= RULES.start_from_parking_m[1]
        errors.append(math.remainder(w.start.a - math.atan2(-u[0], u[1]), 2.0 * math.pi))
    assert max(np.abs(errors)) <= RULES.start_heading_max_rad + 1e-9
    assert min(errors) < -0.15 and max(errors) > 0.15


def test_the_object_is_a_small_box_of_0_2_to_0_5_m_sides(worlds):
    sides = [np.linalg.norm(w.object_polygon[k + 1] - w.object_polygon[k]) for w in worlds.values() for k in (0, 1)]
    assert min(sides) >= RULES.object_side_m[0] - 1e-9 and max(sides) <= RULES.object_side_m[1] + 1e-9
    assert min(sides) < 0.25 and max(sides) > 0.45


# --------------------------------------------------------------------------- the check catches broken hospitals


def _hospital(door_m: float = 0.9, door_at_m: float = 1.0, extra: tuple[DoorSpec, ...] = (), start: Pose | None = None,
              obj: tuple[float, float, float, float] = (5.0, -2.3, 5.3, -2.0), warp: Warp = Warp(),
              room4_off_room3: bool = False):
    """A hand-built hospital: a 9 x 1.5 m hallway; below it room 1, and room 2 only through room 1 (the
    object's room, two doors deep); above it rooms 3 and 4. The hallway-room 1 door is ``door_m`` wide."""
    rooms = [RectRoom("hallway", 0.0, 0.0, 9.0, 1.5), RectRoom("room 1", 0.0, -3.0, 3.0, 0.0),
             RectRoom("room 2", 3.0, -3.0, 6.5, 0.0), RectRoom("room 3", 2.0, 1.5, 5.5, 4.5),
             RectRoom("room 4", 5.5, 1.5, 9.0, 4.5)]
    doors = [DoorSpec(("hallway", "room 1"), False, 0.0, door_at_m, door_at_m + door_m),
             DoorSpec(("room 1", "room 2"), True, 3.0, -2.2, -1.3),
             DoorSpec(("hallway", "room 3"), False, 1.5, 3.0, 4.0),
             DoorSpec(("room 3", "room 4"), True, 5.5, 2.5, 3.4) if room4_off_room3 else
             DoorSpec(("hallway", "room 4"), False, 1.5, 6.5, 7.4), *extra]
    x0, y0, x1, y1 = obj
    box = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    return build_hospital(rooms, doors, start or Pose(0.7, 0.75, 0.0), np.array([[0.0, 0.0], [0.0, 1.5]]), box,
                          warp=warp)


def test_the_hand_built_hospital_is_legal_on_both_grids():
    assert check_hospital(_hospital()) == [] and check_hospital(_hospital(), config=FAST) == []


def test_a_0_5_m_door_is_legal_and_the_robot_passes_it_on_both_grids():
    assert check_hospital(_hospital(door_m=0.5)) == [] and check_hospital(_hospital(door_m=0.5), config=FAST) == []


def test_a_door_too_narrow_is_reported_and_the_robot_cannot_pass_it():
    problems = check_hospital(_hospital(door_m=0.42), config=FAST)
    assert any("0.420 m wide" in p for p in problems)
    assert any("hallway-room 1: the robot cannot pass" in p for p in problems)
    assert any("room 2 cannot be reached" in p for p in problems)
    # allowed by a looser rule, the 0.42 m door still does not let the 0.2 m disc with its margin through
    loose = check_hospital(_hospital(door_m=0.42), dataclasses.replace(RULES, door_width_m=(0.4, 1.5)), FAST)
    assert not any("wide" in p for p in loose) and any("cannot pass" in p for p in loose)


def test_a_door_post_between_flush_and_a_jamb_from_a_corner_is_reported():
    # the hallway-room 1 door's first post is door_at_m from the corner the parking wall makes with room 1's wall
    assert any("a post 0.20 m from a corner" in p for p in check_hospital(_hospital(door_at_m=0.2), config=FAST))
    assert any("a post 0.15 m from a corner" in p for p in check_hospital(_hospital(door_at_m=0.15), config=FAST))


@pytest.mark.parametrize("door_at_m", [0.0, 0.05, 0.1])
def test_a_door_flush_with_a_corner_or_a_tenth_from_it_is_legal_on_both_grids(door_at_m):
    assert check_hospital(_hospital(door_at_m=door_at_m), config=FAST) == []
    assert check_hospital(_hospital(door_at_m=door_at_m)) == []


def test_a_loop_of_doors_is_reported():
    loop = _hospital(extra=(DoorSpec(("room 3", "room 4"), True, 5.5, 2.5, 3.4),))
    assert any("loop" in p for p in check_hospital(loop, config=FAST))


def test_the_object_in_another_room_than_the_deepest_is_reported():
    elsewhere = _hospital(obj=(1.2, -2.3, 1.5, -2.0))                         # in room 1
    assert any("the object is not in room 2" in p for p in check_hospital(elsewhere, config=FAST))


def test_two_rooms_equally_deep_are_reported():
    tie = _hospital(room4_off_room3=True)                                    # room 2 and room 4 both two deep
    assert any("several rooms need the most doors" in p for p in check_hospital(tie, config=FAST))


def test_a_start_too_far_too_close_or_seeing_the_parking_wall_is_reported():
    far = check_hospital(_hospital(start=Pose(1.4, 0.75, 0.0)), config=FAST)
    assert any("1.40 m from the parking wall" in p for p in far)
    cramped = check_hospital(_hospital(start=Pose(0.2, 0.75, 0.0)), config=FAST)
    assert any("from a wall" in p for p in cramped)
    turned = check_hospital(_hospital(start=Pose(0.7, 0.75, 1.2)), config=FAST)
    assert any("laser sees the parking wall" in p for p in turned)
    facing = check_hospital(_hospital(start=Pose(0.7, 0.75, math.pi)), config=FAST)
    assert any("not behind" in p for p in facing)


def test_a_missing_wall_is_a_leak():
    w = _hospital()
    top = int(np.argmax(np.minimum(w.segments[:, 1], w.segments[:, 3])))     # room 3's or 4's top wall
    leaky = dataclasses.replace(w, segments=np.delete(w.segments, top, axis=0), n_walls=w.n_walls - 1)
    problems = check_hospital(leaky, config=FAST)
    assert any("not closed: 3.50 m" in p for p in problems)
    assert any("the grid leads from the start outside" in p for p in problems)


def test_a_leak_in_a_generated_L_hallway_is_found(worlds):
    seed = next(s for s, w in worlds.items() if len(_hallway(w)) == 6)
    w = worlds[seed]
    longest = int(np.argmax(np.hypot(*(w.segments[:, 2:] - w.segments[:, :2]).T)))
    leaky = dataclasses.replace(w, segments=np.delete(w.segments, longest, axis=0), n_walls=w.n_walls - 1)
    assert any("not closed" in p for p in check_hospital(leaky, config=FAST))


def test_a_blocked_door_cuts_off_the_rooms_behind_it_and_the_object():
    w = _hospital()
    door = w.doors[1].segment                                                 # room 1 - room 2
    blocked = dataclasses.replace(w, segments=np.vstack([w.segments, door.reshape(1, 4)]))
    problems = check_hospital(blocked, config=FAST)
    assert any("room 1-room 2 is blocked" in p for p in problems)
    assert any("room 2 cannot be reached" in p for p in problems)
    assert any("within 0.8 m of the object" in p for p in problems)
    assert not any("room 1 cannot" in p for p in problems)


def test_an_object_in_front_of_a_door_is_reported():
    in_the_way = _hospital(obj=(3.2, -1.9, 3.5, -1.6))                       # just inside room 2's door
    assert any("room 1-room 2: the robot cannot pass" in p for p in check_hospital(in_the_way, config=FAST))


def test_corners_more_crooked_than_the_bound_are_reported():
    assert check_hospital(_hospital(warp=Warp(turn_y_rad=math.radians(2.0))), config=FAST) == []
    crooked = check_hospital(_hospital(warp=Warp(turn_y_rad=math.radians(3.5))), config=FAST)
    assert any("deg off square" in p for p in crooked)


def test_overlapping_rooms_and_a_wrong_room_count_are_reported():
    w = _hospital()
    moved = [Room(r.name, r.polygon + [0.0, -1.0]) if r.name == "room 3" else r for r in w.rooms]
    assert any("overlap" in p for p in check_hospital(dataclasses.replace(w, rooms=moved), config=FAST))
    strict = dataclasses.replace(RULES, n_rooms=(5, 6))
    assert any("4 rooms" in p for p in check_hospital(w, strict, FAST))


def test_a_room_deeper_than_three_doors_is_reported(worlds):
    seed = next(s for s, w in worlds.items() if max(_depths(w).values()) == 3)
    shallow_rules = dataclasses.replace(RULES, deepest_doors=(2, 2))
    assert any("3 doors deep" in p for p in check_hospital(worlds[seed], shallow_rules, FAST))


def test_a_door_that_names_no_room_of_the_world_is_reported():
    w = _hospital()
    wrong = dataclasses.replace(w, doors=w.doors[:-1] + [Door(("hallway", "room 9"), w.doors[-1].segment)])
    problems = check_hospital(wrong, config=FAST)
    assert any("unknown room" in p for p in problems) and any("room 4" in p for p in problems)
