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
"""
from __future__ import annotations

import numpy as np

from pico_bt.common.frames import norm
from pico_bt.control.request import DriveRequest, DriveState
from pico_bt.tasks.hospital.model import HALLWAY
from pico_bt.tasks.hospital.search.objects import ObjectTrack
from pico_bt.tasks.hospital.skills import SkillContext, SkillStatus
from pico_bt.tasks.hospital.skills.basic import LookAround, Wait
from pico_bt.tasks.hospital.skills.goto import GoTo
from pico_bt.tasks.hospital.skills.route import Route

FOUND_PHRASE = "I found the object!"


def stand_off_point(track: ObjectTrack, here: np.ndarray, stand_off_m: float) -> np.ndarray:
    """``p + stand_off u``: ``stand_off_m`` from the object's nearest seen point towards the robot [m]."""
    u = np.asarray(here, float) - track.near
    n = float(norm(u))
    u = u / n if n > 1e-9 else (track.near - track.xy) / max(float(norm(track.near - track.xy)), 1e-9)
    return track.near + stand_off_m * u


class Search:
    """Search the rooms of ``order`` (room idents) for the object (see the module docstring)."""

    name = "search"

    def __init__(self, order: list[int], note=None) -> None:
        self.order = list(order)
        self.round = 0
        self.index = 0
        self.phase = "route"
        self.sub = None
        self.target: ObjectTrack | None = None
        self.route_failures = 0                 # for the room the search is on
        self.note = note if note is not None else (lambda text: None)
        self.why = ""

    def _next_room(self, ctx: SkillContext) -> bool:
        """Move on to the next room of the order (a new round after the last); False when rounds are spent."""
        self.index += 1
        if self.index >= len(self.order):
            self.round += 1
            self.index = 0
            if self.round >= ctx.cfg.search.rounds or not self.order:
                return False
            self.note(f"search round {self.round + 1}: the object was not seen, every room again")
        self.phase, self.sub = "route", None
        self.route_failures = 0
        return True

    def step(self, ctx: SkillContext) -> SkillStatus:
        sc, hm, wm = ctx.cfg.search, ctx.hm, ctx.wm
        best = hm.objects.best() if hm.objects is not None else None
        if best is not None and self.phase not in ("to object room", "approach", "still", "said"):
            self.target = best
            room = hm.room_at(best.xy)
            where = "outside every room of the map" if room is None else f"in {hm.room(room).name}"
            self.note(f"object seen at ({best.xy[0]:.2f}, {best.xy[1]:.2f}), {where}: going to it")
            self.phase, self.sub = "to object room", Route(room if room is not None else hm.current_room)
        if self.phase == "to object room":
            status = self.sub.step(ctx)
            self.why = f"to the object's room: {self.sub.why}"
            if status is SkillStatus.RUNNING:
                return status
            if status is SkillStatus.FAILURE:
                self.note(f"cannot get to the object's room ({self.sub.why}): searching on")
                hm.objects.tracks = [t for t in hm.objects.tracks if t is not self.target]
                self.phase, self.sub = "route", None
                return SkillStatus.RUNNING
            self.phase = "approach"
            self.sub = GoTo(stand_off_point(self.target, wm.pose[:2], sc.stand_off_m), tolerance_m=0.1,
                            nearest_within_m=0.4)
        if self.phase == "approach":
            status = self.sub.step(ctx)
            self.why = f"to the object: {self.sub.why}"
            if status is SkillStatus.RUNNING:
                return status
            if status is SkillStatus.FAILURE:
                self.note(f"could not get to the object ({self.sub.why}): looking again")
                hm.objects.tracks = [t for t in hm.objects.tracks if t is not self.target]
                self.phase, self.sub = "look", None
                return SkillStatus.RUNNING
            self.phase, self.sub = "still", Wait(sc.still_s)
        if self.phase == "still":
            status = self.sub.step(ctx)
            self.why = "standing still by the object"
            if status is SkillStatus.RUNNING:
                return status
            ctx.out.say.append(FOUND_PHRASE)
            self.note("stood still by the object and said so")
            self.phase = "said"
        if self.phase == "said":
            ctx.out.drive = DriveRequest(DriveState.STOP)
            self.why = "found the object"
            return SkillStatus.SUCCESS
        if not self.order:
            self.why = "no room to search"
            return SkillStatus.FAILURE
        room = self.order[self.index]
        if self.phase == "route":
            if self.sub is None:
                self.sub = Route(room)
            status = self.sub.step(ctx)
            self.why = f"searching {hm.room(room).name}: {self.sub.why}"
            if status is SkillStatus.RUNNING:
                return status
            if status is SkillStatus.FAILURE:
                self.route_failures += 1
                if self.route_failures == 1:             # look round once (the view, the map, the pose) and retry
                    self.note(f"cannot get into {hm.room(room).name} ({self.sub.why}): looking round, then again")
                    self.phase = "recover"
                    self.sub = LookAround(ctx.cfg.hospital.look_turn_rad, ctx.cfg.hospital.look_rate_rad_s)
                    return SkillStatus.RUNNING
                self.note(f"cannot get into {hm.room(room).name} ({self.sub.why}): skipping it")
                return SkillStatus.RUNNING if self._next_room(ctx) else SkillStatus.FAILURE
            middle = hm.hallway_end if room == HALLWAY and hm.hallway_end is not None else hm.room(room).centre
            self.phase, self.sub = "middle", GoTo(middle, tolerance_m=0.3, nearest_within_m=1.5)
        if self.phase == "recover":
            status = self.sub.step(ctx)
            self.why = f"looking round before trying {hm.room(room).name} again: {self.sub.why}"
            if status is SkillStatus.RUNNING:
                return status
            self.phase, self.sub = "route", None
            return SkillStatus.RUNNING
        if self.phase == "middle":
            status = self.sub.step(ctx)
            self.why = f"searching {hm.room(room).name}: to its middle: {self.sub.why}"
            if status is SkillStatus.RUNNING:
                return status
            self.phase, self.sub = "look", LookAround(ctx.cfg.hospital.look_turn_rad, ctx.cfg.hospital.look_rate_rad_s)
        if self.phase == "look":
            if self.sub is None:
                self.sub = LookAround(ctx.cfg.hospital.look_turn_rad, ctx.cfg.hospital.look_rate_rad_s)
            status = self.sub.step(ctx)
            self.why = f"searching {hm.room(room).name}: {self.sub.why}"
            if status is SkillStatus.RUNNING:
                return status
            self.note(f"{hm.room(room).name} searched: no object")
            return SkillStatus.RUNNING if self._next_room(ctx) else SkillStatus.FAILURE
        return SkillStatus.RUNNING
