"""An opening's two ends, read from the map: a wall end (a post), a wall that goes on, the corner of a solid.

Perception finds an opening in one scan; what its ends are is decided here
from the map, which holds every viewpoint so far: the merged walls (fitted
lines of all the scans that saw them) and the occupancy grid. For an
opening with ends ``a``, ``b`` and unit normal ``n`` from its near side
(the room it belongs to) to its far side, let ``u_e`` be the unit direction
from the other end to end ``e`` (out of the opening at ``e``). At each end:

* **along**: a merged wall runs on along the opening's line beyond ``e``
  (points ``e + s u_e`` at three ``s`` from ``post_probe_near_m`` to
  ``post_probe_far_m``, within
  ``post_wall_tolerance_m`` of a wall parallel to ``u_e``, at least two of
  three): ``e`` is a *post*, the end of the wall the opening sits in. An
  opening with a post at only one end is a *one-post* opening: its other
  side is a wall that goes on across its line (a door flush with a corner,
  or the bend of an L hallway); with a post at both ends it is a two-post
  opening.
* **solid**: a merged wall runs from the post into the far side (points
  ``e + s n``, the same three ``s``, all within
  ``post_wall_tolerance_m`` of a wall parallel to ``n``, tried at a few
  offsets along the line, as a post is placed up to a few centimetres off):
  the post is the corner of something solid, a cabinet's or a convex corner
  of the building, and no door's post: a door's jamb is only as thick as
  its wall (the simulator's walls have none).
* **face free**: most of the points ``e + t u_e - s n`` (``t``, ``s`` the
  same three distances) are free: the post's wall has the near side's free
  space along it, as a wall between two rooms has; a cabinet's side face,
  the cabinet standing on the near side, has the cabinet behind it.
* **wall run**: how far the post's own wall runs on along the opening's
  line from the post: a cabinet's face at most 1.2 m, a building's wall
  beside a door mostly more.
* **edge wall**: a merged wall at least ``corner_edge_wall_m`` long lies on
  the perpendicular through ``e`` on the far side, starting within
  ``door_max_width_m`` of it: the line of a wall that bounds the far side
  right at the post, as the inner wall of an L hallway's second leg bounds
  it at the bend's inner corner (also when a door at that corner leaves a
  gap between the corner and the wall); a cabinet standing by a door's post
  in the room behind it has a shorter face there.
* **room behind**: the free cells of the far side, 4-connected to the cells
  just behind the opening's middle within ``corner_behind_m`` of it without
  crossing a merged wall, the opening's line or ``barriers``, reach at least
  ``corner_behind_lateral_m`` past the post along the opening's line
  (``corner_behind_cells`` of them): the far side's free space runs on
  behind the wall the post ends, as a room's does behind its door's wall
  (rooms are wider than their doors), and an L's second leg never does (its
  inner wall starts at the corner).

Everything is in the start frame [m]; the tests return False where the map
does not know (unknown cells are not free, an unmapped wall is no wall), so
evidence for either answer accumulates as the robot sees more.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from pico_bt.common.frames import norms
from pico_bt.mapping.grid import OccupancyGrid
from pico_bt.tasks.hospital.config import HospitalConfig
from pico_bt.tasks.hospital.monitoring.rooms import Region, draw_barriers

#: a wall is parallel to a direction within this angle [rad]
_PARALLEL_RAD = np.radians(25.0)
#: offsets along the opening's line (towards +u_e) at which a solid corner is looked for [m]: the post may be
#: placed a few centimetres short of the true corner (inside its wall) or past it
_SOLID_OFFSETS_M = (-0.1, -0.05, 0.0, 0.05)


@dataclass
class OpeningEnds:
    """What the map says of an opening's ends: ``post[k]`` (end ``k`` of ``(a, b)`` ends a wall along the
    opening), and the one-post opening's post index (None: two posts, or no post seen)."""

    post: tuple[bool, bool]

    @property
    def one_post(self) -> int | None:
        if self.post[0] != self.post[1]:
            return 0 if self.post[0] else 1
        return None


