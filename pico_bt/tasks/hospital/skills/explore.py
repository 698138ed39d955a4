"""See every wall of the room the robot is in: look around, then visit what is left unseen.

The room scan of the 2018 design, made to finish: a look-around first (the
laser sees 4 rad, so a turn of ``look_turn_rad`` sees all round); then, while
the room monitor reports frontiers (free space of the room next to unknown
space, :mod:`pico_bt.tasks.hospital.monitoring.rooms`), the robot drives to a viewpoint for
the nearest one and faces it. A frontier still there after that look is
looked at once more from ``frontier_close_view_m`` (through an opening
that is not a door, say, which a look from the room shows at a grazing
angle only; from a place nearer to it than ``frontier_view_m -
frontier_close_view_m``, so that the second look is not the first again
where a narrow passage makes the nearer places dear), and still there after
that it is given up (a corner the
laser cannot see into), so the skill always ends:
SUCCESS once no frontier is left. At most ``max_room_looks`` frontier looks
are spent in one room; what is left then is given up too. A look counts
once it has ended (faced and settled, or no way to the viewpoint): one cut
short because the planning left the room scan (a door found on the way, in
a hallway with many doors) has looked at nothing.

In the hallway, an opening with one post that the monitoring has not decided
yet (a door at a corner of the hallway, or the bend of an L, which look
alike along the hallway) is looked through first, once each, from the
viewpoint the monitoring gives (``HospitalModel.corner_looks``: before its
middle), facing through it; such a look is no frontier look. The hallway
may spend ``max_hallway_looks`` frontier looks.

A viewpoint for frontier ``f``: among the planning cells the robot can reach
with clearance ``frontier_clearance_m``, the one minimising
``cost(c) + 2 |d(c, f) - frontier_view_m|``, with ``cost`` the path cost from
the robot: a close, reachable place about ``frontier_view_m`` from it.
"""
from __future__ import annotations

import numpy as np

from pico_bt.common.frames import norm, norms
from pico_bt.control.request import DriveRequest, DriveState
from pico_bt.navigation.planner import DistanceField
from pico_bt.tasks.hospital.model import HALLWAY
from pico_bt.tasks.hospital.skills import SkillContext, SkillStatus
from pico_bt.tasks.hospital.skills.basic import LookAround, TurnTo, Wait, heading_to
from pico_bt.tasks.hospital.skills.goto import GoTo, planning_barriers

#: seconds to stand still after facing a frontier, so that scans of the new view arrive
_SETTLE_S = 0.3


def viewpoint(field: DistanceField, frontier: np.ndarray, view_m: float, clearance_m: float,
              within_m: float = np.inf) -> tuple[np.ndarray, float] | None:
    """(viewpoint [m], its score) for ``frontier`` on a distance field from the robot (see the module docstring),
    among the cells nearer to it than ``within_m``."""
    pg = field.grid
    ok = field.reachable() & (pg.coarse >= clearance_m)
    r, c = np.nonzero(ok)
    if len(r) == 0:
        return None
    xy = pg.centre_of(r, c)
    dist = norms(xy - frontier)
    near = dist < within_m
    if not near.any():
        return None
    r, c, xy, dist = r[near], c[near], xy[near], dist[near]
    score = field.cost[r, c] + 2.0 * np.abs(dist - view_m)
    i = int(np.argmin(score))
    return xy[i], float(score[i])


