"""The hospital planning machine: the 2018 design's planning states, declared as data.

States (the seed's, by name):

* ``Initialize``: the start pose is kept as the parking pose (the parking
  wall is behind it), room 0, the hallway, is created, and the robot looks
  all round once (so the wall behind it is mapped before anything else);
  then ``Explore_Hallway``.
* ``Explore_Hallway``: the room scan of the hallway (look around, then visit
  what is left unseen, :class:`pico_bt.tasks.hospital.skills.explore.Explore`). A door of
  the hallway the robot has not been through (``door_in`` unset) sends it to
  ``Go_To_Room`` as soon as it is confirmed, as the seed did; a hallway with
  no frontier left and no such door goes to ``Check_Explored``.
* ``Go_To_Room``: pass one door (:class:`pico_bt.tasks.hospital.skills.door.PassDoor`):
  entry point, face the door, cross on its axis to the exit point. The door
  is chosen on entry: the nearest unexplored door of this room, or, when the
  room is done, the door it was entered by, backwards. Through the door, a
  new room is created on the far side (``door_in``), or the room beyond is
  known (``door_out`` on the way back); then ``Explore_Room``, or
  ``Explore_Hallway`` when back in the hallway.
* ``Explore_Room``: the room scan of a room; a door off it not yet passed
  (a room that opens only off this room) goes to ``Go_To_Room``, and so does
  a room with nothing left to see, through its own door back out. A room
  whose door turns out no door while the robot is in it is merged into the
  room before; when that is the hallway, ``Explore_Hallway`` goes on.
* The hallway's exploration may run on into a room through an opening
  not yet a door (one with a post at one side only, undecided); when the
  monitoring finds it a door with the robot beyond it, the robot is in
  that room: ``Explore_Hallway`` (or ``Check_Explored``) goes to
  ``Explore_Room``.
* ``Check_Explored``: in the hallway, everything explored (every door passed,
  every room explored, nested rooms included) goes to ``Parking``; a door of
  the hallway still to pass goes to ``Go_To_Room``; a door no way to was
  found a moment ago is waited for (the map grows); otherwise what is left
  cannot be reached from here (doors given up, frontiers no viewpoint sees):
  the log says what, and the robot parks.
* ``Parking``: back to the hallway through the door tree
  (:class:`pico_bt.tasks.hospital.skills.route.Route`), to the start, then reverse into the
  parking wall (:class:`pico_bt.tasks.hospital.skills.park.Park`); the touch, "I am
  parked!", the map saved; off the wall straight ahead, then ``Object_Detection``. A try that fails
  starts again from where the robot is; ``parking_attempts`` failures end in
  ``Finished`` (the log says why). A door of the room it is in that turns
  out, on the way back or on the way to the start before reversing, to be
  still to pass (one first seen through another room's door belongs here
  after all; a door at a corner of the hallway that the map decided only
  after the hallway's last look) sends it to ``Go_To_Room`` first.
* ``Object_Detection``: the object search on the saved map
  (:class:`pico_bt.tasks.hospital.search.skill.Search`): the rooms in the order the hint
  and the driving distance give (:func:`pico_bt.tasks.hospital.search.order.search_order`, each pick
  logged with its rule), a look all round in each, the object as what the
  scan sees that the map does not explain; drive to it, stand still, "I
  found the object!". A second program (started with a saved map as its
  only memory) comes here straight from ``Initialize``.
* ``Finished``: stand still (the object found, or every room searched
  ``rounds`` times without it: the search always ends).

The seed's ``Invert_coordinates`` (flipping a room's nodes when a door is
passed the other way) is not needed: rooms, nodes and doors all live in one
frame, the start frame, corrected by the EKF, so a door looks the same from
either side.

A safety net: when exploring has used ``explore_budget_s``, the machine
parks with the map it has (a partial map beats none).

Every condition is a named method of :class:`HospitalPlanning` reading the
world models; each state's ``plan_<State>`` runs a skill that writes the
drive request. Positions in the start frame [m].
"""
from __future__ import annotations

import numpy as np
from transitions import Machine

