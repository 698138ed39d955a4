"""The saved map, ``HospitalRoom.json``: the robot's map of the hospital, in its start frame, as a world file.

It is a valid world file (contracts.md): ``points`` and ``walls`` as in the
EMC format (the merged walls of :class:`pico_bt.mapping.walls.WallMap`),
``start`` (the origin: the frame is the start frame), ``parking_wall`` (the
mapped wall behind the start), and ``rooms``, each with its outline
(``polygon``, the room's region of the occupancy grid, bounded by the doors
and the merged walls), its corner nodes (position, kind ``open`` /
``inward`` / ``outward``, weight = times seen; an open end inside a merged
wall, where a partial view of the wall ended, is left out) and its doors;
``doors`` lists every door with its posts (``segment``), the two rooms it
joins (``rooms``), its ``entry`` and ``exit`` points and its
``door_in`` / ``door_out`` flags. ``hallway_end`` is the hallway's free
point farthest from the start, ``parked_pose`` is where the robot parked
and ``landmarks`` the corners the EKF localised on: a second program starts
from them. :func:`load_saved_map` reads it back for the controller.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from pico_bt.common.frames import norms
from pico_bt.config import ControllerConfig
from pico_bt.perception.types import NodeKind
from pico_bt.tasks.hospital.model import HospitalModel
from pico_bt.tasks.hospital.monitoring.rooms import room_confirmed, room_region
from pico_bt.worldmodel.core import WorldModel

MAP_FILE = "HospitalRoom.json"
MAP_PICTURE = "map.png"
KIND_NAMES = {int(NodeKind.OPEN): "open", int(NodeKind.INWARD): "inward", int(NodeKind.OUTWARD): "outward"}
#: walls shorter than this are not saved [m] (fragments the merging has not absorbed)
_MIN_SAVED_WALL_M = 0.2
#: room outlines are simplified to within this [m] (a few map cells)
_OUTLINE_TOLERANCE_M = 0.1


def _pt(xy) -> dict:
    return {"x": round(float(xy[0]), 4), "y": round(float(xy[1]), 4)}


def room_outline(hm: HospitalModel, seed: np.ndarray, extend_m: float,
                 walls: np.ndarray | None = None) -> np.ndarray | None:
    """The outline (K, 2) [m] of the region of free cells around ``seed``, bounded by the doors and by the
    mapped ``walls`` (W, 4) [m]; None if none.

    The walls seal what the grid alone may not: a thin wall seen many times at
    grazing angles can be worn to free cells (each beam's free polygon clips
    it), and one such hole joins two rooms into one region.
    """
    barriers = hm.barriers(extend_m)
    if walls is not None and len(walls):
        barriers = np.vstack([barriers, np.asarray(walls, float).reshape(-1, 4)])
    region = room_region(hm.grid, seed, barriers)
    if region is None or not region.mask.any():
        return None
    mask = region.mask.astype(np.uint8)
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    if not contours:
        return None
    c = max(contours, key=cv2.contourArea)
    c = cv2.approxPolyDP(c, _OUTLINE_TOLERANCE_M / hm.grid.cell, True).reshape(-1, 2)
    if len(c) < 3:
        return None
    return hm.grid.centre(c[:, 1] + region.win.i0, c[:, 0] + region.win.j0)


def inside_a_wall(xy: np.ndarray, walls: np.ndarray, margin_m: float) -> np.ndarray:
    """Per point (N,): does a wall (W, 4) [m] pass within ``margin_m`` of it and go on past it by at least
    ``margin_m`` on both sides (the point lies inside the wall, not at an end)?"""
    xy = np.asarray(xy, float).reshape(-1, 2)
    if len(xy) == 0 or len(walls) == 0:
        return np.zeros(len(xy), bool)
    p, d = walls[:, :2], walls[:, 2:] - walls[:, :2]
    length = np.maximum(norms(d), 1e-12)
    u = d / length[:, None]
    rel = xy[:, None, :] - p[None, :, :]                                  # (N, W, 2)
    along = np.einsum("nwj,wj->nw", rel, u)
    across = np.abs(rel[..., 0] * u[None, :, 1] - rel[..., 1] * u[None, :, 0])
    inside = (across <= margin_m) & (along >= margin_m) & (along <= length[None, :] - margin_m)
    return inside.any(axis=1)


def parking_wall(walls: np.ndarray, start: np.ndarray, distance_m: float | None) -> np.ndarray | None:
    """The mapped wall (2, 2) the ray back from ``start`` meets about ``distance_m`` away, or None."""
    if distance_m is None or len(walls) == 0:
        return None
    back = np.array([-math.cos(start[2]), -math.sin(start[2])])
    hit = start[:2] + distance_m * back
    p, q = walls[:, :2], walls[:, 2:]
    d = q - p
    t = np.clip(np.einsum("ij,ij->i", hit - p, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-12), 0.0, 1.0)
    dist = norms(p + t[:, None] * d - hit)
    i = int(np.argmin(dist))
    return walls[i].reshape(2, 2) if dist[i] <= 0.15 else None


def map_dict(hm: HospitalModel, wm: WorldModel, cfg: ControllerConfig) -> dict:
    """The saved map as a JSON-ready dict (see the module docstring)."""
    hc, mc = cfg.hospital, cfg.mapping
    walls = hm.walls.walls()
    walls = walls[norms(walls[:, 2:] - walls[:, :2]) >= _MIN_SAVED_WALL_M]
    points = walls.reshape(-1, 2)
    out: dict = {
        "name": "HospitalRoom",
        "description": "the map pico-bt saved after parking, in the robot's start frame",
        "task": "hospital",
        "frame": "start",
        "points": [_pt(p) for p in points],
        "walls": [[2 * i, 2 * i + 1] for i in range(len(walls))],
        "start": {"x": 0.0, "y": 0.0, "a": 0.0},
    }
    if hm.furniture:                  # EMC cabinets: closed polygons as index-pair edges into points
        cabinets = []
        for poly in hm.furniture:
            first = len(out["points"])
            out["points"] += [_pt(q) for q in poly]
            k = len(poly)
            cabinets.append([[first + i, first + (i + 1) % k] for i in range(k)])
        out["cabinets"] = cabinets
    pw = parking_wall(walls, hm.parking.pose, hm.parking.wall_distance_m)
    if pw is not None:
        out["parking_wall"] = np.round(pw, 4).tolist()
    if hm.hallway_end is not None:
        out["hallway_end"] = _pt(hm.hallway_end)
    if hm.parking.parked_pose is not None:
        x, y, a = hm.parking.parked_pose
        out["parked_pose"] = {"x": round(float(x), 4), "y": round(float(y), 4), "a": round(float(a), 4)}
    names = {r.ident: r.name for r in hm.rooms}
    rooms = []
    for r in hm.rooms:
        if r.merged_into is not None:     # its door was no door: it is another room (kept so ids stay 0..n-1)
            rooms.append({"name": r.name, "id": r.ident, "depth": r.depth, "explored": True, "confirmed": False,
                          "nodes": [], "doors": [], "merged_into": r.merged_into})
            continue
        keep = r.nodes.weight >= mc.node_min_weight
        # an open end inside a merged wall ended a partial view of it, not the wall
        keep &= ~((r.nodes.kind == int(NodeKind.OPEN))
                  & inside_a_wall(r.nodes.xy, walls, mc.open_node_inside_wall_m))
        entry: dict = {"name": r.name, "id": r.ident, "depth": r.depth, "explored": bool(r.explored),
                       "confirmed": bool(room_confirmed(r, hc, mc)),
                       "nodes": [{**_pt(xy), "kind": KIND_NAMES[int(k)], "weight": int(w)}
                                 for xy, k, w in zip(r.nodes.xy[keep], r.nodes.kind[keep], r.nodes.weight[keep])],
                       "doors": list(r.doors)}
        outline = room_outline(hm, r.seed, hc.door_barrier_extend_m, walls)
        if outline is not None:
            r.outline = outline
            entry["polygon"] = np.round(outline, 4).tolist()
        rooms.append(entry)
    out["rooms"] = rooms
    out["doors"] = [{"id": d.ident, "rooms": [names[d.room_from], names.get(d.room_to, "unexplored")],
                     "segment": np.round(np.stack([d.a, d.b]), 4).tolist(),
                     "entry": _pt(d.entry(hc.entry_offset_m)), "exit": _pt(d.exit(hc.exit_offset_m)),
                     "door_in": bool(d.door_in), "door_out": bool(d.door_out)} for d in hm.doors]
    loc = wm.localiser
    if loc is not None:
        lm = loc.landmarks
        out["landmarks"] = [{**_pt(xy), "kind": KIND_NAMES[int(k)]}
                            for xy, k in zip(lm.xy[lm.confirmed], lm.kind[lm.confirmed])]
    return out


def save_map(hm: HospitalModel, wm: WorldModel, cfg: ControllerConfig, out_dir: str | Path) -> Path:
    """Write ``HospitalRoom.json`` and ``map.png`` into ``out_dir``; the JSON's path."""
    from pico_bt.tasks.hospital.mapfile.picture import draw_map

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    data = map_dict(hm, wm, cfg)
    path = out_dir / MAP_FILE
    path.write_text(json.dumps(data, indent=1) + "\n")
    ok, png = cv2.imencode(".png", draw_map(data))       # written by Python: any path name works
    if not ok:
        raise OSError(f"could not encode {out_dir / MAP_PICTURE}")
    (out_dir / MAP_PICTURE).write_bytes(png.tobytes())
    return path