class Explore:
    """Explore the current room (see the module docstring)."""

    name = "explore"

    def __init__(self) -> None:
        self.sub = None
        self.frontier: np.ndarray | None = None
        self.close = False                       # the look under way is the close one
        self.look_closer: np.ndarray | None = None   # a frontier that outlived the last look, from afar
        self.corner: int | None = None           # the undecided opening being looked through (its ident)
        self.phase = "look"
        self.why = ""

    def _choose(self, ctx: SkillContext) -> tuple[np.ndarray, np.ndarray] | None:
        """The nearest frontier (by path cost to its viewpoint) and its viewpoint, or None."""
        room = ctx.hm.room(ctx.hm.current_room)
        if not room.frontiers:
            return None
        hc = ctx.cfg.hospital
        here = ctx.wm.pose[:2]
        fronts = np.asarray(room.frontiers, float)
        pg = ctx.planner.window(np.vstack([here, fronts]), planning_barriers(ctx))
        field = ctx.planner.distances(pg, here)
        if self.look_closer is not None:       # the frontier that outlived the last look, from close by
            d = norms(fronts - self.look_closer)
            self.look_closer = None
            i = int(d.argmin())
            if d[i] <= hc.frontier_blacklist_m and field is not None:
                # from closer than the first look, or the second look sees what the first saw
                vp = viewpoint(field, fronts[i], hc.frontier_close_view_m, hc.frontier_clearance_m,
                               within_m=hc.frontier_view_m - hc.frontier_close_view_m)
                if vp is not None:
                    self.close = True
                    return fronts[i], vp[0]
                room.given_up.append(fronts[i].copy())     # no nearer place to look at it from
                keep = norms(fronts - fronts[i]) > hc.frontier_blacklist_m
                if not keep.any():
                    return None
                fronts = fronts[keep]
        self.close = False
        best = None
        for f in fronts:
            vp = None if field is None else viewpoint(field, f, hc.frontier_view_m, hc.frontier_clearance_m)
            if vp is None:
                room.given_up.append(f.copy())       # nowhere to look at it from
                continue
            if best is None or vp[1] < best[2]:
                best = (f, vp[0], vp[1])
        return None if best is None else (best[0], best[1])

    def _corner(self, ctx: SkillContext) -> int | None:
        """The nearest undecided opening with one post not looked through yet (its ident), or None."""
        hm = ctx.hm
        todo = list(hm.corner_looks)
        if not todo:
            return None
        here = ctx.wm.pose[:2]
        return min(todo, key=lambda k: float(norm(hm.corner_looks[k][0] - here)))

    def _note(self, ctx: SkillContext, room, what: str) -> None:
        """The planning log's line on the frontier under way."""
        ctx.hm.note(ctx.wm.now_s, f"{room.name}: frontier at ({self.frontier[0]:.1f}, {self.frontier[1]:.1f}) {what}")

    def step(self, ctx: SkillContext) -> SkillStatus:
        hc = ctx.cfg.hospital
        room = ctx.hm.room(ctx.hm.current_room)
        if self.phase == "look" and room.looked:          # looked all round before (back from another room)
            self.phase = "choose"
        if self.phase == "look":
            if self.sub is None:
                self.sub = LookAround(hc.look_turn_rad, hc.look_rate_rad_s)
            status = self.sub.step(ctx)
            self.why = f"looking around: {self.sub.why}"
            if status is SkillStatus.RUNNING:
                return status
            room.looked = True
            self.phase, self.sub = "choose", None
        if self.phase == "choose":
            corner = self._corner(ctx) if room.ident == HALLWAY else None
            if corner is not None:
                self.corner, (goal, self.frontier) = corner, ctx.hm.corner_looks[corner]
                ctx.hm.corner_looked.append(0.5 * (self.frontier + goal))
                self._note(ctx, room, "is seen through an opening with one post: looking through it")
                self.phase, self.sub = "go", GoTo(goal, tolerance_m=0.2, nearest_within_m=hc.entry_search_m)
        if self.phase == "choose":
            limit = hc.max_hallway_looks if room.ident == HALLWAY else hc.max_room_looks
            if room.looks >= limit and room.frontiers:
                ctx.hm.note(ctx.wm.now_s, f"{room.name}: {len(room.frontiers)} frontier(s) left unseen, given up "
                                          f"after {room.looks} looks (max_room_looks, max_hallway_looks)")
                room.given_up.extend(np.asarray(f, float).copy() for f in room.frontiers)
                room.frontiers = []
            pick = self._choose(ctx)
            if pick is None:
                ctx.out.drive = DriveRequest(DriveState.STOP)
                self.why = "every wall seen"
                return SkillStatus.SUCCESS
            self.frontier, goal = pick
            self.phase, self.sub = "go", GoTo(goal, tolerance_m=0.2)
        if self.phase == "go":
            status = self.sub.step(ctx)
            self.why = f"to look at ({self.frontier[0]:.1f}, {self.frontier[1]:.1f}): {self.sub.why}"
            if status is SkillStatus.RUNNING:
                return status
            if status is SkillStatus.FAILURE:
                if self.corner is None:
                    room.given_up.append(self.frontier.copy())
                    room.looks += 1
                self._note(ctx, room, "given up: the drive to a place to look from failed")
                self.phase, self.sub, self.corner = "choose", None, None
                return SkillStatus.RUNNING
            self.phase = "face"
            self.sub = TurnTo(heading_to(ctx.wm.pose[:2], self.frontier), 0.2)
        if self.phase == "face":
            status = self.sub.step(ctx)
            self.why = f"facing the frontier: {self.sub.why}"
            if status is SkillStatus.RUNNING:
                return status
            self.phase, self.sub = "settle", Wait(_SETTLE_S)
        if self.phase == "settle":
            if self.sub.step(ctx) is SkillStatus.RUNNING:
                self.why = "looking"
                return SkillStatus.RUNNING
            if self.corner is not None:          # looked through the opening: the monitoring decides
                self.phase, self.sub, self.corner = "choose", None, None
                return SkillStatus.RUNNING
            near = [f for f in room.frontiers
                    if norm(np.asarray(f) - self.frontier) <= hc.frontier_blacklist_m]
            if near and not self.close and hc.frontier_close_view_m < hc.frontier_view_m:
                self.look_closer = self.frontier.copy()      # still there: once more, from close by
                self._note(ctx, room, "still there after a look: looking from closer")
            elif near:                                 # looked from close by and still there: give it up
                room.given_up.append(self.frontier.copy())
                self._note(ctx, room, "given up: still there after a look at it")
            room.looks += 1
            self.phase, self.sub = "choose", None
        return SkillStatus.RUNNING
