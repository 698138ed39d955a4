"""Go from the room the robot is in to another room of the map, door by door through the door tree.

The route is :meth:`pico_bt.tasks.hospital.model.HospitalModel.route`: up the
tree to the rooms' common ancestor, then down. Each door is passed with
:class:`pico_bt.tasks.hospital.skills.door.PassDoor`; once through, it is booked in the
model (:meth:`~pico_bt.tasks.hospital.model.HospitalModel.pass_door`: the door's flag and the current room). A door
that cannot be passed fails the route (the caller decides what next).

The machine (:data:`ROUTE`, ``diagrams/skill-route.*``) has one working
phase, ``passing``, which comes back to itself through each door passed: the
next door's pass starts in the same tick, and with no door left the route
has ``arrived`` (also at once, when the robot is in the room already); a
door that fails leaves it ``blocked``.
"""
from __future__ import annotations

from pico_bt.common.machines import Declaration
from pico_bt.control.request import DriveRequest, DriveState
from pico_bt.tasks.hospital.skills import SkillContext, SkillStatus
from pico_bt.tasks.hospital.skills.door import PassDoor
from pico_bt.tasks.hospital.skills.phased import CHECK, DONE, NEXT_TICK, PhasedSkill

ROUTE = Declaration(
    title="route (skill)",
    states=["passing", "arrived", "blocked"],
    initial="passing",
    transitions=[
        {"trigger": CHECK, "source": "passing", "dest": "arrived", "conditions": ["no_door_left"]},
        {"trigger": DONE, "source": "passing", "dest": "passing", "conditions": ["door_passed"],
         "before": "book_door"},
        {"trigger": NEXT_TICK, "source": "passing", "dest": "blocked", "conditions": ["door_failed"]},
    ],
    outcomes={"arrived": "success", "blocked": "failure"},
)


class Route(PhasedSkill):
    """Pass the doors from the current room to room ``target``; SUCCESS in it (at once if already there)."""

    name = "route"
    MACHINE = ROUTE

    def __init__(self, target: int) -> None:
        self.target = target
        self.hops: list[tuple[int, int]] | None = None    # (door, the room beyond it), still to pass
        self.forward = True                                # the first hop's door is passed forwards
        self.sub: PassDoor | None = None
        self.sub_status = SkillStatus.RUNNING
        super().__init__()

    def begin_tick(self, ctx: SkillContext) -> None:
        if self.hops is None:                              # planned on the first tick, from where the robot is
            self.hops = ctx.hm.route(ctx.hm.current_room, self.target)

    # ----------------------------------------------------------------- conditions
    def no_door_left(self, ctx: SkillContext) -> bool:
        """Every door of the route is passed: the robot is in the target room."""
        return not self.hops

    def door_passed(self, ctx: SkillContext) -> bool:
        """The door being passed is behind the robot."""
        return self.sub_status is SkillStatus.SUCCESS

    def door_failed(self, ctx: SkillContext) -> bool:
        """The door being passed could not be (no way to it, or stuck in it)."""
        return self.sub_status is SkillStatus.FAILURE

    # ----------------------------------------------------------------- changes of phase
    def book_door(self, ctx: SkillContext) -> None:
        """Through the first hop's door: the model's flags and current room, and the next hop."""
        door, _room = self.hops[0]
        ctx.hm.pass_door(door, self.forward)
        self.hops.pop(0)
        self.sub = None

    def on_enter_arrived(self, ctx: SkillContext) -> None:
        ctx.out.drive = DriveRequest(DriveState.STOP)
        self.why = f"in {ctx.hm.room(self.target).name}"

    # ----------------------------------------------------------------- per-tick work
    def plan_passing(self, ctx: SkillContext) -> None:
        """Pass the first hop's door, forwards when the room beyond it is the door's ``room_to``."""
        hm = ctx.hm
        door, room = self.hops[0]
        self.forward = hm.door(door).room_to == room
        if self.sub is None:
            self.sub = PassDoor(door, self.forward)
        self.sub_status = self.sub.step(ctx)
        self.why = f"to {hm.room(self.target).name}, door {door}: {self.sub.why}"
