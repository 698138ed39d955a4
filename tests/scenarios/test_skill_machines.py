"""The skills' phase machines: the declaration is what runs, each scenario goes through its phases in order, and
every declared transition is needed (drop any one and some scenario goes another way).

The scenes are painted, not scanned: the tiny hospital's rooms are marked free
and its walls occupied on the robot's grid (as a saved map paints it), the
world model gets exact odometry and no scan, and a kinematic base does what
the drive requests say. So a skill's phases play out in a few hundred cheap
ticks; the monitoring's part (frontiers, the object) is scripted per scene.
"""
from __future__ import annotations

import importlib
import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np
import pytest
from hospital_scenes import tiny_hospital

from pico_bt.common.machines import Declaration
from pico_bt.config import ControllerConfig
from pico_bt.control.request import DriveRequest, DriveState
from pico_bt.navigation.planner import PathPlanner
from pico_bt.robot.io import Command
from pico_bt.tasks.hospital.model import HALLWAY
from pico_bt.tasks.hospital.search.objects import ObjectTrack, ObjectTracker
from pico_bt.tasks.hospital.search.skill import FOUND_PHRASE, SEARCH, Search
from pico_bt.tasks.hospital.skills import SKILL_MACHINES, SkillContext, SkillStatus
from pico_bt.tasks.hospital.skills.door import PASS_DOOR, PassDoor
from pico_bt.tasks.hospital.skills.explore import EXPLORE, Explore
from pico_bt.tasks.hospital.skills.park import PARK, Park
from pico_bt.tasks.hospital.skills.phased import TRIGGERS, PhasedSkill
from pico_bt.tasks.hospital.skills.route import ROUTE, Route
from pico_bt.worldmodel.core import WorldModel
from trees.hospital import new_hospital_model

DT = 0.1            # [s] per tick
SPEED = 0.4         # [m/s] the kinematic base's top speed
TURN = 0.12         # [rad] per tick the base turns towards a drive target


@dataclass
class Run:
    """How a scenario went: the skill's status at the end (RUNNING: out of ticks, or off the trail it was
    watched against), its phase trail and the ticks it took."""

    status: SkillStatus
    trail: list[tuple[str, str, str]]
    skill: PhasedSkill
    scene: Scene
    ticks: int = 0


class Scene:
    """The tiny hospital painted on the grid, in the start frame: a 5 x 1.4 m hallway (x from -0.5 to 4.5, the
    parking wall at x = -0.5), room 1 below it (x 1 to 4, y -3.7 to -0.7) through door 0 (x 2.1 to 2.9 at
    y = -0.7); the robot at the start facing +x unless told otherwise."""

    def __init__(self, pose: tuple[float, float, float] = (0.0, 0.0, 0.0), cfg: ControllerConfig | None = None,
                 room_known: bool = False) -> None:
        self.cfg = cfg or ControllerConfig()
        world = tiny_hospital()
        off = np.array([world.start.x, world.start.y])                   # the start faces +x
        self.hm = new_hospital_model(self.cfg)
        self.hm.grid.paint([r.polygon - off for r in world.rooms], world.segments - np.tile(off, 2))
        self.hm.add_room(np.zeros(2), None)
        self.door = self.hm.add_door(np.array([2.1, -0.7]), np.array([2.9, -0.7]), np.array([0.0, -1.0]), HALLWAY,
                                     None)
        outlines = {r.name: r.polygon - off for r in world.rooms}
        self.hm.room(HALLWAY).outline = outlines["hallway"]
        if room_known:                                   # the room beyond door 0, as the exploration made it
            room = self.hm.add_room(self.door.exit(0.6), self.door.ident)
            room.outline = outlines["room 1"]
            self.door.room_to = room.ident
        self.wm = WorldModel(cfg=self.cfg.worldmodel, watchdog=self.cfg.watchdog)
        self.ctx = SkillContext(self.wm, self.hm, PathPlanner(self.hm.grid, self.cfg.navigation), self.cfg)
        self.pose = np.array(pose, float)
        self.t = 0.0
        self.sent = Command()
        self.stuck = False                   # the base does not move (held by something the map does not show)
        self.wall_x: float | None = None     # a wall across the hallway the footprint stops at (x, start frame)
        self.said: list[str] = []
        self.skill: PhasedSkill | None = None

    def note(self, text: str) -> None:
        """The planning log's line, as the hospital machine keeps it."""
        self.hm.note(self.t, text)

    def block(self, xy: tuple[float, float], half_m: float = 0.15) -> None:
        """Something solid on the map around ``xy`` (a cross of two short walls)."""
        x, y = xy
        self.hm.grid.paint([], np.array([[x - half_m, y, x + half_m, y], [x, y - half_m, x, y + half_m]]))

    def move(self, req: DriveRequest) -> None:
        """The kinematic base: turn at the asked rate, or step towards the target (turning towards it when
        driving; reversing to park it keeps its heading and its speed, past the target if nothing stops it, as
        the drive law's park push does); what it was told is the next tick's ``sent``."""
        x, y, a = self.pose
        v = min(req.max_speed_m_s or SPEED, SPEED)
        self.sent = Command(vx=-v if req.state is DriveState.PARK else (v if req.state is DriveState.DRIVE else 0.0),
                            va=req.rotate_rad_s if req.state is DriveState.ROTATE else 0.0)
        if self.stuck:
            return
        if req.state is DriveState.ROTATE:
            a += float(np.clip(req.rotate_rad_s, -1.2, 1.2)) * DT
        elif req.state in (DriveState.DRIVE, DriveState.PARK) and req.target is not None:
            d = np.asarray(req.target, float) - (x, y)
            dist = float(np.hypot(*d))
            if dist > 1e-9:
                park = req.state is DriveState.PARK
                x, y = np.array([x, y]) + d / dist * (v * DT if park else min(v * DT, dist))
                if not park:
                    a += float(np.clip(math.remainder(math.atan2(d[1], d[0]) - a, 2 * math.pi), -TURN, TURN))
        if self.wall_x is not None and x < self.wall_x:
            x = self.wall_x
        self.pose = np.array([x, y, a])

    def run(self, skill: PhasedSkill, ticks: int = 1500, each_tick: Callable[[Scene], None] | None = None,
            against: Run | None = None) -> Run:
        """Step ``skill`` until it ends (or ``ticks`` run out), the scripted monitoring first each tick.

        ``against``: a run of the same scenario to follow; stop as soon as this one leaves its trail, or takes
        longer on it (the scenarios are deterministic: the same trail ends on the same tick)."""
        status = SkillStatus.RUNNING
        self.skill = skill
        tick = 0
        for tick in range(1, ticks + 1):
            self.t += DT
            self.wm.begin_tick(self.t, self.sent)
            self.wm.update_odometry(*self.pose)
            if each_tick is not None:
                each_tick(self)
            self.ctx.out.say = []
            status = skill.step(self.ctx)
            self.said += self.ctx.out.say
            if status is not SkillStatus.RUNNING:
                break
            if against is not None and (tick >= against.ticks or
                                        [e[1:] for e in skill.trail] != against.trail[:len(skill.trail)]):
                break
            self.move(self.ctx.out.drive)
        return Run(status, [(a, trig, b) for _t, a, trig, b in skill.trail], skill, self, tick)


