"""Room monitoring: the room's region of the map, the frontiers left in it, its corner nodes.

A room's *region* is the set of free map cells 4-connected to its seed (the
robot's cell, when the robot is in it) without crossing a door: every door
of the hospital is drawn as a barrier line across its opening, stretched a
little into the walls. Its *frontier* is the free cells of the region next to
unknown cells (4-neighbours); frontier cells cluster (8-connected) into
frontiers, and clusters smaller than ``frontier_min_cells`` are noise. A
room is explored once the robot has looked all around it and no frontier is
left: its walls are seen all round, with gaps only at its doors.

All masks are over a window of the occupancy grid; positions in the start frame [m].
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from pico_bt.common.frames import norms
from pico_bt.mapping.config import MappingConfig
from pico_bt.mapping.grid import OccupancyGrid, Window
from pico_bt.tasks.hospital.config import HospitalConfig
from pico_bt.tasks.hospital.model import Room, RoomNodes

_CROSS = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))


def mask_contains(mask: np.ndarray, win: Window, grid: OccupancyGrid, xy: np.ndarray,
                  grow_cells: int = 0) -> np.ndarray:
    """Per point (N,) [m]: does its cell lie in ``mask`` (bool, over ``win``), grown by ``grow_cells`` (a square
    of ``2 grow_cells + 1`` cells)? Points outside the window do not."""
    if grow_cells and mask.size:
        k = 2 * grow_cells + 1
        mask = cv2.dilate(mask.astype(np.uint8), np.ones((k, k), np.uint8)).astype(bool)
    rc = grid.index(np.asarray(xy, float).reshape(-1, 2)) - np.array([win.i0, win.j0])
    ok = (rc[:, 0] >= 0) & (rc[:, 0] < mask.shape[0]) & (rc[:, 1] >= 0) & (rc[:, 1] < mask.shape[1])
    out = np.zeros(len(rc), bool)
    out[ok] = mask[rc[ok, 0], rc[ok, 1]]
    return out


@dataclass
class Region:
    """A room's region: the mask over ``win`` and the barrier mask drawn on it."""

    win: Window
    mask: np.ndarray          # (rows, cols) bool: the region's free cells
    barrier: np.ndarray       # (rows, cols) bool: door lines

    def contains(self, grid: OccupancyGrid, xy: np.ndarray, grow_cells: int = 0) -> np.ndarray:
        """Per point (N,): does its cell lie in the region (grown by ``grow_cells``)?"""
        return mask_contains(self.mask, self.win, grid, xy, grow_cells)

    def bounds_xy(self, grid: OccupancyGrid) -> np.ndarray:
        """Start-frame corners (2, 2) of the region's bounding box [m] (its window if it is empty)."""
        i, j = np.nonzero(self.mask)
        if len(i) == 0:
            return grid.centre(np.array([self.win.i0, self.win.i1 - 1]), np.array([self.win.j0, self.win.j1 - 1]))
        return grid.centre(np.array([i.min(), i.max()]) + self.win.i0, np.array([j.min(), j.max()]) + self.win.j0)


def draw_barriers(shape: tuple[int, int], grid: OccupancyGrid, win: Window, barriers: np.ndarray) -> np.ndarray:
    """A bool mask over ``win`` with the barrier segments (B, 4) [m] drawn 2 cells thick."""
    out = np.zeros(shape, np.uint8)
    if len(barriers):
        pts = grid.to_cell(np.asarray(barriers, float).reshape(-1, 2, 2)) - np.array([win.j0, win.i0])
        cv2.polylines(out, list(np.rint(pts * 16).astype(np.int32)), False, 1, thickness=2,
                      lineType=cv2.LINE_8, shift=4)
    return out.astype(bool)


def room_region(grid: OccupancyGrid, seed: np.ndarray, barriers: np.ndarray, search_m: float = 0.3,
                barrier_mask: np.ndarray | None = None) -> Region | None:
    """The region of free cells 4-connected to ``seed`` [m] not crossing ``barriers`` (B, 4) [m] (nor the cells of
    ``barrier_mask``, a barrier mask drawn before over the same known window).

    A seed on a cell that is not free (the robot's own cell at first) starts
    from the nearest free cell within ``search_m``; None if there is none.
    """
    win = grid.known_window()
    if win.empty():
        return None
    free = grid.free(win)
    barrier = draw_barriers(free.shape, grid, win, barriers)
    if barrier_mask is not None and barrier_mask.shape == barrier.shape:
        barrier |= barrier_mask
    open_ = (free & ~barrier).astype(np.uint8)
    rc = grid.index(np.asarray(seed, float)) - np.array([win.i0, win.j0])
    r = max(1, int(round(search_m / grid.cell)))
    i0, j0 = max(rc[0] - r, 0), max(rc[1] - r, 0)
    patch = open_[i0:rc[0] + r + 1, j0:rc[1] + r + 1]
    if patch.size == 0 or not patch.any():
        return None
    pi, pj = np.nonzero(patch)
    k = int(np.argmin((pi + i0 - rc[0]) ** 2 + (pj + j0 - rc[1]) ** 2))
    start = (int(pj[k] + j0), int(pi[k] + i0))                 # (x = column, y = row)
    fill = np.zeros((open_.shape[0] + 2, open_.shape[1] + 2), np.uint8)
    cv2.floodFill(open_, fill, start, 1, 0, 0, 4 | cv2.FLOODFILL_MASK_ONLY | cv2.FLOODFILL_FIXED_RANGE | (1 << 8))
    return Region(win, fill[1:-1, 1:-1].astype(bool), barrier)


