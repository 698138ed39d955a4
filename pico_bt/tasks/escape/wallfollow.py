"""Following walls: along one wall at a set distance (the perimeter), or between two (a corridor).

Pure functions on the total-least-squares wall segments perception fits
(robot frame, end points ``p0 -> p1``), so both followers work at every wall
orientation and tell a corner from a far wall, an opening from a corner, by
geometry, not by the three booleans that fooled the 2018 follower.

* :func:`follow_wall_setpoint`: the escape machine's ``Follow_Wall`` (its
  fallback when no exit is in view). It follows the perimeter at its set
  distance through inward corners (turn onto the wall ahead) and outward
  corners (go round the wall's end), and where the free space beside the
  followed wall narrows to a passage (an exit flush with a room corner, a
  corridor) it keeps to the middle of it: so it turns into every opening it
  passes, and drives down the corridor behind.
* :func:`follow_corridor_setpoint`: the escape machine's
  ``Traverse_Corridor``: the set-point ahead on the centre line of the side
  walls seen now, the corridor's direction and width re-measured from them
  every scan (a corridor that turns is followed as it turns).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pico_bt.common.frames import columns, norm, norms
from pico_bt.common.geometry import segment_distances
from pico_bt.tasks.escape.config import EscapeConfig

#: which way the travel direction lies from a wall's normal: t = side * R(+90 deg) n
SIDE_SIGN: dict[str, float] = {"right": 1.0, "left": -1.0}
#: numerical guard, not a tunable: walls within ~3 deg of parallel (|n1 x n2| below this) do not form a corner
PARALLEL_SIN = 0.05


@dataclass
class WallFollowPlan:
    """One tick of :func:`follow_wall_setpoint`, in the robot frame at the current pose.

    ``case``: ``along`` (follow the wall), ``inward corner`` (a wall ahead
    meets the followed one: follow it next), ``outward corner`` (the wall ends
    ahead: go round its end) or ``no wall`` (nothing long enough seen:
    ``target`` is None, look around). ``direction``: unit travel direction
    along the wall now followed; ``wall``: index of that segment (-1: none);
    ``distance_m``: the distance kept from the wall, the set distance or less
    where the free space beside the wall is narrower than twice that.
    """

    case: str
    target: np.ndarray | None = None
    direction: np.ndarray | None = None
    wall: int = -1
    distance_m: float = 0.0


def wall_lines(p0: np.ndarray, p1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals ``n`` (M, 2), pointing away from the robot, and offsets ``c`` (M,) of segment lines.

    ``p0``, ``p1`` are the total-least-squares fits' end points (projected on
    the fitted lines), robot frame, so the line through them is the fitted
    line ``{p : n . p = c}``: ``u = (p1 - p0) / |p1 - p0|``,
    ``n = +-(-u_y, u_x)`` with the sign making ``c = n . p0 >= 0``.
    """
    q = p1 - p0
    u = q / np.maximum(norms(q)[..., None], 1e-12)
    n = columns(-u[:, 1], u[:, 0])
    c = np.einsum("ij,ij->i", n, p0)
    flip = np.where(c < 0, -1.0, 1.0)
    return n * flip[:, None], c * flip