def near_parallel_wall(walls: np.ndarray, pts: np.ndarray, direction: np.ndarray, tol_m: float) -> np.ndarray:
    """Per point (N,): does a wall (W, 4) parallel to ``direction`` (within 25 degrees) pass within ``tol_m``?

    Distance to a segment ``p + w q``: ``|p' + clip(w, 0, 1) q|`` with ``p' = p - x``, ``w = -p' . q / |q|^2``.
    """
    pts = np.asarray(pts, float).reshape(-1, 2)
    w = np.asarray(walls, float).reshape(-1, 4)
    if not len(w) or not len(pts):
        return np.zeros(len(pts), bool)
    q = w[:, 2:] - w[:, :2]
    length = np.maximum(norms(q), 1e-9)
    d = np.asarray(direction, float) / max(float(np.hypot(*direction)), 1e-9)
    parallel = np.abs(q @ d) / length >= np.cos(_PARALLEL_RAD)
    if not parallel.any():
        return np.zeros(len(pts), bool)
    p0, q = w[parallel, :2], q[parallel]
    rel = p0[None, :, :] - pts[:, None, :]                                   # (N, W, 2)
    t = np.clip(-np.einsum("nwj,wj->nw", rel, q) / np.maximum((q * q).sum(axis=1), 1e-12), 0.0, 1.0)
    dist = norms(rel + t[..., None] * q[None, :, :])
    return dist.min(axis=1) <= tol_m


def wall_across(walls: np.ndarray, a: np.ndarray, b: np.ndarray, cfg: HospitalConfig) -> float:
    """How much [m] of opening ``a``-``b``'s line, ``post_probe_near_m`` from each end aside, lies on a merged
    wall (W, 4) parallel to it (within ``post_wall_tolerance_m``, sampled every ``post_wall_tolerance_m``).

    A door's line is open between its posts, so no wall runs along it; a wall that does is one the map holds
    from other viewpoints, and this sighting saw across it: the wall beside a door seen at a grazing angle
    from far away, or a stretch in the shadow of a cabinet, the scan's gap running from the door's post to the
    cabinet's corner. (The grid is no judge here: the beams' free polygons wear a thin wall seen at a grazing
    angle to free cells; the merged walls, fitted lines of every scan that saw them, keep it.)
    """
    a, b = np.asarray(a, float), np.asarray(b, float)
    length = float(np.hypot(*(b - a)))
    inner = length - 2.0 * cfg.post_probe_near_m
    if inner <= 0.0:
        return 0.0
    step = cfg.post_wall_tolerance_m
    u = (b - a) / length
    s = cfg.post_probe_near_m + np.arange(0.5 * step, inner, step)
    on = near_parallel_wall(walls, a[None, :] + s[:, None] * u[None, :], u, cfg.post_wall_tolerance_m)
    return float(on.sum()) * step


#: the spacing [m] of the points probed along a post's wall
_ALONG_STEP_M = 0.05


def _probe(cfg: HospitalConfig) -> np.ndarray:
    """The three distances [m] from an end at which walls are probed."""
    return np.linspace(cfg.post_probe_near_m, cfg.post_probe_far_m, 3)


