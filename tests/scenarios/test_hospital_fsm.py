"""The hospital planning machine, state by state: real scans of small hospitals in, transitions and drive
requests out.

A kinematic stand-in for the base follows each drive request (rotate, or step
towards the target at 0.4 m/s), so a scenario plays out in a few hundred
ticks without the simulator; the tree, the guard and the contact check are
not in the loop here (tests/end_to_end/test_hospital_end_to_end.py has them).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hospital_scenes import Harness, mapped_by_looking, nested_hospital, tiny_hospital

from fsm.hospital import PARKED_PHRASE, HospitalPlanning, build_machine
from pico_bt.common.frames import rotation
from pico_bt.config import ControllerConfig
from pico_bt.control.request import MAP_FINAL, DriveState
from pico_bt.navigation.planner import PathPlanner
from pico_bt.robot.io import Command
from pico_bt.tasks.hospital.model import HALLWAY
from pico_bt.tasks.hospital.skills.park import Park
from sim.generate import DoorSpec, RectRoom, build_hospital
from sim.world import Pose

DT = 0.05


class Scenario:
    """A planner over a harness, and a kinematic robot that does what the drive requests say."""

    def __init__(self, world, config: ControllerConfig | None = None, pose=None,
                 harness: Harness | None = None) -> None:
        if harness is None:
            self.h = Harness(world, config)
            self.h.hm.rooms.clear()                         # the machine's Initialize creates the hallway
        else:
            self.h = harness                                # its models as they are (a saved map, say)
        s = world.start
        self.pose = np.array(pose if pose is not None else (s.x, s.y, s.a), float)
        self.map_done_calls = 0
        self.p = HospitalPlanning(self.h.wm, self.h.hm, PathPlanner(self.h.hm.grid, self.h.cfg.navigation), self.h.cfg)
        self.machine = build_machine(self.p)
        self.h.see(tuple(self.pose))
        self.p.on_enter_Initialize()
        self.said: list[str] = []
        self.blocked_behind: float | None = None          # a wall behind the start: the touch (x in the world)

    def move(self) -> None:
        req = self.p.out.drive
        v = min(req.max_speed_m_s or 0.4, 0.4)
        # what the base was told (the world model reads it as the last command sent)
        self.h.wm.sent = Command(
            vx=-v if req.state is DriveState.PARK else (v if req.state is DriveState.DRIVE else 0.0),
            va=req.rotate_rad_s if req.state is DriveState.ROTATE else 0.0)
        x, y, a = self.pose
        if req.state is DriveState.ROTATE:
            a += float(np.clip(req.rotate_rad_s, -1.2, 1.2)) * DT
        elif req.state in (DriveState.DRIVE, DriveState.PARK) and req.target is not None:
            d = np.asarray(req.target, float) - self.h.to_start((x, y, a))[:2]
            # the target is in the start frame: move in it, then back to the world
            sx, sy, sa = self.h.to_start((x, y, a))
            dist = float(np.linalg.norm(d))
            v = min(req.max_speed_m_s or 0.4, 0.4)
            step = min(v * DT, dist)
            if dist > 1e-9:
                sx, sy = sx + d[0] / dist * step, sy + d[1] / dist * step
                if req.state is DriveState.DRIVE:
                    sa = sa + float(np.clip(math.atan2(d[1], d[0]) - sa, -0.06, 0.06))
            x0, y0, a0 = self.h.start
            c, s = math.cos(a0), math.sin(a0)
            x, y, a = x0 + c * sx - s * sy, y0 + s * sx + c * sy, sa + a0
            if self.blocked_behind is not None and x < self.blocked_behind:
                x = self.blocked_behind                  # touching the parking wall: no further
        self.pose = np.array([x, y, a])

    def run(self, until, ticks: int = 2000) -> int:
        """Plan and move until ``until()`` holds; the ticks it took (fails the test after ``ticks``)."""
        for k in range(ticks):
            self.p.plan()
            out = self.p.out
            self.said += out.say
            self.map_done_calls += out.events.count(MAP_FINAL)
            out.say, out.events = [], []
            if until():
                return k
            self.move()
            self.h.see(tuple(self.pose))
        raise AssertionError(f"not reached in {ticks} ticks: state {self.p.state}, {self.h.hm.skill}")

    @property
    def state(self) -> str:
        return self.p.state


@pytest.mark.slow
def test_initialize_keeps_the_start_as_the_parking_pose_and_looks_all_round_before_exploring():
    sc = Scenario(tiny_hospital())
    sc.p.plan()
    assert sc.state == "Initialize" and sc.p.out.drive.state is DriveState.ROTATE
    assert len(sc.h.hm.rooms) == 1 and sc.h.hm.rooms[0].name == "hallway"
    assert np.allclose(sc.h.hm.parking.pose, [0.0, 0.0, 0.0], atol=1e-6)
    sc.run(lambda: sc.state != "Initialize", ticks=200)
    turned = sc.h.wm.heading_unwrapped
    assert turned >= sc.h.cfg.hospital.look_turn_rad - 0.1
    assert sc.state in ("Explore_Hallway", "Go_To_Room")   # a door found while looking goes straight to it


@pytest.mark.slow
def test_a_door_of_the_hallway_sends_the_robot_through_it_into_a_new_room_one_door_deep():
    sc = Scenario(tiny_hospital())
    sc.run(lambda: sc.state == "Go_To_Room", ticks=400)
    door = sc.h.hm.door(sc.p.door_id)
    assert sc.p.door_forward and door.room_from == HALLWAY
    # the drive goes to the door's entry point first
    sc.run(lambda: sc.state != "Go_To_Room")
    assert sc.state == "Explore_Room"
    room = sc.h.hm.room(sc.h.hm.current_room)
    assert room.name == "room 1" and room.depth == 1 and room.parent_door == door.ident
    assert door.door_in and door.room_to == room.ident
    # the robot stands past the door, on the room's side
    assert door.side(sc.h.wm.pose[:2]) > 0.3


@pytest.mark.slow
def test_a_room_with_nothing_left_to_see_is_left_through_its_own_door_back_into_the_hallway():
    sc = Scenario(tiny_hospital())
    sc.run(lambda: sc.state == "Explore_Room", ticks=800)
    sc.run(lambda: sc.state == "Go_To_Room", ticks=600)
    assert not sc.p.door_forward and sc.h.hm.room(sc.h.hm.current_room).explored
    sc.run(lambda: sc.state != "Go_To_Room")
    assert sc.state == "Explore_Hallway" and sc.h.hm.current_room == HALLWAY
    assert sc.h.hm.doors[0].door_out



@pytest.mark.slow
def test_a_room_whose_door_turns_out_no_door_while_it_is_explored_is_the_hallway_explored_on():
    """The monitoring merges the room into the hallway (furnished seed 27: a door at the hallway's corner whose two
    sides met round it): Explore_Room hands over to Explore_Hallway, not to a Go_To_Room out through the
    hallway's door, which it has none of."""
    sc = Scenario(tiny_hospital())
    sc.run(lambda: sc.state == "Explore_Room", ticks=800)
    door = sc.h.hm.door(sc.h.hm.room(sc.h.hm.current_room).parent_door)
    sc.h.hm.merge_through(door.ident, "its two sides meet round it")
    assert sc.h.hm.current_room == HALLWAY
    sc.p.plan()
    assert sc.state == "Explore_Hallway"
    assert sc.h.hm.log[-1][1].startswith("the room being explored is the hallway")
    sc.run(lambda: sc.state not in ("Explore_Hallway", "Check_Explored"), ticks=1500)
    assert sc.state == "Parking" and not any("door None" in text for _t, text in sc.h.hm.log)

