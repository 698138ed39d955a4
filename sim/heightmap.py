"""EMC 2018 heightmaps: a grayscale image turned into wall segments.

Conventions (EMC 2018): ``resolution_m`` metres per pixel; the image centre is
the world origin; world +x points to the top of the image, +y to the left.
A pixel of value ``v`` is an obstacle the laser sees when ``v < threshold``.

Pixel ``(row r, column c)`` covers the square ``[c, c+1] x [r, r+1]`` in
*corner coordinates* ``(u, v)`` (u to the right, v down, unit = 1 px). With an
image of ``H`` rows and ``W`` columns the world point of a corner is::

    x = (H/2 - v) * resolution_m        (image up    -> +x)
    y = (W/2 - u) * resolution_m        (image left  -> +y)

Segments follow the pixel boundaries exactly: the obstacle mask is placed on
the odd sites of a (2H+1, 2W+1) lattice and dilated with a 3x3 kernel, so the
lattice's obstacle region is the closed union of the pixel squares and every
border site OpenCV traces (outer borders and hole borders alike are traced on
obstacle sites) sits on an even site, i.e. on a pixel edge or corner
(lattice site ``(i, j)`` is corner point ``(u, v) = (j/2, i/2)``).
``approxPolyDP`` with an epsilon of about one pixel then only merges the
collinear steps of a staircase.
"""
from __future__ import annotations

import os
import struct
import sys
from contextlib import contextmanager
from pathlib import Path

import cv2
import numpy as np

RESOLUTION_M = 0.025      # EMC 2018: metres per pixel
THRESHOLD = 179           # EMC 2018: the laser (0.3 m high) sees pixel values below this
EPSILON_PX = 0.75         # approxPolyDP tolerance [px]: merges pixel staircases, keeps a 1 px wall


def obstacle_mask(image: np.ndarray, threshold: int = THRESHOLD) -> np.ndarray:
    """Boolean (H, W) mask of the pixels the laser sees: ``image < threshold``."""
    return np.asarray(image) < threshold


class TooManySegments(ValueError):
    """The outlines of a mask need more segments than allowed; ``str()`` is the count found so far."""


def mask_segments(mask: np.ndarray, resolution_m: float = RESOLUTION_M,
                  epsilon_px: float = EPSILON_PX, max_segments: int | None = None) -> np.ndarray:
    """Boundary segments (S, 4) rows (x1, y1, x2, y2) [m] of an obstacle mask, world frame.

    Each connected obstacle region gives its closed outline and one closed
    outline per hole, on the pixel boundaries (see the module docstring).
    With ``max_segments``, :class:`TooManySegments` is raised as soon as the
    outlines need more (every outline has at least four), before the per-outline work.
    """
    mask = np.asarray(mask, dtype=bool)
    h, w = mask.shape
    lattice = np.zeros((2 * h + 3, 2 * w + 3), dtype=np.uint8)    # one free site of border all round
    lattice[2:-1:2, 2:-1:2] = mask
    lattice = cv2.dilate(lattice, np.ones((3, 3), np.uint8))
    border = lattice.astype(bool) & ~cv2.erode(lattice, np.ones((3, 3), np.uint8)).astype(bool)
    contours, _ = cv2.findContours(lattice, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
    if max_segments is not None and 4 * len(contours) > max_segments:
        raise TooManySegments(str(4 * len(contours)))
    rows = []
    n_rows = 0
    for contour in contours:
        ring = _rectilinear_ring(contour.reshape(-1, 2), border)
        if len(ring) < 3:
            continue
        poly = cv2.approxPolyDP(ring.reshape(-1, 1, 2).astype(np.int32), 2.0 * epsilon_px, True)
        poly = poly.reshape(-1, 2)
        if len(poly) < 3 or abs(cv2.contourArea(poly.astype(np.float32))) <= 0.0:
            poly = ring                              # too small to simplify: keep every corner
        poly = poly.astype(np.float64)
        u = (poly[:, 0] - 1.0) / 2.0                 # lattice site -> corner coordinates [px]
        v = (poly[:, 1] - 1.0) / 2.0
        pts = np.column_stack([(h / 2.0 - v) * resolution_m, (w / 2.0 - u) * resolution_m])
        rows.append(np.hstack([pts, np.roll(pts, -1, axis=0)]))
        n_rows += len(pts)
        if max_segments is not None and n_rows > max_segments:
            raise TooManySegments(str(n_rows))
    if not rows:
        return np.zeros((0, 4))
    seg = np.vstack(rows)
    keep = np.hypot(seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1]) > 0.0
    return seg[keep]


