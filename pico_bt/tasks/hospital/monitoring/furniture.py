"""Furniture is not architecture: closed boxes in the map, and openings that are no doors.

**Closed boxes.** A cabinet, a bed or a table is a solid box the laser sees
at its height from outside only. Once the robot has seen every face of one
(over time, from more than one viewpoint: a free-standing cabinet shows at
most two faces at a time), its inside is a pocket of unknown cells that no
free cell touches: the faces it saw close it all round, whether it stands
free or against the walls. The building's own unknown never looks so: what
lies beyond its outer walls reaches the edge of the known map, and a room not
entered yet touches free cells at its door, or is a frontier. So a *closed
box* is a 4-connected set of unknown cells of the known window that touches
no free cell (8-neighbours) and not the window's edge, at least
``furniture_min_side_m`` and at most ``furniture_max_side_m`` across; the box
is the pocket grown by ``furniture_face_cells`` cells (its faces), where at
least ``furniture_free_around`` of the ring around it is free (furniture
stands in a room). A box against a wall hides the wall behind it: the
merged walls are carried on behind what hides them (:func:`completed_walls`)
before the pockets are found.

**No door.** A door is an opening in a wall with the room's free space
behind it, and the 2018 rules have no loops: every true door is the only way
between its two sides. An opening tracked as a door, but not passed yet, is
no door when, with the furniture erased from the map (a closed box's cells
count as free; the merged walls that are its faces are no barriers),

* its two sides meet round it: a way at least ``furniture_way_m`` wide (the
  free space eroded by half that; narrower gaps are holes in walls seen at
  grazing angles) leads from its exit point to its entry point without
  crossing it, the walls, or a door already passed. This is the gap between
  a free-standing cabinet and a wall, or between a cabinet and the corner it
  stands in (a room is bounded by its walls, not by what stands in it); or
* what lies behind it is seen all round (no unknown cell touches it) and the
  disc fits nowhere in it: a niche, not a room.

Either must hold in ``door_no_door_checks`` checks in a row (hysteresis: one
scan's noise does not unmake a door). Positions in the start frame [m].
"""
from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from pico_bt.mapping.grid import OccupancyGrid, Window
from pico_bt.tasks.hospital.config import HospitalConfig
from pico_bt.tasks.hospital.model import Door
from pico_bt.tasks.hospital.monitoring.rooms import draw_barriers, mask_contains

_EIGHT = np.ones((3, 3), np.uint8)


@dataclass
class Boxes:
    """The closed boxes found in a window of the map: a mask of their cells (faces included) and outlines."""

    win: Window
    mask: np.ndarray                                       # (rows, cols) bool
    outlines: list[np.ndarray] = field(default_factory=list)   # (4, 2) rectangles [m], start frame
    completions: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))   # completed_walls' pieces used

    @staticmethod
    def none() -> Boxes:
        return Boxes(Window(0, 0, 0, 0), np.zeros((0, 0), bool))

    def contains(self, grid: OccupancyGrid, xy: np.ndarray, grow_cells: int = 0) -> np.ndarray:
        """Per point (N,): does it lie on a box (its cell in the mask, grown by ``grow_cells``)?"""
        return mask_contains(self.mask, self.win, grid, xy, grow_cells)

    def share_on(self, grid: OccupancyGrid, segments: np.ndarray, grow_cells: int = 0) -> np.ndarray:
        """Per segment (S, 4) [m]: the share of nine points along it (ends included) that lie on a box
        (:meth:`contains`)."""
        pts = _nine_points(segments)
        return self.contains(grid, pts.reshape(-1, 2), grow_cells).reshape(pts.shape[:2]).mean(axis=1)


def _nine_points(segments: np.ndarray) -> np.ndarray:
    """Nine points (S, 9, 2) [m] evenly along each segment (S, 4), its ends included."""
    w = np.asarray(segments, float).reshape(-1, 4)
    t = np.linspace(0.0, 1.0, 9)
    return w[:, None, :2] + t[None, :, None] * (w[:, None, 2:] - w[:, None, :2])