@pytest.mark.slow
def test_a_room_that_opens_only_off_another_room_is_explored_from_it_two_doors_deep():
    sc = Scenario(nested_hospital())
    seen = []
    for _ in range(12):
        sc.run(lambda: sc.state == "Explore_Room", ticks=1500)
        seen.append((sc.h.hm.room(sc.h.hm.current_room).name, sc.h.hm.room(sc.h.hm.current_room).depth))
        if any(depth == 2 for _name, depth in seen):
            break
        sc.run(lambda: sc.state != "Explore_Room", ticks=1500)
    assert (max(d for _n, d in seen)) == 2
    deep = sc.h.hm.room(sc.h.hm.current_room)
    parent = sc.h.hm.door(deep.parent_door)
    assert parent.room_from != HALLWAY and sc.h.hm.room(parent.room_from).depth == 1


@pytest.fixture(scope="module")
def explored_tiny():
    sc = Scenario(tiny_hospital())
    sc.run(lambda: sc.state == "Check_Explored", ticks=2500)
    return sc


@pytest.mark.slow
def test_check_explored_parks_once_every_door_is_passed_and_every_room_explored(explored_tiny):
    sc = explored_tiny
    assert sc.p.hospital_explored()
    sc.p.plan()
    assert sc.state == "Parking"


