"""Park: back to the start, face the start heading, reverse slowly until the footprint touches the wall behind.

The laser does not see behind the robot, so the wall comes from the map: the
distance ``D`` from the start back to the first occupied cell along the
start heading's reverse (:func:`wall_behind`), seen when the robot looked
around at the start. With no wall mapped within ``parking_search_m`` the
skill fails at once: it never reverses into what it has not seen.

1. The robot drives to the stand-off point ``start - (D - parking_stand_off_m) h``
   (``h`` the start heading's unit vector) and turns to the start heading.
2. It reverses at ``parking_speed_m_s`` towards ``start - (D + parking_extra_m) h``:
   past the wall, so it is the touch that ends it. The speed holds all the
   way (the motion layer does not slow down for a park target): ramping down
   near the target, the push fell under the mark the touch is felt by
   whenever the wall stood a little farther than the map said. The touch is
   felt, not seen: the command sent (after the safety guard) has been
   reversing for ``touch_window_s`` while odometry shows less than
   ``touch_progress_m`` of progress over that window (a stop the guard
   ordered is no touch). The safety guard is told how far it may go blind.
   The touch sets ``touched``: the planner says it is parked then.
3. It leaves the wall straight ahead, ``parking_leave_m`` along its heading,
   without turning or sliding: with the footprint on the wall, any turn or
   sideways drive (the next skill's first command) scrapes it. Blocked in
   front, it gives up the leave after three times the time it should take
   at the motion layer's ``min_speed_m_s`` and succeeds all the same.

The phases are a declared machine (:data:`PARK`, drawn in
``diagrams/skill-park.*``; how a tick runs through it:
:mod:`pico_bt.tasks.hospital.skills.phased`): ``approach`` and ``align``
(step 1), ``reverse`` (step 2), ``leave`` (step 3); it ends ``off_wall`` or
``blocked_ahead`` (both a success: the robot has parked), or fails:
``no_wall`` (nothing mapped behind the start), ``unreachable`` (no way to the
stand-off point), ``missed`` (reversed past the mapped wall without a touch).
The wall is looked up in the map on the first tick, so ``no_wall`` can only
hold then, in ``approach``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pico_bt.common.frames import norm
from pico_bt.common.machines import Declaration
from pico_bt.control.request import DriveRequest, DriveState
from pico_bt.mapping.grid import OccupancyGrid
from pico_bt.tasks.hospital.skills import SkillContext, SkillStatus
from pico_bt.tasks.hospital.skills.basic import TurnTo
from pico_bt.tasks.hospital.skills.goto import GoTo
from pico_bt.tasks.hospital.skills.phased import CHECK, DONE, NEXT_TICK, PhasedSkill

PARK = Declaration(
    title="park (skill)",
    states=["approach", "align", "reverse", "leave", "off_wall", "blocked_ahead", "no_wall", "unreachable",
            "missed"],
    initial="approach",
    transitions=[
        {"trigger": CHECK, "source": "approach", "dest": "no_wall", "conditions": ["no_wall_behind"]},
        {"trigger": DONE, "source": "approach", "dest": "align", "conditions": ["at_stand_off"], "after": "drop_sub"},
        {"trigger": NEXT_TICK, "source": "approach", "dest": "unreachable", "conditions": ["no_way_to_stand_off"]},
        {"trigger": DONE, "source": "align", "dest": "reverse", "conditions": ["turn_over"]},
        {"trigger": NEXT_TICK, "source": "reverse", "dest": "leave", "conditions": ["touched_wall"]},
        {"trigger": NEXT_TICK, "source": "reverse", "dest": "missed", "conditions": ["past_the_wall"]},
        {"trigger": CHECK, "source": "leave", "dest": "off_wall", "conditions": ["far_enough_off"]},
        {"trigger": CHECK, "source": "leave", "dest": "blocked_ahead", "conditions": ["leaving_too_long"]},
    ],
    outcomes={"off_wall": "success", "blocked_ahead": "success", "no_wall": "failure", "unreachable": "failure",
              "missed": "failure"},
)


def wall_behind(grid: OccupancyGrid, pose: np.ndarray, min_m: float, max_m: float = 3.0) -> float | None:
    """Distance [m] from ``pose`` back (against its heading) to the first occupied cell, or None within ``max_m``.

    Sampled every half cell along ``p - t (cos a, sin a)``, ``min_m <= t <= max_m`` (nothing is closer
    than the footprint to where the robot stood).
    """
    t = np.arange(min_m, max_m, 0.5 * grid.cell)
    back = np.array([-math.cos(pose[2]), -math.sin(pose[2])])
    pts = np.asarray(pose[:2], float) + t[:, None] * back
    hit = np.flatnonzero(grid.state_at(pts) == 1)
    return float(t[hit[0]]) if len(hit) else None


@dataclass(frozen=True)
class Push:
    """What the reverse phase measures this tick.

    ``target``: the reverse's aim, ``start - (D + parking_extra_m) h`` [m];
    ``moved``: odometry progress over the last ``touch_window_s`` [m], over a
    span of ``span`` [s]; ``reversing``: seconds since the reverse began;
    ``pushed``: the command sent has been reversing at least half the parking
    speed for ``touch_window_s``.
    """

    target: np.ndarray
    moved: float
    span: float
    reversing: float
    pushed: bool


class Park(PhasedSkill):
    """Park against the wall behind the start pose (see the module docstring)."""

    name = "park"
    MACHINE = PARK

    def __init__(self) -> None:
        self.sub: GoTo | TurnTo | None = None
        self.sub_status = SkillStatus.RUNNING       # how the sub-skill's step went this tick
        self.reverse_since: float | None = None
        self.pushing_since: float | None = None
        self.push: Push | None = None               # this tick's, while reversing
        self.wall_m: float | None = None
        self.touched = False
        self.leave_from: np.ndarray | None = None     # pose at the touch
        self.leave_since = 0.0
        super().__init__()

    def begin_tick(self, ctx: SkillContext) -> None:
        """The wall behind the start, from the map, until there is one (the first tick: see the module docstring)."""
        if self.wall_m is None:
            start = ctx.hm.parking.pose
            self.wall_m = wall_behind(ctx.hm.grid, start, ctx.cfg.safety.footprint_radius_m,
                                      ctx.cfg.hospital.parking_search_m)
            ctx.hm.parking.wall_distance_m = self.wall_m

    @staticmethod
    def start_heading(ctx: SkillContext) -> np.ndarray:
        """``h``: the unit vector of the start heading [start frame]."""
        start = ctx.hm.parking.pose
        return np.array([math.cos(start[2]), math.sin(start[2])])

    def left_by(self, ctx: SkillContext) -> float:
        """How far the robot has come off the wall along its heading at the touch [m]."""
        a0 = float(self.leave_from[2])
        return float(np.dot(ctx.wm.pose[:2] - self.leave_from[:2], [math.cos(a0), math.sin(a0)]))

    @staticmethod
    def leave_allowed_s(ctx: SkillContext) -> float:
        """Three times the time the leave takes at the motion layer's ``min_speed_m_s`` [s]."""
        return 3.0 * ctx.cfg.hospital.parking_leave_m / max(ctx.cfg.motion.min_speed_m_s, 1e-3)

    # ----------------------------------------------------------------- conditions
    def no_wall_behind(self, ctx: SkillContext) -> bool:
        """No wall mapped within ``parking_search_m`` behind the start: reversing there would be blind."""
        return self.wall_m is None

    def at_stand_off(self, ctx: SkillContext) -> bool:
        """The drive to the stand-off point has arrived."""
        return self.sub_status is SkillStatus.SUCCESS

    def no_way_to_stand_off(self, ctx: SkillContext) -> bool:
        """The drive to the stand-off point failed."""
        return self.sub_status is SkillStatus.FAILURE

    def turn_over(self, ctx: SkillContext) -> bool:
        """The turn to the start heading has ended (faced, or timed out)."""
        return self.sub_status is not SkillStatus.RUNNING

    def touched_wall(self, ctx: SkillContext) -> bool:
        """The touch: pushed back for ``touch_window_s``, reversing for more than twice that, with odometry
        over at least 90 % of the window showing less than ``touch_progress_m`` of progress."""
        hc, p = ctx.cfg.hospital, self.push
        return p.pushed and p.reversing > 2.0 * hc.touch_window_s and p.span >= 0.9 * hc.touch_window_s \
            and p.moved < hc.touch_progress_m

    def past_the_wall(self, ctx: SkillContext) -> bool:
        """Reversed past the target, ``(p - target) . (-h) > 0``, without a touch: the wall is not where mapped."""
        return float(np.dot(ctx.wm.pose[:2] - self.push.target, -self.start_heading(ctx))) > 0.0

    def far_enough_off(self, ctx: SkillContext) -> bool:
        """Off the wall by ``parking_leave_m``."""
        return self.left_by(ctx) >= ctx.cfg.hospital.parking_leave_m

    def leaving_too_long(self, ctx: SkillContext) -> bool:
        """Leaving has taken longer than :meth:`leave_allowed_s` (blocked in front)."""
        return ctx.wm.now_s - self.leave_since > self.leave_allowed_s(ctx)

    # ----------------------------------------------------------------- changes of phase
    def drop_sub(self, ctx: SkillContext) -> None:
        self.sub = None

    def on_enter_reverse(self, ctx: SkillContext) -> None:
        self.sub = None
        self.reverse_since = ctx.wm.now_s
        ctx.wm.reset_progress()

    def on_enter_leave(self, ctx: SkillContext) -> None:
        """The touch: ``touched`` (the planning says it is parked), and a stop before leaving the wall."""
        self.touched = True
        self.leave_from, self.leave_since = ctx.wm.pose.copy(), ctx.wm.now_s
        ctx.out.drive = DriveRequest(DriveState.STOP)
        self.why = f"touched the wall after {self.push.reversing:.1f} s of reversing"

    def on_enter_off_wall(self, ctx: SkillContext) -> None:
        ctx.out.drive = DriveRequest(DriveState.STOP)
        self.why = f"off the wall by {self.left_by(ctx):.2f} m"

    def on_enter_blocked_ahead(self, ctx: SkillContext) -> None:
        ctx.out.drive = DriveRequest(DriveState.STOP)
        self.why = f"left the wall by only {self.left_by(ctx):.2f} m in {self.leave_allowed_s(ctx):.1f} s " \
                   f"(blocked ahead)"

    def on_enter_no_wall(self, ctx: SkillContext) -> None:
        ctx.out.drive = DriveRequest(DriveState.STOP)
        self.why = f"no wall mapped within {ctx.cfg.hospital.parking_search_m:.1f} m behind the start"

    def on_enter_missed(self, ctx: SkillContext) -> None:
        ctx.out.drive = DriveRequest(DriveState.STOP)
        self.why = "reversed past the mapped wall without touching it"

    # ----------------------------------------------------------------- per-tick work
    def plan_approach(self, ctx: SkillContext) -> None:
        """Drive to the stand-off point ``start - (D - parking_stand_off_m) h`` (or the nearest reachable)."""
        hc = ctx.cfg.hospital
        stand_off = ctx.hm.parking.pose[:2] - (self.wall_m - hc.parking_stand_off_m) * self.start_heading(ctx)
        if self.sub is None:
            self.sub = GoTo(stand_off, nearest_within_m=hc.parking_stand_off_m)
        self.sub_status = self.sub.step(ctx)
        self.why = f"to the parking spot: {self.sub.why}"

    def plan_align(self, ctx: SkillContext) -> None:
        """Turn to the start heading, within ``parking_align_rad``."""
        if self.sub is None:
            self.sub = TurnTo(float(ctx.hm.parking.pose[2]), ctx.cfg.hospital.parking_align_rad)
        self.sub_status = self.sub.step(ctx)
        self.why = f"facing away from the wall: {self.sub.why}"

    def plan_reverse(self, ctx: SkillContext) -> None:
        """Measure the push (:class:`Push`) and reverse at ``parking_speed_m_s`` towards the target past the wall;
        the guard may go blind as far as the target and 5 cm more."""
        wm, hc = ctx.wm, ctx.cfg.hospital
        target = ctx.hm.parking.pose[:2] - (self.wall_m + hc.parking_extra_m) * self.start_heading(ctx)
        moved, _turn, span = wm.progress(hc.touch_window_s)
        # the base was told to reverse (the guard let it through) and did not move: it is against something
        pushing = wm.sent.vx <= -0.5 * hc.parking_speed_m_s
        self.pushing_since = (self.pushing_since or wm.now_s) if pushing else None
        pushed = self.pushing_since is not None and wm.now_s - self.pushing_since >= hc.touch_window_s
        self.push = Push(target, moved, span, wm.now_s - self.reverse_since, pushed)
        allowance = float(norm(wm.pose[:2] - target)) + 0.05
        ctx.out.drive = DriveRequest(DriveState.PARK, target=target, max_speed_m_s=hc.parking_speed_m_s,
                                     blind_extra_m=allowance)
        self.why = f"reversing, {self.push.reversing:.1f} s"

    def plan_leave(self, ctx: SkillContext) -> None:
        """Straight ahead off the wall: a target on the robot's own heading every tick (bearing 0, a pure vx)."""
        wm, hc, mc = ctx.wm, ctx.cfg.hospital, ctx.cfg.motion
        ahead = self.left_by(ctx)
        h = np.array([math.cos(wm.pose[2]), math.sin(wm.pose[2])])
        target = wm.pose[:2] + (hc.parking_leave_m - ahead + mc.close_m) * h
        ctx.out.drive = DriveRequest(DriveState.DRIVE, target=target, max_speed_m_s=hc.parking_speed_m_s)
        self.why = f"leaving the wall, {ahead:.2f} of {hc.parking_leave_m:.2f} m"
