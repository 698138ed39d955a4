"""Foxglove's message types as JSON: the schemas (``jsonschema`` encoding) and builders for the messages.

Foxglove recognises a channel by its schema *name* (``foxglove.LaserScan``,
...) and reads JSON messages by field name; the schemas here are written out
for the fields this project sends, with Foxglove's names, types and enum
numbers (Log levels 1-5, line type 2 = LINE_LIST). Times are
``{"sec", "nsec"}``; lengths in metres, angles in radians; poses lie in the
x-y plane (z = 0), headings are rotations about z as unit quaternions
``(0, 0, sin(a/2), cos(a/2))``.

Nothing here knows the simulator or the controller: the builders take
numbers and arrays.
"""
from __future__ import annotations

import math
from typing import Any, Iterable

import numpy as np

# Log levels (foxglove.LogLevel).
DEBUG, INFO, WARNING, ERROR = 1, 2, 3, 4
# LinePrimitive types (foxglove.LineType).
LINE_STRIP, LINE_LOOP, LINE_LIST = 0, 1, 2


# --- schemas ---------------------------------------------------------------------------------------------------

def _obj(title: str, description: str = "", **props: dict) -> dict:
    return {"title": title, "description": description, "type": "object", "properties": props}


def _num(description: str = "") -> dict:
    return {"type": "number", "description": description}


def _str(description: str = "") -> dict:
    return {"type": "string", "description": description}


def _arr(items: dict, description: str = "") -> dict:
    return {"type": "array", "items": items, "description": description}


TIME = _obj("time", "seconds and nanoseconds", sec={"type": "integer", "minimum": 0},
            nsec={"type": "integer", "minimum": 0, "maximum": 999_999_999})
VECTOR3 = _obj("foxglove.Vector3", "a vector [m]", x=_num(), y=_num(), z=_num())
QUATERNION = _obj("foxglove.Quaternion", "a rotation", x=_num(), y=_num(), z=_num(), w=_num())
POSE = _obj("foxglove.Pose", "a position and orientation", position=VECTOR3, orientation=QUATERNION)
COLOR = _obj("foxglove.Color", "RGBA, each 0 to 1", r=_num(), g=_num(), b=_num(), a=_num())
POINT3 = _obj("foxglove.Point3", "a point [m]", x=_num(), y=_num(), z=_num())
LINE = _obj("foxglove.LinePrimitive", "lines through points", type={"type": "integer", "enum": [0, 1, 2]},
            pose=POSE, thickness=_num("[m], or px when scale_invariant"), scale_invariant={"type": "boolean"},
            points=_arr(POINT3), color=COLOR, colors=_arr(COLOR), indices=_arr({"type": "integer"}))
SPHERE = _obj("foxglove.SpherePrimitive", "a sphere", pose=POSE, size=VECTOR3, color=COLOR)
TEXT = _obj("foxglove.TextPrimitive", "a label", pose=POSE, billboard={"type": "boolean"},
            font_size=_num(), scale_invariant={"type": "boolean"}, color=COLOR, text=_str())
KEY_VALUE = _obj("foxglove.KeyValuePair", "", key=_str(), value=_str())
ENTITY = _obj("foxglove.SceneEntity", "primitives in one frame", timestamp=TIME, frame_id=_str(), id=_str(),
              lifetime=TIME, frame_locked={"type": "boolean"}, metadata=_arr(KEY_VALUE),
              arrows=_arr({"type": "object"}), cubes=_arr({"type": "object"}), spheres=_arr(SPHERE),
              cylinders=_arr({"type": "object"}), lines=_arr(LINE), triangles=_arr({"type": "object"}),
              texts=_arr(TEXT), models=_arr({"type": "object"}))
DELETION = _obj("foxglove.SceneEntityDeletion", "", timestamp=TIME, type={"type": "integer", "enum": [0, 1]},
                id=_str())
TRANSFORM = _obj("foxglove.FrameTransform", "the pose of child_frame_id in parent_frame_id", timestamp=TIME,
                 parent_frame_id=_str(), child_frame_id=_str(), translation=VECTOR3, rotation=QUATERNION)

SCHEMAS: dict[str, dict] = {
    "foxglove.LaserScan": _obj("foxglove.LaserScan", "a planar laser scan", timestamp=TIME, frame_id=_str(),
                               pose=POSE, start_angle=_num("[rad]"), end_angle=_num("[rad]"),
                               ranges=_arr({"type": ["number", "null"]}, "[m]; null: no information"),
                               intensities=_arr({"type": "number"})),
    "foxglove.FrameTransforms": _obj("foxglove.FrameTransforms", "transforms", transforms=_arr(TRANSFORM)),
    "foxglove.SceneUpdate": _obj("foxglove.SceneUpdate", "entities to show and to delete",
                                 deletions=_arr(DELETION), entities=_arr(ENTITY)),
    "foxglove.Log": _obj("foxglove.Log", "a log line", timestamp=TIME,
                         level={"type": "integer", "enum": [0, 1, 2, 3, 4, 5]}, message=_str(), name=_str(),
                         file=_str(), line={"type": "integer", "minimum": 0}),
    "pico.Command": _obj("pico.Command", "the velocity command of one controller tick (robot frame)",
                         timestamp=TIME, vx=_num("[m/s] forward"), vy=_num("[m/s] left"),
                         va=_num("[rad/s] counter-clockwise"), say=_arr({"type": "string"})),
}