@pytest.mark.slow
def test_parking_reverses_blind_only_as_far_as_the_map_says_the_wall_is_then_says_parked_on_the_touch(explored_tiny):
    sc = explored_tiny
    sc.blocked_behind = 0.2                                # the parking wall at x = 0, footprint 0.2 m
    sc.run(lambda: sc.p.out.drive.state is DriveState.PARK, ticks=1500)
    req = sc.p.out.drive
    wall = sc.h.hm.parking.wall_distance_m
    assert wall == pytest.approx(0.5, abs=0.06)             # the start is 0.5 m from the parking wall
    assert req.max_speed_m_s <= 0.25                         # a slow touch
    # blind travel allowed from here: to the mapped wall and parking_extra_m past it, no more
    to_wall = float(sc.h.wm.pose[0]) + wall
    allowed = req.blind_extra_m
    assert to_wall < allowed <= to_wall + sc.h.cfg.hospital.parking_extra_m + 0.06
    sc.run(lambda: PARKED_PHRASE in sc.said, ticks=600)
    assert sc.map_done_calls == 1 and sc.h.hm.parking.parked_pose is not None
    assert sc.pose[0] == pytest.approx(0.2, abs=1e-6)        # said against the wall
    assert not sc.h.hm.parking.parked                        # ... then off it, before the search
    touch = sc.pose.copy()
    sc.run(lambda: sc.h.hm.parking.parked, ticks=200)
    # straight ahead: neither turned nor slid along the wall (either scrapes it)
    ahead, beside = rotation(touch[2]).T @ (sc.pose[:2] - touch[:2])     # in the robot frame at the touch
    assert ahead == pytest.approx(sc.h.cfg.hospital.parking_leave_m, abs=0.03)
    assert beside == pytest.approx(0.0, abs=1e-6) and sc.pose[2] == pytest.approx(touch[2], abs=1e-9)
    assert sc.map_done_calls == 1
    sc.p.plan()
    assert sc.state == "Object_Detection"


@pytest.mark.slow
def test_exploring_longer_than_the_budget_parks_with_the_map_there_is():
    cfg = ControllerConfig()
    cfg.hospital.explore_budget_s = 3.0
    sc = Scenario(nested_hospital(), config=cfg)
    sc.run(lambda: sc.state == "Parking", ticks=1500)
    assert not sc.p.hospital_explored()
    assert any("parking" in text for _t, text in sc.p.log)


@pytest.mark.slow
def test_a_door_still_to_pass_found_on_the_way_back_puts_parking_off():
    """Parking on the way back (Route), a door of the room it is in turns out to be unexplored (one seen through
    another room's door is moved to its room only once the robot is back): it goes through it first."""
    sc = Scenario(tiny_hospital())
    sc.run(lambda: sc.state == "Go_To_Room", ticks=1500)
    door = sc.p.door_id
    sc.machine.set_state("Parking", sc.p)                   # as if Check_Explored had found nothing to reach
    sc.p.on_enter_Parking()
    sc.p.plan()
    assert sc.state == "Go_To_Room" and sc.p.door_id == door
    assert any("parking put off" in text for _t, text in sc.p.log)


