"""The hospital planning machine, state by state: real scans of small hospitals in, transitions and drive
requests out.

A kinematic stand-in for the base follows each drive request (rotate, or step
towards the target at 0.4 m/s), so a scenario plays out in a few hundred
ticks without the simulator; the tree, the guard and the contact check are
not in the loop here (tests/test_hospital_end_to_end.py has them).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hospital_scenes import Harness, nested_hospital, tiny_hospital

from fsm.hospital import PARKED_PHRASE, HospitalPlanning, build_machine
from pico_bt.common.frames import rotation
from pico_bt.config import ControllerConfig
from pico_bt.control.request import MAP_FINAL, DriveState
from pico_bt.navigation.planner import PathPlanner
from pico_bt.robot.io import Command
from pico_bt.tasks.hospital.model import HALLWAY
from sim.generate import DoorSpec, RectRoom, build_hospital
from sim.world import Pose

DT = 0.05


class Scenario:
    """A planner over a harness, and a kinematic robot that does what the drive requests say."""

    def __init__(self, world, config: ControllerConfig | None = None, pose=None) -> None:
        self.h = Harness(world, config)
        self.h.hm.rooms.clear()                             # the machine's Initialize creates the hallway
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


def test_a_room_with_nothing_left_to_see_is_left_through_its_own_door_back_into_the_hallway():
    sc = Scenario(tiny_hospital())
    sc.run(lambda: sc.state == "Explore_Room", ticks=800)
    sc.run(lambda: sc.state == "Go_To_Room", ticks=600)
    assert not sc.p.door_forward and sc.h.hm.room(sc.h.hm.current_room).explored
    sc.run(lambda: sc.state != "Go_To_Room")
    assert sc.state == "Explore_Hallway" and sc.h.hm.current_room == HALLWAY
    assert sc.h.hm.doors[0].door_out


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


def test_check_explored_parks_once_every_door_is_passed_and_every_room_explored(explored_tiny):
    sc = explored_tiny
    assert sc.p.hospital_explored()
    sc.p.plan()
    assert sc.state == "Parking"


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


def test_exploring_longer_than_the_budget_parks_with_the_map_there_is():
    cfg = ControllerConfig()
    cfg.hospital.explore_budget_s = 3.0
    sc = Scenario(nested_hospital(), config=cfg)
    sc.run(lambda: sc.state == "Parking", ticks=1500)
    assert not sc.p.hospital_explored()
    assert any("parking" in text for _t, text in sc.p.log)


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