def completed_walls(walls: np.ndarray, reach_m: float) -> np.ndarray:
    """The pieces (C, 4) [m] that carry the merged ``walls`` (W, 4) on behind what hides them, at most ``reach_m``.

    A cabinet against a wall hides the wall behind it, and one in a corner the corner: the laser never sees
    them, so the box's pocket of unknown stays open to what lies beyond the wall until the wall is carried
    on. For each pair of walls, with unit directions ``u_i``, ``u_j``:

    * collinear (``|u_i x u_j| < sin 3 deg`` and each end within ``2 cm`` of the other's line): the gap between
      their nearest ends, if shorter than ``reach_m``, is bridged;
    * crossing: the lines meet at ``P = p_i + s u_i`` (``s`` from the 2-D cross products); if ``P`` lies
      beyond an end of each wall (or on it) by at most ``reach_m``, both ends are carried to ``P`` (a
      corner).

    A door's gap in its wall is bridged too: that is harmless, as only the pockets use the pieces.
    """
    w = np.asarray(walls, float).reshape(-1, 4)
    if len(w) < 2:
        return np.zeros((0, 4))
    p0, p1 = w[:, :2], w[:, 2:]
    d = p1 - p0
    length = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-9)
    u = d / length[:, None]
    i, j = np.triu_indices(len(w), 1)                                       # every pair, vectorised
    cross = u[i, 0] * u[j, 1] - u[i, 1] * u[j, 0]
    par = np.abs(cross) < np.sin(np.radians(3.0))
    # collinear pairs: the gap between their nearest ends, where j lies beside i
    pi, pj = i[par], j[par]
    n_i = np.column_stack([-u[pi, 1], u[pi, 0]])
    col = (np.abs(((p0[pj] - p0[pi]) * n_i).sum(axis=1)) <= 0.02) & \
        (np.abs(((p1[pj] - p0[pi]) * n_i).sum(axis=1)) <= 0.02)
    ci, cj = pi[col], pj[col]
    ends_i, ends_j = np.stack([p0[ci], p1[ci]], axis=1), np.stack([p0[cj], p1[cj]], axis=1)     # (C, 2, 2)
    gaps = np.hypot(*(ends_i[:, :, None, :] - ends_j[:, None, :, :]).transpose(3, 0, 1, 2)).reshape(-1, 4)
    flat = gaps.argmin(axis=1)
    a, b = flat // 2, flat % 2
    si = ((ends_j - p0[ci][:, None, :]) * u[ci][:, None, :]).sum(axis=2)
    beside = (si.min(axis=1) >= length[ci] - 1e-6) | (si.max(axis=1) <= 1e-6)
    sel = np.flatnonzero((gaps[np.arange(len(ci)), flat] <= reach_m) & beside)
    pieces = [np.hstack([ends_i[sel, a[sel]], ends_j[sel, b[sel]]])]
    # crossing pairs: P = p0_i + s_i u_i = p0_j + s_j u_j, both ends carried to P
    cr = np.flatnonzero(~par)
    i, j, cross = i[cr], j[cr], cross[cr]
    r = p0[j] - p0[i]
    s_i = (r[:, 0] * u[j, 1] - r[:, 1] * u[j, 0]) / cross
    s_j = (r[:, 0] * u[i, 1] - r[:, 1] * u[i, 0]) / cross
    beyond_i = np.maximum(np.maximum(-s_i, s_i - length[i]), 0.0)
    beyond_j = np.maximum(np.maximum(-s_j, s_j - length[j]), 0.0)
    ok = (beyond_i <= reach_m) & (beyond_j <= reach_m) & ((beyond_i > 0) | (beyond_j > 0))
    point = p0[i] + s_i[:, None] * u[i]
    for k, s_k, beyond in ((i, s_i, beyond_i), (j, s_j, beyond_j)):
        m = ok & (beyond > 0)
        end = np.where((s_k < 0)[:, None], p0[k], p1[k])
        pieces.append(np.hstack([end[m], point[m]]))
    return np.vstack(pieces).reshape(-1, 4)