@pytest.mark.slow
@pytest.mark.parametrize("phase, put_off", [("approach", True), ("align", False)])
def test_a_door_found_on_the_way_to_the_start_puts_parking_off_until_the_robot_turns_to_reverse(phase, put_off):
    """Parking from the hallway: the route back has arrived at once and the robot drives to the start; a door of
    the hallway decided only now (a door at a corner of the hallway, from the last look's scans) is still to pass:
    before the robot faces away to reverse, it goes through it first; once it turns to reverse, it parks."""
    sc = Scenario(tiny_hospital())
    sc.run(lambda: sc.state == "Go_To_Room", ticks=1500)
    door = sc.p.door_id
    sc.machine.set_state("Parking", sc.p)
    sc.p.on_enter_Parking()
    park = Park()
    park.machine.set_state(phase)
    sc.p._start(park)
    sc.p.plan()
    assert (sc.state == "Go_To_Room" and sc.p.door_id == door) is put_off
    assert (sc.state == "Parking") is not put_off


@pytest.mark.slow
def test_past_the_exploring_budget_a_door_found_on_the_way_back_does_not_put_parking_off():
    cfg = ControllerConfig()
    sc = Scenario(tiny_hospital(), config=cfg)
    sc.run(lambda: sc.state == "Go_To_Room", ticks=1500)
    cfg.hospital.explore_budget_s = 0.0
    sc.machine.set_state("Parking", sc.p)
    sc.p.on_enter_Parking()
    sc.p.plan()
    assert sc.state == "Parking"


def long_hallway():
    """A 14 m hallway: its far end lies beyond the laser's 10 m, a frontier after the first look all round; the
    door at its far end is out of view from the start."""
    hallway = RectRoom("hallway", 0.0, 0.0, 14.0, 1.4)
    room = RectRoom("room 1", 11.0, -3.0, 14.0, 0.0)
    door = DoorSpec(("hallway", "room 1"), False, 0.0, 12.0, 12.8)
    return build_hospital([hallway, room], [door], Pose(0.5, 0.7, 0.0), np.array([[0.0, 0.0], [0.0, 1.4]]),
                          np.zeros((0, 2)), name="long-hallway")


@pytest.mark.slow
def test_a_frontier_look_cut_short_by_the_planning_counts_for_nothing_one_that_ends_counts_once():
    # nothing interrupts the look at the far end but the test itself
    sc = Scenario(long_hallway())
    hall = sc.h.hm.room(HALLWAY)
    sc.run(lambda: sc.state == "Explore_Hallway" and getattr(sc.p.skill, "phase", "") == "go", ticks=400)
    assert hall.frontiers and hall.looks == 0
    sc.run(lambda: sc.h.wm.pose[0] > 1.5, ticks=200)
    sc.p.on_enter_Explore_Hallway()          # what a door found on the way does: the room scan starts again
    assert hall.looks == 0
    phases = []
    sc.run(lambda: phases.append(sc.p.skill.phase) or hall.looks > 0, ticks=800)
    assert hall.looks == 1 and "settle" in phases


@pytest.mark.slow
def test_frontiers_left_when_the_looks_are_spent_are_given_up_and_the_log_says_so():
    cfg = ControllerConfig()
    cfg.hospital.max_room_looks = cfg.hospital.max_hallway_looks = 0
    sc = Scenario(long_hallway(), cfg)
    hall = sc.h.hm.room(HALLWAY)
    sc.run(lambda: sc.state == "Check_Explored", ticks=400)
    assert hall.given_up and not hall.frontiers
    assert any("given up after 0 looks" in text for _t, text in sc.p.log)


def hallway_flush_door():
    """A 6 m hallway whose only door is flush with its far corner: the end wall runs on as the room's wall, so
    from the hallway the opening has one post and looks like an L's bend; the room lies beside the opening,
    behind the hallway's wall, where no look from the hallway sees."""
    hallway = RectRoom("hallway", 0.0, 0.0, 6.0, 1.4)
    room = RectRoom("room 1", 3.0, -3.0, 6.0, 0.0)
    door = DoorSpec(("hallway", "room 1"), False, 0.0, 5.1, 6.0)
    return build_hospital([hallway, room], [door], Pose(0.5, 0.7, 0.0), np.array([[0.0, 0.0], [0.0, 1.4]]),
                          np.zeros((0, 2)), name="hallway-flush-door")