# --------------------------------------------------------------------- scripted monitoring

@dataclass
class Frontiers:
    """A stand-in for the room monitor's frontiers: ``points`` of the room the robot is in, each gone once the
    robot stands within ``seen_m`` of it facing it (within 0.3 rad), unless it is ``lasting`` (a corner the
    laser cannot see into); given-up frontiers are not reported, as the monitor does not report them."""

    points: list[np.ndarray]
    lasting: bool = False
    seen_m: float = 1.6
    gone: list[bool] = field(default_factory=list)

    def __call__(self, scene: Scene) -> None:
        if not self.gone:
            self.gone = [False] * len(self.points)
        x, y, a = scene.wm.pose
        room = scene.hm.room(scene.hm.current_room)
        for k, f in enumerate(self.points):
            d = f - (x, y)
            facing = abs(math.remainder(math.atan2(d[1], d[0]) - a, 2 * math.pi)) < 0.3
            if not self.lasting and float(np.hypot(*d)) < self.seen_m and facing:
                self.gone[k] = True
        blacklist = scene.cfg.hospital.frontier_blacklist_m
        room.frontiers = [f.copy() for k, f in enumerate(self.points) if not self.gone[k]
                          and all(np.hypot(*(f - g)) > blacklist for g in room.given_up)]


def object_at(xy: tuple[float, float], when: Callable[[Scene], bool] = lambda scene: True
              ) -> Callable[[Scene], None]:
    """A stand-in for the object monitor: a confirmed object at ``xy`` (its near side 0.15 m up) from the first
    tick at which ``when`` holds."""
    shown = [False]

    def update(scene: Scene) -> None:
        no_object(scene)
        if not shown[0] and when(scene):
            shown[0] = True
            p = np.asarray(xy, float)
            sc = scene.cfg.search
            scene.hm.objects.tracks.append(ObjectTrack(p, p + (0.0, 0.15), hits=sc.confirm_hits, confirmed=True))
    return update


def no_object(scene: Scene) -> None:
    """The object monitor, seeing nothing."""
    sc = scene.cfg.search
    if scene.hm.objects is None:
        scene.hm.objects = ObjectTracker(sc.associate_m, sc.confirm_hits, sc.drop_misses, sc.view_range_m)


def one_round() -> ControllerConfig:
    cfg = ControllerConfig()
    cfg.search.rounds = 1
    return cfg


# --------------------------------------------------------------------- scenarios, per skill
# Each takes the skill class (a mutant in the last test) and returns its run.

def door_from_the_hallway(cls=PassDoor, **watch) -> Run:
    """From the start, through door 0 into room 1: to the entry point, face the door, cross."""
    sc = Scene()
    return sc.run(cls(sc.door.ident, True), **watch)


def door_already_in_the_doorway(cls=PassDoor, **watch) -> Run:
    """Standing in the doorway already: no drive to the entry point, face through and cross from here."""
    sc = Scene(pose=(2.5, -0.6, 0.0))
    return sc.run(cls(sc.door.ident, True), **watch)