def closed_boxes(grid: OccupancyGrid, cfg: HospitalConfig, walls: np.ndarray | None = None) -> Boxes:
    """The closed boxes of the known map (see the module docstring); ``walls`` (W, 4) [m]: the merged walls,
    carried on behind what hides them (:func:`completed_walls`) to close the pockets of boxes that stand
    against them."""
    win = grid.known_window()
    if win.empty():
        return Boxes.none()
    unknown = grid.unknown(win)
    pieces = np.zeros((0, 4))
    if walls is not None and len(walls):
        pieces = completed_walls(walls, cfg.furniture_max_side_m)
        unknown = unknown & ~draw_barriers(unknown.shape, grid, win, np.vstack([walls, pieces]))
    unknown = unknown.astype(np.uint8)
    free = grid.free(win).astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(unknown, connectivity=4)
    if n <= 1:
        return Boxes(win, np.zeros(unknown.shape, bool), completions=pieces)
    near_free = cv2.dilate(free, _EIGHT).astype(bool)
    # a face seen at a grazing angle may keep a hole or two (the free polygons shave a corner): a pocket is
    # open only where free space touches it along more than furniture_leak_cells cells
    touched = np.bincount(labels[near_free], minlength=n) > cfg.furniture_leak_cells
    edge = np.concatenate([labels[0], labels[-1], labels[:, 0], labels[:, -1]])
    touched[np.unique(edge)] = True
    lo = max(1, int(np.floor(cfg.furniture_min_side_m / grid.cell)) - 2)      # inside its faces
    hi = int(np.ceil(cfg.furniture_max_side_m / grid.cell))
    w, h = stats[:, cv2.CC_STAT_WIDTH], stats[:, cv2.CC_STAT_HEIGHT]
    keep = ~touched & (np.minimum(w, h) >= lo) & (np.maximum(w, h) <= hi)
    keep[0] = False
    k = 2 * cfg.furniture_face_cells + 1
    outlines, grown = [], np.zeros(unknown.shape, np.uint8)
    face_cells = _wall_cells(walls, grid) if walls is not None and keep.any() else None
    for label in np.flatnonzero(keep):
        x0, y0 = stats[label, cv2.CC_STAT_LEFT], stats[label, cv2.CC_STAT_TOP]
        pad = k + 3
        r0, c0 = max(y0 - pad, 0), max(x0 - pad, 0)
        r1 = min(y0 + stats[label, cv2.CC_STAT_HEIGHT] + pad, unknown.shape[0])
        c1 = min(x0 + stats[label, cv2.CC_STAT_WIDTH] + pad, unknown.shape[1])
        pocket = (labels[r0:r1, c0:c1] == label).astype(np.uint8)
        box = cv2.dilate(pocket, np.ones((k, k), np.uint8))
        # furniture stands in a room: free space lies around it (a closed pocket among walls does not)
        ring = cv2.dilate(box, np.ones((7, 7), np.uint8)).astype(bool) & ~box.astype(bool)
        if free[r0:r1, c0:c1][ring].mean() < cfg.furniture_free_around:
            continue
        if walls is not None and _faces(face_cells, win, (r0, c0), box.astype(bool)) < cfg.furniture_min_faces:
            continue              # a pocket the building's walls close (outside a notch of it) has no faces
        grown[r0:r1, c0:c1] |= box
        rows, cols = np.nonzero(pocket)
        cells = np.column_stack([cols + c0, rows + r0]).astype(np.float32)
        (cx, cy), (bw, bh), ang = cv2.minAreaRect(cells)
        corners = cv2.boxPoints(((cx, cy), (bw + k, bh + k), ang))      # the faces too
        outlines.append(np.column_stack([grid.x0 + (win.j0 + corners[:, 0] + 0.5) * grid.cell,
                                         grid.y0 + (win.i0 + corners[:, 1] + 0.5) * grid.cell]))
    return Boxes(win, grown.astype(bool), outlines, pieces)


def _wall_cells(walls: np.ndarray, grid: OccupancyGrid) -> np.ndarray:
    """The cells (W', 9, 2) (row, col) of nine points along each merged wall (W, 4) [m] at least 0.2 m long."""
    w = np.asarray(walls, float).reshape(-1, 4)
    w = w[np.hypot(w[:, 2] - w[:, 0], w[:, 3] - w[:, 1]) >= 0.2]
    return grid.index(_nine_points(w).reshape(-1, 2)).reshape(len(w), 9, 2)


def _faces(wall_cells: np.ndarray, win: Window, origin: tuple[int, int], box: np.ndarray) -> int:
    """How many walls, of their cells ``wall_cells`` (:func:`_wall_cells`), lie on ``box`` (a mask whose cell
    (0, 0) is ``origin`` (row, col) of ``win``) along at least 80 % of their length: the faces of the box that
    were seen."""
    if not len(wall_cells):
        return 0
    rc = wall_cells.reshape(-1, 2) - np.array([win.i0 + origin[0], win.j0 + origin[1]])
    ok = (rc[:, 0] >= 0) & (rc[:, 0] < box.shape[0]) & (rc[:, 1] >= 0) & (rc[:, 1] < box.shape[1])
    on = np.zeros(len(rc), bool)
    on[ok] = box[rc[ok, 0], rc[ok, 1]]
    return int((on.reshape(wall_cells.shape[:2]).mean(axis=1) >= 0.8).sum())