def _outward(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit directions out of the opening at ``a`` (from ``b`` to ``a``) and at ``b``."""
    u = (b - a) / max(float(np.hypot(*(b - a))), 1e-9)
    return -u, u


def opening_ends(walls: np.ndarray, a: np.ndarray, b: np.ndarray, cfg: HospitalConfig) -> OpeningEnds:
    """Which ends of opening ``a``-``b`` [m] end a merged wall (W, 4) running on along its line (see the module
    docstring)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    post = []
    for e, u in zip((a, b), _outward(a, b)):
        pts = e[None, :] + _probe(cfg)[:, None] * u[None, :]
        post.append(int(near_parallel_wall(walls, pts, u, cfg.post_wall_tolerance_m).sum()) >= 2)
    return OpeningEnds((post[0], post[1]))


def solid_corner(walls: np.ndarray, e: np.ndarray, u: np.ndarray, n: np.ndarray, cfg: HospitalConfig) -> bool:
    """Does a merged wall run from post ``e`` into the far side (along ``n``)? ``u``: out of the opening at
    ``e``. See the module docstring."""
    s = _probe(cfg)
    for off in _SOLID_OFFSETS_M:
        pts = e[None, :] + off * u[None, :] + s[:, None] * n[None, :]
        if near_parallel_wall(walls, pts, n, cfg.post_wall_tolerance_m).all():
            return True
    return False


def _along(walls: np.ndarray, e: np.ndarray, u: np.ndarray, reach_m: float) -> tuple[np.ndarray, np.ndarray]:
    """The points every 5 cm from 0.05 m to ``reach_m`` along ``u`` from post ``e``: their distances [m] and
    which lie within 6 cm of a merged wall parallel to ``u``."""
    s = np.arange(_ALONG_STEP_M, reach_m + 1e-9, _ALONG_STEP_M)
    return s, near_parallel_wall(walls, e[None, :] + s[:, None] * u[None, :], u, 0.06)


def wall_run(walls: np.ndarray, e: np.ndarray, u: np.ndarray, reach_m: float) -> float:
    """How far [m] the merged wall that post ``e`` ends runs along ``u`` from it (:func:`_along`, up to the
    first gap), at most ``reach_m``."""
    s, on = _along(walls, e, u, reach_m)
    gap = np.flatnonzero(~on)
    return float(s[gap[0] - 1]) if len(gap) and gap[0] > 0 else (0.0 if len(gap) else float(s[-1]))


def wall_line(walls: np.ndarray, e: np.ndarray, u: np.ndarray, reach_m: float) -> float:
    """How much [m] of the line from post ``e`` along ``u``, within ``reach_m``, lies on merged walls parallel to
    ``u`` (:func:`_along`), gaps included: a cabinet standing against the wall by a door's post hides a stretch
    of the wall, which runs on beyond it on the same line."""
    return float(_along(walls, e, u, reach_m)[1].sum()) * _ALONG_STEP_M


def edge_wall(walls: np.ndarray, e: np.ndarray, u: np.ndarray, n: np.ndarray, cfg: HospitalConfig) -> bool:
    """Does a merged wall at least ``corner_edge_wall_m`` long lie on the perpendicular through ``e`` on the far
    side, starting within ``door_max_width_m`` of it (see the module docstring)? Points every 5 cm along
    ``e + s n`` (tried at a few offsets along the opening's line): the first one on a wall parallel to ``n``
    lies within the door width, and those on such walls from there on add up to the length. A cabinet standing
    by the post, in the room behind a door, has a shorter face there."""
    step = 0.05
    s = np.arange(0.1, cfg.door_max_width_m + cfg.corner_edge_wall_m + 1e-9, step)
    need = int(np.ceil(cfg.corner_edge_wall_m / step))
    for off in _SOLID_OFFSETS_M:
        pts = e[None, :] + off * u[None, :] + s[:, None] * n[None, :]
        on = near_parallel_wall(walls, pts, n, cfg.post_wall_tolerance_m)
        first = np.flatnonzero(on)
        if len(first) and s[first[0]] <= cfg.door_max_width_m and int(on[first[0]:].sum()) >= need:
            return True
    return False


def room_behind(grid: OccupancyGrid, walls: np.ndarray, barriers: np.ndarray, a: np.ndarray, b: np.ndarray,
                n: np.ndarray, post: int, cfg: HospitalConfig) -> bool:
    """Does the far side's free space run on past post ``post`` (0: ``a``, 1: ``b``) behind its wall (see the
    module docstring)? ``barriers`` (B, 4) [m]: other openings and doors, not crossed either."""
    a, b, n = np.asarray(a, float), np.asarray(b, float), np.asarray(n, float)
    mid = 0.5 * (a + b)
    reach = cfg.corner_behind_m
    win = grid.window_around(np.array([mid - reach, mid + reach]))
    if win.empty():
        return False
    lines = np.vstack([np.asarray(walls, float).reshape(-1, 4), np.asarray(barriers, float).reshape(-1, 4),
                       np.concatenate([a, b])[None]])
    open_ = (grid.free(win) & ~draw_barriers(win.shape, grid, win, lines)).astype(np.uint8)
    # start from the free cells just behind the opening's middle third
    starts = mid[None, :] + np.linspace(-1 / 6, 1 / 6, 5)[:, None] * (b - a)[None, :] + 0.15 * n[None, :]
    rc = grid.index(starts) - np.array([win.i0, win.j0])
    ok = (rc[:, 0] >= 0) & (rc[:, 0] < win.shape[0]) & (rc[:, 1] >= 0) & (rc[:, 1] < win.shape[1])
    rc = rc[ok]
    rc = rc[open_[rc[:, 0], rc[:, 1]] > 0]
    if not len(rc):
        return False
    fill = np.zeros((open_.shape[0] + 2, open_.shape[1] + 2), np.uint8)
    for r, c in rc:
        if not fill[r + 1, c + 1]:
            cv2.floodFill(open_, fill, (int(c), int(r)), 1, 0, 0,
                          4 | cv2.FLOODFILL_MASK_ONLY | cv2.FLOODFILL_FIXED_RANGE | (1 << 8))
    reached = fill[1:-1, 1:-1].astype(bool)
    i, j = np.nonzero(reached)
    xy = grid.centre(i + win.i0, j + win.j0)
    e, u = (a, _outward(a, b)[0]) if post == 0 else (b, _outward(a, b)[1])
    rel = xy - e[None, :]
    beyond = (rel @ u >= cfg.corner_behind_lateral_m) & (rel @ n > 0.05) & (norms(rel) <= reach)
    return int(beyond.sum()) >= cfg.corner_behind_cells


def face_free(grid: OccupancyGrid, e: np.ndarray, u: np.ndarray, n: np.ndarray, cfg: HospitalConfig,
              region: Region | None = None) -> bool:
    """Is the near face of the wall that post ``e`` ends (running along ``u`` from it) free space: most of the
    points ``e + t u - s n``, ``t`` and ``s`` the three probe distances, known free? With ``region``, free space of
    that region: most of the points lie in it (a room's free space seen behind the wall, through its own door, is
    not the hallway's)."""
    s = _probe(cfg)
    pts = (e[None, None, :] + s[:, None, None] * u[None, None, :] - s[None, :, None] * n[None, None, :]).reshape(-1, 2)
    if region is not None:
        return int(region.contains(grid, pts).sum()) * 2 > len(pts)
    return int((grid.state_at(pts) < 0).sum()) * 2 > len(pts)


def solid_post(walls: np.ndarray, a: np.ndarray, b: np.ndarray, n: np.ndarray, cfg: HospitalConfig,
               grid: OccupancyGrid | None = None) -> bool:
    """Is opening ``a``-``b`` [m] (normal ``n`` into its far side) a one-post opening whose post is no wall's end
    between two spaces (see the module docstring): a solid's corner (a face runs from it into the far side),
    or, with the ``grid``, the end of a wall whose near face is not free (a cabinet's side face, the cabinet on
    the near side)? Such an opening is the gap between a cabinet and a wall, or between the convex corner of the
    building and a wall, not a door."""
    a, b, n = np.asarray(a, float), np.asarray(b, float), np.asarray(n, float)
    post = opening_ends(walls, a, b, cfg).one_post
    if post is None:
        return False
    e, u = (a, _outward(a, b)[0]) if post == 0 else (b, _outward(a, b)[1])
    return solid_corner(walls, e, u, n, cfg) or (grid is not None and not face_free(grid, e, u, n, cfg))


def post_and_direction(a: np.ndarray, b: np.ndarray, post: int) -> tuple[np.ndarray, np.ndarray]:
    """End ``post`` (0: ``a``, 1: ``b``) of an opening and the unit direction out of the opening there."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return (a, _outward(a, b)[0]) if post == 0 else (b, _outward(a, b)[1])