# --- messages --------------------------------------------------------------------------------------------------

def stamp(t_s: float) -> dict:
    """``{"sec", "nsec"}`` of a time [s] >= 0."""
    ns = to_ns(t_s)
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def to_ns(t_s: float) -> int:
    """Seconds to whole nanoseconds (rounded)."""
    return int(round(max(t_s, 0.0) * 1e9))


def from_stamp(t: dict) -> float:
    return t["sec"] + t["nsec"] * 1e-9


def rotation_z(a: float) -> dict:
    """The unit quaternion of a rotation by ``a`` [rad] about z."""
    return {"x": 0.0, "y": 0.0, "z": math.sin(a / 2), "w": math.cos(a / 2)}


def heading(q: dict) -> float:
    """The rotation about z [rad] of a quaternion with x = y = 0: ``a = 2 atan2(z, w)``."""
    return 2.0 * math.atan2(q["z"], q["w"])


def pose(x: float = 0.0, y: float = 0.0, a: float = 0.0) -> dict:
    return {"position": {"x": float(x), "y": float(y), "z": 0.0}, "orientation": rotation_z(float(a))}


def color(rgb: tuple[int, int, int], alpha: float = 1.0) -> dict:
    """An OpenCV BGR colour (0-255) as Foxglove RGBA (0-1)."""
    b, g, r = rgb
    return {"r": r / 255, "g": g / 255, "b": b / 255, "a": alpha}


def frame_transform(t_s: float, parent: str, child: str, x: float, y: float, a: float) -> dict:
    return {"timestamp": stamp(t_s), "parent_frame_id": parent, "child_frame_id": child,
            "translation": {"x": float(x), "y": float(y), "z": 0.0}, "rotation": rotation_z(float(a))}


def laser_scan(t_s: float, frame: str, ranges: np.ndarray, start_angle: float, end_angle: float) -> dict:
    """A scan; ranges that are not finite (no information) become null."""
    r = np.asarray(ranges, dtype=float)
    return {"timestamp": stamp(t_s), "frame_id": frame, "pose": pose(), "start_angle": float(start_angle),
            "end_angle": float(end_angle),
            "ranges": [round(v, 4) if math.isfinite(v) else None for v in r.tolist()], "intensities": []}


def log(t_s: float, level: int, message: str, name: str) -> dict:
    return {"timestamp": stamp(t_s), "level": level, "message": message, "name": name, "file": "", "line": 0}


def points(xy: Iterable) -> list[dict]:
    return [{"x": float(x), "y": float(y), "z": 0.0} for x, y in np.asarray(xy, float).reshape(-1, 2)]


def line_list(segments: np.ndarray, rgb: tuple[int, int, int], thickness_m: float, kind: int = LINE_LIST) -> dict:
    """Segments (N, 4) as one line list (or one strip / loop through the points (N, 2) with ``kind``)."""
    return {"type": kind, "pose": pose(), "thickness": thickness_m, "scale_invariant": False,
            "points": points(segments), "color": color(rgb), "colors": [], "indices": []}


def sphere(x: float, y: float, diameter_m: float, rgb: tuple[int, int, int]) -> dict:
    return {"pose": pose(x, y), "size": {"x": diameter_m, "y": diameter_m, "z": diameter_m}, "color": color(rgb)}


def text(x: float, y: float, label: str, rgb: tuple[int, int, int], font_px: float = 14.0) -> dict:
    return {"pose": pose(x, y), "billboard": True, "font_size": font_px, "scale_invariant": True,
            "color": color(rgb), "text": label}


def entity(t_s: float, frame: str, ident: str, lines: list | None = None, spheres: list | None = None,
           texts: list | None = None, metadata: dict[str, str] | None = None) -> dict:
    return {"timestamp": stamp(t_s), "frame_id": frame, "id": ident, "lifetime": {"sec": 0, "nsec": 0},
            "frame_locked": False, "metadata": [{"key": k, "value": v} for k, v in (metadata or {}).items()],
            "arrows": [], "cubes": [], "spheres": spheres or [], "cylinders": [], "lines": lines or [],
            "triangles": [], "texts": texts or [], "models": []}


def scene_update(entities: list[dict], deletions: list[dict] | None = None) -> dict[str, Any]:
    return {"deletions": deletions or [], "entities": entities}

