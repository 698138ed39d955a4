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
that it is given up (a corner the laser cannot see into), so the skill
always ends:
SUCCESS once no frontier is left. At most ``max_room_looks`` frontier looks
are spent in one room; what is left then is given up too. A look counts
once it has ended (faced and settled, or no way to the viewpoint): one cut
short because the planning left the room scan (a door found on the way, in
a hallway with many doors) has looked at nothing.

In the hallway, an opening with one post that the monitoring has not decided
yet (a door at a corner of the hallway, or the bend of an L, which look
alike along the hallway) is looked through first, once each, from the
viewpoint the monitoring gives (``HospitalModel.corner_looks``: before its
middle), facing through it; such a look is no frontier look and is never
given up as one. The hallway may spend ``max_hallway_looks`` frontier looks.

A viewpoint for frontier ``f``: among the planning cells the robot can reach
with clearance ``frontier_clearance_m``, the one minimising
``cost(c) + 2 |d(c, f) - frontier_view_m|``, with ``cost`` the path cost from
the robot: a close, reachable place about ``frontier_view_m`` from it, and
of those, the best that sees the frontier over the map (no occupied cell
on the line between them: :class:`Sight`), so that a cabinet is looked
past, not at.

The phases are a declared machine (:data:`EXPLORE`, drawn in
``diagrams/skill-explore.*``; how a tick runs through it:
:mod:`pico_bt.tasks.hospital.skills.phased`): ``look`` (all round, skipped in
a room looked at before), ``choose`` (the nearest frontier and its
viewpoint, or ``explored``), ``go`` (to the viewpoint), ``face`` (the
frontier), ``settle`` (stand still while the new view's scans arrive), then
``choose`` again on the next tick: the frontier still there is looked at once
more from close by, or given up.
"""
from __future__ import annotations

import numpy as np

from pico_bt.common.frames import norm, norms
from pico_bt.common.machines import Declaration
from pico_bt.control.request import DriveRequest, DriveState
from pico_bt.mapping.grid import OccupancyGrid
from pico_bt.navigation.planner import DistanceField
from pico_bt.tasks.hospital.model import HALLWAY, Room
from pico_bt.tasks.hospital.skills import SkillContext, SkillStatus
from pico_bt.tasks.hospital.skills.basic import LookAround, TurnTo, Wait, heading_to
from pico_bt.tasks.hospital.skills.goto import GoTo, planning_barriers
from pico_bt.tasks.hospital.skills.phased import CHECK, DONE, NEXT_TICK, PhasedSkill

#: seconds to stand still after facing a frontier, so that scans of the new view arrive
_SETTLE_S = 0.3

EXPLORE = Declaration(
    title="explore (skill)",
    states=["look", "choose", "go", "face", "settle", "explored"],
    initial="look",
    transitions=[
        {"trigger": CHECK, "source": "look", "dest": "choose", "conditions": ["looked_before"]},
        {"trigger": DONE, "source": "look", "dest": "choose", "conditions": ["looked_round"], "after": "mark_looked"},
        {"trigger": DONE, "source": "choose", "dest": "go", "conditions": ["frontier_picked"]},
        {"trigger": DONE, "source": "choose", "dest": "explored", "unless": ["frontier_picked"]},
        {"trigger": DONE, "source": "go", "dest": "face", "conditions": ["at_viewpoint"]},
        {"trigger": NEXT_TICK, "source": "go", "dest": "choose",
         "conditions": ["no_way_to_viewpoint", "looking_through_opening"],
         "before": ["note_no_way_through", "mark_opening_looked"]},
        {"trigger": NEXT_TICK, "source": "go", "dest": "choose", "conditions": ["no_way_to_viewpoint"],
         "before": ["give_up_unreachable", "count_look"]},
        {"trigger": DONE, "source": "face", "dest": "settle", "conditions": ["faced"]},
        {"trigger": NEXT_TICK, "source": "settle", "dest": "choose",
         "conditions": ["settled", "looking_through_opening"], "before": "mark_opening_looked"},
        {"trigger": NEXT_TICK, "source": "settle", "dest": "choose",
         "conditions": ["settled", "frontier_still_there", "can_look_closer"],
         "before": ["ask_for_closer_look", "count_look"]},
        {"trigger": NEXT_TICK, "source": "settle", "dest": "choose", "conditions": ["settled", "frontier_still_there"],
         "before": ["give_up_still_there", "count_look"]},
        {"trigger": NEXT_TICK, "source": "settle", "dest": "choose", "conditions": ["settled"], "before": "count_look"},
    ],
    outcomes={"explored": "success"},
)


def viewpoint(field: DistanceField, frontier: np.ndarray, view_m: float, clearance_m: float,
              within_m: float = np.inf, sight: Sight | None = None) -> tuple[np.ndarray, float] | None:
    """(viewpoint [m], its score) for ``frontier`` on a distance field from the robot (see the module docstring),
    among the cells nearer to it than ``within_m``; with ``sight``, the best-scoring one of them that sees the
    frontier (:class:`Sight`), the best of all if none of the ``sight.checks`` best does."""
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
    if sight is not None:
        best = np.argsort(score, kind="stable")[:sight.checks]
        clear = sight.clear(xy[best], frontier)
        if clear.any():
            i = int(best[int(np.argmax(clear))])
    return xy[i], float(score[i])


class Sight:
    """Lines of sight on the occupancy grid: a viewpoint sees a frontier when no occupied cell lies on the line
    between them, sampled a cell apart, but for the last ``margin_m`` at the frontier (a frontier runs along
    the wall it meets). A viewpoint behind a cabinet looks at the cabinet's side, and a frontier looked at
    from there twice is given up while still unseen."""

    def __init__(self, grid: OccupancyGrid, margin_m: float, checks: int) -> None:
        self.grid, self.margin_m, self.checks = grid, margin_m, checks

    def clear(self, xy: np.ndarray, target: np.ndarray) -> np.ndarray:
        """Per point of ``xy`` (N, 2) [m]: is the line from it to ``target`` [m] free of occupied cells?"""
        d = target[None, :] - xy
        length = norms(d)
        span = np.maximum(length - self.margin_m, 0.0)
        k = max(2, int(np.ceil(float(span.max(initial=0.0)) / self.grid.cell)) + 1)
        f = np.linspace(0.0, 1.0, k)
        u = d / np.maximum(length, 1e-9)[:, None]
        pts = xy[:, None, :] + (f[None, :, None] * span[:, None, None]) * u[:, None, :]
        hit = self.grid.state_at(pts.reshape(-1, 2)).reshape(len(xy), k) > 0
        return ~hit.any(axis=1)


class Explore(PhasedSkill):
    """Explore the current room (see the module docstring)."""

    name = "explore"
    MACHINE = EXPLORE

    def __init__(self) -> None:
        self.sub: LookAround | GoTo | TurnTo | Wait | None = None
        self.sub_status = SkillStatus.RUNNING         # how the sub-skill's step went this tick
        self.frontier: np.ndarray | None = None
        self.pick: tuple[np.ndarray, np.ndarray] | None = None   # this tick's choice: (frontier, viewpoint)
        self.close = False                       # the look under way is the close one
        self.look_closer: np.ndarray | None = None   # a frontier that outlived the last look, from afar
        self.corner: int | None = None           # the undecided opening being looked through (its ident)
        self.room: Room | None = None            # the room the robot is in, this tick
        super().__init__()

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
        sight = Sight(ctx.hm.grid, hc.frontier_sight_margin_m, hc.frontier_sight_checks)
        if self.look_closer is not None:       # the frontier that outlived the last look, from close by
            d = norms(fronts - self.look_closer)
            self.look_closer = None
            i = int(d.argmin())
            if d[i] <= hc.frontier_blacklist_m and field is not None:
                # from closer than the first look, or the second look sees what the first saw
                vp = viewpoint(field, fronts[i], hc.frontier_close_view_m, hc.frontier_clearance_m,
                               within_m=hc.frontier_view_m - hc.frontier_close_view_m, sight=sight)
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
            vp = None if field is None else viewpoint(field, f, hc.frontier_view_m, hc.frontier_clearance_m,
                                                      sight=sight)
            if vp is None:
                room.given_up.append(f.copy())       # nowhere to look at it from
                continue
            if best is None or vp[1] < best[2]:
                best = (f, vp[0], vp[1])
        return None if best is None else (best[0], best[1])

    def _corner(self, ctx: SkillContext) -> int | None:
        """The nearest undecided opening with one post not looked through yet (its ident), or None."""
        hm = ctx.hm
        if not hm.corner_looks:
            return None
        here = ctx.wm.pose[:2]
        return min(hm.corner_looks, key=lambda k: float(norm(hm.corner_looks[k][0] - here)))

    def _note(self, ctx: SkillContext, room, what: str) -> None:
        """The planning log's line on the frontier under way."""
        ctx.note(f"{room.name}: frontier at ({self.frontier[0]:.1f}, {self.frontier[1]:.1f}) {what}")

    def begin_tick(self, ctx: SkillContext) -> None:
        self.room = ctx.hm.room(ctx.hm.current_room)

    # ----------------------------------------------------------------- conditions
    def looked_before(self, ctx: SkillContext) -> bool:
        """The room was looked at all round before (the robot is back from another room)."""
        return self.room.looked

    def looked_round(self, ctx: SkillContext) -> bool:
        """The look all round has turned its full turn."""
        return self.sub_status is not SkillStatus.RUNNING

    def frontier_picked(self, ctx: SkillContext) -> bool:
        """A frontier is left that some reachable viewpoint sees."""
        return self.pick is not None

    def at_viewpoint(self, ctx: SkillContext) -> bool:
        """The drive to the frontier's viewpoint has arrived."""
        return self.sub_status is SkillStatus.SUCCESS

    def no_way_to_viewpoint(self, ctx: SkillContext) -> bool:
        """The drive to the frontier's viewpoint failed."""
        return self.sub_status is SkillStatus.FAILURE

    def looking_through_opening(self, ctx: SkillContext) -> bool:
        """The look under way is through an undecided opening with one post, not at a frontier."""
        return self.corner is not None

    def faced(self, ctx: SkillContext) -> bool:
        """The turn to face the frontier has ended."""
        return self.sub_status is not SkillStatus.RUNNING

    def settled(self, ctx: SkillContext) -> bool:
        """The robot has stood still facing the frontier for the settle time."""
        return self.sub_status is not SkillStatus.RUNNING

    def frontier_still_there(self, ctx: SkillContext) -> bool:
        """A frontier of the room lies within ``frontier_blacklist_m`` of the one just looked at."""
        hc = ctx.cfg.hospital
        return any(norm(np.asarray(f) - self.frontier) <= hc.frontier_blacklist_m for f in self.room.frontiers)

    def can_look_closer(self, ctx: SkillContext) -> bool:
        """The look was from afar, and a close look (``frontier_close_view_m < frontier_view_m``) is configured."""
        hc = ctx.cfg.hospital
        return not self.close and hc.frontier_close_view_m < hc.frontier_view_m

    # ----------------------------------------------------------------- changes of phase
    def mark_looked(self, ctx: SkillContext) -> None:
        self.room.looked = True

    def give_up_unreachable(self, ctx: SkillContext) -> None:
        self.room.given_up.append(self.frontier.copy())
        self._note(ctx, self.room, "given up: the drive to a place to look from failed")

    def ask_for_closer_look(self, ctx: SkillContext) -> None:
        """The frontier outlived a look from afar: the next choice looks at it from close by."""
        self.look_closer = self.frontier.copy()
        self._note(ctx, self.room, "still there after a look: looking from closer")

    def mark_opening_looked(self, ctx: SkillContext) -> None:
        """The look through the opening has ended (settled, or no way to its viewpoint): the monitoring offers
        it again only for its second look (a look cut short, the planning leaving the hallway's scan on the
        way, has looked at nothing and is offered again)."""
        ctx.hm.corner_looked.append(0.5 * (self.pick[0] + self.pick[1]))

    def note_no_way_through(self, ctx: SkillContext) -> None:
        self._note(ctx, self.room, "given up: the drive to a place to look through it from failed")

    def give_up_still_there(self, ctx: SkillContext) -> None:
        """Looked at from close by (or no close look) and still there: a corner the laser cannot see into."""
        self.room.given_up.append(self.frontier.copy())
        self._note(ctx, self.room, "given up: still there after a look at it")

    def count_look(self, ctx: SkillContext) -> None:
        """A frontier look has ended (it counts towards ``max_room_looks``)."""
        self.room.looks += 1

    def on_enter_choose(self, ctx: SkillContext) -> None:
        self.sub, self.corner = None, None

    def on_enter_go(self, ctx: SkillContext) -> None:
        self.frontier, goal = self.pick
        if self.corner is None:
            self.sub = GoTo(goal, tolerance_m=0.2)
        else:
            self.sub = GoTo(goal, tolerance_m=0.2, nearest_within_m=ctx.cfg.hospital.entry_search_m)

    def on_enter_face(self, ctx: SkillContext) -> None:
        self.sub = TurnTo(heading_to(ctx.wm.pose[:2], self.frontier), 0.2)

    def on_enter_settle(self, ctx: SkillContext) -> None:
        self.sub = Wait(_SETTLE_S)

    def on_enter_explored(self, ctx: SkillContext) -> None:
        ctx.out.drive = DriveRequest(DriveState.STOP)
        self.why = "every wall seen"

    # ----------------------------------------------------------------- per-tick work
    def plan_look(self, ctx: SkillContext) -> None:
        """Turn ``look_turn_rad`` in place."""
        hc = ctx.cfg.hospital
        if self.sub is None:
            self.sub = LookAround(hc.look_turn_rad, hc.look_rate_rad_s)
        self.sub_status = self.sub.step(ctx)
        self.why = f"looking around: {self.sub.why}"

    def plan_choose(self, ctx: SkillContext) -> None:
        """In the hallway, an undecided opening with one post to look through first; else, with
        ``max_room_looks`` (``max_hallway_looks``) spent, give up the frontiers left; then pick the nearest one
        (or none)."""
        hc, room = ctx.cfg.hospital, self.room
        corner = self._corner(ctx) if room.ident == HALLWAY else None
        if corner is not None:
            goal, face = ctx.hm.corner_looks[corner]
            self.corner, self.pick, self.frontier = corner, (face, goal), face
            self._note(ctx, room, "is seen through an opening with one post: looking through it")
            return
        limit = hc.max_hallway_looks if room.ident == HALLWAY else hc.max_room_looks
        if room.looks >= limit and room.frontiers:
            ctx.note(f"{room.name}: {len(room.frontiers)} frontier(s) left unseen, given up "
                     f"after {room.looks} looks (max_room_looks, max_hallway_looks)")
            room.given_up.extend(np.asarray(f, float).copy() for f in room.frontiers)
            room.frontiers = []
        self.pick = self._choose(ctx)

    def plan_go(self, ctx: SkillContext) -> None:
        """Drive to the viewpoint."""
        self.sub_status = self.sub.step(ctx)
        self.why = f"to look at ({self.frontier[0]:.1f}, {self.frontier[1]:.1f}): {self.sub.why}"

    def plan_face(self, ctx: SkillContext) -> None:
        """Turn to face the frontier."""
        self.sub_status = self.sub.step(ctx)
        self.why = f"facing the frontier: {self.sub.why}"

    def plan_settle(self, ctx: SkillContext) -> None:
        """Stand still while the new view's scans arrive."""
        self.sub_status = self.sub.step(ctx)
        if self.sub_status is SkillStatus.RUNNING:
            self.why = "looking"
