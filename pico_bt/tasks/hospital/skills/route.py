"""Go from the room the robot is in to another room of the map, door by door through the door tree.

The route is :meth:`pico_bt.tasks.hospital.model.HospitalModel.route`: up the
tree to the rooms' common ancestor, then down. Each door is passed with
:class:`pico_bt.tasks.hospital.skills.door.PassDoor`; once through, the current room is the
room beyond, and the door's ``door_in`` / ``door_out`` flag is set. A door
that cannot be passed fails the route (the caller decides what next).
"""
from __future__ import annotations

from pico_bt.control.request import DriveRequest, DriveState
from pico_bt.tasks.hospital.skills import SkillContext, Status
from pico_bt.tasks.hospital.skills.door import PassDoor


def mark_passed(ctx: SkillContext, door_id: int, forward: bool) -> int:
    """Book a door passed forwards (into ``room_to``) or back: its flag, and the current room; the new room."""
    hm = ctx.hm
    d = hm.door(door_id)
    if forward:
        d.door_in = True
        hm.current_room = d.room_to
    else:
        d.door_out = True
        hm.current_room = d.room_from
    return hm.current_room


class Route:
    """Pass the doors from the current room to room ``target``; SUCCESS in it (at once if already there)."""

    name = "route"

    def __init__(self, target: int) -> None:
        self.target = target
        self.hops: list[tuple[int, int]] | None = None
        self.sub: PassDoor | None = None
        self.why = ""

    def step(self, ctx: SkillContext) -> Status:
        hm = ctx.hm
        if self.hops is None:
            self.hops = hm.route(hm.current_room, self.target)
        while True:
            if not self.hops:
                ctx.wm.drive = DriveRequest(DriveState.STOP)
                self.why = f"in {hm.room(self.target).name}"
                return Status.SUCCESS
            door, room = self.hops[0]
            forward = hm.door(door).room_to == room
            if self.sub is None:
                self.sub = PassDoor(door, forward)
            status = self.sub.step(ctx)
            self.why = f"to {hm.room(self.target).name}, door {door}: {self.sub.why}"
            if status is Status.RUNNING:
                return status
            if status is Status.FAILURE:
                return status
            mark_passed(ctx, door, forward)
            self.hops.pop(0)
            self.sub = None