from pico_bt.common.frames import norm
from pico_bt.common.machines import make_machine
from pico_bt.config import ControllerConfig
from pico_bt.control.request import MAP_FINAL, DriveRequest, DriveState, PlanOutput
from pico_bt.navigation.planner import PathPlanner
from pico_bt.tasks.hospital.model import HALLWAY, Door, HospitalModel
from pico_bt.tasks.hospital.monitoring.rooms import room_region
from pico_bt.tasks.hospital.search.objects import ObjectTracker
from pico_bt.tasks.hospital.search.order import parse_hint, search_order
from pico_bt.tasks.hospital.search.skill import Search
from pico_bt.tasks.hospital.skills import SkillContext, SkillStatus
from pico_bt.tasks.hospital.skills.basic import LookAround
from pico_bt.tasks.hospital.skills.door import PassDoor
from pico_bt.tasks.hospital.skills.explore import Explore
from pico_bt.tasks.hospital.skills.park import Park
from pico_bt.tasks.hospital.skills.route import Route
from pico_bt.worldmodel.core import WorldModel

STATES: list[str] = ["Initialize", "Explore_Hallway", "Go_To_Room", "Explore_Room", "Check_Explored", "Parking",
                     "Object_Detection", "Finished"]
INITIAL = "Initialize"
TRIGGER = "step"

# Per source state the first transition whose conditions hold fires (declaration order).
TRANSITIONS: list[dict] = [
    {"trigger": TRIGGER, "source": "Initialize", "dest": "Object_Detection", "conditions": ["map_given"]},
    {"trigger": TRIGGER, "source": "Initialize", "dest": "Explore_Hallway", "conditions": ["initialized"]},
    {"trigger": TRIGGER, "source": "Explore_Hallway", "dest": "Explore_Room", "conditions": ["in_a_room"],
     "before": "note_in_a_room"},
    {"trigger": TRIGGER, "source": "Explore_Hallway", "dest": "Parking", "conditions": ["exploring_too_long"]},
    {"trigger": TRIGGER, "source": "Explore_Hallway", "dest": "Go_To_Room", "conditions": ["door_to_explore"]},
    {"trigger": TRIGGER, "source": "Explore_Hallway", "dest": "Check_Explored", "conditions": ["room_done"]},
    {"trigger": TRIGGER, "source": "Go_To_Room", "dest": "Explore_Room", "conditions": ["door_passed", "in_a_room"]},
    {"trigger": TRIGGER, "source": "Go_To_Room", "dest": "Explore_Hallway", "conditions": ["door_passed"]},
    {"trigger": TRIGGER, "source": "Go_To_Room", "dest": "Explore_Room", "conditions": ["door_failed", "in_a_room"]},
    {"trigger": TRIGGER, "source": "Go_To_Room", "dest": "Explore_Hallway", "conditions": ["door_failed"]},
    {"trigger": TRIGGER, "source": "Explore_Room", "dest": "Parking", "conditions": ["exploring_too_long"]},
    {"trigger": TRIGGER, "source": "Explore_Room", "dest": "Explore_Hallway", "unless": ["in_a_room"],
     "before": "note_room_is_hallway"},
    {"trigger": TRIGGER, "source": "Explore_Room", "dest": "Go_To_Room", "conditions": ["door_to_explore"]},
    {"trigger": TRIGGER, "source": "Explore_Room", "dest": "Go_To_Room", "conditions": ["room_done"],
     "unless": ["door_pending"]},
    {"trigger": TRIGGER, "source": "Check_Explored", "dest": "Explore_Room", "conditions": ["in_a_room"],
     "before": "note_in_a_room"},
    {"trigger": TRIGGER, "source": "Check_Explored", "dest": "Parking", "conditions": ["hospital_explored"]},
    {"trigger": TRIGGER, "source": "Check_Explored", "dest": "Go_To_Room", "conditions": ["door_to_explore"]},
    {"trigger": TRIGGER, "source": "Check_Explored", "dest": "Parking", "unless": ["door_pending"],
     "after": "note_left_unexplored"},
    {"trigger": TRIGGER, "source": "Parking", "dest": "Object_Detection", "conditions": ["parked"]},
    {"trigger": TRIGGER, "source": "Parking", "dest": "Finished", "conditions": ["parking_failed"]},
    {"trigger": TRIGGER, "source": "Parking", "dest": "Go_To_Room", "conditions": ["door_found_on_the_way_back"],
     "before": "note_door_found"},
    {"trigger": TRIGGER, "source": "Object_Detection", "dest": "Finished", "conditions": ["object_found"]},
    {"trigger": TRIGGER, "source": "Object_Detection", "dest": "Finished", "conditions": ["search_ended"],
     "after": "note_not_found"},
]