@pytest.mark.slow
@pytest.mark.parametrize("close_look", [True, False])
def test_a_frontier_that_outlives_a_look_from_afar_is_looked_at_from_close_by_before_it_is_given_up(close_look):
    cfg = ControllerConfig()
    if not close_look:
        cfg.hospital.frontier_close_view_m = cfg.hospital.frontier_view_m      # no second, closer look
    sc = Scenario(hallway_flush_door(), cfg)
    sc.run(lambda: sc.state == "Parking", ticks=3000)
    inside = sc.h.to_start((4.0, -2.0, 0.0))[:2]                               # deep in the room, out of view
    seen = sc.h.hm.grid.state_at(np.array([inside]))[0] == -1                  # mapped free
    closer = any("looking from closer" in text for _t, text in sc.p.log)
    assert closer == close_look and seen == close_look
    assert any("given up" in text for _t, text in sc.p.log) != close_look


# ----------------------------------------------------------------- each planning state's own exits
def no_door_hallway(length_m: float = 12.0):
    """A hallway with no door at all, longer than the laser's 10 m: its far end is a frontier after the first
    look all round."""
    hallway = RectRoom("hallway", 0.0, 0.0, length_m, 1.4)
    return build_hospital([hallway], [], Pose(0.5, 0.7, 0.0), np.array([[0.0, 0.0], [0.0, 1.4]]), np.zeros((0, 2)),
                          name="no-door-hallway")


def run_states(sc: Scenario, until, ticks: int = 2000) -> list[tuple[str, float]]:
    """``sc.run`` that also keeps each state entered, with the time [s] it was entered."""
    seen = [(sc.state, sc.h.wm.now_s)]

    def watch() -> bool:
        if sc.state != seen[-1][0]:
            seen.append((sc.state, sc.h.wm.now_s))
        return until()
    sc.run(watch, ticks)
    return seen


@pytest.mark.slow
def test_explore_hallway_on_its_own_looks_at_the_far_end_then_checks_and_parks_without_a_room():
    """A 12 m hallway, no door: the far end lies beyond the laser; Explore_Hallway drives out to look at it, and
    with no frontier left and no door ever seen it goes to Check_Explored (never Go_To_Room), which parks."""
    sc = Scenario(no_door_hallway())
    states = run_states(sc, lambda: sc.state == "Parking", ticks=1500)
    hall = sc.h.hm.room(HALLWAY)
    assert [s for s, _t in states] == ["Initialize", "Explore_Hallway", "Check_Explored", "Parking"]
    assert hall.looks >= 1 and hall.explored and not hall.frontiers and not hall.given_up
    far_end = sc.h.to_start((12.0 - 0.3, 0.7, 0.0))[:2]
    assert sc.h.hm.grid.state_at(np.array([far_end]))[0] == -1             # the far end is mapped free


def blocked_door_scenario(gap_m: float, config: ControllerConfig | None = None) -> tuple[Scenario, np.ndarray]:
    """The tiny hospital, the robot in Go_To_Room for its only door; then a partition goes up across the
    hallway between the robot and the door (world x = 1.5 m), leaving ``gap_m`` at the far wall. The walls
    as they were are returned, to take the partition down again."""
    sc = Scenario(tiny_hospital(), config)
    sc.run(lambda: sc.state == "Go_To_Room", ticks=400)
    walls = sc.h.world.segments.copy()
    sc.h.world.segments = np.vstack([walls, [[1.5, 0.0, 1.5, 1.4 - gap_m]]])
    return sc, walls


