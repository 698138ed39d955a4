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
``entry_search_m``.
"""
from __future__ import annotations

import math

import numpy as np

from pico_bt.control.request import DriveRequest, DriveState
from pico_bt.tasks.hospital.model import Door
from pico_bt.tasks.hospital.skills import SkillContext, SkillStatus
from pico_bt.tasks.hospital.skills.basic import TurnTo
from pico_bt.tasks.hospital.skills.goto import GoTo


def travel_direction(door: Door, forward: bool) -> np.ndarray:
    """The unit direction of travel through ``door``: its normal (``room_from`` -> ``room_to``) or the reverse."""
    return door.normal if forward else -door.normal


class PassDoor:
    """Pass door ``door_id`` forwards (from its ``room_from``) or back; SUCCESS once past its far point."""

    name = "pass door"

    def __init__(self, door_id: int, forward: bool) -> None:
        self.door_id, self.forward = door_id, forward
        self.phase = "approach"
        self.sub: GoTo | TurnTo | None = None
        self.cross_since: float | None = None
        self.exit_m: float | None = None          # how far past the door line the crossing ends, once known
        self.why = ""

    def points(self, ctx: SkillContext) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(before, after, u) for the door as it is estimated now [m]."""
        hc = ctx.cfg.hospital
        d = ctx.hm.door(self.door_id)
        u = travel_direction(d, self.forward)
        exit_m = hc.exit_offset_m if self.exit_m is None else self.exit_m
        return d.midpoint - hc.entry_offset_m * u, d.midpoint + exit_m * u, u

    def free_depth(self, ctx: SkillContext, door: Door, u: np.ndarray) -> float:
        """How far [m] past the door line, along its axis ``u``, the first occupied cell or other door's line
        lies (``exit_offset_m`` plus the footprint and clearance if nothing is nearer)."""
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

    def step(self, ctx: SkillContext) -> SkillStatus:
        wm, hc = ctx.wm, ctx.cfg.hospital
        if not ctx.hm.has_door(self.door_id):     # the monitoring found it no door (furniture) on the way
            ctx.out.drive = DriveRequest(DriveState.STOP)
            self.why = "the door turned out to be no door"
            return SkillStatus.FAILURE
        before, after, u = self.points(ctx)
        door = ctx.hm.door(self.door_id)
        m = door.midpoint
        s = float(np.dot(wm.pose[:2] - m, u))                        # along the way through
        r = wm.pose[:2] - m
        lateral = abs(float(u[0] * r[1] - u[1] * r[0]))             # off the door's axis
        in_doorway = lateral < 0.5 * door.width and -hc.entry_offset_m < s < hc.exit_offset_m
        if self.phase == "approach":
            if in_doorway and s > -0.5 * hc.entry_offset_m:   # already at the door (or in it): cross from here
                self.phase = "align"
            else:
                if self.sub is None:
                    self.sub = GoTo(before, skip_door=None, nearest_within_m=hc.entry_search_m)
                status = self.sub.step(ctx)
                self.why = f"to the door: {self.sub.why}"
                if status is SkillStatus.FAILURE:
                    return SkillStatus.FAILURE
                if status is SkillStatus.RUNNING:
                    return SkillStatus.RUNNING
                self.phase, self.sub = "align", None
        if self.phase == "align":
            if self.sub is None:
                self.sub = TurnTo(math.atan2(u[1], u[0]), hc.cross_align_rad)
            status = self.sub.step(ctx)
            self.why = f"facing the door: {self.sub.why}"
            if status is SkillStatus.RUNNING:
                return SkillStatus.RUNNING
            self.phase, self.sub = "cross", None
            self.cross_since = wm.now_s
            depth = self.free_depth(ctx, door, u)
            self.exit_m = float(np.clip(depth - ctx.cfg.safety.footprint_radius_m - hc.exit_clearance_m,
                                        hc.exit_min_m, hc.exit_offset_m))
            before, _after, u = self.points(ctx)
        exit_m = hc.exit_offset_m if self.exit_m is None else self.exit_m
        # cross
        if s >= exit_m - ctx.cfg.navigation.goal_reached_m and lateral < door.width:
            ctx.out.drive = DriveRequest(DriveState.STOP)
            self.why = "through the door"
            return SkillStatus.SUCCESS
        if wm.now_s - self.cross_since > hc.cross_timeout_s:
            ctx.out.drive = DriveRequest(DriveState.STOP)
            self.why = f"still in the door after {hc.cross_timeout_s:.0f} s"
            return SkillStatus.FAILURE
        target = m + min(s + hc.cross_lookahead_m, exit_m) * u
        ctx.out.drive = DriveRequest(DriveState.DRIVE, target=target, centre=True, max_speed_m_s=hc.cross_speed_m_s)
        self.why = f"crossing, {s:+.2f} m past the door line"
        return SkillStatus.RUNNING