def door_with_its_entry_point_blocked(cls=PassDoor, **watch) -> Run:
    """Something stands on the door's entry point: no way to it, the door is unreachable (for now)."""
    sc = Scene()
    sc.block(tuple(sc.door.entry(sc.cfg.hospital.entry_offset_m)))
    return sc.run(cls(sc.door.ident, True), **watch)


def door_held_while_crossing(cls=PassDoor, **watch) -> Run:
    """In the doorway, the base stops moving: crossing takes too long, the robot is stuck in the door."""
    sc = Scene(pose=(2.5, -0.6, -math.pi / 2))
    sc.stuck = True
    return sc.run(cls(sc.door.ident, True), ticks=400, **watch)


def door_found_no_door_on_the_way(cls=PassDoor, **watch) -> Run:
    """On the way to the entry point the monitoring finds the door no door (furniture) and drops it: stop,
    vanished."""
    sc = Scene()

    def drop(scene: Scene) -> None:
        if scene.hm.has_door(scene.door.ident) and scene.skill.phase == "align":
            scene.hm.drop_door(scene.door.ident, "a cabinet's gap")
    return sc.run(cls(sc.door.ident, True), each_tick=drop, **watch)


def route_to_where_it_is(cls=Route, **watch) -> Run:
    """A route to the room the robot is in has arrived at once."""
    sc = Scene()
    return sc.run(cls(HALLWAY), **watch)


def route_through_one_door(cls=Route, **watch) -> Run:
    """From the hallway into room 1 through door 0, which is booked: door_in, and the current room."""
    sc = Scene(room_known=True)
    return sc.run(cls(1), **watch)


def route_with_its_door_blocked(cls=Route, **watch) -> Run:
    """The entry point of the route's door is blocked: the route is blocked."""
    sc = Scene(room_known=True)
    sc.block(tuple(sc.door.entry(sc.cfg.hospital.entry_offset_m)))
    return sc.run(cls(1), **watch)


def explore_one_frontier(cls=Explore, **watch) -> Run:
    """Look all round, then the frontier at the hallway's far end: go to a place to look from, face it, settle;
    it is gone, nothing is left: explored."""
    sc = Scene()
    return sc.run(cls(), each_tick=Frontiers([np.array([4.2, 0.0])]), **watch)


def explore_a_lasting_frontier(cls=Explore, **watch) -> Run:
    """A frontier no look makes go away: looked at from afar, then once more from close by, then given up."""
    sc = Scene()
    return sc.run(cls(), each_tick=Frontiers([np.array([4.2, 0.0])], lasting=True), **watch)


def explore_a_room_looked_at_before(cls=Explore, **watch) -> Run:
    """Back in a room looked at all round before, with nothing left to see: no look, explored at once."""
    sc = Scene()
    sc.hm.room(HALLWAY).looked = True
    return sc.run(cls(), each_tick=Frontiers([]), **watch)


def explore_held_on_the_way(cls=Explore, **watch) -> Run:
    """Looked all round, the base stops moving on the way to the viewpoint: the drive takes too long, the
    frontier is given up, explored."""
    frontiers = Frontiers([np.array([4.2, 0.0])])

    def hold(scene: Scene) -> None:
        scene.stuck = scene.stuck or scene.skill.phase == "go"
        frontiers(scene)
    return Scene().run(cls(), each_tick=hold, **watch)


class OneOpening:
    """A stand-in for the hallway's corner-door monitor: one undecided opening with one post (ident 7) to look
    through from ``goal`` facing ``face``, offered until it has been looked at (as the monitor does)."""

    def __init__(self, goal: tuple[float, float], face: tuple[float, float], then: Callable[[Scene], None]):
        self.goal, self.face, self.then = np.array(goal, float), np.array(face, float), then

    def __call__(self, scene: Scene) -> None:
        hm = scene.hm
        hm.corner_looks.pop(7, None)
        if not hm.corner_looks_at(0.5 * (self.goal + self.face), scene.cfg.hospital.door_associate_m):
            hm.corner_looks[7] = (self.goal, self.face)
        self.then(scene)


def explore_an_opening_with_one_post(cls=Explore, **watch) -> Run:
    """An undecided opening at the hallway's far end, and a frontier beyond it no look makes go away: looked
    through first (no frontier look), then the frontier from afar and from close by, then given up."""
    opening = OneOpening((3.0, 0.0), (4.2, 0.0), Frontiers([np.array([4.2, 0.0])], lasting=True))
    return Scene().run(cls(), each_tick=opening, **watch)


def explore_an_opening_held_on_the_way(cls=Explore, **watch) -> Run:
    """The base is held on its way to look through an undecided opening: that look ends, the frontier beyond
    it is not given up with it (looked at, and given up when its own drive fails too)."""
    opening = OneOpening((3.0, 0.0), (4.2, 0.0), Frontiers([np.array([4.2, 0.0])]))

    def hold(scene: Scene) -> None:
        scene.stuck = scene.stuck or scene.skill.phase == "go"
        opening(scene)
    return Scene().run(cls(), each_tick=hold, **watch)


def park_from_the_hallway(cls=Park, **watch) -> Run:
    """From 1 m down the hallway facing back: to the stand-off point, face away from the wall, reverse to the
    touch, then off the wall straight ahead."""
    sc = Scene(pose=(1.0, 0.1, math.pi))
    sc.wall_x = -0.5 + sc.cfg.safety.footprint_radius_m
    return sc.run(cls(), **watch)


