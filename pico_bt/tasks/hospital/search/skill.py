"""Find the object: visit rooms in the order given, look all round in each, and go to the object once seen.

For each room of the order: the route there (:class:`pico_bt.tasks.hospital.skills.route.Route`),
then to the room's middle (the centroid of its saved outline, or the
reachable point nearest to it; for the hallway, its far end
``hallway_end``) and a look all round. The object monitor
(:mod:`pico_bt.tasks.hospital.search.objects`) watches every scan all the while, on the
way too (it may see the object through a door); as soon as it confirms an
object, the robot takes the route to the object's room (the saved outline
that holds it), then drives to the stand-off point ``p + stand_off u`` (``p`` the object's surface point nearest to the
robot, ``u`` the unit vector from it towards the robot), stops, stands still
for ``still_s`` and says "I found the object!". A room whose route fails is
skipped (after one look round and a second try); after ``rounds`` rounds
without the object the search ends (FAILURE): it never loops for ever.

The phases are a declared machine (:data:`SEARCH`, drawn in
``diagrams/skill-search.*``; how a tick runs through it:
:mod:`pico_bt.tasks.hospital.skills.phased`). The rooms: ``route`` (to the
room of the order the search is on), ``recover`` (the look round after a
first failed route), ``middle``, ``look``. The object: ``to_object_room``,
``approach``, ``still``, then ``said`` (success). A confirmed object
pre-empts any of the room phases (checked once per tick, before the phase's
work: the object monitor's best track when the tick began). It ends
``nothing_to_search`` (an empty order) or ``not_found`` (the rounds spent),
both failures.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

from pico_bt.common.frames import norm
from pico_bt.common.machines import Declaration
from pico_bt.control.request import DriveRequest, DriveState
from pico_bt.tasks.hospital.model import HALLWAY
from pico_bt.tasks.hospital.search.objects import ObjectTrack
from pico_bt.tasks.hospital.skills import SkillContext, SkillStatus
from pico_bt.tasks.hospital.skills.basic import LookAround, Wait
from pico_bt.tasks.hospital.skills.goto import GoTo
from pico_bt.tasks.hospital.skills.phased import CHECK, DONE, NEXT_TICK, PhasedSkill
from pico_bt.tasks.hospital.skills.route import Route

FOUND_PHRASE = "I found the object!"

#: the phases of the search of the rooms, which a confirmed object pre-empts
ROOM_PHASES = ["route", "recover", "middle", "look"]

SEARCH = Declaration(
    title="search (skill)",
    states=[*ROOM_PHASES, "to_object_room", "approach", "still", "said", "nothing_to_search", "not_found"],
    initial="route",
    transitions=[
        {"trigger": CHECK, "source": ROOM_PHASES, "dest": "to_object_room", "conditions": ["object_seen"]},
        # recover and middle follow the work of a room of the order: an empty order is found in route or look
        {"trigger": CHECK, "source": ["route", "look"], "dest": "nothing_to_search", "conditions": ["no_rooms"]},
        {"trigger": DONE, "source": "to_object_room", "dest": "approach", "conditions": ["in_object_room"]},
        {"trigger": NEXT_TICK, "source": "to_object_room", "dest": "route", "conditions": ["object_room_unreachable"],
         "before": "give_up_object_room"},
        {"trigger": DONE, "source": "approach", "dest": "still", "conditions": ["at_object"]},
        {"trigger": NEXT_TICK, "source": "approach", "dest": "look", "conditions": ["object_unreachable"],
         "before": "give_up_object"},
        {"trigger": DONE, "source": "still", "dest": "said", "conditions": ["stood_still"]},
        {"trigger": DONE, "source": "route", "dest": "middle", "conditions": ["in_room"]},
        {"trigger": NEXT_TICK, "source": "route", "dest": "recover", "conditions": ["no_way_into_room"],
         "unless": ["tried_twice"], "before": ["count_route_failure", "note_looking_round"]},
        {"trigger": NEXT_TICK, "source": "route", "dest": "route",
         "conditions": ["no_way_into_room", "tried_twice", "rooms_left"],
         "before": ["count_route_failure", "note_skipping", "next_room"]},
        {"trigger": NEXT_TICK, "source": "route", "dest": "not_found",
         "conditions": ["no_way_into_room", "tried_twice"],
         "before": ["count_route_failure", "note_skipping"]},
        {"trigger": NEXT_TICK, "source": "recover", "dest": "route", "conditions": ["looked_round"]},
        {"trigger": DONE, "source": "middle", "dest": "look", "conditions": ["middle_done"]},
        {"trigger": NEXT_TICK, "source": "look", "dest": "route", "conditions": ["looked_round", "rooms_left"],
         "before": ["note_searched", "next_room"]},
        {"trigger": NEXT_TICK, "source": "look", "dest": "not_found", "conditions": ["looked_round"],
         "before": "note_searched"},
    ],
    outcomes={"said": "success", "nothing_to_search": "failure", "not_found": "failure"},
)


def stand_off_point(track: ObjectTrack, here: np.ndarray, stand_off_m: float) -> np.ndarray:
    """``p + stand_off u``: ``stand_off_m`` from the object's nearest seen point towards the robot [m]."""
    u = np.asarray(here, float) - track.near
    n = float(norm(u))
    u = u / n if n > 1e-9 else (track.near - track.xy) / max(float(norm(track.near - track.xy)), 1e-9)
    return track.near + stand_off_m * u