@pytest.mark.slow
def test_a_door_with_no_way_to_it_fails_go_to_room_back_to_explore_hallway_and_is_retried_after_door_retry_s():
    """Robot in the hallway, the only door behind a partition whose gap (0.3 m) no robot passes but the laser
    sees through: Go_To_Room finds no way to the door and fails; the machine goes back to Explore_Hallway, and
    the same door is tried again once ``door_retry_s`` has passed, not before."""
    sc, _walls = blocked_door_scenario(gap_m=0.3)
    door = sc.p.door_id
    sc.run(lambda: sc.state != "Go_To_Room", ticks=800)
    failed_at = sc.h.wm.now_s
    assert sc.state == "Explore_Hallway" and sc.p.no_path == {door: 1}
    assert any(f"door {door} failed" in text and "no path" in text for _t, text in sc.p.log)
    states = run_states(sc, lambda: sc.state == "Go_To_Room", ticks=800)
    retry = sc.h.cfg.hospital.door_retry_s
    assert sc.p.door_id == door and sc.p.door_forward
    assert failed_at + retry - DT <= states[-1][1] <= failed_at + retry + 2 * DT, (failed_at, states)


@pytest.mark.slow
def test_check_explored_waits_for_a_door_to_be_retried_and_goes_back_to_go_to_room_for_it():
    """The same partition: with the hallway seen and the door failed a moment ago, Check_Explored neither parks
    nor waits for ever: the door pending, it stays; at the retry it goes back to Go_To_Room for that door,
    and (the partition taken down meanwhile) the robot gets through it into the room."""
    sc, walls = blocked_door_scenario(gap_m=0.3)
    door = sc.p.door_id
    states = run_states(sc, lambda: sc.state == "Check_Explored", ticks=800)
    assert [s for s, _t in states][-2:] == ["Explore_Hallway", "Check_Explored"]
    assert sc.p.door_pending() and not sc.p.hospital_explored()
    sc.h.world.segments = walls                                   # someone takes the partition down
    sc.run(lambda: sc.state != "Check_Explored", ticks=800)
    assert sc.state == "Go_To_Room" and sc.p.door_id == door
    sc.run(lambda: sc.state == "Explore_Room", ticks=2000)       # through (a second no-path try may come first:
    assert sc.h.hm.room(sc.h.hm.current_room).name == "room 1"     # the map forgets the partition over scans)


@pytest.mark.slow
def test_check_explored_parks_when_nothing_left_is_reachable_and_the_log_names_what_is_left():
    """A partition right across the hallway cuts its only door off after it was seen: Go_To_Room finds no way;
    the door is neither passed nor given up, so the hospital is not explored, but there is nothing left to try
    from here (its entry point no longer lies in the hallway): Check_Explored parks, and says what it left."""
    sc, _walls = blocked_door_scenario(gap_m=0.0)
    door = sc.p.door_id
    states = run_states(sc, lambda: sc.state == "Parking", ticks=800)
    assert [s for s, _t in states][-3:] == ["Explore_Hallway", "Check_Explored", "Parking"]
    assert not sc.p.hospital_explored() and not sc.h.hm.door(door).door_in
    assert any(f"doors [{door}] left (nothing reachable to try)" in text for _t, text in sc.p.log), sc.p.log


@pytest.mark.slow
def test_explore_room_stays_while_a_door_of_the_room_waits_to_be_retried_and_leaves_once_it_is_given_up():
    """In room 1 of the nested hospital, the door on to room 2 behind a partition (a 0.3 m gap): Go_To_Room
    finds no way and comes back to Explore_Room. The room's scan done, the room is still not left while that
    door waits for its retry; retried after ``door_retry_s``, it fails again and is given up (after
    ``door_no_path_attempts`` = 2), and only then the robot leaves room 1 through its own door."""
    cfg = ControllerConfig()
    cfg.hospital.door_no_path_attempts = 2
    sc = Scenario(nested_hospital(), cfg)
    sc.run(lambda: sc.state == "Go_To_Room" and sc.p.door_forward and
           sc.h.hm.door(sc.p.door_id).room_from != HALLWAY, ticks=3000)
    inner, room_1 = sc.p.door_id, sc.h.hm.current_room
    sc.h.world.segments = np.vstack([sc.h.world.segments, [[3.0, -3.0, 3.0, -0.3]]])   # room 1's side of the door
    sc.run(lambda: sc.state != "Go_To_Room", ticks=800)
    assert sc.state == "Explore_Room" and sc.p.no_path == {inner: 1}
    waited = []
    sc.run(lambda: waited.append((sc.state, sc.p.room_done(), sc.p.door_pending())) or sc.state == "Go_To_Room",
           ticks=800)
    assert ("Explore_Room", True, True) in waited                  # the scan had ended while the door waited
    assert sc.p.door_id == inner and sc.p.door_forward             # the retry, not the way out
    sc.run(lambda: sc.state == "Go_To_Room" and not sc.p.door_forward, ticks=800)
    assert sc.p.no_path[inner] == 2 and sc.p.door_id == sc.h.hm.room(room_1).parent_door