def park_with_nothing_behind(cls=Park, **watch) -> Run:
    """Parking pose facing the parking wall: behind it the hallway runs on past ``parking_search_m``, nothing to
    reverse against: no wall, at once."""
    sc = Scene()
    sc.hm.parking.pose = np.array([0.0, 0.0, math.pi])
    return sc.run(cls(), **watch)


def park_held_on_the_way(cls=Park, **watch) -> Run:
    """The base is held on its way to the stand-off point: the drive takes too long, no way to it."""
    sc = Scene(pose=(1.0, 0.0, math.pi))
    sc.stuck = True
    return sc.run(cls(), **watch)


def park_where_the_wall_is_not(cls=Park, **watch) -> Run:
    """The mapped wall is not there (the base goes through): reversed past it without a touch."""
    sc = Scene(pose=(1.0, 0.1, math.pi))
    return sc.run(cls(), **watch)


def park_blocked_ahead(cls=Park, **watch) -> Run:
    """The touch, then the base is held: it gives up leaving the wall and has parked all the same."""
    sc = Scene(pose=(1.0, 0.1, math.pi))
    sc.wall_x = -0.5 + sc.cfg.safety.footprint_radius_m

    def hold(scene: Scene) -> None:
        scene.stuck = scene.stuck or scene.skill.phase == "leave"
    return sc.run(cls(), each_tick=hold, **watch)


def search_finds_the_object(cls=Search, **watch) -> Run:
    """Room 1 first: the route into it, to its middle, a look round; the object seen meanwhile: to its room
    (there already), to it, stand still, say so."""
    sc = Scene(room_known=True, cfg=one_round())
    looking = object_at((3.5, -3.0), when=lambda scene: scene.skill.phase == "look")
    return sc.run(cls([1, HALLWAY], note=sc.note), each_tick=looking, **watch)


def search_without_the_object(cls=Search, **watch) -> Run:
    """Both rooms, one round, no object: route, middle, look in each, then not found."""
    sc = Scene(room_known=True, cfg=one_round())
    return sc.run(cls([HALLWAY, 1], note=sc.note), each_tick=no_object, **watch)


def search_skips_a_room_it_cannot_get_into(cls=Search, **watch) -> Run:
    """Room 1's door is blocked: look round, try again, skip it; then the hallway; not found."""
    sc = Scene(room_known=True, cfg=one_round())
    sc.block(tuple(sc.door.entry(sc.cfg.hospital.entry_offset_m)))
    return sc.run(cls([1, HALLWAY], note=sc.note), each_tick=no_object, **watch)


def search_with_its_last_room_blocked(cls=Search, **watch) -> Run:
    """The only room of the order cannot be got into, twice: the rounds are spent, not found."""
    sc = Scene(room_known=True, cfg=one_round())
    sc.block(tuple(sc.door.entry(sc.cfg.hospital.entry_offset_m)))
    return sc.run(cls([1], note=sc.note), each_tick=no_object, **watch)


def search_with_no_rooms(cls=Search, **watch) -> Run:
    """An empty order: nothing to search."""
    sc = Scene()
    return sc.run(cls([], note=sc.note), each_tick=no_object, **watch)


def search_cannot_reach_the_objects_room(cls=Search, **watch) -> Run:
    """The object is seen in room 1, whose door is blocked: search on (in the hallway), not found."""
    sc = Scene(room_known=True, cfg=one_round())
    sc.block(tuple(sc.door.entry(sc.cfg.hospital.entry_offset_m)))
    return sc.run(cls([HALLWAY], note=sc.note), each_tick=object_at((3.5, -3.0)), **watch)


def search_cannot_reach_the_object(cls=Search, **watch) -> Run:
    """An object seen outside every room, where no path goes: look round again (then on to not found)."""
    sc = Scene(room_known=True, cfg=one_round())
    return sc.run(cls([HALLWAY], note=sc.note), each_tick=object_at((12.0, 8.0)), **watch)


SCENARIOS: dict[str, list[Callable[..., Run]]] = {
    "pass_door": [door_from_the_hallway, door_already_in_the_doorway, door_with_its_entry_point_blocked,
                  door_held_while_crossing, door_found_no_door_on_the_way],
    "route": [route_to_where_it_is, route_through_one_door, route_with_its_door_blocked],
    "explore": [explore_one_frontier, explore_a_lasting_frontier, explore_a_room_looked_at_before,
                explore_held_on_the_way, explore_an_opening_with_one_post, explore_an_opening_held_on_the_way],
    "park": [park_from_the_hallway, park_with_nothing_behind, park_held_on_the_way,
             park_where_the_wall_is_not, park_blocked_ahead],
    "search": [search_finds_the_object, search_without_the_object, search_skips_a_room_it_cannot_get_into,
               search_with_its_last_room_blocked, search_with_no_rooms, search_cannot_reach_the_objects_room,
               search_cannot_reach_the_object],
}
SKILLS: dict[str, tuple[type[PhasedSkill], Declaration]] = {
    "pass_door": (PassDoor, PASS_DOOR), "route": (Route, ROUTE), "explore": (Explore, EXPLORE),
    "park": (Park, PARK), "search": (Search, SEARCH),
}


