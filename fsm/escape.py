"""The escape-room planning machine, declared as data.

States (what the robot is doing about the task):

* ``Scan``: rotate in place to look around (the laser sees +-2 rad, so a turn
  of ``2 pi - 4`` rad covers everything; the machine gives up at
  ``scan_turn_rad``). Leaves as soon as an exit is confirmed.
* ``Go_To_Exit``: drive to the entry set-point, ``entry_offset_m`` in front
  of the confirmed gap's midpoint on the room side:
  ``entry = m - entry_offset n`` (``m`` midpoint, ``n`` inward normal).
  The exit is chosen on entry (the confirmed one with most sightings) and
  kept: another candidate gaining more sightings later changes nothing.
  In the room the chosen gap is in view, so if the world model stops
  tracking it (dropped after its misses, or no longer confirmed) it was not
  there: back to ``Scan``.
* ``Traverse_Corridor``: follow the corridor as it is seen: the set-point
  ``corridor_lookahead_m`` ahead on the centre line of the side walls in view
  (:func:`pico_bt.tasks.escape.wallfollow.follow_corridor_setpoint`), the corridor's
  direction and width re-measured from them every scan, so drift in the
  frame the exit was remembered in and a corridor that turns change
  nothing. No reaction to individual walls beyond that (the seed's lesson):
  only the safety guard and a dead-end check remain. Inside the corridor the
  gap is beside or behind the robot and cannot be re-seen, so losing its
  track is expected: the planner keeps the last estimate it held. There is
  no distance to drive: the robot cannot see the finish line, and the rules
  say only that it is more than 3 m in. It drives on until it is out of the
  corridor by evidence (:meth:`EscapePlanning.out_of_corridor`).
* ``Go_To_Vantage_Point``: a full turn found no exit: drive to a new vantage
  point (the centre of what was seen, or a step towards the farthest point
  seen), then ``Scan`` again.
* ``Follow_Wall``: the fallback when no exit is visible from anywhere the
  robot has looked (``follow_after_scans`` Scans, at the start and at vantage
  points, found nothing): follow the wall on ``follow_side`` at
  ``follow_distance_m`` (:func:`pico_bt.tasks.escape.wallfollow.follow_wall_setpoint`), on
  the fitted wall segments, through inward and outward corners. The exit is
  in the perimeter, so following the perimeter passes its mouth; there the
  followed wall ends (go round its end) or, with an exit flush with a corner,
  runs on into the corridor past a wall that stops short of it (keep to the
  middle of the passage): either way the follower turns into the corridor.
  The world model keeps tracking gaps meanwhile: a confirmed exit goes to
  ``Go_To_Exit``; side walls on both sides no farther apart than
  ``corridor_max_width_m`` (a corridor: a room is wider) go straight to
  ``Traverse_Corridor``. Bounded by ``follow_budget_s`` and
  ``follow_budget_m``, then ``Scan`` again (which, having looked enough,
  comes back to ``Follow_Wall``).
* ``Finished``: out of the corridor (open space on both sides, no wall
  ahead, for ``out_hold_s``): stop.

Every condition about the exit being driven to uses the chosen exit
(:meth:`EscapePlanning.current_exit`); only ``exit_confirmed`` (any exit
known, to leave ``Scan``, ``Go_To_Vantage_Point`` or ``Follow_Wall``) asks
the world model for its best one.

Every condition is a named method of :class:`EscapePlanning` that reads the
world model; each state's ``plan_<State>`` writes the world model's drive
request, which the tree's ``Drive`` behaviour turns into a command.
All positions are in the odometry frame [m].
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from transitions import Machine

from pico_bt.common.frames import bounds, norm, norms
from pico_bt.common.machines import make_machine
from pico_bt.control.request import DriveRequest, DriveState, PlanOutput
from pico_bt.tasks.escape.config import EscapeConfig
from pico_bt.tasks.escape.wallfollow import (
    SIDE_SIGN,
    CorridorPlan,
    WallFollowPlan,
    follow_corridor_setpoint,
    follow_wall_setpoint,
)
from pico_bt.worldmodel import ExitCandidate, WorldModel, odom_to_robot, robot_to_odom
from pico_bt.worldmodel import rotation as rotation_matrix
from pico_bt.worldmodel.config import WorldModelConfig

STATES: list[str] = ["Scan", "Go_To_Exit", "Traverse_Corridor", "Go_To_Vantage_Point", "Follow_Wall",
                     "Finished"]
INITIAL = "Scan"
TRIGGER = "step"

# Per source state the first transition whose conditions hold fires (declaration order).
TRANSITIONS: list[dict] = [
    {"trigger": TRIGGER, "source": "Scan", "dest": "Go_To_Exit", "conditions": ["exit_confirmed"]},
    {"trigger": TRIGGER, "source": "Scan", "dest": "Follow_Wall",
     "conditions": ["scan_complete", "looked_from_enough_places"], "after": "count_empty_scan"},
    {"trigger": TRIGGER, "source": "Scan", "dest": "Go_To_Vantage_Point", "conditions": ["scan_complete"],
     "unless": ["looked_from_enough_places"], "after": "count_empty_scan"},
    {"trigger": TRIGGER, "source": "Go_To_Exit", "dest": "Scan", "unless": ["chosen_exit_tracked"]},
    {"trigger": TRIGGER, "source": "Go_To_Exit", "dest": "Traverse_Corridor", "conditions": ["at_entry_point"]},
    {"trigger": TRIGGER, "source": "Traverse_Corridor", "dest": "Finished", "conditions": ["out_of_corridor"]},
    {"trigger": TRIGGER, "source": "Traverse_Corridor", "dest": "Scan", "conditions": ["dead_end"],
     "after": "reject_exit"},
    {"trigger": TRIGGER, "source": "Go_To_Vantage_Point", "dest": "Go_To_Exit", "conditions": ["exit_confirmed"]},
    {"trigger": TRIGGER, "source": "Go_To_Vantage_Point", "dest": "Scan", "conditions": ["vantage_done"]},
    {"trigger": TRIGGER, "source": "Follow_Wall", "dest": "Go_To_Exit", "conditions": ["exit_confirmed"]},
    {"trigger": TRIGGER, "source": "Follow_Wall", "dest": "Traverse_Corridor", "conditions": ["in_corridor"]},
    {"trigger": TRIGGER, "source": "Follow_Wall", "dest": "Scan", "conditions": ["follow_budget_spent"]},
]


def copy_candidate(c: ExitCandidate) -> ExitCandidate:
    """An independent copy of ``c`` (posts and normal copied), unaffected by later tracking updates."""
    return replace(c, a=c.a.copy(), b=c.b.copy(), inward=c.inward.copy())


def entry_point(c: ExitCandidate, cfg: EscapeConfig) -> np.ndarray:
    """entry = m - entry_offset n: in front of the gap, room side [m, odometry frame]."""
    return c.midpoint - cfg.entry_offset_m * c.inward


def along_corridor(c: ExitCandidate, xy: np.ndarray) -> float:
    """Signed distance of ``xy`` past the gap line along its inward normal: (p - m) . n [m]."""
    return float(np.dot(np.asarray(xy) - c.midpoint, c.inward))


def wall_across(n: np.ndarray, seg_odom: np.ndarray, pose: np.ndarray, cfg: EscapeConfig) -> bool:
    """Is a fitted wall across the corridor, whose direction is ``n`` (unit), just ahead of the robot at ``pose``?

    With the corridor axis ``n`` and its lateral axis ``t = R(90 deg) n``, a
    segment ``p0 p1`` (odometry frame) is across when ``|u . n| <= sin(dead_end_angle)``
    for its unit direction ``u``, it lies ahead within ``dead_end_m``:
    ``0 < (m - x) . n < dead_end_m`` for its midpoint ``m`` and the robot's
    position ``x``, and its lateral extent ``[p0 . t, p1 . t]`` covers the
    robot's ``x . t``. Single points (a spike, a self-hit) never form a
    segment, so they cannot end a corridor.
    """
    if len(seg_odom) == 0:
        return False
    t = np.array([-n[1], n[0]])
    p0, p1 = seg_odom[:, :2], seg_odom[:, 2:]
    d = p1 - p0
    u = d / np.maximum(norms(d)[..., None], 1e-9)
    square = np.abs(u @ n) <= math.sin(cfg.dead_end_angle_rad)
    ahead = (0.5 * (p0 + p1) - pose[:2]) @ n
    near = (ahead > 0.0) & (ahead < cfg.dead_end_m)
    lo, hi = np.minimum(p0 @ t, p1 @ t), np.maximum(p0 @ t, p1 @ t)
    x = float(pose[:2] @ t)
    covers = (lo <= x) & (hi >= x)
    return bool(np.any(square & near & covers))


def clear_around(xy: np.ndarray, axis: np.ndarray, cfg: EscapeConfig) -> bool:
    """No scan point (robot frame) beside or ahead of the robot: open space on both sides, no wall ahead.

    With the corridor's direction ``axis`` (unit, robot frame), a point ``p``
    is in the box when ``-out_behind_m <= p . axis <= out_ahead_m`` and
    ``|axis x p| <= out_side_m``.
    """
    if len(xy) == 0:
        return True
    along = xy @ axis
    side = np.abs(axis[0] * xy[:, 1] - axis[1] * xy[:, 0])
    inside = (along >= -cfg.out_behind_m) & (along <= cfg.out_ahead_m) & (side <= cfg.out_side_m)
    return not bool(inside.any())


def vantage_point(points_odom: np.ndarray, pose: np.ndarray, cfg: EscapeConfig) -> np.ndarray:
    """Where to look from next, given the points seen while scanning (odometry frame).

    The centre of the seen points' bounding box (a rectangle is centrally
    symmetric, so this is the room's centre in any frame; from there every
    wall is seen at a good angle) when it is more than ``vantage_wall_m``
    away; otherwise a step of
    at most ``vantage_step_m`` towards the farthest point seen, stopping
    ``vantage_wall_m`` short of it.
    """
    here = pose[:2]
    if len(points_odom) == 0:
        return here + cfg.vantage_step_m * np.array([math.cos(pose[2]), math.sin(pose[2])])
    lo, hi = bounds(points_odom)
    centre = 0.5 * (lo + hi)
    if norm(centre - here) > cfg.vantage_wall_m:
        return centre
    d = norms(points_odom - here)
    far = points_odom[int(np.argmax(d))]
    u = (far - here) / max(float(d.max()), 1e-9)
    return here + u * max(0.0, min(cfg.vantage_step_m, float(d.max()) - cfg.vantage_wall_m))


class EscapePlanning:
    """The machine's model: conditions and per-state plans over a :class:`WorldModel`."""

    state: str

    def __init__(self, world_model: WorldModel, cfg: EscapeConfig, wm_cfg: WorldModelConfig,
                 out: PlanOutput | None = None) -> None:
        self.wm = world_model
        self.out = out if out is not None else PlanOutput()     # the drive request and the state, for control
        self.cfg = cfg
        self.wm_cfg = wm_cfg
        self.scan_start_heading = 0.0
        self.scan_seen: list[np.ndarray] = []
        self.vantage: np.ndarray | None = None
        self.vantage_since_s = 0.0
        self.exit_id: int | None = None                 # ident of the exit chosen on entering Go_To_Exit
        self.exit_kept: ExitCandidate | None = None     # its last tracked estimate (a copy of the candidate)
        self.dead_end_since_s: float | None = None      # when a wall across the corridor was first seen
        self.empty_scans = 0                            # completed Scans that found no exit
        self.follow_since_s = 0.0
        self.follow_driven_m = 0.0
        self.follow_last_xy: np.ndarray | None = None
        self.follow_direction: np.ndarray | None = None  # odometry frame, unit; kept across entries
        self.follow: WallFollowPlan | None = None        # this tick's wall-following plan (robot frame)
        self.corridor_axis: np.ndarray | None = None     # odometry frame, unit: the corridor as last seen
        self.corridor_width_m = 0.0                      # its width as last seen (or the exit's)
        self.corridor_seen = False                       # side walls on both sides seen since entering it
        self.corridor: CorridorPlan | None = None        # this tick's corridor plan (robot frame)
        self.out_since_s: float | None = None            # since when the robot has been out in the open

    # ----------------------------------------------------------------- conditions
    def exit_confirmed(self) -> bool:
        """A confirmed, not rejected exit candidate exists."""
        return self.wm.exit() is not None

    def scan_complete(self) -> bool:
        """Scan has turned ``scan_turn_rad`` without confirming an exit."""
        return abs(self.wm.heading_unwrapped - self.scan_start_heading) >= self.cfg.scan_turn_rad

    def chosen_exit_tracked(self) -> bool:
        """The exit chosen on entering Go_To_Exit is still tracked by the world model, confirmed and not
        rejected (in the room it is in view: a dropped track means it was not there)."""
        c = self.tracked_exit()
        return c is not None and c.confirmed

    def at_entry_point(self) -> bool:
        """Within ``entry_reached_m`` of the chosen exit's entry set-point, or already past its gap line."""
        c = self.current_exit()
        if c is None:
            return False
        here = self.wm.pose[:2]
        return bool(norm(entry_point(c, self.cfg) - here) < self.cfg.entry_reached_m
                    or along_corridor(c, here) > -self.cfg.entry_reached_m)

    def out_of_corridor(self) -> bool:
        """Out of the corridor by evidence: after side walls were seen on both sides beside it, no scan point
        beside the robot or ahead of it (:func:`clear_around`, along the corridor's last direction)
        in scans with at least half their beams known, for ``out_hold_s``. The robot cannot see the
        finish line; it can see that the corridor is behind it."""
        f = self.wm.features
        known = f is not None and len(f.points) > 0 and \
            float(np.mean(f.points.valid | f.points.no_return)) >= 0.5
        axis = None if self.corridor_axis is None else rotation_matrix(self.wm.pose[2]).T @ self.corridor_axis
        out = self.corridor_seen and known and axis is not None and \
            clear_around(self.wm.points_robot(), axis, self.cfg)
        if not out:
            self.out_since_s = None
            return False
        if self.out_since_s is None:
            self.out_since_s = self.wm.now_s
        return self.wm.now_s - self.out_since_s >= self.cfg.out_hold_s

    def in_corridor(self) -> bool:
        """Following the wall, side walls on both sides and beside the robot (:func:`follow_corridor_setpoint`
        along the follower's direction) no farther apart than ``corridor_max_width_m``: in a corridor, not
        in a room (nor in a room looking down a corridor)."""
        if self.follow is None or self.follow.direction is None:
            return False
        plan = follow_corridor_setpoint(*self.walls_robot(), self.follow.direction, 0.0, self.cfg)
        return plan.beside and plan.width_m <= self.cfg.corridor_max_width_m

    def dead_end(self) -> bool:
        """Inside the corridor, a fitted wall across it ahead (:func:`wall_across`, along the corridor's
        direction as last seen) for ``dead_end_hold_s``: the exit was not one."""
        c = self.current_exit()
        inside = self.corridor_axis is not None and (c is None or along_corridor(c, self.wm.pose[:2]) > 0.0)
        across = inside and wall_across(self.corridor_axis, self.wm.segments_odom(), self.wm.pose, self.cfg)
        if not across:
            self.dead_end_since_s = None
            return False
        if self.dead_end_since_s is None:
            self.dead_end_since_s = self.wm.now_s
        return self.wm.now_s - self.dead_end_since_s >= self.cfg.dead_end_hold_s

    def looked_from_enough_places(self) -> bool:
        """This completed Scan makes ``follow_after_scans`` Scans without an exit: no exit is
        visible from anywhere the robot has looked (the empty Scans before it, plus this one)."""
        return self.empty_scans + 1 >= self.cfg.follow_after_scans

    def follow_budget_spent(self) -> bool:
        """Follow_Wall has run ``follow_budget_s`` or driven ``follow_budget_m``."""
        return (self.wm.now_s - self.follow_since_s >= self.cfg.follow_budget_s
                or self.follow_driven_m >= self.cfg.follow_budget_m)

    def vantage_done(self) -> bool:
        """The vantage point is reached, or it took longer than ``vantage_timeout_s``."""
        if self.vantage is None:
            return True
        near = norm(self.vantage - self.wm.pose[:2]) < self.cfg.entry_reached_m
        return bool(near or self.wm.now_s - self.vantage_since_s > self.cfg.vantage_timeout_s)

    # ----------------------------------------------------------------- helpers
    def tracked_exit(self) -> ExitCandidate | None:
        """The world model's candidate for the chosen exit (same ident), if tracked and not rejected."""
        if self.exit_id is None:
            return None
        for c in self.wm.candidates:
            if c.ident == self.exit_id:
                return None if c.rejected else c
        return None

    def current_exit(self) -> ExitCandidate | None:
        """The exit being driven to: the one chosen on entering Go_To_Exit.

        While the world model tracks it, its candidate (the estimate keeps
        improving, and a copy of it is kept); once the track is dropped (in
        the corridor the gap cannot be re-seen), the last kept estimate.
        None only when nothing was chosen or the choice was rejected.
        """
        c = self.tracked_exit()
        if c is not None:
            self.exit_kept = copy_candidate(c)
            return c
        kept = self.exit_kept
        return None if kept is None or kept.rejected or self.exit_rejected_in_wm() else kept

    def exit_rejected_in_wm(self) -> bool:
        """The world model still holds the chosen exit's candidate, marked rejected."""
        return any(c.ident == self.exit_id and c.rejected for c in self.wm.candidates)

    def count_empty_scan(self) -> None:
        """A Scan ended without an exit: one more place looked from."""
        self.empty_scans += 1

    def walls_robot(self) -> tuple[np.ndarray, np.ndarray]:
        """The last scan's fitted wall segments (end points p0, p1) in the robot frame at the current pose."""
        f = self.wm.features
        if f is None or len(f.segments) == 0:
            return np.zeros((0, 2)), np.zeros((0, 2))
        seg = f.segments
        return (odom_to_robot(robot_to_odom(seg.p0, self.wm.scan_pose), self.wm.pose),
                odom_to_robot(robot_to_odom(seg.p1, self.wm.scan_pose), self.wm.pose))

    def reject_exit(self) -> None:
        """The chosen exit was a dead end: never choose it again."""
        for c in (self.tracked_exit(), self.exit_kept):
            if c is not None:
                c.rejected = True
        self.exit_id = None
        self.exit_kept = None

    # ----------------------------------------------------------------- state entry
    def on_enter_Scan(self) -> None:
        self.scan_start_heading = self.wm.heading_unwrapped
        self.scan_seen = []

    def on_enter_Go_To_Exit(self) -> None:
        """Choose the exit to drive to (the world model's best) and keep a copy of it."""
        c = self.wm.exit()
        self.exit_id = None if c is None else c.ident
        self.exit_kept = None if c is None else copy_candidate(c)

    def on_enter_Go_To_Vantage_Point(self) -> None:
        seen = np.vstack(self.scan_seen) if self.scan_seen else np.zeros((0, 2))
        self.vantage = vantage_point(seen, self.wm.pose, self.cfg)
        self.vantage_since_s = self.wm.now_s

    def on_enter_Traverse_Corridor(self) -> None:
        """Start following the corridor: along the chosen exit's normal and at its width, or (from
        Follow_Wall, no exit chosen) along the follower's direction at the width of the walls beside it."""
        c = self.current_exit()
        if c is not None:
            self.corridor_axis, self.corridor_width_m = c.inward.copy(), c.width
        else:
            rot = rotation_matrix(self.wm.pose[2])
            plan = follow_corridor_setpoint(*self.walls_robot(), self.follow.direction, 0.0, self.cfg)
            self.corridor_axis, self.corridor_width_m = rot @ plan.axis, plan.width_m
        self.corridor_seen = False
        self.out_since_s = None
        self.dead_end_since_s = None

    def on_enter_Follow_Wall(self) -> None:
        self.follow_since_s = self.wm.now_s
        self.follow_driven_m = 0.0
        self.follow_last_xy = self.wm.pose[:2].copy()

    # ----------------------------------------------------------------- per-tick plans
    def plan(self) -> None:
        """Fire the first transition whose conditions hold, then write this state's drive request."""
        self.step()
        getattr(self, f"plan_{self.state}")()
        self.out.state = self.state

    def plan_Scan(self) -> None:
        pts = self.wm.points_odom
        if len(pts):
            self.scan_seen.append(pts[:: max(1, len(pts) // self.cfg.scan_memory_points)])
        self.out.drive = DriveRequest(DriveState.ROTATE, rotate_rad_s=self.cfg.scan_rotate_rad_s)

    def plan_Go_To_Exit(self) -> None:
        c = self.current_exit()          # tracked: otherwise this tick's step went back to Scan
        self.out.drive = DriveRequest(DriveState.DRIVE, target=entry_point(c, self.cfg))

    def plan_Traverse_Corridor(self) -> None:
        """The set-point ahead on the centre line of the side walls seen now (:func:`follow_corridor_setpoint`);
        the corridor's direction and width as they show them are kept for the next scan."""
        rot = rotation_matrix(self.wm.pose[2])
        plan = follow_corridor_setpoint(*self.walls_robot(), rot.T @ self.corridor_axis, self.corridor_width_m,
                                        self.cfg)
        self.corridor = plan
        self.corridor_axis = rot @ plan.axis
        if plan.left >= 0 and plan.right >= 0:
            self.corridor_width_m = plan.width_m
        self.corridor_seen = self.corridor_seen or plan.beside
        self.out.drive = DriveRequest(DriveState.DRIVE, target=robot_to_odom(plan.target, self.wm.pose), centre=True)

    def plan_Go_To_Vantage_Point(self) -> None:
        self.out.drive = DriveRequest(DriveState.DRIVE, target=self.vantage)

    def plan_Follow_Wall(self) -> None:
        """Set-point along the wall (:func:`follow_wall_setpoint`); no wall in view: rotate in place to find one
        (the laser does not see behind)."""
        here = self.wm.pose[:2]
        if self.follow_last_xy is not None:
            self.follow_driven_m += float(norm(here - self.follow_last_xy))
        self.follow_last_xy = here.copy()
        rot = rotation_matrix(self.wm.pose[2])
        previous = None if self.follow_direction is None else rot.T @ self.follow_direction
        self.follow = follow_wall_setpoint(*self.walls_robot(), self.cfg, previous)
        if self.follow.target is None:
            self.out.drive = DriveRequest(DriveState.ROTATE,
                                         rotate_rad_s=SIDE_SIGN[self.cfg.follow_side] * self.cfg.scan_rotate_rad_s)
            return
        self.follow_direction = rot @ self.follow.direction
        self.out.drive = DriveRequest(DriveState.DRIVE, target=robot_to_odom(self.follow.target, self.wm.pose))

    def plan_Finished(self) -> None:
        self.out.drive = DriveRequest(DriveState.STOP)


def build_machine(model: EscapePlanning, graph: bool = False) -> Machine:
    """The escape planning machine on ``model``; ``graph=True``: a GraphMachine from the same data."""
    return make_machine(model, STATES, TRANSITIONS, INITIAL, "escape room planning", graph)