class Search(PhasedSkill):
    """Search the rooms of ``order`` (room idents) for the object (see the module docstring)."""

    name = "search"
    MACHINE = SEARCH

    def __init__(self, order: list[int], note: Callable[[str], None] | None = None) -> None:
        self.order = list(order)
        self.round = 0
        self.index = 0
        self.sub: Route | GoTo | LookAround | Wait | None = None
        self.sub_status = SkillStatus.RUNNING      # how the sub-skill's step went this tick
        self.seen: ObjectTrack | None = None       # the object monitor's best track when this tick began
        self.target: ObjectTrack | None = None
        self.stand_off: np.ndarray | None = None      # where the drive to the object is going [m]
        self.route_failures = 0                 # for the room the search is on
        self.note = note if note is not None else (lambda text: None)
        super().__init__()

    def begin_tick(self, ctx: SkillContext) -> None:
        hm = ctx.hm
        self.seen = hm.objects.best() if hm.objects is not None else None

    def room_name(self, ctx: SkillContext) -> str:
        """The name of the room of the order the search is on."""
        return ctx.hm.room(self.order[self.index]).name

    # ----------------------------------------------------------------- conditions
    def object_seen(self, ctx: SkillContext) -> bool:
        """The object monitor has confirmed an object."""
        return self.seen is not None

    def no_rooms(self, ctx: SkillContext) -> bool:
        """The order is empty: there is no room to search."""
        return not self.order

    def in_object_room(self, ctx: SkillContext) -> bool:
        """The route to the object's room has arrived."""
        return self.sub_status is SkillStatus.SUCCESS

    def object_room_unreachable(self, ctx: SkillContext) -> bool:
        """The route to the object's room failed."""
        return self.sub_status is SkillStatus.FAILURE

    def at_object(self, ctx: SkillContext) -> bool:
        """The drive to the stand-off point by the object has arrived."""
        return self.sub_status is SkillStatus.SUCCESS

    def object_unreachable(self, ctx: SkillContext) -> bool:
        """The drive to the stand-off point by the object failed."""
        return self.sub_status is SkillStatus.FAILURE

    def stood_still(self, ctx: SkillContext) -> bool:
        """The robot has stood still by the object for ``still_s``."""
        return self.sub_status is not SkillStatus.RUNNING

    def in_room(self, ctx: SkillContext) -> bool:
        """The route to the room being searched has arrived."""
        return self.sub_status is SkillStatus.SUCCESS

    def no_way_into_room(self, ctx: SkillContext) -> bool:
        """The route to the room being searched failed."""
        return self.sub_status is SkillStatus.FAILURE

    def tried_twice(self, ctx: SkillContext) -> bool:
        """The route into this room has failed before (once more, after a look round)."""
        return self.route_failures >= 1

    def rooms_left(self, ctx: SkillContext) -> bool:
        """A room of the order is left in this round, or a round is left (``search.rounds``)."""
        return self.index + 1 < len(self.order) or self.round + 1 < ctx.cfg.search.rounds

    def looked_round(self, ctx: SkillContext) -> bool:
        """The look all round has turned its full turn."""
        return self.sub_status is not SkillStatus.RUNNING

    def middle_done(self, ctx: SkillContext) -> bool:
        """The drive to the room's middle has ended (there, or no way further: look from where it stands)."""
        return self.sub_status is not SkillStatus.RUNNING

    # ----------------------------------------------------------------- changes of phase
    def next_room(self, ctx: SkillContext) -> None:
        """Move on to the next room of the order (the first again, in a new round, after the last)."""
        self.index += 1
        if self.index >= len(self.order):
            self.round += 1
            self.index = 0
            self.note(f"search round {self.round + 1}: the object was not seen, every room again")
        self.route_failures = 0

    def count_route_failure(self, ctx: SkillContext) -> None:
        self.route_failures += 1

    def note_looking_round(self, ctx: SkillContext) -> None:
        self.note(f"cannot get into {self.room_name(ctx)} ({self.sub.why}): looking round, then again")

    def note_skipping(self, ctx: SkillContext) -> None:
        self.note(f"cannot get into {self.room_name(ctx)} ({self.sub.why}): skipping it")

    def note_searched(self, ctx: SkillContext) -> None:
        self.note(f"{self.room_name(ctx)} searched: no object")

    def give_up_object_room(self, ctx: SkillContext) -> None:
        """No way to the object's room: forget that object and search on."""
        self.note(f"cannot get to the object's room ({self.sub.why}): searching on")
        self._forget_target(ctx)

    def give_up_object(self, ctx: SkillContext) -> None:
        """No way to the object: forget it and look round again."""
        self.note(f"could not get to the object ({self.sub.why}): looking again")
        self._forget_target(ctx)

    def _forget_target(self, ctx: SkillContext) -> None:
        hm = ctx.hm
        hm.objects.tracks = [t for t in hm.objects.tracks if t is not self.target]

    def on_enter_route(self, ctx: SkillContext) -> None:
        self.sub = None

    def on_enter_recover(self, ctx: SkillContext) -> None:
        self.sub = LookAround(ctx.cfg.hospital.look_turn_rad, ctx.cfg.hospital.look_rate_rad_s)

    def on_enter_middle(self, ctx: SkillContext) -> None:
        """To the room's middle: the hallway's far end, or the centroid of the room's saved outline."""
        hm, room = ctx.hm, self.order[self.index]
        middle = hm.hallway_end if room == HALLWAY and hm.hallway_end is not None else hm.room(room).centre
        self.sub = GoTo(middle, tolerance_m=0.3, nearest_within_m=1.5)

    def on_enter_look(self, ctx: SkillContext) -> None:
        self.sub = LookAround(ctx.cfg.hospital.look_turn_rad, ctx.cfg.hospital.look_rate_rad_s)

    def on_enter_to_object_room(self, ctx: SkillContext) -> None:
        """The object seen becomes the target: the route to its room (the saved outline that holds it)."""
        hm, best = ctx.hm, self.seen
        self.target = best
        room = hm.room_at(best.xy)
        where = "outside every room of the map" if room is None else f"in {hm.room(room).name}"
        self.note(f"object seen at ({best.xy[0]:.2f}, {best.xy[1]:.2f}), {where}: going to it")
        self.sub = Route(room if room is not None else hm.current_room)

    def on_enter_approach(self, ctx: SkillContext) -> None:
        self._drive_to_stand_off(ctx)

    def _drive_to_stand_off(self, ctx: SkillContext) -> None:
        """Drive to the stand-off point of the object's surface as last seen; if the planner cannot reach it (on
        the clearance of something beside the object), to the reachable place nearest to that surface, within
        ``reach_m`` of it."""
        search = ctx.cfg.search
        self.stand_off = stand_off_point(self.target, ctx.wm.pose[:2], search.stand_off_m)
        self.sub = GoTo(self.stand_off, tolerance_m=0.1, nearest_within_m=search.reach_m, nearest_to=self.target.near)

    def on_enter_still(self, ctx: SkillContext) -> None:
        self.sub = Wait(ctx.cfg.search.still_s)

    def on_enter_said(self, ctx: SkillContext) -> None:
        ctx.out.say.append(FOUND_PHRASE)
        self.note("stood still by the object and said so")
        ctx.out.drive = DriveRequest(DriveState.STOP)
        self.why = "found the object"

    def on_enter_nothing_to_search(self, ctx: SkillContext) -> None:
        self.why = "no room to search"

    # ----------------------------------------------------------------- per-tick work
    def plan_to_object_room(self, ctx: SkillContext) -> None:
        self.sub_status = self.sub.step(ctx)
        self.why = f"to the object's room: {self.sub.why}"

    def plan_approach(self, ctx: SkillContext) -> None:
        """Drive to the stand-off point; the object is seen better as the robot nears it, so the point follows
        its latest seen surface, the drive starting again when it moved more than ``stand_off_refresh_m``."""
        fresh = stand_off_point(self.target, ctx.wm.pose[:2], ctx.cfg.search.stand_off_m)
        if norm(fresh - self.stand_off) > ctx.cfg.search.stand_off_refresh_m:
            self._drive_to_stand_off(ctx)
        self.sub_status = self.sub.step(ctx)
        self.why = f"to the object: {self.sub.why}"

    def plan_still(self, ctx: SkillContext) -> None:
        self.sub_status = self.sub.step(ctx)
        self.why = "standing still by the object"

    def plan_route(self, ctx: SkillContext) -> None:
        if self.sub is None:
            self.sub = Route(self.order[self.index])
        self.sub_status = self.sub.step(ctx)
        self.why = f"searching {self.room_name(ctx)}: {self.sub.why}"

    def plan_recover(self, ctx: SkillContext) -> None:
        self.sub_status = self.sub.step(ctx)
        self.why = f"looking round before trying {self.room_name(ctx)} again: {self.sub.why}"

    def plan_middle(self, ctx: SkillContext) -> None:
        self.sub_status = self.sub.step(ctx)
        self.why = f"searching {self.room_name(ctx)}: to its middle: {self.sub.why}"

    def plan_look(self, ctx: SkillContext) -> None:
        self.sub_status = self.sub.step(ctx)
        self.why = f"searching {self.room_name(ctx)}: {self.sub.why}"