@pytest.fixture(scope="module")
def runs() -> dict[str, Run]:
    """Every scenario, run once with the skills as declared."""
    return {s.__name__: s() for scenarios in SCENARIOS.values() for s in scenarios}


# --------------------------------------------------------------------- the declaration is what runs

NEW_SKILL = {"pass_door": lambda: PassDoor(0, True), "route": lambda: Route(0), "explore": Explore, "park": Park,
             "search": lambda: Search([0])}


@pytest.mark.parametrize("name", sorted(SKILLS))
def test_the_skill_runs_the_machine_its_module_declares(name):
    cls, declaration = SKILLS[name]
    module_name, _, attr = SKILL_MACHINES[name].partition(":")
    assert getattr(importlib.import_module(module_name), attr) is declaration     # the one pico diagrams draws
    assert cls.MACHINE is declaration and cls.step is PhasedSkill.step           # no if-chain of its own
    skill = NEW_SKILL[name]()
    machine = skill.machine
    assert list(machine.states) == declaration.states and skill.phase == declaration.initial
    assert set(machine.events) == {t["trigger"] for t in declaration.transitions} <= set(TRIGGERS)
    built = sorted((trigger, src, tr.dest) for trigger, event in machine.events.items()
                   for src, transitions in event.transitions.items() for tr in transitions)
    assert built == sorted((trig, src, dest) for t in declaration.transitions for src, trig, dest in edges(t))
    finals = set(declaration.outcomes)
    assert finals <= set(declaration.states) and set(declaration.outcomes.values()) <= {"success", "failure"}
    assert not {src for t in declaration.transitions for src, _trig, _dest in edges(t)} & finals


@pytest.mark.parametrize("name", sorted(SKILLS))
def test_every_condition_and_callback_is_a_method_with_a_docstring_or_a_plain_action(name):
    cls, declaration = SKILLS[name]
    for t in declaration.transitions:
        for key in ("conditions", "unless"):
            for cond in [t[key]] if isinstance(t.get(key), str) else t.get(key, []):
                assert callable(getattr(cls, cond, None)) and getattr(cls, cond).__doc__, f"{name}: {cond}"
        for key in ("before", "after"):
            for cb in [t[key]] if isinstance(t.get(key), str) else t.get(key, []):
                assert callable(getattr(cls, cb, None)), f"{name}: {cb}"
    working = [s for s in declaration.states if s not in declaration.outcomes]
    assert all(callable(getattr(cls, f"plan_{s}", None)) for s in working)


# --------------------------------------------------------------------- scenarios: the phases in order

@pytest.mark.slow
def test_a_door_from_the_hallway_is_approached_faced_and_crossed(runs):
    run = runs["door_from_the_hallway"]
    assert run.status is SkillStatus.SUCCESS
    assert run.trail == [("approach", "done", "align"), ("align", "done", "cross"), ("cross", "check", "passed")]
    assert run.scene.door.side(run.scene.wm.pose[:2]) > 0.4 and run.skill.why == "through the door"


@pytest.mark.slow
def test_a_robot_in_the_doorway_skips_the_approach(runs):
    run = runs["door_already_in_the_doorway"]
    assert run.status is SkillStatus.SUCCESS
    assert run.trail == [("approach", "check", "align"), ("align", "done", "cross"), ("cross", "check", "passed")]


@pytest.mark.slow
def test_a_door_whose_entry_point_is_blocked_is_unreachable_the_planning_tries_it_later(runs):
    run = runs["door_with_its_entry_point_blocked"]
    assert run.status is SkillStatus.FAILURE and run.skill.phase == "unreachable"
    assert run.trail == [("approach", "next_tick", "unreachable")] and "no path" in run.skill.why


@pytest.mark.slow
def test_a_robot_held_in_the_doorway_is_stuck_after_the_crossing_timeout(runs):
    run = runs["door_held_while_crossing"]
    assert run.status is SkillStatus.FAILURE and run.skill.phase == "stuck"
    assert [b for _a, _t, b in run.trail] == ["align", "cross", "stuck"]
    t_cross, t_stuck = (t for t, _a, _trig, b in run.skill.trail if b in ("cross", "stuck"))
    assert t_stuck - t_cross == pytest.approx(run.scene.cfg.hospital.cross_timeout_s, abs=1.5 * DT)


@pytest.mark.slow
def test_a_door_found_no_door_on_the_way_stops_the_skill(runs):
    run = runs["door_found_no_door_on_the_way"]
    assert run.status is SkillStatus.FAILURE and run.skill.phase == "vanished"
    assert run.trail == [("approach", "done", "align"), ("align", "check", "vanished")]
    assert run.skill.why == "the door turned out to be no door"
    assert run.scene.ctx.out.drive.state is DriveState.STOP


def test_a_route_to_the_room_it_is_in_has_arrived_at_once(runs):
    run = runs["route_to_where_it_is"]
    assert run.status is SkillStatus.SUCCESS and run.trail == [("passing", "check", "arrived")]
    assert run.skill.why == "in hallway"