def frontiers(grid: OccupancyGrid, region: Region, min_cells: int) -> tuple[np.ndarray, np.ndarray]:
    """(centroids (F, 2) [m], sizes (F,) in cells) of the region's frontiers (see the module docstring)."""
    rows, cols = np.nonzero(region.mask.any(axis=1))[0], np.nonzero(region.mask.any(axis=0))[0]
    if len(rows) == 0:
        return np.zeros((0, 2)), np.zeros(0, int)
    # only the region's bounding box (plus one cell) can hold its frontier
    r0, r1 = max(rows[0] - 1, 0), min(rows[-1] + 2, region.mask.shape[0])
    c0, c1 = max(cols[0] - 1, 0), min(cols[-1] + 2, region.mask.shape[1])
    sub = Window(region.win.i0 + r0, region.win.i0 + r1, region.win.j0 + c0, region.win.j0 + c1)
    unknown = grid.unknown(sub) & ~region.barrier[r0:r1, c0:c1]
    near_unknown = cv2.dilate(unknown.astype(np.uint8), _CROSS).astype(bool)
    front = (region.mask[r0:r1, c0:c1] & near_unknown).astype(np.uint8)
    n, _labels, stats, centroids = cv2.connectedComponentsWithStats(front, connectivity=8)
    if n <= 1:
        return np.zeros((0, 2)), np.zeros(0, int)
    area = stats[1:, cv2.CC_STAT_AREA]
    keep = area >= min_cells
    cxy = centroids[1:][keep]                     # (col, row), fractional
    xy = np.column_stack([grid.x0 + (sub.j0 + cxy[:, 0] + 0.5) * grid.cell,
                          grid.y0 + (sub.i0 + cxy[:, 1] + 0.5) * grid.cell])
    return xy, area[keep].astype(int)


def farthest_cell(grid: OccupancyGrid, region: Region, origin: np.ndarray) -> np.ndarray | None:
    """The centre [m] of the region's cell farthest (straight line) from ``origin`` [m]; None for an empty region."""
    i, j = np.nonzero(region.mask)
    if len(i) == 0:
        return None
    xy = grid.centre(i + region.win.i0, j + region.win.j0)
    return xy[int(np.argmax(norms(xy - np.asarray(origin, float))))]


def drop_given_up(xy: np.ndarray, sizes: np.ndarray, given_up: list[np.ndarray],
                  radius_m: float) -> tuple[np.ndarray, np.ndarray]:
    """The frontiers farther than ``radius_m`` from every given-up one."""
    if len(xy) == 0 or not given_up:
        return xy, sizes
    g = np.asarray(given_up, float).reshape(-1, 2)
    far = norms(xy[:, None, :] - g[None, :, :]).min(axis=1) > radius_m
    return xy[far], sizes[far]


def update_nodes(nodes: RoomNodes, xy: np.ndarray, kind: np.ndarray, cfg: MappingConfig) -> RoomNodes:
    """A room's nodes after one scan's corner nodes ``xy`` (K, 2) [m, start frame] of ``kind``.

    Each observed node joins the nearest room node of its kind within
    ``node_associate_m`` (one-to-one, nearest pairs first): the node moves to
    the running mean of its sightings, ``x <- x + (o - x) / w`` with ``w`` its
    new weight. The others become new nodes of weight 1.
    """
    xy = np.asarray(xy, float).reshape(-1, 2)
    kind = np.asarray(kind, int).reshape(-1)
    out_xy, out_kind, out_w = nodes.xy.copy(), nodes.kind.copy(), nodes.weight.copy()
    taken = np.zeros(len(xy), bool)
    if len(out_xy) and len(xy):
        d = norms(xy[:, None, :] - out_xy[None, :, :])
        d[kind[:, None] != out_kind[None, :]] = np.inf
        used = np.zeros(len(out_xy), bool)
        for flat in np.argsort(d, axis=None):
            i, j = np.unravel_index(flat, d.shape)
            if d[i, j] > cfg.node_associate_m:
                break
            if taken[i] or used[j]:
                continue
            taken[i] = used[j] = True
            out_w[j] += 1
            out_xy[j] += (xy[i] - out_xy[j]) / out_w[j]
    new = ~taken
    return RoomNodes(np.vstack([out_xy, xy[new]]), np.concatenate([out_kind, kind[new]]),
                     np.concatenate([out_w, np.ones(int(new.sum()), int)]))


def inward_corners(room: Room, min_weight: int) -> int:
    """The room's inward corners seen at least ``min_weight`` times (the seed's room hypothesis needs three)."""
    from pico_bt.perception.types import NodeKind
    n = room.nodes
    return int(np.count_nonzero((n.kind == int(NodeKind.INWARD)) & (n.weight >= min_weight)))


def room_explored(room: Room) -> bool:
    """Looked all around and no frontier left: the room's walls are seen all round, gaps only at doors."""
    return room.looked and not room.frontiers


def room_confirmed(room: Room, cfg: HospitalConfig, mapping: MappingConfig) -> bool:
    """The seed's room hypothesis: at least ``room_min_corners`` inward corners seen ``node_min_weight`` times
    (three, not four: a door at the end of a wall takes a corner's place). The hallway always is one."""
    return room.ident == 0 or inward_corners(room, mapping.node_min_weight) >= cfg.room_min_corners