#: what the robot says when it has parked (the 2018 rules' phrase)
PARKED_PHRASE = "I am parked!"


class HospitalPlanning:
    """The machine's model: conditions and per-state plans over the world models.

    It writes the planning's output ``out`` (the drive request, the state, what to say) and announces
    :data:`~pico_bt.control.request.MAP_FINAL` there once the map is final (the robot has parked, or has given
    up parking): its task saves the map after the tick's decision. ``hint``: what the search is told (the
    command line's, else the configuration's ``search.hint``).
    """

    state: str

    def __init__(self, wm: WorldModel, hm: HospitalModel, planner: PathPlanner, cfg: ControllerConfig,
                 hint: str | dict | None = None, out: PlanOutput | None = None) -> None:
        self.wm, self.hm, self.cfg = wm, hm, cfg
        self.hint = cfg.search.hint if hint is None else hint
        self.out = out if out is not None else PlanOutput()     # the drive request, state, speech and events
        self.ctx = SkillContext(wm, hm, planner, cfg, self.out)
        self.skill = None                       # the skill the current state runs
        self.skill_status = SkillStatus.RUNNING
        self.door_id: int | None = None         # Go_To_Room: the door being passed
        self.door_forward = True
        self.parking_failures = 0
        self.explore_since_s: float | None = None
        self.door_attempts: dict[int, int] = {}     # failures at the door itself (facing or crossing it)
        self.no_path: dict[int, int] = {}           # failures to find a way to it
        self.retry_after: dict[int, float] = {}     # not before this time again [s]

    # ----------------------------------------------------------------- conditions
    def initialized(self) -> bool:
        """The hallway exists, the parking pose is kept and the first look all round is done."""
        return len(self.hm.rooms) > 0 and self.skill_status is SkillStatus.SUCCESS

    def exploring_too_long(self) -> bool:
        """Exploring has used ``explore_budget_s``: park with the map there is."""
        return self.explore_since_s is not None and \
            self.wm.now_s - self.explore_since_s >= self.cfg.hospital.explore_budget_s

    def door_to_explore(self) -> bool:
        """The current room has a door leading on that the robot has not been through, nor given up on."""
        return self._next_door() is not None

    def door_pending(self) -> bool:
        """A door of this room to go through, or its own door out, waits to be tried again (no way to it was
        found a moment ago)."""
        room = self.hm.room(self.hm.current_room)
        if room.parent_door is not None and self._waiting(self.hm.door(room.parent_door)):
            return True
        return any(not self._given_up(d) and self._waiting(d) and d.entry_here
                   for d in self.hm.unexplored_doors(self.hm.current_room))

    def room_done(self) -> bool:
        """The room scan of the current room has ended: no frontier left (explored), or nothing left to try."""
        return self.skill_status is not SkillStatus.RUNNING

    def door_passed(self) -> bool:
        """Go_To_Room's door is passed."""
        return self.skill_status is SkillStatus.SUCCESS

    def door_failed(self) -> bool:
        """Go_To_Room could not pass its door (no path to it, or it took too long)."""
        return self.skill_status is SkillStatus.FAILURE

    def in_a_room(self) -> bool:
        """The robot is in a room, not the hallway."""
        return self.hm.current_room != HALLWAY

    def hospital_explored(self) -> bool:
        """Every door has been through (or given up) and every room is explored."""
        hm = self.hm
        doors_done = all(d.door_in or self._given_up(d) for d in hm.doors)
        return doors_done and all(r.explored for r in hm.rooms)

    def map_given(self) -> bool:
        """A second program: the saved map of a run that parked is all it knows; the search is what is left."""
        return self.hm.parking.parked

    def parked(self) -> bool:
        return self.hm.parking.parked

    def door_found_on_the_way_back(self) -> bool:
        """Still on the way back, or on the way to the start before facing away to reverse, within the exploring
        budget, a door of the room the robot is in turns out to be still to pass: one seen through another
        room's door is moved to its room only once the robot is back where its entry point lies, and a door at
        a corner of the hallway may be decided from the last look's scans a moment after it."""
        on_the_way = isinstance(self.skill, Route) or (isinstance(self.skill, Park) and self.skill.phase == "approach")
        return on_the_way and self.skill_status is SkillStatus.RUNNING and not self.exploring_too_long() and \
            self.door_to_explore()

    def parking_failed(self) -> bool:
        """Parking failed ``parking_attempts`` times (no way back to the hallway, or no touch)."""
        return self.state == "Parking" and self.skill_status is SkillStatus.FAILURE

    def object_found(self) -> bool:
        return self.hm.object_found

    def search_ended(self) -> bool:
        """The search has visited every room its rounds allow without finding the object."""
        return self.skill_status is SkillStatus.FAILURE

    # ----------------------------------------------------------------- helpers
    def _given_up(self, d: Door) -> bool:
        """Failed ``door_attempts`` times at the door itself, or ``door_no_path_attempts`` times to find a way to
        it."""
        hc = self.cfg.hospital
        return self.door_attempts.get(d.ident, 0) >= hc.door_attempts or \
            self.no_path.get(d.ident, 0) >= hc.door_no_path_attempts

    def _waiting(self, d: Door) -> bool:
        """No way to the door was found a moment ago: wait ``door_retry_s`` (the map grows) before trying again."""
        return self.wm.now_s < self.retry_after.get(d.ident, -np.inf)

    def _next_door(self) -> Door | None:
        """The nearest door of the current room not yet passed inwards and not given up, whose entry point the
        monitoring finds in this room (a door seen through another opening waits for the robot to be there)."""
        doors = [d for d in self.hm.unexplored_doors(self.hm.current_room)
                 if not self._given_up(d) and not self._waiting(d) and d.entry_here]
        if not doors:
            return None
        here = self.wm.pose[:2]
        return min(doors, key=lambda d: float(norm(d.midpoint - here)))

    def note(self, text: str) -> None:
        """Keep a line of the planning log (:meth:`~pico_bt.tasks.hospital.model.HospitalModel.note`)."""
        self.hm.note(self.wm.now_s, text)

    @property
    def log(self) -> list[tuple[float, str]]:
        """The planning log: (time [s], what was decided and why), of the planning, its skills and the monitoring."""
        return self.hm.log

    def _run(self) -> None:
        """Step the current skill; STOP when there is none."""
        if self.skill is None:
            self.ctx.out.drive = DriveRequest(DriveState.STOP)
            return
        if self.skill_status is SkillStatus.RUNNING:
            self.skill_status = self.skill.step(self.ctx)
        else:
            self.ctx.out.drive = DriveRequest(DriveState.STOP)
        self.hm.skill = f"{self.skill.name}: {self.skill.why}"

    def _start(self, skill) -> None:
        self.skill, self.skill_status = skill, SkillStatus.RUNNING

    # ----------------------------------------------------------------- state entry
    def on_enter_Initialize(self) -> None:
        hm = self.hm
        if hm.parking.parked:                  # a second program: the map says where to park
            self.note("started with a saved map: searching for the object")
            self._start(None)
            return
        hm.parking.pose = self.wm.pose.copy()
        if not hm.rooms:
            hm.add_room(self.wm.pose[:2], None)
        self._start(LookAround(self.cfg.hospital.look_turn_rad, self.cfg.hospital.look_rate_rad_s))
        self.note("start pose kept as the parking pose; room 0 is the hallway; looking all round")

    def on_exit_Initialize(self) -> None:
        self.hm.room(HALLWAY).looked = True

    def on_enter_Explore_Hallway(self) -> None:
        if self.explore_since_s is None:
            self.explore_since_s = self.wm.now_s
        self.hm.task = "explore"
        self._start(Explore())

    def on_enter_Explore_Room(self) -> None:
        self._start(Explore())

    def on_enter_Go_To_Room(self) -> None:
        d = self._next_door()
        if d is not None:
            self.door_id, self.door_forward = d.ident, True
            self.note(f"to the unexplored door {d.ident} of {self.hm.room(self.hm.current_room).name}")
        else:
            room = self.hm.room(self.hm.current_room)
            self.door_id, self.door_forward = room.parent_door, False
            self.note(f"{room.name} done: back out through door {room.parent_door}")
        self._start(PassDoor(self.door_id, self.door_forward))

    def on_enter_Check_Explored(self) -> None:
        self._start(None)

    def on_enter_Parking(self) -> None:
        self.hm.task = "park"
        self.note(f"parking: {len(self.hm.route(self.hm.current_room, HALLWAY))} door(s) back to the hallway")
        self._start(Route(HALLWAY))

    def on_enter_Object_Detection(self) -> None:
        hm = self.hm
        hm.task = "search"
        search = self.cfg.search
        if hm.objects is None:
            hm.objects = ObjectTracker(search.associate_m, search.confirm_hits, search.drop_misses, search.view_range_m)
        try:
            kind, name = parse_hint(self.hint)
            order = search_order(hm, self.hint, hm.current_room, search.search_hallway_end)
        except ValueError as exc:
            self.note(f"{exc}: searching without a hint")
            kind, name, order = "none", None, search_order(hm, None, hm.current_room, search.search_hallway_end)
        if kind == "room" and not any(hm.room(r).name == name for r, _ in order[:1]):
            self.note(f"the hint names room {name!r}, which the map does not have")
        for room, rule in order:
            self.note(f"search {hm.room(room).name}: {rule}")
        self._start(Search([r for r, _ in order], self.note))

    def plan_Object_Detection(self) -> None:
        self._run()
        if self.skill_status is SkillStatus.SUCCESS:
            self.hm.object_found = True

    def note_not_found(self) -> None:
        self.note(f"object not found after {self.cfg.search.rounds} round(s) of every room: search ended")

    def on_enter_Finished(self) -> None:
        self.hm.task = "done"
        self._start(None)

    def note_in_a_room(self) -> None:
        self.note(f"in {self.hm.room(self.hm.current_room).name}: a door of the hallway was found behind the robot")

    def note_room_is_hallway(self) -> None:
        self.note("the room being explored is the hallway (its door was no door): exploring the hallway")

    def note_door_found(self) -> None:
        self.hm.task = "explore"
        self.note("parking put off: a door of this room is still to pass")

    def note_left_unexplored(self) -> None:
        """Check_Explored parks although not everything is explored: say what is left."""
        hm = self.hm
        rooms = [r.name for r in hm.rooms if not r.explored]
        doors = [d.ident for d in hm.doors if not d.door_in]
        self.note(f"parking with unexplored rooms {rooms} and doors {doors} left (nothing reachable to try)")

    def plan_Go_To_Room(self) -> None:
        """Pass the door; the moment it is passed (or fails), book it: flags, the new room, the current room."""
        before = self.skill_status
        self._run()
        if before is not SkillStatus.RUNNING:
            return
        if self.skill_status is SkillStatus.SUCCESS:
            self._passed(self.door_id, self.door_forward)
        elif self.skill_status is SkillStatus.FAILURE:
            d = self.door_id
            if self.skill.phase == "unreachable":    # no way to it from here, yet: try again later
                self.no_path[d] = self.no_path.get(d, 0) + 1
                self.retry_after[d] = self.wm.now_s + self.cfg.hospital.door_retry_s
            else:
                self.door_attempts[d] = self.door_attempts.get(d, 0) + 1
            self.note(f"door {d} failed: {self.skill.why}")

    def _passed(self, door_id: int, forward: bool) -> None:
        """Go_To_Room passed its door: the room beyond is created the first time (the seed's Go_To_Room does
        this), then the door's flag and the current room (:meth:`~pico_bt.tasks.hospital.model.HospitalModel.pass_door`)."""
        hm = self.hm
        d = hm.door(door_id)
        if forward and d.room_to is None:
            exit_m = getattr(self.skill, "exit_m", None) or self.cfg.hospital.exit_offset_m
            seed = d.exit(exit_m)
            known = self._room_holding(seed, d)
            if known is not None:          # no loops: a door into a room reached another way is no door
                before = hm.room(d.room_from).name
                why = f"it leads into {hm.room(known).name}, which is reached another way (no loops)"
                hm.drop_door(d.ident, why)
                hm.current_room = known
                self.note(f"door {d.ident} of {before} is no door: {why}; the robot is in {hm.room(known).name}")
                return
            room = hm.add_room(seed, d.ident)
            d.room_to = room.ident
            self.note(f"through door {d.ident}: new room {room.name} ({room.depth} door(s) from the hallway)")
        here = hm.pass_door(door_id, forward)
        if not forward:
            self.note(f"back through door {d.ident} into {hm.room(here).name}")

    def _room_holding(self, xy: np.ndarray, through: Door) -> int | None:
        """The known room (not ``through``'s own) whose region, bounded by the doors (``through`` too) and the
        merged walls, holds ``xy`` [m]; None if none does."""
        hm, hc = self.hm, self.cfg.hospital
        barriers = np.vstack([hm.barriers(hc.door_barrier_extend_m), hm.walls.walls()])
        for r in hm.live_rooms():
            if r.ident == through.room_from:
                continue
            region = room_region(hm.grid, r.seed, barriers)
            if region is not None and region.contains(hm.grid, xy[None])[0]:
                return r.ident
        return None

    # ----------------------------------------------------------------- per-tick plans
    def plan(self) -> None:
        """Fire the first transition whose conditions hold, then run this state's skill."""
        self.step()
        getattr(self, f"plan_{self.state}", self._run)()
        self.out.state = self.state

    def plan_Parking(self) -> None:
        """Back to the hallway through the door tree, then the parking manoeuvre; a failed try starts again from
        where the robot is, up to ``parking_attempts`` times."""
        hm = self.hm
        if hm.parking.parked or self.skill_status is not SkillStatus.RUNNING:
            self.ctx.out.drive = DriveRequest(DriveState.STOP)
            return
        status = self.skill.step(self.ctx)
        hm.skill = f"{self.skill.name}: {self.skill.why}"
        if isinstance(self.skill, Park) and self.skill.touched and hm.parking.parked_pose is None:
            hm.parking.parked_pose = self.wm.pose.copy()     # said against the wall; Park then leaves it
            self.ctx.out.say.append(PARKED_PHRASE)
            self.note("parked against the wall behind the start")
            self.out.events.append(MAP_FINAL)
        if status is SkillStatus.RUNNING:
            return
        if isinstance(self.skill, Route) and status is SkillStatus.SUCCESS:
            self._start(Park())
            return
        if status is SkillStatus.SUCCESS:
            hm.parking.parked = True
            self.note(f"parking done: {self.skill.why}")
            return
        self.parking_failures += 1
        if self.parking_failures >= self.cfg.hospital.parking_attempts:
            self.note(f"parking failed {self.parking_failures} times ({self.skill.why}): giving up; the map is saved")
            self.skill_status = SkillStatus.FAILURE
            self.out.events.append(MAP_FINAL)
            return
        self.note(f"parking failed ({self.skill.why}): trying again")
        self._start(Route(HALLWAY))


def build_machine(model: HospitalPlanning, graph: bool = False) -> Machine:
    """The hospital planning machine on ``model``; ``graph=True``: a GraphMachine from the same data."""
    return make_machine(model, STATES, TRANSITIONS, INITIAL, "hospital planning", graph)