def test_a_route_through_a_door_books_it_and_arrives(runs):
    run = runs["route_through_one_door"]
    assert run.status is SkillStatus.SUCCESS
    assert run.trail == [("passing", "done", "passing"), ("passing", "check", "arrived")]
    assert run.scene.hm.current_room == 1 and run.scene.door.door_in


def test_a_route_whose_door_cannot_be_passed_is_blocked(runs):
    run = runs["route_with_its_door_blocked"]
    assert run.status is SkillStatus.FAILURE and run.trail == [("passing", "next_tick", "blocked")]
    assert run.scene.hm.current_room == HALLWAY and not run.scene.door.door_in


LOOK_AT_A_FRONTIER = [("choose", "done", "go"), ("go", "done", "face"), ("face", "done", "settle"),
                      ("settle", "next_tick", "choose")]


def test_exploring_looks_round_then_looks_at_the_frontier_then_is_done(runs):
    run = runs["explore_one_frontier"]
    assert run.status is SkillStatus.SUCCESS
    assert run.trail == [("look", "done", "choose"), *LOOK_AT_A_FRONTIER, ("choose", "done", "explored")]
    hall = run.scene.hm.room(HALLWAY)
    assert hall.looked and hall.looks == 1 and not hall.given_up


def test_a_frontier_that_lasts_is_looked_at_again_from_close_by_then_given_up(runs):
    run = runs["explore_a_lasting_frontier"]
    assert run.status is SkillStatus.SUCCESS
    assert run.trail == [("look", "done", "choose"), *LOOK_AT_A_FRONTIER, *LOOK_AT_A_FRONTIER,
                         ("choose", "done", "explored")]
    hall = run.scene.hm.room(HALLWAY)
    assert hall.looks == 2 and len(hall.given_up) == 1
    log = [text for _t, text in run.scene.hm.log]
    assert any("looking from closer" in t for t in log) and any("still there after a look at it" in t for t in log)


def test_a_room_looked_at_before_is_not_looked_round_again(runs):
    run = runs["explore_a_room_looked_at_before"]
    assert run.status is SkillStatus.SUCCESS
    assert run.trail == [("look", "check", "choose"), ("choose", "done", "explored")]


def test_a_frontier_whose_viewpoint_cannot_be_reached_is_given_up(runs):
    run = runs["explore_held_on_the_way"]
    assert run.status is SkillStatus.SUCCESS
    assert run.trail == [("look", "done", "choose"), ("choose", "done", "go"), ("go", "next_tick", "choose"),
                         ("choose", "done", "explored")]
    hall = run.scene.hm.room(HALLWAY)
    assert hall.looks == 1 and len(hall.given_up) == 1


def test_an_opening_with_one_post_is_looked_through_before_the_frontiers_and_is_no_frontier_look(runs):
    run = runs["explore_an_opening_with_one_post"]
    assert run.status is SkillStatus.SUCCESS
    assert run.trail == [("look", "done", "choose"), *LOOK_AT_A_FRONTIER, *LOOK_AT_A_FRONTIER, *LOOK_AT_A_FRONTIER,
                         ("choose", "done", "explored")]
    hall = run.scene.hm.room(HALLWAY)
    assert hall.looks == 2 and len(hall.given_up) == 1                # the opening's look counted no frontier look
    log = [text for _t, text in run.scene.hm.log]
    assert any("looking through it" in t for t in log)


def test_an_opening_whose_viewpoint_cannot_be_reached_gives_up_no_frontier(runs):
    run = runs["explore_an_opening_held_on_the_way"]
    assert run.status is SkillStatus.SUCCESS
    go_and_fail = [("choose", "done", "go"), ("go", "next_tick", "choose")]
    assert run.trail == [("look", "done", "choose"), *go_and_fail, *go_and_fail, ("choose", "done", "explored")]
    hall = run.scene.hm.room(HALLWAY)
    assert hall.looks == 1 and len(hall.given_up) == 1                # the frontier's own drive, not the opening's


def test_parking_approaches_faces_away_reverses_to_the_touch_then_leaves_the_wall(runs):
    run = runs["park_from_the_hallway"]
    assert run.status is SkillStatus.SUCCESS and run.skill.touched
    assert run.trail == [("approach", "done", "align"), ("align", "done", "reverse"), ("reverse", "next_tick", "leave"),
                         ("leave", "check", "off_wall")]
    touch = run.skill.leave_from
    assert touch[0] == pytest.approx(run.scene.wall_x) and run.scene.pose[0] - touch[0] >= \
        run.scene.cfg.hospital.parking_leave_m
    assert run.scene.hm.parking.wall_distance_m == pytest.approx(0.5, abs=0.06)


def test_parking_with_no_wall_mapped_behind_the_start_fails_at_once(runs):
    run = runs["park_with_nothing_behind"]
    assert run.status is SkillStatus.FAILURE and run.trail == [("approach", "check", "no_wall")]
    assert run.scene.hm.parking.wall_distance_m is None and run.scene.ctx.out.drive.state is DriveState.STOP


def test_parking_with_no_way_to_the_stand_off_point_fails(runs):
    run = runs["park_held_on_the_way"]
    assert run.status is SkillStatus.FAILURE and run.trail == [("approach", "next_tick", "unreachable")]


