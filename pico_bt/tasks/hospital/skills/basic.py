"""The simplest skills: look around in place, turn to a heading, wait."""
from __future__ import annotations

import math

from pico_bt.common.frames import wrap_angle
from pico_bt.control import drive
from pico_bt.control.request import DriveRequest, DriveState
from pico_bt.tasks.hospital.skills import SkillContext, SkillStatus


class LookAround:
    """Turn in place by ``turn_rad`` at ``rate_rad_s`` (counter-clockwise for a positive rate).

    The laser sees 4 rad; a turn of ``2 pi - 4`` more has seen all round.
    Turning is measured on the odometry's continuous heading.
    """

    name = "look around"

    def __init__(self, turn_rad: float, rate_rad_s: float) -> None:
        self.turn_rad, self.rate_rad_s = turn_rad, rate_rad_s
        self.start: float | None = None
        self.why = ""

    def step(self, ctx: SkillContext) -> SkillStatus:
        wm = ctx.wm
        if self.start is None:
            self.start = wm.heading_unwrapped
        turned = abs(wm.heading_unwrapped - self.start)
        if turned >= self.turn_rad:
            ctx.out.drive = DriveRequest(DriveState.STOP)
            self.why = f"turned {turned:.2f} rad"
            return SkillStatus.SUCCESS
        ctx.out.drive = DriveRequest(DriveState.ROTATE, rotate_rad_s=self.rate_rad_s)
        self.why = f"turned {turned:.2f} of {self.turn_rad:.2f} rad"
        return SkillStatus.RUNNING


class TurnTo:
    """Turn in place to the odometry-frame ``heading`` [rad], within ``tolerance_rad``.

    The rate is the motion layer's heading law, ``va = k e`` with ``e`` the
    wrapped heading error, at least ``min_rotate_rad_s`` in magnitude.
    """

    name = "turn to"

    def __init__(self, heading: float, tolerance_rad: float, timeout_s: float = 10.0) -> None:
        self.heading, self.tolerance_rad, self.timeout_s = heading, tolerance_rad, timeout_s
        self.since: float | None = None
        self.why = ""

    def step(self, ctx: SkillContext) -> SkillStatus:
        wm = ctx.wm
        if self.since is None:
            self.since = wm.now_s
        err = float(wrap_angle(self.heading - wm.pose[2]))
        if abs(err) <= self.tolerance_rad:
            ctx.out.drive = DriveRequest(DriveState.STOP)
            self.why = f"heading within {abs(err):.3f} rad"
            return SkillStatus.SUCCESS
        if wm.now_s - self.since > self.timeout_s:
            self.why = f"heading still {err:.2f} rad off after {self.timeout_s:.0f} s"
            return SkillStatus.FAILURE
        ctx.out.drive = DriveRequest(DriveState.ROTATE, rotate_rad_s=drive.turn_rate(err, ctx.cfg.motion))
        self.why = f"turning, {err:.2f} rad to go"
        return SkillStatus.RUNNING


class Wait:
    """Stand still for ``seconds`` (let scans of a new view arrive)."""

    name = "wait"

    def __init__(self, seconds: float) -> None:
        self.seconds = seconds
        self.since: float | None = None
        self.why = ""

    def step(self, ctx: SkillContext) -> SkillStatus:
        wm = ctx.wm
        if self.since is None:
            self.since = wm.now_s
        ctx.out.drive = DriveRequest(DriveState.STOP)
        left = self.seconds - (wm.now_s - self.since)
        self.why = f"waiting {max(left, 0.0):.1f} s"
        return SkillStatus.SUCCESS if left <= 0 else SkillStatus.RUNNING


def heading_to(frm, to) -> float:
    """The odometry-frame heading [rad] from point ``frm`` towards point ``to``."""
    return math.atan2(float(to[1] - frm[1]), float(to[0] - frm[0]))