def hallway_far_from_its_wall():
    """The tiny hospital, but the robot starts 2.2 m from the wall behind it: farther than ``parking_search_m``
    (1.5 m) looks for a wall to reverse onto."""
    w = tiny_hospital()
    w.start = Pose(2.2, 0.7, 0.0)
    return w


@pytest.mark.slow
def test_parking_that_fails_every_try_gives_up_after_parking_attempts_and_finishes_with_the_map_saved():
    """No wall mapped behind the parking pose (the start is too far from it): each try finds nothing to reverse
    onto and fails; the robot tries again ``parking_attempts`` times in all, then gives up: Finished, never
    "I am parked!", the map saved once all the same. (An exploring budget of 0 s sends it to park at once.)"""
    cfg = ControllerConfig()
    cfg.hospital.explore_budget_s = 0.0
    sc = Scenario(hallway_far_from_its_wall(), cfg)
    states = run_states(sc, lambda: sc.state == "Finished", ticks=1500)
    assert [s for s, _t in states][-2:] == ["Parking", "Finished"]
    assert sc.p.parking_failures == cfg.hospital.parking_attempts
    assert sum("parking failed (" in text for _t, text in sc.p.log) == cfg.hospital.parking_attempts - 1
    assert any(f"parking failed {cfg.hospital.parking_attempts} times" in text and "giving up" in text
               for _t, text in sc.p.log), sc.p.log
    assert PARKED_PHRASE not in sc.said and sc.map_done_calls == 1 and sc.h.hm.parking.parked_pose is None


@pytest.mark.slow
def test_object_detection_on_a_saved_map_finds_the_object_placed_since_and_says_so():
    """The tiny hospital mapped and the map saved (the monitoring frozen, the map the search's reference), the
    robot parked; then the object is put in room 1. The machine goes from Initialize straight to
    Object_Detection, searches, drives up to the object, stands still, says "I found the object!" and is
    Finished, within the rules' 0.8 m of it."""
    from pico_bt.tasks.hospital.mapfile.save import map_dict, reference_of, saved_map_from_dict
    from pico_bt.tasks.hospital.search.skill import FOUND_PHRASE
    from sim.geometry import distance_to_polygon, polygon_edges

    world = tiny_hospital()
    h = mapped_by_looking(world)
    h.monitor.frozen = True
    h.hm.reference = reference_of(saved_map_from_dict(map_dict(h.hm, h.wm, h.cfg)), h.cfg.mapping.cell_m)
    h.hm.parking.parked = True
    h.hm.current_room = HALLWAY
    parked = (world.start.x + 0.1, world.start.y, world.start.a)        # off the parking wall
    walls = world.segments.copy()
    world.segments = np.vstack([walls, polygon_edges(world.object_polygon)])
    sc = Scenario(world, harness=h, pose=parked)
    states = run_states(sc, lambda: sc.state == "Finished", ticks=3000)
    assert [s for s, _t in states] == ["Initialize", "Object_Detection", "Finished"]
    assert sc.h.hm.object_found and FOUND_PHRASE in sc.said
    assert distance_to_polygon(world.object_polygon, float(sc.pose[0]), float(sc.pose[1])) < 0.8