def test_parking_that_reverses_past_the_mapped_wall_without_a_touch_fails(runs):
    run = runs["park_where_the_wall_is_not"]
    assert run.status is SkillStatus.FAILURE and not run.skill.touched
    assert run.trail[-1] == ("reverse", "next_tick", "missed")


def test_parking_held_against_the_wall_gives_up_leaving_it_and_has_parked(runs):
    run = runs["park_blocked_ahead"]
    assert run.status is SkillStatus.SUCCESS and run.skill.touched
    assert run.trail[-2:] == [("reverse", "next_tick", "leave"), ("leave", "check", "blocked_ahead")]
    assert "blocked ahead" in run.skill.why


SEARCH_A_ROOM = [("route", "done", "middle"), ("middle", "done", "look")]


def test_the_search_goes_to_the_object_seen_stands_still_by_it_and_says_so(runs):
    run = runs["search_finds_the_object"]
    assert run.status is SkillStatus.SUCCESS and run.scene.said == [FOUND_PHRASE]
    assert run.trail == [*SEARCH_A_ROOM, ("look", "check", "to_object_room"), ("to_object_room", "done", "approach"),
                         ("approach", "done", "still"), ("still", "done", "said")]
    assert np.hypot(*(run.scene.wm.pose[:2] - (3.5, -2.85))) <= run.scene.cfg.search.stand_off_m + 0.15


def test_the_robot_stands_by_the_objects_surface_as_it_is_seen_nearer_not_as_first_seen():
    """The object is first seen with its near side at (3.5, -2.0), 0.85 m off where it truly is (3.5, -2.85): the
    approach starts for the first point; as the robot nears it the track's near point moves to the truth, and the
    robot ends by the true surface."""
    sc = Scene(room_known=True, cfg=one_round())
    first = object_at((3.5, -3.0), when=lambda scene: scene.skill.phase == "look")

    approaching = [0]

    def seen_better(scene: Scene) -> None:
        first(scene)
        tracks = scene.hm.objects.tracks
        if tracks and not hasattr(scene, "poor"):
            tracks[0].near = np.array([3.5, -2.0])                 # a poor first view
            scene.poor = True
        if tracks and scene.skill.phase == "approach":
            approaching[0] += 1
            if approaching[0] == 5:                                # seen better on the way
                tracks[0].near = np.array([3.5, -2.85])
                scene.moved = True
    run = sc.run(Search([1, HALLWAY], note=sc.note), each_tick=seen_better)
    assert run.status is SkillStatus.SUCCESS and getattr(run.scene, "moved", False)
    assert np.hypot(*(run.scene.wm.pose[:2] - (3.5, -2.85))) <= run.scene.cfg.search.stand_off_m + 0.15


def test_a_search_without_the_object_visits_every_room_then_ends(runs):
    run = runs["search_without_the_object"]
    assert run.status is SkillStatus.FAILURE and run.skill.phase == "not_found"
    assert run.trail == [*SEARCH_A_ROOM, ("look", "next_tick", "route"), *SEARCH_A_ROOM,
                         ("look", "next_tick", "not_found")]
    assert run.scene.hm.current_room == 1


def test_a_room_the_search_cannot_get_into_is_tried_again_after_a_look_round_then_skipped(runs):
    run = runs["search_skips_a_room_it_cannot_get_into"]
    assert run.status is SkillStatus.FAILURE
    assert run.trail == [("route", "next_tick", "recover"), ("recover", "next_tick", "route"),
                         ("route", "next_tick", "route"), *SEARCH_A_ROOM, ("look", "next_tick", "not_found")]
    log = [text for _t, text in run.scene.hm.log]
    assert [t for t in log if t.startswith("cannot get into room 1")] == [
        "cannot get into room 1 (to room 1, door 0: to the door: no path to (2.50, -0.25)): looking round, then again",
        "cannot get into room 1 (to room 1, door 0: to the door: no path to (2.50, -0.25)): skipping it"]


def test_a_search_whose_last_room_cannot_be_got_into_ends(runs):
    run = runs["search_with_its_last_room_blocked"]
    assert run.status is SkillStatus.FAILURE and run.skill.phase == "not_found"
    assert run.trail == [("route", "next_tick", "recover"), ("recover", "next_tick", "route"),
                         ("route", "next_tick", "not_found")]


def test_a_search_with_no_rooms_has_nothing_to_search(runs):
    run = runs["search_with_no_rooms"]
    assert run.status is SkillStatus.FAILURE and run.trail == [("route", "check", "nothing_to_search")]
    assert run.skill.why == "no room to search"


def test_an_object_whose_room_cannot_be_reached_is_forgotten_and_the_search_goes_on(runs):
    run = runs["search_cannot_reach_the_objects_room"]
    assert run.trail[:2] == [("route", "check", "to_object_room"), ("to_object_room", "next_tick", "route")]
    assert run.trail[2:] == [*SEARCH_A_ROOM, ("look", "next_tick", "not_found")]
    assert run.scene.hm.objects.tracks == []


def test_an_object_that_cannot_be_reached_is_forgotten_and_the_search_looks_round_again(runs):
    run = runs["search_cannot_reach_the_object"]
    assert run.trail[:3] == [("route", "check", "to_object_room"), ("to_object_room", "done", "approach"),
                             ("approach", "next_tick", "look")]
    assert run.trail[3:] == [("look", "next_tick", "not_found")] and run.scene.hm.objects.tracks == []


