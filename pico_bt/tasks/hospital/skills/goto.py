"""Drive to a point of the start frame along a path planned on the robot's own map.

The path (:class:`pico_bt.navigation.planner.PathPlanner`) keeps clear of walls,
of unknown space and of every door but none: doors, and openings not yet
confirmed as doors, are barriers, so a drive never slips into another room
by accident (passing a door is :mod:`pico_bt.tasks.hospital.skills.door`'s job). The robot
drives waypoint to waypoint with the drive-to-point law; the path is planned
again every ``replan_s`` (the map grows as it drives) and whenever the line
to the next waypoint is no longer clear.
"""
from __future__ import annotations

import numpy as np

from pico_bt.common.frames import norm, norms
from pico_bt.control.request import DriveRequest, DriveState
from pico_bt.navigation.planner import PlanGrid
from pico_bt.tasks.hospital.barriers import opening_barriers
from pico_bt.tasks.hospital.skills import SkillContext, SkillStatus


def planning_barriers(ctx: SkillContext, skip_door: int | None = None, openings: bool = True) -> np.ndarray:
    """Barrier lines (B, 4) [m]: every door but ``skip_door``, and (``openings``) every tracked opening of door
    width that is not (yet) a door.

    Once the map is final (:attr:`HospitalModel.map_final`) a door never passed is no barrier: it leads to no
    room of the map, so no route goes through it, and the monitoring that would have found it no door (a gap
    between a cabinet and a wall, seen in the last seconds of parking, across the hallway) has stopped; as a
    barrier it could cut the hallway in two for the search (furnished seed 49).
    """
    hc = ctx.cfg.hospital
    doors = ctx.hm.barriers(hc.door_barrier_extend_m, skip=skip_door, passed_only=ctx.hm.map_final)
    if not openings:
        return doors
    return np.vstack([doors, opening_barriers(ctx.hm, ctx.wm.candidates, hc)])


class GoTo:
    """Drive to ``goal`` [m, start frame], within ``goal_reached_m`` (or ``tolerance_m``).

    With ``nearest_within_m``, a goal the planner cannot reach is moved to the reachable planning cell
    nearest to it (or to ``nearest_to``, where that is what the robot is to be near), if one lies that close.
    """

    name = "go to"

    def __init__(self, goal: np.ndarray, tolerance_m: float | None = None, skip_door: int | None = None,
                 max_speed_m_s: float | None = None, nearest_within_m: float = 0.0,
                 nearest_to: np.ndarray | None = None) -> None:
        self.goal = np.asarray(goal, float).copy()
        self.nearest_within_m = nearest_within_m
        self.nearest_to = None if nearest_to is None else np.asarray(nearest_to, float).copy()
        self.tolerance_m = tolerance_m
        self.skip_door = skip_door
        self.max_speed_m_s = max_speed_m_s
        self.path: np.ndarray | None = None
        self.grid: PlanGrid | None = None
        self.next = 1
        self.planned_at = -np.inf
        self.since: float | None = None
        self.deadline = np.inf
        self.why = ""

    def plan(self, ctx: SkillContext) -> bool:
        """Plan from the robot to the goal: in a window around both; failing that, over the whole known map;
        failing that, with only the doors as barriers (an opening not yet a door may be a false one)."""
        here = ctx.wm.pose[:2]
        planner = ctx.planner
        w = ctx.hm.grid.known_window()
        everywhere = ctx.hm.grid.centre(np.array([w.i0, w.i1 - 1]), np.array([w.j0, w.j1 - 1]))
        for points, openings in ((np.vstack([here, self.goal]), True), (everywhere, True), (everywhere, False)):
            pg = planner.window(points, planning_barriers(ctx, self.skip_door, openings))
            if pg.line_clear(here, self.goal, ctx.cfg.navigation.min_clearance_m):
                # the straight line keeps its clearance: that is the shortest path, no search needed
                self.path, self.grid, self.next = np.vstack([here, self.goal]), pg, 1
                self.planned_at = ctx.wm.now_s
                return True
            field = planner.distances(pg, here)
            if field is None:
                continue
            path = planner.path(field, self.goal)
            if path is None and self.nearest_within_m > 0:
                anchor = self.goal if self.nearest_to is None else self.nearest_to
                near = planner.nearest_reachable(field, anchor, self.nearest_within_m)
                if near is not None:
                    self.goal = near
                    path = planner.path(field, near)
            if path is not None:
                self.path, self.grid, self.next = path, pg, 1
                self.planned_at = ctx.wm.now_s
                return True
        self.path = None
        self.planned_at = ctx.wm.now_s
        return False

    def step(self, ctx: SkillContext) -> SkillStatus:
        wm, nav = ctx.wm, ctx.cfg.navigation
        here = wm.pose[:2]
        tol = nav.goal_reached_m if self.tolerance_m is None else self.tolerance_m
        if norm(self.goal - here) <= tol:
            ctx.out.drive = DriveRequest(DriveState.STOP)
            self.why = "at the goal"
            return SkillStatus.SUCCESS
        if self.since is None:
            self.since = wm.now_s
        stale = wm.now_s - self.planned_at >= nav.replan_s
        blocked = self.path is not None and self.grid is not None and \
            not self.grid.line_clear(here, self.path[self.next], nav.min_clearance_m * 0.9)
        if self.path is None or stale or blocked:
            first = self.path is None and self.deadline == np.inf
            if not self.plan(ctx):
                ctx.out.drive = DriveRequest(DriveState.STOP)
                self.why = f"no path to ({self.goal[0]:.2f}, {self.goal[1]:.2f})"
                return SkillStatus.FAILURE
            if first:
                length = float(norms(np.diff(self.path, axis=0)).sum())
                self.deadline = wm.now_s + nav.timeout_min_s + nav.timeout_per_m_s * length
        if wm.now_s > self.deadline:
            ctx.out.drive = DriveRequest(DriveState.STOP)
            self.why = "took too long"
            return SkillStatus.FAILURE
        while self.next < len(self.path) - 1 and norm(self.path[self.next] - here) <= nav.waypoint_reached_m:
            self.next += 1
        ctx.out.drive = DriveRequest(DriveState.DRIVE, target=self.path[self.next].copy(), max_speed_m_s=self.max_speed_m_s)
        self.why = f"to ({self.goal[0]:.2f}, {self.goal[1]:.2f}), waypoint {self.next} of {len(self.path) - 1}"
        return SkillStatus.RUNNING
