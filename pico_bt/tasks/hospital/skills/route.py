"""Go from the room the robot is in to another room of the map, door by door through the door tree.

The route is :meth:`pico_bt.tasks.hospital.model.HospitalModel.route`: up the
tree to the rooms' common ancestor, then down. Each door is passed with
:class:`pico_bt.tasks.hospital.skills.door.PassDoor`; once through, it is booked in the
model (:meth:`~pico_bt.tasks.hospital.model.HospitalModel.pass_door`: the door's flag and the current room). A door
that cannot be passed fails the route (the caller decides what next).
"""
from __future__ import annotations

from pico_bt.control.request import DriveRequest, DriveState
from pico_bt.tasks.hospital.skills import SkillContext, SkillStatus
from pico_bt.tasks.hospital.skills.door import PassDoor


class Route:
    """Pass the doors from the current room to room ``target``; SUCCESS in it (at once if already there)."""

    name = "route"

    def __init__(self, target: int) -> None:
        self.target = target
        self.hops: list[tuple[int, int]] | None = None
        self.sub: PassDoor | None = None
        self.why = ""

    def step(self, ctx: SkillContext) -> SkillStatus:
        hm = ctx.hm
        if self.hops is None:
            self.hops = hm.route(hm.current_room, self.target)
        while True:
            if not self.hops:
                ctx.out.drive = DriveRequest(DriveState.STOP)
                self.why = f"in {hm.room(self.target).name}"
                return SkillStatus.SUCCESS
            door, room = self.hops[0]
            forward = hm.door(door).room_to == room
            if self.sub is None:
                self.sub = PassDoor(door, forward)
            status = self.sub.step(ctx)
            self.why = f"to {hm.room(self.target).name}, door {door}: {self.sub.why}"
            if status is SkillStatus.RUNNING:
                return status
            if status is SkillStatus.FAILURE:
                return status
            hm.pass_door(door, forward)
            self.hops.pop(0)
            self.sub = None
