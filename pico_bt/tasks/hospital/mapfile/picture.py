"""``map.png``: the saved map drawn with OpenCV, over nothing but itself.

x to the right, y up, in the robot's start frame: walls black, room outlines
tinted with their names, doors as a green line with the entry point (blue)
and the exit point (red), corner nodes by kind (inward green, outward red,
open yellow), the start (the origin) and the parked pose as arrows.
"""
from __future__ import annotations

import math

import cv2
import numpy as np

_PX_PER_M = 60.0
_MARGIN_PX = 30
_WHITE = (255, 255, 255)
_WALL = (20, 20, 20)
_DOOR = (40, 170, 40)
_ENTRY = (200, 80, 0)
_EXIT = (0, 0, 210)
_TEXT = (70, 70, 70)
_START = (40, 160, 40)
_PARKED = (200, 120, 0)
_NODE = {"inward": (0, 150, 0), "outward": (0, 0, 220), "open": (0, 190, 230)}
_FILLS = [(245, 230, 235), (225, 245, 230), (245, 235, 220), (220, 235, 250), (240, 240, 215), (232, 232, 232),
          (235, 225, 245)]


def drawable_text(text: str) -> str:
    """``text`` as OpenCV's Hershey fonts can draw it: printable ASCII, anything else as '?'
    (cv2.putText crashes the process on a string it cannot encode as UTF-8)."""
    return "".join(c if " " <= c <= "~" else "?" for c in str(text))


def label_point(polygon_px: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """The pixel of ``polygon_px`` (K, 2) farthest from its outline (an L hallway's vertex mean can lie
    outside it, on a wall), of those within a pixel of farthest the nearest to the vertex mean (the middle of
    a straight hallway, not its end); the vertex mean if the polygon covers no pixel of ``shape``."""
    mask = np.zeros(shape, np.uint8)
    cv2.fillPoly(mask, [polygon_px.astype(np.int32)], 1)
    if not mask.any():
        return polygon_px.mean(axis=0)
    # a zero border: outside the picture is outside the room too
    dist = cv2.distanceTransform(cv2.copyMakeBorder(mask, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=0), cv2.DIST_L2, 3)
    v, u = np.nonzero(dist >= dist.max() - 1.0)
    mid = polygon_px.mean(axis=0) + 1.0
    k = int(np.argmin((u - mid[0]) ** 2 + (v - mid[1]) ** 2))
    return np.array([u[k] - 1, v[k] - 1])


def draw_map(data: dict) -> np.ndarray:
    """The picture (BGR) of a saved map dict (:func:`pico_bt.tasks.hospital.mapfile.save.map_dict`)."""
    pts = np.array([[p["x"], p["y"]] for p in data.get("points", [])] or [[0.0, 0.0]], float)
    extra = [np.asarray(r["polygon"], float) for r in data.get("rooms", []) if "polygon" in r]
    allp = np.vstack([pts, [[0.0, 0.0]], *extra])
    lo, hi = allp.min(axis=0) - 0.3, allp.max(axis=0) + 0.3
    w = int(math.ceil((hi[0] - lo[0]) * _PX_PER_M)) + 2 * _MARGIN_PX
    h = int(math.ceil((hi[1] - lo[1]) * _PX_PER_M)) + 2 * _MARGIN_PX
    img = np.full((h, w, 3), _WHITE, np.uint8)

    def px(xy) -> np.ndarray:
        xy = np.asarray(xy, float)
        u = _MARGIN_PX + (xy[..., 0] - lo[0]) * _PX_PER_M
        v = _MARGIN_PX + (hi[1] - xy[..., 1]) * _PX_PER_M
        return np.rint(np.stack([u, v], axis=-1)).astype(np.int32)

    def tup(p) -> tuple[int, int]:
        return int(p[0]), int(p[1])

    for k, r in enumerate(data.get("rooms", [])):
        if "polygon" in r:
            cv2.fillPoly(img, [px(r["polygon"])], _FILLS[k % len(_FILLS)], cv2.LINE_AA)
    for i, j in data.get("walls", []):
        cv2.line(img, tup(px(pts[i])), tup(px(pts[j])), _WALL, 2, cv2.LINE_AA)
    for d in data.get("doors", []):
        a, b = px(np.asarray(d["segment"], float))
        cv2.line(img, tup(a), tup(b), _DOOR, 2, cv2.LINE_AA)
        en, ex = px([d["entry"]["x"], d["entry"]["y"]]), px([d["exit"]["x"], d["exit"]["y"]])
        cv2.circle(img, tup(en), 4, _ENTRY, -1, cv2.LINE_AA)
        cv2.circle(img, tup(ex), 4, _EXIT, -1, cv2.LINE_AA)
    for r in data.get("rooms", []):
        for n in r.get("nodes", []):
            cv2.circle(img, tup(px([n["x"], n["y"]])), 3, _NODE.get(n["kind"], _TEXT), -1, cv2.LINE_AA)
        if "polygon" in r:
            c = label_point(px(np.asarray(r["polygon"], float)), img.shape[:2])
            label = f"{r['name']} ({r.get('depth', 0)})"
            cv2.putText(img, drawable_text(label), (int(c[0]) - 4 * len(label), int(c[1])),
                        cv2.FONT_HERSHEY_SIMPLEX, 0.45, _TEXT, 1, cv2.LINE_AA)

    def arrow(pose, colour) -> None:
        x, y, a = pose
        p0, p1 = px([x, y]), px([x + 0.4 * math.cos(a), y + 0.4 * math.sin(a)])
        cv2.arrowedLine(img, tup(p0), tup(p1), colour, 2, cv2.LINE_AA, tipLength=0.35)

    arrow((0.0, 0.0, 0.0), _START)
    if "parked_pose" in data:
        pp = data["parked_pose"]
        arrow((pp["x"], pp["y"], pp["a"]), _PARKED)
    if "parking_wall" in data:
        a, b = px(np.asarray(data["parking_wall"], float))
        cv2.line(img, tup(a), tup(b), _PARKED, 4, cv2.LINE_AA)
    title = f"{data.get('name', 'map')}: start frame, {len(data.get('rooms', []))} rooms, " \
            f"{len(data.get('doors', []))} doors"
    cv2.putText(img, drawable_text(title), (8, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, _TEXT, 1, cv2.LINE_AA)
    return img