def hidden_walls(walls: np.ndarray, boxes: Boxes, grid: OccupancyGrid, reach_m: float,
                 face_cells: int) -> np.ndarray:
    """The pieces (C, 4) [m] of :func:`completed_walls` that run behind a box: the wall a cabinet against it
    hides. Drawn as barriers, they keep the box's cells, erased as free, from joining the room with what lies
    behind its wall.

    A piece runs behind a box when at least 80 % of nine points along it lie on the box or on a cell next to
    it: the piece is the wall's line, and the box's pocket, bounded by that line, may stop a cell short of it
    once grown (a door 0.2 m beside such a box was taken for no door: the way round it ran through the box).
    Each piece is carried on ``face_cells`` cells past both its ends, as far as the box's grown faces reach
    past the corners that end it, so no cell of the box lies on the wall's line beyond the piece. (In the
    world that showed the failure, the choice of pieces alone mended it.)"""
    pieces = boxes.completions if len(boxes.completions) else completed_walls(walls, reach_m)
    if not len(pieces) or not len(boxes.outlines):
        return np.zeros((0, 4))
    behind = pieces[boxes.share_on(grid, pieces, grow_cells=1) >= 0.8]
    d = behind[:, 2:] - behind[:, :2]
    grow = face_cells * grid.cell * d / np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-9)[:, None]
    return np.hstack([behind[:, :2] - grow, behind[:, 2:] + grow])


def building_walls(walls: np.ndarray, boxes: Boxes, grid: OccupancyGrid) -> np.ndarray:
    """The merged walls (W, 4) [m] that are not faces of a box: a face lies on its box along at least 80 % of
    its length (nine points along it); a wall a box stands against runs on past it."""
    if not len(walls) or not len(boxes.outlines):
        return walls
    return walls[boxes.share_on(grid, walls) < 0.8]


def _fill(open_: np.ndarray, start: tuple[int, int]) -> np.ndarray:
    """The 4-connected component of ``open_`` (uint8) holding ``start`` (row, col), as a bool mask."""
    fill = np.zeros((open_.shape[0] + 2, open_.shape[1] + 2), np.uint8)
    cv2.floodFill(open_, fill, (start[1], start[0]), 1, 0, 0,
                  4 | cv2.FLOODFILL_MASK_ONLY | cv2.FLOODFILL_FIXED_RANGE | (1 << 8))
    return fill[1:-1, 1:-1].astype(bool)


@dataclass
class DoorTest:
    """The map made ready once per check for every door's test: free space with the furniture erased and the
    barriers drawn (``open_``), the same eroded by the footprint (``passable``), and the unknown, over ``win``."""

    grid: OccupancyGrid
    win: Window
    open_: np.ndarray
    way: np.ndarray           # open_ eroded by half furniture_way_m: where a way round may run
    fits: np.ndarray          # open_ eroded by the footprint: where the robot fits
    unknown: np.ndarray
    way_cells: int
    radius_cells: int


def _eroded(mask: np.ndarray, r: int) -> np.ndarray:
    disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
    return cv2.erode(mask.astype(np.uint8), disc).astype(bool)


def door_test(grid: OccupancyGrid, boxes: Boxes, barriers: np.ndarray, radius_m: float,
              cfg: HospitalConfig) -> DoorTest | None:
    """The map for :func:`no_door_reason`; ``barriers`` (B, 4) [m]: the building's walls and the doors passed;
    ``radius_m``: the robot's footprint."""
    win = grid.known_window()
    if win.empty():
        return None
    free = grid.free(win)
    if boxes.mask.size and boxes.win == win:
        free = free | boxes.mask
    open_ = free & ~draw_barriers(free.shape, grid, win, barriers)
    r = max(1, int(round(radius_m / grid.cell)))
    w = max(1, int(round(0.5 * cfg.furniture_way_m / grid.cell)))
    return DoorTest(grid, win, open_, _eroded(open_, w), _eroded(open_, r), grid.unknown(win), w, r)


def _erased(mask: np.ndarray, t: DoorTest, segment: np.ndarray, thickness: int) -> np.ndarray:
    """A copy of ``mask`` (bool, over the test's window) with ``segment`` (4,) [m] erased ``thickness`` cells wide,
    as uint8 (0, 1); ``.view(bool)`` reads it as a mask."""
    out = mask.astype(np.uint8)
    ends = t.grid.to_cell(np.asarray(segment, float).reshape(1, 2, 2)) - np.array([t.win.j0, t.win.i0])
    cv2.polylines(out, list(np.rint(ends * 16).astype(np.int32)), False, 0, thickness=thickness,
                  lineType=cv2.LINE_8, shift=4)
    return out


