"""Foxglove's message types, built with the Foxglove SDK (``foxglove.messages``, protobuf on the wire).

The SDK carries the schemas (``foxglove.LaserScan``, ``foxglove.SceneUpdate``,
...) and encodes the messages; this module only turns this project's numbers
and arrays into them. Lengths are in metres, angles in radians, times in
whole nanoseconds; poses lie in the x-y plane (z = 0), a heading ``a`` is the
rotation about z, the unit quaternion ``(0, 0, sin(a/2), cos(a/2))``.

The one channel the SDK has no type for is the velocity command with its
speech (:data:`COMMAND_SCHEMA`, JSON): Foxglove has no twist message.

Reading a log back (:mod:`pico_cli.replay`) goes through plain dicts, the
shape of Foxglove's JSON encoding, so logs written before the SDK (JSON
messages) read the same way: :func:`as_dict`.

Nothing here knows the simulator or the controller.
"""
from __future__ import annotations

import math
from typing import Any, Iterable

import numpy as np
from foxglove.messages import (Color, Duration, FrameTransform, FrameTransforms, KeyValuePair, LaserScan,
                               LinePrimitive, LinePrimitiveLineType, Log, LogLevel, Point3, Pose, Quaternion,
                               SceneEntity, SceneUpdate, SpherePrimitive, TextPrimitive, Timestamp, Vector3)

DEBUG, INFO, WARNING, ERROR = LogLevel.Debug, LogLevel.Info, LogLevel.Warning, LogLevel.Error
LINE_STRIP, LINE_LOOP, LINE_LIST = (LinePrimitiveLineType.LineStrip, LinePrimitiveLineType.LineLoop,
                                    LinePrimitiveLineType.LineList)

#: The JSON schema of ``/cmd`` (Foxglove has no type for a velocity command and what was said with it).
COMMAND_SCHEMA: dict = {
    "title": "pico.Command", "type": "object",
    "description": "the velocity command of one controller tick (robot frame)",
    "properties": {
        "timestamp": {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}},
        "vx": {"type": "number", "description": "[m/s] forward"},
        "vy": {"type": "number", "description": "[m/s] left"},
        "va": {"type": "number", "description": "[rad/s] counter-clockwise"},
        "say": {"type": "array", "items": {"type": "string"}},
    },
}


# --- times -------------------------------------------------------------------------------------------------------

def to_ns(t_s: float) -> int:
    """Seconds >= 0 to whole nanoseconds (rounded)."""
    return int(round(max(t_s, 0.0) * 1e9))


def timestamp(t_ns: int) -> Timestamp:
    return Timestamp(t_ns // 1_000_000_000, t_ns % 1_000_000_000)


def stamp_dict(t_ns: int) -> dict:
    """``{"sec", "nsec"}`` of a time [ns] (the JSON command's stamp)."""
    return {"sec": t_ns // 1_000_000_000, "nsec": t_ns % 1_000_000_000}


# --- geometry ----------------------------------------------------------------------------------------------------

def rotation_z(a: float) -> Quaternion:
    """The unit quaternion of a rotation by ``a`` [rad] about z."""
    return Quaternion(x=0.0, y=0.0, z=math.sin(a / 2), w=math.cos(a / 2))


def heading(q: dict) -> float:
    """The rotation about z [rad] of a quaternion (a dict) with x = y = 0: ``a = 2 atan2(z, w)``."""
    return 2.0 * math.atan2(q.get("z", 0.0), q.get("w", 1.0))


def pose(x: float = 0.0, y: float = 0.0, a: float = 0.0) -> Pose:
    return Pose(position=Vector3(x=float(x), y=float(y), z=0.0), orientation=rotation_z(float(a)))


def color(bgr: tuple[int, int, int], alpha: float = 1.0) -> Color:
    """An OpenCV BGR colour (0-255) as Foxglove RGBA (0-1)."""
    b, g, r = bgr
    return Color(r=r / 255, g=g / 255, b=b / 255, a=alpha)


def points(xy: Iterable) -> list[Point3]:
    return [Point3(x=float(x), y=float(y), z=0.0) for x, y in np.asarray(xy, float).reshape(-1, 2)]


# --- messages ----------------------------------------------------------------------------------------------------

def frame_transform(t_ns: int, parent: str, child: str, x: float, y: float, a: float) -> FrameTransform:
    return FrameTransform(timestamp=timestamp(t_ns), parent_frame_id=parent, child_frame_id=child,
                          translation=Vector3(x=float(x), y=float(y), z=0.0), rotation=rotation_z(float(a)))


def frame_transforms(transforms: list[FrameTransform]) -> FrameTransforms:
    return FrameTransforms(transforms=transforms)


def laser_scan(t_ns: int, frame: str, ranges: np.ndarray, start_angle: float, end_angle: float) -> LaserScan:
    """A scan whose beams spread evenly from ``start_angle`` to ``end_angle`` [rad]; a range that is not finite
    (NaN: no information) goes as it is, Foxglove draws no point for it."""
    return LaserScan(timestamp=timestamp(t_ns), frame_id=frame, pose=pose(), start_angle=float(start_angle),
                     end_angle=float(end_angle), ranges=np.asarray(ranges, float).tolist())


def log(t_ns: int, level: LogLevel, message: str, name: str) -> Log:
    return Log(timestamp=timestamp(t_ns), level=level, message=message, name=name)


def line_list(segments: np.ndarray, bgr: tuple[int, int, int], thickness_m: float,
              kind: LinePrimitiveLineType = LINE_LIST) -> LinePrimitive:
    """Segments (N, 4) as one line list (or one strip / loop through the points (N, 2) with ``kind``)."""
    return LinePrimitive(type=kind, pose=pose(), thickness=thickness_m, scale_invariant=False,
                         points=points(segments), color=color(bgr))


def sphere(x: float, y: float, diameter_m: float, bgr: tuple[int, int, int]) -> SpherePrimitive:
    return SpherePrimitive(pose=pose(x, y), size=Vector3(x=diameter_m, y=diameter_m, z=diameter_m),
                           color=color(bgr))


def text(x: float, y: float, label: str, bgr: tuple[int, int, int], font_px: float = 14.0) -> TextPrimitive:
    return TextPrimitive(pose=pose(x, y), billboard=True, font_size=font_px, scale_invariant=True,
                         color=color(bgr), text=label)


def entity(t_ns: int, frame: str, ident: str, lines: list | None = None, spheres: list | None = None,
           texts: list | None = None, metadata: dict[str, str] | None = None) -> SceneEntity:
    """One entity of a scene; it replaces the entity of the same ``ident`` and lives until replaced."""
    return SceneEntity(timestamp=timestamp(t_ns), frame_id=frame, id=ident, lifetime=Duration(0, 0),
                       frame_locked=False,
                       metadata=[KeyValuePair(key=k, value=v) for k, v in (metadata or {}).items()],
                       spheres=spheres or [], lines=lines or [], texts=texts or [])


def scene_update(entities: list[SceneEntity]) -> SceneUpdate:
    return SceneUpdate(entities=entities)


# --- reading back ------------------------------------------------------------------------------------------------

def as_dict(decoded: Any) -> dict:
    """A decoded log message as a dict in the shape of Foxglove's JSON encoding (field names as in the
    schema, enums as numbers, every field present): a protobuf message through ``json_format``, a JSON
    message (an old log's) as it is."""
    if isinstance(decoded, dict):
        return decoded
    from google.protobuf.json_format import MessageToDict
    return MessageToDict(decoded, preserving_proto_field_name=True, always_print_fields_with_no_presence=True,
                         use_integers_for_enums=True)
