"""Pass a door: drive to the point before it, face through it, cross along its axis to the point past it.

With the door's midpoint ``m`` and the unit direction of travel ``u`` (its
normal, or the reverse to go back), the points are::

    before = m - entry_offset u,     after = m + exit_offset u

(the seed's entry and exit points). Crossing, the set-point is on the door's
axis ``cross_lookahead_m`` ahead of the robot's projection on it,
``target = m + min(s + lookahead, exit_offset) u`` with ``s = (p - m) . u``,
so a robot off the axis is pulled onto it; the holonomic base also centres
sideways between the posts the laser sees (the Drive behaviour's centring).
The speed is capped at ``cross_speed_m_s``. The door's posts are the
monitoring's latest estimate, so a door seen better on the way in is passed
where it is, not where it was first seen.

What lies behind a door may be nearer than ``exit_offset``: furniture, or,
for an opening that is no door, another door's line (the gap between a
cabinet and a wall seen as a door, with the room's own door just behind).
So when the crossing starts the far point is pulled in to keep the
footprint and ``exit_clearance_m`` before the first occupied cell or other
door line on the axis (``exit = clip(D - r - c, exit_min_m, exit_offset)``,
``D`` that distance, ``r`` the footprint radius), never crossing into a
room beyond. The entry point, should the planner find it unreachable (on a
wall's or a door's clearance), moves to the nearest reachable place within
``entry_search_m``. The monitoring may find on the way that the door is no
door (furniture, :mod:`pico_bt.tasks.hospital.monitoring.furniture`): the
skill then stops and ends ``vanished``.

The phases are a declared machine (:data:`PASS_DOOR`, drawn in
``diagrams/skill-pass_door.*``; how a tick runs through it:
:mod:`pico_bt.tasks.hospital.skills.phased`): ``approach`` (drive to
``before``; a robot already in the doorway, past half the entry offset,
skips to facing it), ``align`` (face ``u``), ``cross``; it ends ``passed``,
``unreachable`` (no way to ``before``: the planning tries that door again
later), ``stuck`` (still in the door after ``cross_timeout_s``) or
``vanished`` (the door was found no door).

Skipping the approach keeps the drive to ``before`` that was under way, if
any: ``align`` starts its turn only when it has no sub-skill, so that drive
runs on (under ``align``'s name) until it ends, and crossing starts then.
That is how the skill has always behaved (the behaviour is frozen by the
recorded runs); it is a known oddity, not a design.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pico_bt.common.machines import Declaration
from pico_bt.control.request import DriveRequest, DriveState
from pico_bt.tasks.hospital.model import Door
from pico_bt.tasks.hospital.skills import SkillContext, SkillStatus
from pico_bt.tasks.hospital.skills.basic import TurnTo
from pico_bt.tasks.hospital.skills.goto import GoTo
from pico_bt.tasks.hospital.skills.phased import CHECK, DONE, NEXT_TICK, PhasedSkill

PASS_DOOR = Declaration(
    title="pass door (skill)",
    states=["approach", "align", "cross", "passed", "unreachable", "stuck", "vanished"],
    initial="approach",
    transitions=[
        {"trigger": CHECK, "source": ["approach", "align", "cross"], "dest": "vanished", "conditions": ["door_gone"]},
        {"trigger": CHECK, "source": "approach", "dest": "align", "conditions": ["at_door"]},
        {"trigger": DONE, "source": "approach", "dest": "align", "conditions": ["at_entry_point"],
         "after": "drop_sub"},
        {"trigger": NEXT_TICK, "source": "approach", "dest": "unreachable", "conditions": ["no_way_to_entry"]},
        {"trigger": DONE, "source": "align", "dest": "cross", "conditions": ["turn_over"]},
        {"trigger": CHECK, "source": "cross", "dest": "passed", "conditions": ["through_door"]},
        {"trigger": CHECK, "source": "cross", "dest": "stuck", "conditions": ["crossing_too_long"]},
    ],
    outcomes={"passed": "success", "unreachable": "failure", "stuck": "failure", "vanished": "failure"},
)


def travel_direction(door: Door, forward: bool) -> np.ndarray:
    """The unit direction of travel through ``door``: its normal (``room_from`` -> ``room_to``) or the reverse."""
    return door.normal if forward else -door.normal


@dataclass(frozen=True)
class DoorWay:
    """The door as the robot stands to it this tick (start frame, metres).

    ``before``, ``after``: the entry and exit points; ``u``: the unit direction
    of travel; ``m``: the midpoint; ``s = (p - m) . u``: how far the robot is
    past the door line; ``lateral = |u x (p - m)|``: how far off the door's
    axis; ``in_doorway``: ``lateral < width / 2`` and
    ``-entry_offset < s < exit_offset``.
    """

    before: np.ndarray
    after: np.ndarray
    u: np.ndarray
    m: np.ndarray
    width: float
    s: float
    lateral: float
    in_doorway: bool


def door_way(door: Door, forward: bool, xy: np.ndarray, entry_offset_m: float, exit_offset_m: float) -> DoorWay:
    """The :class:`DoorWay` of ``door`` passed ``forward`` (or back) for the robot at ``xy`` [m]."""
    u = travel_direction(door, forward)
    m = door.midpoint
    s = float(np.dot(xy - m, u))                        # along the way through
    r = xy - m
    lateral = abs(float(u[0] * r[1] - u[1] * r[0]))     # off the door's axis
    in_doorway = lateral < 0.5 * door.width and -entry_offset_m < s < exit_offset_m
    return DoorWay(door.midpoint - entry_offset_m * u, door.midpoint + exit_offset_m * u, u, m, door.width, s,
                   lateral, in_doorway)


class PassDoor(PhasedSkill):
    """Pass door ``door_id`` forwards (from its ``room_from``) or back; SUCCESS once past its far point."""

    name = "pass door"
    MACHINE = PASS_DOOR

    def __init__(self, door_id: int, forward: bool) -> None:
        self.door_id, self.forward = door_id, forward
        self.sub: GoTo | TurnTo | None = None
        self.sub_status = SkillStatus.RUNNING       # how the sub-skill's step went this tick
        self.cross_since: float | None = None
        self.exit_m: float | None = None            # how far past the door line the crossing ends, once crossing
        self.way: DoorWay | None = None             # this tick's (None once the door is gone)
        super().__init__()

    def begin_tick(self, ctx: SkillContext) -> None:
        hc = ctx.cfg.hospital
        if not ctx.hm.has_door(self.door_id):
            self.way = None
            return
        self.way = door_way(ctx.hm.door(self.door_id), self.forward, ctx.wm.pose[:2], hc.entry_offset_m,
                            hc.exit_offset_m)

    def free_depth(self, ctx: SkillContext, door: Door, u: np.ndarray) -> float:
        """How far [m] past ``door``'s line, along the direction of travel ``u``, the first occupied cell or
        other door's line lies (``exit_offset_m`` plus the footprint and clearance if nothing is nearer)."""
        hc = ctx.cfg.hospital
        r = ctx.cfg.safety.footprint_radius_m
        reach = hc.exit_offset_m + r + hc.exit_clearance_m
        m = door.midpoint
        s = np.arange(0.05, reach + 1e-9, 0.05)
        occupied = np.flatnonzero(ctx.hm.grid.state_at(m[None, :] + s[:, None] * u[None, :]) > 0)
        depth = float(s[occupied[0]]) if len(occupied) else reach
        lines = ctx.hm.barriers(0.0, skip=door.ident)
        if len(lines):
            p, q = lines[:, :2] - m, lines[:, 2:] - lines[:, :2]
            den = u[0] * q[:, 1] - u[1] * q[:, 0]                 # u x q
            ok = np.abs(den) > 1e-9
            den = np.where(ok, den, 1.0)
            along = (p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0]) / den     # (p x q) / (u x q): along the axis
            on = (p[:, 0] * u[1] - p[:, 1] * u[0]) / den              # (p x u) / (u x q): along the line
            hit = ok & (along > 0.0) & (on >= 0.0) & (on <= 1.0)
            if hit.any():
                depth = min(depth, float(along[hit].min()))
        return depth

    # ----------------------------------------------------------------- conditions
    def door_gone(self, ctx: SkillContext) -> bool:
        """The monitoring has found the door no door (furniture) and removed it."""
        return self.way is None

    def at_door(self, ctx: SkillContext) -> bool:
        """Already in the doorway and past half the entry offset (``s > -entry_offset / 2``): cross from here."""
        return self.way.in_doorway and self.way.s > -0.5 * ctx.cfg.hospital.entry_offset_m

    def at_entry_point(self, ctx: SkillContext) -> bool:
        """The drive to the point before the door has arrived."""
        return self.sub_status is SkillStatus.SUCCESS

    def no_way_to_entry(self, ctx: SkillContext) -> bool:
        """The drive to the point before the door failed (no path, or it took too long)."""
        return self.sub_status is SkillStatus.FAILURE

    def turn_over(self, ctx: SkillContext) -> bool:
        """The turn to face through the door has ended (faced, or timed out: crossing corrects the rest)."""
        return self.sub_status is not SkillStatus.RUNNING

    def through_door(self, ctx: SkillContext) -> bool:
        """Within ``goal_reached_m`` of the far point along the axis, ``s >= exit - goal_reached``, and less than
        a door's width off it."""
        way = self.way
        return way.s >= self.exit_m - ctx.cfg.navigation.goal_reached_m and way.lateral < way.width

    def crossing_too_long(self, ctx: SkillContext) -> bool:
        """Crossing has taken longer than ``cross_timeout_s``."""
        return ctx.wm.now_s - self.cross_since > ctx.cfg.hospital.cross_timeout_s

    # ----------------------------------------------------------------- changes of phase
    def drop_sub(self, ctx: SkillContext) -> None:
        self.sub = None

    def on_enter_cross(self, ctx: SkillContext) -> None:
        """Start crossing; the far point pulled in before what lies behind the door (the module docstring)."""
        hc = ctx.cfg.hospital
        self.sub = None
        self.cross_since = ctx.wm.now_s
        depth = self.free_depth(ctx, ctx.hm.door(self.door_id), self.way.u)
        self.exit_m = float(np.clip(depth - ctx.cfg.safety.footprint_radius_m - hc.exit_clearance_m,
                                    hc.exit_min_m, hc.exit_offset_m))

    def on_enter_passed(self, ctx: SkillContext) -> None:
        ctx.out.drive = DriveRequest(DriveState.STOP)
        self.why = "through the door"

    def on_enter_stuck(self, ctx: SkillContext) -> None:
        ctx.out.drive = DriveRequest(DriveState.STOP)
        self.why = f"still in the door after {ctx.cfg.hospital.cross_timeout_s:.0f} s"

    def on_enter_vanished(self, ctx: SkillContext) -> None:
        ctx.out.drive = DriveRequest(DriveState.STOP)
        self.why = "the door turned out to be no door"

    # ----------------------------------------------------------------- per-tick work
    def plan_approach(self, ctx: SkillContext) -> None:
        """Drive to the point before the door."""
        if self.sub is None:
            self.sub = GoTo(self.way.before, skip_door=None, nearest_within_m=ctx.cfg.hospital.entry_search_m)
        self.sub_status = self.sub.step(ctx)
        self.why = f"to the door: {self.sub.why}"

    def plan_align(self, ctx: SkillContext) -> None:
        """Face the direction of travel, within ``cross_align_rad`` (see the module docstring on a drive under
        way)."""
        u = self.way.u
        if self.sub is None:
            self.sub = TurnTo(math.atan2(u[1], u[0]), ctx.cfg.hospital.cross_align_rad)
        self.sub_status = self.sub.step(ctx)
        self.why = f"facing the door: {self.sub.why}"

    def plan_cross(self, ctx: SkillContext) -> None:
        """Drive along the door's axis to the far point (the module docstring's ``target``), slowly, centred."""
        hc, way = ctx.cfg.hospital, self.way
        target = way.m + min(way.s + hc.cross_lookahead_m, self.exit_m) * way.u
        ctx.out.drive = DriveRequest(DriveState.DRIVE, target=target, centre=True, max_speed_m_s=hc.cross_speed_m_s)
        self.why = f"crossing, {way.s:+.2f} m past the door line"