@dataclass(frozen=True)
class _Probe:
    """The square of cells within ``r`` of a cell (clipped to the test's window: rows ``i0:i1``, columns
    ``j0:j1``) and each one's signed distance past a door's line, ``(c - m) . n`` [m]."""

    rc: np.ndarray
    i0: int
    j0: int
    i1: int
    j1: int
    side: np.ndarray


def _probe(rc: np.ndarray, r: int, t: DoorTest, d: Door) -> _Probe | None:
    """The :class:`_Probe` of door ``d`` around cell ``rc`` (row, col) of the test's window; None if the square
    lies outside it."""
    shape = t.open_.shape
    i0, j0 = max(int(rc[0]) - r, 0), max(int(rc[1]) - r, 0)
    i1, j1 = min(int(rc[0]) + r + 1, shape[0]), min(int(rc[1]) + r + 1, shape[1])
    if i1 <= i0 or j1 <= j0:
        return None
    centres = t.grid.block_centres(np.arange(i0 + t.win.i0, i1 + t.win.i0), np.arange(j0 + t.win.j0, j1 + t.win.j0))
    return _Probe(rc, i0, j0, i1, j1, (centres - d.midpoint) @ d.normal)


def _nearest_on_side(mask: np.ndarray, probe: _Probe | None, far: bool,
                     within: np.ndarray | None = None) -> tuple[int, int] | None:
    """The (row, col) of the set cell of ``mask`` (and of ``within``, if given) in the probe's square nearest its
    cell, among the cells on one side of the door's line: past it (``far``) or before it; None if there is none.
    Ties go to the first in row-major order."""
    if probe is None:
        return None
    i0, j0, i1, j1 = probe.i0, probe.j0, probe.i1, probe.j1
    cells = mask[i0:i1, j0:j1] & (probe.side > 0.0 if far else probe.side < 0.0)
    if within is not None:
        cells &= within[i0:i1, j0:j1]
    pi, pj = np.nonzero(cells)
    if not len(pi):
        return None
    k = int(np.argmin((pi + i0 - probe.rc[0]) ** 2 + (pj + j0 - probe.rc[1]) ** 2))
    return int(pi[k] + i0), int(pj[k] + j0)


def no_door_reason(d: Door, t: DoorTest, cfg: HospitalConfig) -> str:
    """Why door ``d`` is no door, "" when nothing says so (see the module docstring).

    The door is drawn as a barrier on the test's map: on the free space 2 cells wide, on the eroded free
    spaces ``2 + 2 r`` cells wide (eroding ``A & ~B`` is eroding ``A`` less ``B`` dilated by the same disc).
    """
    grid, r, w = t.grid, t.radius_cells, t.way_cells
    line = d.barrier(0.0)             # the door itself: its posts' walls bound it
    open_u8, way_u8 = _erased(t.open_, t, line, 2), _erased(t.way, t, line, 2 + 2 * w)
    open_, way, fits = open_u8.view(bool), way_u8.view(bool), _erased(t.fits, t, line, 2 + 2 * r).view(bool)
    origin = np.array([t.win.i0, t.win.j0])
    search = r + int(round(cfg.door_side_probe_m / grid.cell))
    # the sides right at the door (its exit point may lie beyond what is behind it: a shallow pocket)
    entry = grid.index(d.entry(cfg.door_side_probe_m)[None])[0] - origin
    exit_ = grid.index(d.exit(cfg.door_side_probe_m)[None])[0] - origin
    # each side is probed on its own side of the door line (the nearest open cell may lie across it)
    beyond = _probe(exit_, search, t, d)
    far_open = _nearest_on_side(open_, beyond, True)
    if far_open is None:
        return ""
    behind = _fill(open_u8, far_open)
    far = _nearest_on_side(way, beyond, True, within=behind)
    near = _nearest_on_side(way, _probe(entry, search, t, d), False)
    if far is not None and near is not None and _fill(way_u8, far)[near]:
        return "its two sides meet round it: a way without walls joins them"
    if (fits & behind).any():
        return ""
    if not (cv2.dilate(behind.astype(np.uint8), _EIGHT).astype(bool) & t.unknown).any():
        return "what lies behind it is seen all round and the robot fits nowhere in it: a niche"
    return ""