# --------------------------------------------------------------------- every transition is needed

def without(declaration: Declaration, k: int) -> Declaration:
    """The declaration with its ``k``-th transition dropped."""
    return replace(declaration, transitions=[t for i, t in enumerate(declaration.transitions) if i != k])


def edges(t: dict) -> set[tuple[str, str, str]]:
    sources = [t["source"]] if isinstance(t["source"], str) else t["source"]
    return {(s, t["trigger"], t["dest"]) for s in sources}


@pytest.mark.parametrize("name", sorted(SKILLS))
def test_every_declared_transition_is_taken_in_some_scenario(runs, name):
    _cls, declaration = SKILLS[name]
    taken = {e for s in SCENARIOS[name] for e in runs[s.__name__].trail}
    missing = [t for t in declaration.transitions if not edges(t) & taken]
    assert not missing, f"{name}: no scenario takes {missing}"


def goes_otherwise(scenario: Callable[..., Run], mutant: type[PhasedSkill], reference: Run) -> bool:
    """Does ``scenario`` with the skill ``mutant`` go otherwise than ``reference`` (another trail or end, or it
    breaks on the way)?"""
    try:
        run = scenario(mutant, against=reference)
    except Exception:  # noqa: BLE001 -- any error: a phase working on what its missing transition prepares
        return True
    return (run.status, run.trail) != (reference.status, reference.trail)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SKILLS))
def test_dropping_any_declared_transition_changes_how_some_scenario_goes(runs, name):
    """Mutants: the skill with one transition left out of its declaration. Only the scenarios that take one of
    its edges can notice (a transition that never fires changes nothing), and one of them must."""
    cls, declaration = SKILLS[name]
    unnoticed = []
    for k, t in enumerate(declaration.transitions):
        mutant = type(f"{cls.__name__}Without{k}", (cls,), {"MACHINE": without(declaration, k)})
        scenarios = [s for s in SCENARIOS[name] if edges(t) & set(runs[s.__name__].trail)]
        if not any(goes_otherwise(s, mutant, runs[s.__name__]) for s in scenarios):
            unnoticed.append(t)
    assert not unnoticed, f"{name}: leaving these out changes no scenario: {unnoticed}"


# --------------------------------------------------------------------- the pictures

@pytest.fixture(scope="module")
def drawn(tmp_path_factory):
    from pico_cli import diagrams

    out = tmp_path_factory.mktemp("skill-diagrams")
    diagrams.write_diagrams(out, render=False)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SKILLS))
def test_pico_diagrams_draws_each_skill_machine_from_its_declaration(drawn, name):
    _cls, declaration = SKILLS[name]
    mmd = (drawn / f"skill-{name}.mmd").read_text()
    dot = (drawn / f"skill-{name}.dot").read_text()
    body = mmd.split("stateDiagram-v2", 1)[1]
    assert [line.strip() for line in body.splitlines()[1:len(declaration.states) + 1]] == declaration.states
    assert f"[*] --> {declaration.initial}" in mmd
    for t in declaration.transitions:
        conds = [*([t["conditions"]] if isinstance(t.get("conditions"), str) else t.get("conditions", [])),
                 *(f"!{u}" for u in ([t["unless"]] if isinstance(t.get("unless"), str) else t.get("unless", [])))]
        for src, trigger, dest in edges(t):
            assert f"{src} --> {dest} : {trigger} [{' & '.join(conds)}]" in mmd
    for final, outcome in declaration.outcomes.items():
        assert f"{final} --> [*] : {outcome}" in mmd
        assert re.search(rf"\b{final}\s+\[fillcolor={'palegreen' if outcome == 'success' else 'lightpink'},"
                         rf"[^]]*peripheries=2", dot), f"{final} is not drawn as a final state"
    assert f"skill-{name}.dot" in (drawn / "README.md").read_text()


def test_once_the_map_is_final_a_door_never_passed_cuts_no_way():
    """A gap between a cabinet and the hallway's wall taken for a door in the last second of parking, across the
    hallway: the monitoring that would have found it no door has stopped with the map saved. Before, the search
    found no path past it to every room beyond (furnished seed 49); a door never passed leads to no room of the
    final map, and no longer bars the way."""
    from pico_bt.tasks.hospital.mapfile.save import map_dict, reference_of, saved_map_from_dict
    from pico_bt.tasks.hospital.skills.goto import GoTo

    scene = Scene()
    scene.hm.add_door(np.array([1.0, 0.65]), np.array([1.0, -0.65]), np.array([1.0, 0.0]), HALLWAY, None)
    far = np.array([3.8, 0.0])
    assert GoTo(far).step(scene.ctx) is SkillStatus.FAILURE              # while mapping: a door, a barrier
    hm, cfg = scene.hm, scene.cfg
    hm.reference = reference_of(saved_map_from_dict(map_dict(hm, scene.wm, cfg)), cfg.mapping.cell_m)
    assert hm.map_final
    assert GoTo(far).step(scene.ctx) is SkillStatus.RUNNING             # the map final: a way past it
    scene.door.room_to = 1                                              # a door passed still bars the way
    assert len(hm.barriers(0.0, passed_only=True)) == 1