def _rectilinear_ring(pts: np.ndarray, border: np.ndarray) -> np.ndarray:
    """The corners of a traced lattice outline, with the corners the 8-connected trace cut restored.

    OpenCV steps diagonally across every concave corner of the (rectilinear)
    outline; the skipped corner is the one of ``(x_k, y_k+1)``, ``(x_k+1, y_k)``
    that is a border site. Points where the outline goes straight on are dropped.
    """
    if len(pts) < 3:
        return pts
    nxt = np.roll(pts, -1, axis=0)
    d = nxt - pts
    diag = np.flatnonzero((np.abs(d[:, 0]) == 1) & (np.abs(d[:, 1]) == 1))
    if len(diag):
        c1 = np.column_stack([pts[diag, 0], nxt[diag, 1]])
        c2 = np.column_stack([nxt[diag, 0], pts[diag, 1]])
        use1 = border[c1[:, 1], c1[:, 0]]
        corner = np.where(use1[:, None], c1, c2)
        pts = np.insert(pts, diag + 1, corner, axis=0)
    prev = np.roll(pts, 1, axis=0)
    nxt = np.roll(pts, -1, axis=0)
    d_in, d_out = pts - prev, nxt - pts
    turn = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0] != 0
    return pts[turn]


def world_to_pixel(xy: np.ndarray, shape: tuple[int, int],
                   resolution_m: float = RESOLUTION_M) -> np.ndarray:
    """Integer (row, col) of the pixel holding each world point (N, 2); inverse of the module formula."""
    xy = np.atleast_2d(np.asarray(xy, dtype=np.float64))
    h, w = shape
    v = h / 2.0 - xy[:, 0] / resolution_m
    u = w / 2.0 - xy[:, 1] / resolution_m
    return np.column_stack([np.floor(v), np.floor(u)]).astype(np.int64)


PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def image_size(path: str | Path) -> tuple[int, int] | None:
    """(width, height) [px] from the header of a PNG or binary/ASCII PGM, without decoding; None for other files.

    PNG: the IHDR chunk right after the 8-byte signature holds width and
    height as big-endian 32-bit numbers. PGM: ``P5``/``P2``, then width and
    height as text, ``#`` comments allowed between tokens.
    """
    with open(path, "rb") as fh:
        head = fh.read(4096)
    if head.startswith(PNG_SIGNATURE):
        if len(head) < 24 or head[12:16] != b"IHDR":
            return None
        return struct.unpack(">II", head[16:24])
    if head[:2] in (b"P5", b"P2"):
        tokens: list[bytes] = []
        for line in head[2:].splitlines():
            tokens.extend(line.split(b"#", 1)[0].split())
            if len(tokens) >= 2:
                break
        try:
            return int(tokens[0]), int(tokens[1])
        except (IndexError, ValueError):
            return None
    return None


@contextmanager
def _quiet_stderr():
    """Silence what C libraries write to file descriptor 2 (libpng's warnings) for the duration."""
    try:
        fd = sys.stderr.fileno()
    except (AttributeError, OSError, ValueError):     # no real stderr (captured): nothing to silence
        yield
        return
    sys.stderr.flush()
    saved = os.dup(fd)
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), fd)
        yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)


def read_image(path: str | Path) -> np.ndarray | None:
    """The image at ``path`` as 8-bit grayscale, or None when OpenCV cannot read it.

    The file is read by Python (any path works) and decoded in memory;
    OpenCV's log and libpng's warnings are silenced meanwhile: the caller
    reports the failure in one line.
    """
    try:
        data = np.fromfile(path, dtype=np.uint8)
    except OSError:
        return None
    level = cv2.utils.logging.getLogLevel()
    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)
    try:
        with _quiet_stderr():
            img = cv2.imdecode(data, cv2.IMREAD_GRAYSCALE)
    except cv2.error:
        img = None
    finally:
        cv2.utils.logging.setLogLevel(level)
    if img is None or img.size == 0:
        return None
    return img