def ray_hits(direction: np.ndarray, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """Distance along the ray ``s t`` (from the robot, unit ``t``) to each segment; inf where it misses.

    Solving ``s t = p0 + w q`` with 2-D cross products ``a x b = a_x b_y - a_y b_x``:
    ``s = (p0 x q) / (t x q)``, ``w = (p0 x t) / (t x q)``; a hit needs
    ``s > 0`` and ``0 <= w <= 1`` (parallel segments, ``t x q = 0``, miss).
    """
    q = p1 - p0
    tx, ty = float(direction[0]), float(direction[1])
    den = tx * q[:, 1] - ty * q[:, 0]
    ok = np.abs(den) > 1e-9
    den = np.where(ok, den, 1.0)
    s = (p0[:, 0] * q[:, 1] - p0[:, 1] * q[:, 0]) / den
    w = (p0[:, 0] * ty - p0[:, 1] * tx) / den
    return np.where(ok & (s > 0) & (w >= 0) & (w <= 1), s, np.inf)


def clip_to_window(p0: np.ndarray, p1: np.ndarray, t: np.ndarray, lo: float, hi: float
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The parts of segments ``p0 p1`` (M, 2) whose along-coordinate ``s = p . t`` lies in ``[lo, hi]``.

    With ``s0 = p0 . t``, ``s1 = p1 . t``, the part is ``p0 + w q`` for
    ``w`` in ``[w_lo, w_hi]``, ``w = (s - s0) / (s1 - s0)`` clipped to [0, 1]
    (a segment square to ``t`` is all in or all out). Returns the clipped end
    points and a mask of the segments that have a part in the window.
    """
    s0, s1 = p0 @ t, p1 @ t
    ds = s1 - s0
    flat = np.abs(ds) < 1e-9
    safe = np.where(flat, 1.0, ds)
    wa, wb = (lo - s0) / safe, (hi - s0) / safe
    w_lo = np.where(flat, 0.0, np.clip(np.minimum(wa, wb), 0.0, 1.0))
    w_hi = np.where(flat, 1.0, np.clip(np.maximum(wa, wb), 0.0, 1.0))
    inside = np.where(flat, (s0 >= lo) & (s0 <= hi), w_hi > w_lo)
    q = p1 - p0
    return p0 + w_lo[:, None] * q, p0 + w_hi[:, None] * q, inside


def travel_directions(n: np.ndarray, side: str) -> np.ndarray:
    """Per wall, the unit travel direction (M, 2) that keeps it on ``side``: ``t = sigma R(+90 deg) n =
    sigma (-n_y, n_x)``, ``sigma = +1`` for the right side, -1 for the left (:data:`SIDE_SIGN`)."""
    return SIDE_SIGN[side] * columns(-n[:, 1], n[:, 0])


def followed_wall(p0: np.ndarray, p1: np.ndarray, t: np.ndarray, long_enough: np.ndarray,
                  previous_direction: np.ndarray | None, cfg: EscapeConfig) -> int:
    """The index of the wall to follow: the nearest long enough one (:func:`segment_distances`), among

    * those whose ``t`` turns at most ``follow_max_turn_rad`` from ``previous_direction``
      (``t . t_prev >= cos(follow_max_turn_rad)``), if any does: the follower never turns back on
      itself, e.g. between two corridor walls;
    * and among those within ``follow_keep_rad`` of it that still run on ahead
      (``max(p0 . t, p1 . t) > 0``), if there is one: the wall being followed is kept until the
      follower turns off it at a corner, however near another wall comes (the wall across an exit
      flush with a corner).
    """
    dist = np.where(long_enough, segment_distances(p0, p1), np.inf)
    if previous_direction is not None:
        prev = np.asarray(previous_direction, float)
        keeps_on = t @ prev >= math.cos(cfg.follow_max_turn_rad)
        if (keeps_on & long_enough).any():
            dist = np.where(keeps_on, dist, np.inf)
        # the wall being followed, still running on ahead, is kept: a nearer wall across is no reason to turn
        runs_on = long_enough & (t @ prev >= math.cos(cfg.follow_keep_rad)) & \
            (np.maximum(np.einsum("ij,ij->i", p0, t), np.einsum("ij,ij->i", p1, t)) > 0.0)
        if runs_on.any():
            dist = np.where(runs_on, dist, np.inf)
    return int(np.argmin(dist))


@dataclass
class Beside:
    """The other walls against the followed one (:func:`walls_beside`): ``meets`` (M,), those that meet it;
    ``width_m``, the free width beside it the nearest bounding wall leaves (inf: none)."""

    meets: np.ndarray
    width_m: float


def walls_beside(p0: np.ndarray, p1: np.ndarray, others: np.ndarray, n_i: np.ndarray, c_i: float,
                 t_i: np.ndarray, s_end: float, cfg: EscapeConfig) -> Beside:
    """The other walls (``others``) placed against the followed one (normal ``n_i``, offset ``c_i``, travel
    direction ``t_i``, far end at ``s_end`` along it).

    Each is placed by its distance from the followed wall's line towards the robot,
    ``h = c_i - n_i . p`` (``h = 0`` on the wall), over its part whose along-coordinate
    ``p . t_i`` lies within ``[-follow_passage_behind_m, follow_corner_m + follow_lookahead_m]``
    (:func:`clip_to_window`); with ``h_lo, h_hi`` the smallest and largest ``h`` of that part:

    - ``h_hi <= follow_wall_tol_m``: on or behind the followed wall's line (its continuation, or
      walls seen through an opening in it): ignored;
    - it crosses that line (``h0 h1 < 0``, at ``w = h0 / (h0 - h1)`` along the part) more than
      ``follow_passage_min_m`` past the followed wall's far end: the far side of an opening there,
      not a wall that meets it: ignored;
    - ``h_lo < follow_passage_min_m``: it reaches the followed wall, or so near it that the robot
      cannot pass between: it ``meets`` it;
    - otherwise it bounds the free space beside the wall: ``width_m = min h_lo`` over these (the far
      wall of a corridor, the far side of an exit flush with a corner, whose wall stops short of
      the followed one).
    """
    q0, q1, inside = clip_to_window(p0, p1, t_i, -cfg.follow_passage_behind_m,
                                    cfg.follow_corner_m + cfg.follow_lookahead_m)
    h0, h1 = c_i - q0 @ n_i, c_i - q1 @ n_i
    h_lo, h_hi = np.minimum(h0, h1), np.maximum(h0, h1)
    crossing = h0 * h1 < 0.0
    w_x = np.where(crossing, h0 / np.where(crossing, h0 - h1, 1.0), 0.0)
    s_x = (q0 + w_x[:, None] * (q1 - q0)) @ t_i                  # where it crosses the followed wall's line
    past_end = crossing & (s_x > s_end + cfg.follow_passage_min_m)
    near = others & inside & (h_hi > cfg.follow_wall_tol_m) & ~past_end
    meets = near & (h_lo < cfg.follow_passage_min_m)
    bounds = near & ~meets
    return Beside(meets, float(h_lo[bounds].min()) if bounds.any() else math.inf)


def inward_corner(p0: np.ndarray, p1: np.ndarray, n: np.ndarray, c: np.ndarray, t: np.ndarray, i: int,
                  meets: np.ndarray, keep: float, cfg: EscapeConfig) -> WallFollowPlan | None:
    """Turn onto a wall ahead that meets the followed one ``i``, or None if there is none.

    The nearest wall that meets it crossing the ray ``s t_i`` at ``s < follow_corner_m``
    (:func:`ray_hits`), wall ``j``, not parallel to it (``|det [n_i; n_j]| > PARALLEL_SIN``), is
    followed next: the path corner ``k`` solves ``n_i . k = c_i - keep, n_j . k = c_j - keep`` and
    ``target = k + L t_j`` (a left turn when following the right wall), ``L = follow_lookahead_m``.
    """
    hits = np.where(meets, ray_hits(t[i], p0, p1), np.inf)
    j = int(np.argmin(hits))
    meet = np.array([n[i], n[j]])
    if hits[j] < cfg.follow_corner_m and abs(np.linalg.det(meet)) > PARALLEL_SIN:
        corner = np.linalg.solve(meet, np.array([float(c[i]) - keep, c[j] - keep]))
        return WallFollowPlan("inward corner", corner + cfg.follow_lookahead_m * t[j], t[j].copy(), j, keep)
    return None


def outward_corner(p0: np.ndarray, p1: np.ndarray, others: np.ndarray, t_i: np.ndarray, i: int,
                   cfg: EscapeConfig) -> WallFollowPlan | None:
    """Go round the followed wall's far end ``e`` when it is near, or None.

    ``e`` is the end of wall ``i`` farthest along ``t_i``; it is near when ``e . t_i < L``
    (``L = follow_lookahead_m``). The free width beyond it, ``g``, is the distance from ``e`` to the
    nearest other wall that reaches past it (``max(p0 . t_i, p1 . t_i) > e . t_i``) and does not
    touch it (more than ``follow_wall_tol_m`` away: not the end's own corner wall). If
    ``g >= follow_passage_min_m``, go round ``e`` on the circle of radius
    ``r = min(follow_distance_m, g / 2)``: ``target = e + r R(-sigma delta) u``, ``u = -e / |e|``
    (from the end towards the robot), ``delta = follow_pivot_rad``. A narrower gap is no way
    through: None, follow on.
    """
    sigma = SIDE_SIGN[cfg.follow_side]
    ends = np.array([p0[i], p1[i]])
    e = ends[int(np.argmax(ends @ t_i))]
    if float(e @ t_i) < cfg.follow_lookahead_m:
        beyond = others & (np.maximum(p0 @ t_i, p1 @ t_i) > float(e @ t_i))
        gap = segment_distances(p0, p1, e)
        gap = np.where(beyond & (gap > cfg.follow_wall_tol_m), gap, np.inf)
        g = float(gap.min()) if len(gap) else math.inf
        if g >= cfg.follow_passage_min_m:
            radius = min(cfg.follow_distance_m, 0.5 * g)
            u = -e / max(float(norm(e)), 1e-9)
            cs, sn = math.cos(-sigma * cfg.follow_pivot_rad), math.sin(-sigma * cfg.follow_pivot_rad)
            target = e + radius * np.array([cs * u[0] - sn * u[1], sn * u[0] + cs * u[1]])
            return WallFollowPlan("outward corner", target, t_i.copy(), i, radius)
    return None


def along_wall(n_i: np.ndarray, c_i: float, t_i: np.ndarray, i: int, keep: float, cfg: EscapeConfig
               ) -> WallFollowPlan:
    """Along wall ``i``: ``target = (c_i - keep) n_i + L t_i``, the point ``L = follow_lookahead_m`` ahead on
    the line at distance ``keep`` from the wall. The holonomic base translates straight at it, so a distance
    error is corrected sideways while driving."""
    return WallFollowPlan("along", (c_i - keep) * n_i + cfg.follow_lookahead_m * t_i, t_i.copy(), i, keep)


def follow_wall_setpoint(p0: np.ndarray, p1: np.ndarray, cfg: EscapeConfig,
                         previous_direction: np.ndarray | None = None) -> WallFollowPlan:
    """The wall follower's set-point from the fitted wall segments ``p0 -> p1`` (M, 2), robot frame.

    A pipeline of pure stages, each with its maths in its docstring:

    1. the walls at least ``follow_min_wall_m`` long (none: ``no wall``, look around), their lines
       (:func:`wall_lines`: normal ``n``, offset ``c``) and the travel directions that keep each on
       ``follow_side`` (:func:`travel_directions`);
    2. the wall to follow, ``i`` (:func:`followed_wall`);
    3. the other walls against it (:func:`walls_beside`): those that meet it, and the free width
       ``w`` beside it, which sets the distance kept, ``keep = min(follow_distance_m, w / 2)``:
       the middle of a passage narrower than twice the set distance;
    4. the first of: an inward corner (:func:`inward_corner`), an outward corner or an opening past
       the wall's end (:func:`outward_corner`), else along the wall (:func:`along_wall`).
    """
    p0, p1 = np.asarray(p0, float).reshape(-1, 2), np.asarray(p1, float).reshape(-1, 2)
    long_enough = norms(p1 - p0) >= max(cfg.follow_min_wall_m, 1e-6)
    if not long_enough.any():
        return WallFollowPlan("no wall")
    n, c = wall_lines(p0, p1)
    t = travel_directions(n, cfg.follow_side)
    i = followed_wall(p0, p1, t, long_enough, previous_direction, cfg)
    others = long_enough.copy()
    others[i] = False
    s_end = float(max(p0[i] @ t[i], p1[i] @ t[i]))                  # the followed wall's far end, along t
    beside = walls_beside(p0, p1, others, n[i], float(c[i]), t[i], s_end, cfg)
    keep = min(cfg.follow_distance_m, 0.5 * beside.width_m)
    plan = inward_corner(p0, p1, n, c, t, i, beside.meets, keep, cfg)
    if plan is None:
        plan = outward_corner(p0, p1, others, t[i], i, cfg)
    if plan is None:
        plan = along_wall(n[i], float(c[i]), t[i], i, keep, cfg)
    return plan


@dataclass
class CorridorPlan:
    """One tick of :func:`follow_corridor_setpoint`, robot frame at the current pose.

    ``target``: the set-point on the corridor's centre line; ``axis``: the
    corridor's direction as its side walls show it now (unit); ``width_m``:
    the distance between the side walls when both are seen (else the width
    it was given); ``left`` / ``right``: indices of the side walls used (-1:
    none on that side); ``beside``: both are seen and both run beside the
    robot (their along-extents cover its position): it is in the corridor,
    not looking into it from outside.
    """

    target: np.ndarray
    axis: np.ndarray
    width_m: float
    left: int = -1
    right: int = -1
    beside: bool = False


def follow_corridor_setpoint(p0: np.ndarray, p1: np.ndarray, axis: np.ndarray, width_m: float,
                             cfg: EscapeConfig) -> CorridorPlan:
    """The corridor's centre line ``L`` ahead, from the side walls seen now (robot frame).

    ``axis`` is the corridor's direction as last known (unit, robot frame) and
    ``width_m`` its width. A side wall is a fitted segment at least
    ``corridor_wall_min_m`` long whose unit direction ``u`` (signed so that
    ``u . axis >= 0``) lies within ``corridor_axis_tol_rad`` of ``axis``,
    whose line passes within ``corridor_side_m`` of the robot and which
    reaches ahead of it (``max(p0 . axis, p1 . axis) > 0``). It lies on the
    left when its normal (from the robot towards it) does, ``axis x n > 0``.
    On each side the wall used is the one whose along-extent covers the
    look-ahead ``L = corridor_lookahead_m``, else the one reaching farthest
    ahead: past a bend, the walls after it, as soon as they are seen there.

    With the foot of the robot on a side wall's line, ``f = c n``, its point
    ``L`` ahead is ``w = f + L u``. Both sides seen: ``target = (w_l + w_r) / 2``,
    the new axis the mean of their directions, and the width the sum of
    their offsets ``c_l + c_r`` (``beside`` when both reach back to the
    robot, ``min(p0 . axis, p1 . axis) <= 0``); one side: ``target = w - (width/2) n`` (half
    the width off that wall); none: ``target = L axis``, straight on.
    """
    axis = np.asarray(axis, float) / max(float(norm(axis)), 1e-12)
    look = cfg.corridor_lookahead_m
    p0, p1 = np.asarray(p0, float).reshape(-1, 2), np.asarray(p1, float).reshape(-1, 2)
    if len(p0) == 0:
        return CorridorPlan(look * axis, axis, width_m)
    q = p1 - p0
    length = norms(q)
    u = q / np.maximum(length, 1e-12)[:, None]
    u *= np.where(u @ axis < 0.0, -1.0, 1.0)[:, None]
    n, c = wall_lines(p0, p1)
    s0, s1 = p0 @ axis, p1 @ axis
    s_lo, s_hi = np.minimum(s0, s1), np.maximum(s0, s1)
    side_wall = ((length >= cfg.corridor_wall_min_m) & (u @ axis >= math.cos(cfg.corridor_axis_tol_rad))
                 & (c <= cfg.corridor_side_m) & (s_hi > 0.0))
    on_left = axis[0] * n[:, 1] - axis[1] * n[:, 0] > 0.0

    def pick(mask: np.ndarray) -> int:
        if not mask.any():
            return -1
        covers = mask & (s_lo <= look) & (s_hi >= look)
        if covers.any():
            return int(np.flatnonzero(covers)[np.argmin(c[covers])])
        return int(np.flatnonzero(mask)[np.argmax(s_hi[mask])])

    left, right = pick(side_wall & on_left), pick(side_wall & ~on_left)
    ahead = {k: c[k] * n[k] + look * u[k] for k in (left, right) if k >= 0}
    if left >= 0 and right >= 0:
        new_axis = u[left] + u[right]
        new_axis /= max(float(norm(new_axis)), 1e-12)
        beside = bool(s_lo[left] <= 0.0 and s_lo[right] <= 0.0)
        return CorridorPlan(0.5 * (ahead[left] + ahead[right]), new_axis, float(c[left] + c[right]), left, right,
                            beside)
    if left >= 0 or right >= 0:
        k = max(left, right)
        return CorridorPlan(ahead[k] - 0.5 * width_m * n[k], u[k].copy(), width_m, left, right)
    return CorridorPlan(look * axis, axis, width_m)