@dataclass
class SavedMap:
    """A saved map read back: what a second program starts from (start frame)."""

    walls: np.ndarray                                   # (W, 4)
    rooms: list[dict]
    doors: list[dict]
    parked_pose: np.ndarray | None = None
    parking_wall: np.ndarray | None = None
    landmarks: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    landmark_kinds: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    source: str = ""
    hallway_end: np.ndarray | None = None               # (2,) the hallway's free point farthest from the start
    cabinets: list[np.ndarray] = field(default_factory=list)   # furniture: closed polygons (K, 2)


class MapError(ValueError):
    """A saved map that cannot be used: one line naming the file and what is wrong."""


def load_saved_map(path: str | Path) -> SavedMap:
    """Read ``HospitalRoom.json`` back; :class:`MapError` names what is wrong."""
    p = Path(path)
    try:
        data = json.loads(p.read_text())
    except FileNotFoundError:
        raise MapError(f"{p}: no such map file") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise MapError(f"{p}: not a readable JSON map ({exc})") from None
    return saved_map_from_dict(data, str(p))


def saved_map_from_dict(data: object, source: str = "<map>") -> SavedMap:
    """A saved map from its JSON content; :class:`MapError` names what is wrong."""
    if not isinstance(data, dict):
        raise MapError(f"{source}: top level: must be a JSON object")
    try:
        pts = np.array([[float(q["x"]), float(q["y"])] for q in data["points"]]).reshape(-1, 2)
        walls = np.array([[*pts[int(i)], *pts[int(j)]] for i, j in data["walls"]]).reshape(-1, 4)
        rooms, doors = list(data["rooms"]), list(data["doors"])
        for r in rooms:
            str(r["name"]), int(r["id"]), int(r.get("depth", 0))
            if "polygon" in r:
                np.asarray(r["polygon"], float).reshape(-1, 2)
        for d in doors:
            int(d["id"])
            np.asarray(d["segment"], float).reshape(2, 2)
            [float(d[k][c]) for k in ("entry", "exit") for c in ("x", "y")]
        kinds = {v: k for k, v in KIND_NAMES.items()}
        lms = data.get("landmarks", [])
        lm_xy = np.array([[float(q["x"]), float(q["y"])] for q in lms]).reshape(-1, 2)
        lm_kind = np.array([kinds[q["kind"]] for q in lms], int)
        pp = data.get("parked_pose")
        parked = None if pp is None else np.array([float(pp["x"]), float(pp["y"]), float(pp["a"])])
        pw = data.get("parking_wall")
        pwall = None if pw is None else np.asarray(pw, float).reshape(2, 2)
        he = data.get("hallway_end")
        hallway_end = None if he is None else np.array([float(he["x"]), float(he["y"])])
        cabinets = [np.array([pts[int(i)] for i, _j in c]).reshape(-1, 2) for c in data.get("cabinets", [])]
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise MapError(f"{source}: not a saved pico-bt map ({type(exc).__name__}: {exc})") from None
    if not np.all(np.isfinite(walls)) or not np.all(np.isfinite(lm_xy)):
        raise MapError(f"{source}: points: not finite")
    if hallway_end is not None and not np.all(np.isfinite(hallway_end)):
        raise MapError(f"{source}: hallway_end: not finite")
    if any(len(c) < 3 or not np.all(np.isfinite(c)) for c in cabinets):
        raise MapError(f"{source}: cabinets: a polygon of fewer than three finite points")
    return SavedMap(walls, rooms, doors, parked, pwall, lm_xy, lm_kind, source, hallway_end, cabinets)


def reference_of(saved: SavedMap, cell_m: float):
    """The object search's reference (:class:`pico_bt.tasks.hospital.search.objects.ReferenceMap`) of a saved map."""
    from pico_bt.tasks.hospital.search.objects import ReferenceMap

    outlines = [np.asarray(r["polygon"], float) for r in saved.rooms if "polygon" in r]
    doors = np.array([np.asarray(d["segment"], float).reshape(4) for d in saved.doors]).reshape(-1, 4)
    # furniture saved with the map explains what the scan sees of it, faces never seen included
    edges = [np.hstack([c, np.roll(c, -1, axis=0)]) for c in saved.cabinets]
    walls = np.vstack([saved.walls, *edges]) if edges else saved.walls
    return ReferenceMap(walls, outlines, doors, cell_m)
