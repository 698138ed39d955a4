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
"""
from __future__ import annotations

import math

import numpy as np

from pico_bt.common.frames import norm
from pico_bt.control.request import DriveRequest, DriveState
from pico_bt.mapping.grid import OccupancyGrid
from pico_bt.tasks.hospital.skills import SkillContext, SkillStatus
from pico_bt.tasks.hospital.skills.basic import TurnTo
from pico_bt.tasks.hospital.skills.goto import GoTo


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


class Park:
    """Park against the wall behind the start pose (see the module docstring)."""

    name = "park"

    def __init__(self) -> None:
        self.phase = "approach"
        self.sub: GoTo | TurnTo | None = None
        self.reverse_since: float | None = None
        self.pushing_since: float | None = None
        self.wall_m: float | None = None
        self.touched = False
        self.leave_from: np.ndarray | None = None     # pose at the touch
        self.leave_since = 0.0
        self.why = ""

    def step(self, ctx: SkillContext) -> SkillStatus:
        wm, hc = ctx.wm, ctx.cfg.hospital
        start = ctx.hm.parking.pose
        h = np.array([math.cos(start[2]), math.sin(start[2])])
        if self.wall_m is None:
            self.wall_m = wall_behind(ctx.hm.grid, start, ctx.cfg.safety.footprint_radius_m,
                                      hc.parking_search_m)
            ctx.hm.parking.wall_distance_m = self.wall_m
        wall = self.wall_m
        if wall is None:                 # nothing behind the start in the map: reversing there would be blind
            ctx.out.drive = DriveRequest(DriveState.STOP)
            self.why = f"no wall mapped within {hc.parking_search_m:.1f} m behind the start"
            return SkillStatus.FAILURE
        if self.phase == "approach":
            stand_off = start[:2] - (wall - hc.parking_stand_off_m) * h
            if self.sub is None:
                self.sub = GoTo(stand_off, nearest_within_m=hc.parking_stand_off_m)
            status = self.sub.step(ctx)
            self.why = f"to the parking spot: {self.sub.why}"
            if status is not SkillStatus.SUCCESS:
                return status
            self.phase, self.sub = "align", None
        if self.phase == "align":
            if self.sub is None:
                self.sub = TurnTo(float(start[2]), hc.parking_align_rad)
            status = self.sub.step(ctx)
            self.why = f"facing away from the wall: {self.sub.why}"
            if status is SkillStatus.RUNNING:
                return status
            self.phase, self.sub = "reverse", None
            self.reverse_since = wm.now_s
            wm.reset_progress()
        if self.phase == "leave":
            return self._leave(ctx)
        # reverse until the touch
        reach = wall + hc.parking_extra_m
        target = start[:2] - reach * h
        moved, _turn, span = wm.progress(hc.touch_window_s)
        reversing = wm.now_s - self.reverse_since
        # the base was told to reverse (the guard let it through) and did not move: it is against something
        pushing = wm.sent.vx <= -0.5 * hc.parking_speed_m_s
        self.pushing_since = (self.pushing_since or wm.now_s) if pushing else None
        pushed = self.pushing_since is not None and wm.now_s - self.pushing_since >= hc.touch_window_s
        if pushed and reversing > 2.0 * hc.touch_window_s and span >= 0.9 * hc.touch_window_s \
                and moved < hc.touch_progress_m:
            self.touched, self.phase = True, "leave"
            self.leave_from, self.leave_since = wm.pose.copy(), wm.now_s
            ctx.out.drive = DriveRequest(DriveState.STOP)
            self.why = f"touched the wall after {reversing:.1f} s of reversing"
            return SkillStatus.RUNNING
        behind = float(np.dot(wm.pose[:2] - target, -h))     # > 0: past the target without a touch
        if behind > 0.0:
            ctx.out.drive = DriveRequest(DriveState.STOP)
            self.why = "reversed past the mapped wall without touching it"
            return SkillStatus.FAILURE
        allowance = float(norm(wm.pose[:2] - target)) + 0.05
        ctx.out.drive = DriveRequest(DriveState.PARK, target=target, max_speed_m_s=hc.parking_speed_m_s,
                                blind_extra_m=allowance)
        self.why = f"reversing, {reversing:.1f} s"
        return SkillStatus.RUNNING

    def _leave(self, ctx: SkillContext) -> SkillStatus:
        """Straight ahead, off the wall touched (step 3 of the module docstring)."""
        wm, hc, mc = ctx.wm, ctx.cfg.hospital, ctx.cfg.motion
        a0 = float(self.leave_from[2])
        ahead = float(np.dot(wm.pose[:2] - self.leave_from[:2], [math.cos(a0), math.sin(a0)]))
        if ahead >= hc.parking_leave_m:
            ctx.out.drive = DriveRequest(DriveState.STOP)
            self.why = f"off the wall by {ahead:.2f} m"
            return SkillStatus.SUCCESS
        allowed = 3.0 * hc.parking_leave_m / max(mc.min_speed_m_s, 1e-3)
        if wm.now_s - self.leave_since > allowed:
            ctx.out.drive = DriveRequest(DriveState.STOP)
            self.why = f"left the wall by only {ahead:.2f} m in {allowed:.1f} s (blocked ahead)"
            return SkillStatus.SUCCESS
        # a target on the robot's own heading every tick: bearing 0, so the drive is a pure vx
        h = np.array([math.cos(wm.pose[2]), math.sin(wm.pose[2])])
        target = wm.pose[:2] + (hc.parking_leave_m - ahead + mc.close_m) * h
        ctx.out.drive = DriveRequest(DriveState.DRIVE, target=target, max_speed_m_s=hc.parking_speed_m_s)
        self.why = f"leaving the wall, {ahead:.2f} of {hc.parking_leave_m:.2f} m"
        return SkillStatus.RUNNING
