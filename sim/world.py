"""Worlds: the walls the laser sees and the robot must not hit, plus the task's ground truth.

Frame: world metres and radians; a heading ``a`` is counter-clockwise from +x.
Loading (JSON world files, EMC vector maps, EMC heightmaps) is in this module;
everything refused is a :class:`pico_bt.common.errors.WorldError` with one line that
names the file, the key and what is wrong: ``FILE: KEY: what is wrong``.

Formats (see contracts.md):

- JSON world: a superset of the EMC vector map (``points``, ``walls``,
  ``cabinets``, ``start``) plus ``name``, ``description``, ``task``, ``finish``,
  ``rooms``, ``doors``, ``parking_wall``, ``object``, ``hint`` and ``heightmap``
  (an image path relative to the JSON file, whose outlines are added as walls).
  Unknown keys (EMC's ``_comment``) are ignored.
- A heightmap image (.pgm, .png) on its own: EMC 2018 conventions, see
  :mod:`sim.heightmap`; start at the origin facing +x; no finish.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pico_bt.common.errors import WorldError
from sim import heightmap as hm
from sim.config import WorldLimits
from sim.geometry import clearance, points_in_polygon, polygon_area, polygon_centroid, polygon_edges, polygon_is_simple
from sim.laser import cast_rays

TASKS = ("escape-room", "hospital")
IMAGE_SUFFIXES = (".pgm", ".png")
MIN_POLYGON_AREA_M2 = 1e-6        # a cabinet or object polygon must enclose more than this
START_ON_WALL_TOL_M = 0.01        # a start closer than this to a segment lies on the wall
DEFAULT_START_GRID_M = 0.05       # default_start: spacing of the candidate grid
ENCLOSED_RAYS = 64                # default_start: a point is enclosed when rays this many ways all hit
#: the world format's bounds (README, Worlds): every coordinate within +-10 km of the origin, headings
#: within +-100 rad; beyond them float arithmetic on the map (squares, pixels, angles) stops being exact
MAX_COORD_M = 10_000.0
MAX_HEADING_RAD = 100.0


#: the keys of the JSON world format (contracts.md) and the EMC vector map
KNOWN_KEYS = frozenset({"name", "description", "task", "points", "walls", "cabinets", "start", "finish",
                        "rooms", "doors", "parking_wall", "object", "hint", "heightmap",
                        # the robot's saved map (HospitalRoom.json) adds these; a world ignores them
                        "frame", "hallway_end", "parked_pose", "landmarks"})

@dataclass(frozen=True)
class Pose:
    """A pose in the world frame [m, m, rad]."""

    x: float
    y: float
    a: float


@dataclass
class Room:
    """A ground-truth room: a name and a polygon (K, 2) [m], for scoring only."""

    name: str
    polygon: np.ndarray


@dataclass
class Door:
    """A ground-truth door: the opening segment (2, 2) [m] between two named rooms, for scoring only."""

    rooms: tuple[str, str]
    segment: np.ndarray


@dataclass
class World:
    """A loaded, validated world.

    ``segments`` holds every solid edge the laser sees, walls and cabinet edges
    alike, as rows ``(x1, y1, x2, y2)`` [m]; ``n_walls`` of them (the first ones)
    come from ``walls`` (and heightmap outlines), the rest from cabinets, in the
    order of ``cabinets`` (each a closed polygon (K, 2), edge k from vertex k to
    k+1). ``object_polygon`` is not in ``segments``: it appears only after
    parking (the simulator adds it).
    """

    name: str
    segments: np.ndarray                      # (W, 4) float64
    n_walls: int
    task: str | None = None                   # "escape-room" | "hospital" | None
    start: Pose | None = None
    finish: np.ndarray | None = None          # (2, 2): a segment
    rooms: list[Room] = field(default_factory=list)
    parking_wall: np.ndarray | None = None    # (2, 2)
    object_polygon: np.ndarray | None = None  # (K, 2)
    hint: dict | None = None
    source: str = "<memory>"                  # the file it came from, for messages
    cabinets: list[np.ndarray] = field(default_factory=list)   # closed polygons (K, 2)
    doors: list[Door] = field(default_factory=list)
    description: str = ""
    solid_mask: Any = None                    # heightmap worlds: (mask, resolution_m) for inside tests
    unknown_keys: list[str] = field(default_factory=list)    # top-level keys the format does not know (kept out)

    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, ymin, xmax, ymax) of all segments [m]."""
        pts = self.segments.reshape(-1, 2)
        return float(pts[:, 0].min()), float(pts[:, 1].min()), float(pts[:, 0].max()), float(pts[:, 1].max())

    def clearance(self, xy: Any) -> float | np.ndarray:
        """Distance [m] from a point (2,) or points (N, 2) to the nearest segment (see :func:`sim.geometry.clearance`)."""
        pts = np.asarray(xy, dtype=np.float64)
        d = clearance(np.atleast_2d(pts), self.segments)
        return float(d[0]) if pts.ndim == 1 else d

    def inside_solid(self, xy: Any) -> bool | np.ndarray:
        """True where a point (2,) or points (N, 2) lies inside a cabinet or a heightmap obstacle."""
        pts = np.asarray(xy, dtype=np.float64)
        p = np.atleast_2d(pts)
        inside = np.zeros(len(p), dtype=bool)
        for poly in self.cabinets:
            inside |= points_in_polygon(p, poly)
        if self.solid_mask is not None:
            mask, res = self.solid_mask
            rc = hm.world_to_pixel(p, mask.shape, res)
            ok = (rc[:, 0] >= 0) & (rc[:, 0] < mask.shape[0]) & (rc[:, 1] >= 0) & (rc[:, 1] < mask.shape[1])
            inside[ok] |= mask[rc[ok, 0], rc[ok, 1]]
        return bool(inside[0]) if pts.ndim == 1 else inside

    def enclosed(self, xy: Any, n_rays: int = ENCLOSED_RAYS) -> bool:
        """True when rays from ``xy`` in ``n_rays`` evenly spread directions all hit a segment."""
        angles = np.arange(n_rays) * (2.0 * math.pi / n_rays)
        return bool(np.all(np.isfinite(cast_rays(self.segments, (float(xy[0]), float(xy[1])), angles))))




def default_start(world: World, radius_m: float, grid_m: float = DEFAULT_START_GRID_M,
                  limits: WorldLimits | None = None) -> Pose:
    """A start for a world that has none (the EMC maps): the most open enclosed free point, heading 0.

    Candidates are the points of a ``grid_m`` grid over the world's bounds
    (aligned to the bounds' lower corner, so the choice is deterministic); the
    grid coarsens (``g = grid_m sqrt(cells / start_search_cells)``) until it
    holds at most ``limits.start_search_cells`` points, so memory and time stay
    bounded for any world. Of those not inside a solid and with clearance >=
    ``radius_m`` they are tried in order of decreasing clearance (ties: lower
    x, then lower y), and the first one that is enclosed (rays in
    ``ENCLOSED_RAYS`` directions all hit a segment: not outside the building)
    is returned; at most ``limits.start_search_tries`` are tried.
    """
    limits = limits or WorldLimits()
    xmin, ymin, xmax, ymax = world.bounds()
    span_x, span_y = xmax - xmin, ymax - ymin
    cells = (span_x / grid_m + 1.0) * (span_y / grid_m + 1.0)
    if cells > limits.start_search_cells:
        grid_m *= math.sqrt(cells / limits.start_search_cells) * 1.01
    nx = min(int(math.floor(span_x / grid_m)) + 1, limits.start_search_cells)
    ny = min(int(math.floor(span_y / grid_m)) + 1, max(1, limits.start_search_cells // nx))
    xs = xmin + grid_m * np.arange(nx)
    ys = ymin + grid_m * np.arange(ny)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    pts = np.round(np.column_stack([gx.ravel(), gy.ravel()]), 9)   # no float dust in the chosen pose
    clear = world.clearance(pts)
    ok = (clear >= radius_m) & ~world.inside_solid(pts)
    pts, clear = pts[ok], clear[ok]
    order = np.lexsort((pts[:, 1], pts[:, 0], -clear))
    for i in order[:limits.start_search_tries]:
        if world.enclosed(pts[i]):
            return Pose(float(pts[i, 0]), float(pts[i, 1]), 0.0)
    tried = "" if len(order) <= limits.start_search_tries else f" among the {limits.start_search_tries} most open"
    raise WorldError(f"{world.source}: start: the world has none and no enclosed free point "
                     f"with {radius_m} m clearance was found{tried} (grid {grid_m:.3g} m): give a start pose")


# --------------------------------------------------------------------------- loading


class _Checker:
    """Validation helpers that raise one-line WorldErrors naming the file and the key."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, key: str, what: str) -> None:
        raise WorldError(f"{self.source}: {key}: {what}")

    def number(self, value: Any, key: str, limit: float = MAX_COORD_M) -> float:
        """A finite number within +-``limit`` (a coordinate: 10 km), as a float."""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, f"must be a number, not {_show(value)}")
        if isinstance(value, float) and not math.isfinite(value):
            self.fail(key, f"must be a finite number, not {value}")
        if abs(value) > limit:       # compared before float(): an int of 400 digits does not fit one
            self.fail(key, f"{_show(value)} is out of range (at most {limit:g} either way)")
        return float(value)

    def text(self, value: Any, key: str) -> str:
        if not isinstance(value, str):
            self.fail(key, f"must be a string, not {_show(value)}")
        return value

    def simple_polygon(self, poly: np.ndarray, key: str) -> np.ndarray:
        """``poly`` if it encloses an area and no two of its edges cross (not a bow-tie)."""
        if not polygon_is_simple(poly):
            self.fail(key, "the polygon crosses itself (edges that are not neighbours intersect)")
        if polygon_area(poly) <= MIN_POLYGON_AREA_M2:
            self.fail(key, "the polygon encloses no area (its points are collinear or coincide)")
        return poly

    def xy(self, value: Any, key: str) -> np.ndarray:
        """[x, y] pair of numbers."""
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            self.fail(key, f"must be a point [x, y], not {_show(value)}")
        return np.array([self.number(value[0], f"{key}[0]"), self.number(value[1], f"{key}[1]")])

    def segment(self, value: Any, key: str) -> np.ndarray:
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            self.fail(key, f"must be a segment [[x1, y1], [x2, y2]], not {_show(value)}")
        seg = np.vstack([self.xy(value[0], f"{key}[0]"), self.xy(value[1], f"{key}[1]")])
        if np.all(seg[0] == seg[1]):
            self.fail(key, "segment has zero length")
        return seg

    def polygon(self, value: Any, key: str) -> np.ndarray:
        if not isinstance(value, (list, tuple)):
            self.fail(key, f"must be a list of [x, y] points, not {_show(value)}")
        if len(value) < 3:
            self.fail(key, f"a polygon needs at least three points, got {len(value)}")
        return np.vstack([self.xy(p, f"{key}[{i}]") for i, p in enumerate(value)])

    def index_pair(self, value: Any, key: str, n_points: int) -> tuple[int, int]:
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            self.fail(key, f"must be a pair of point indices [i, j], not {_show(value)}")
        out = []
        for v in value:
            if isinstance(v, bool) or not isinstance(v, int):
                self.fail(key, f"point indices must be integers, not {_show(v)}")
            if not 0 <= v < n_points:
                self.fail(key, f"index {v} out of range ({n_points} points)")
            out.append(v)
        return out[0], out[1]

    def edge_ring(self, value: Any, key: str, points: np.ndarray) -> np.ndarray:
        """A closed polygon (K, 2) given as index-pair edges in any order and direction."""
        if not isinstance(value, (list, tuple)):
            self.fail(key, f"must be a list of index-pair edges, not {_show(value)}")
        edges = [self.index_pair(e, f"{key}[{i}]", len(points)) for i, e in enumerate(value)]
        if len(edges) < 3:
            self.fail(key, f"a closed polygon needs at least three edges, got {len(edges)}")
        nbrs: dict[int, list[int]] = {}
        for i, j in edges:
            if i == j:
                self.fail(key, f"edge [{i}, {j}] has zero length")
            nbrs.setdefault(i, []).append(j)
            nbrs.setdefault(j, []).append(i)
        if any(len(n) != 2 for n in nbrs.values()) or len(nbrs) != len(edges):
            self.fail(key, "edges do not form one closed polygon (every point must join exactly two edges)")
        ring = [edges[0][0], edges[0][1]]
        while len(ring) < len(edges):
            a, b = nbrs[ring[-1]]
            ring.append(a if a != ring[-2] else b)
        if ring[0] not in nbrs[ring[-1]] or len(set(ring)) != len(edges):
            self.fail(key, "edges do not form one closed polygon")
        poly = points[ring]
        if len(np.unique(poly, axis=0)) < 3:
            self.fail(key, "a closed polygon needs at least three distinct points")
        return poly


def _show(value: Any) -> str:
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10 ** 30:
        return f"an integer of {len(str(abs(value))) if abs(value) < 10 ** 4000 else 'over 4000'} digits"
    try:
        text = json.dumps(value) if not isinstance(value, float) else repr(value)
    except (ValueError, RecursionError):
        text = type(value).__name__
    return text if len(text) <= 40 else text[:37] + "..."


def _bad_text(value: Any, key: str) -> tuple[str, str] | None:
    """(key, string shown escaped) of the first string in ``value`` that is not valid Unicode, or None.

    JSON's ``\\ud800`` escapes decode to lone surrogates; they cannot be
    printed, written as UTF-8 or drawn, so the world is refused rather than
    crash later. Walks the nesting with a stack (no recursion limit).
    """
    stack = [(key, value)]
    while stack:
        where, v = stack.pop()
        if isinstance(v, dict):
            for k, item in reversed(list(v.items())):
                if not _is_text(k):
                    return f"{where} (a key)" if where else "a key", _escaped(k)
                stack.append((f"{where}.{k}" if where else k, item))
        elif isinstance(v, list):
            stack.extend((f"{where}[{i}]", item) for i, item in reversed(list(enumerate(v))))
        elif isinstance(v, str) and not _is_text(v):
            return where, _escaped(v)
    return None


def _is_text(s: str) -> bool:
    try:
        s.encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


def _escaped(s: str) -> str:
    return s.encode("utf-8", "backslashreplace").decode("ascii", "replace")


def _display_stem(path: Path) -> str:
    """The file's stem as text: bytes that are not UTF-8 (os.fsdecode's surrogates) become U+FFFD."""
    return path.stem.encode("utf-8", "surrogateescape").decode("utf-8", "replace")


def load_world(path: str | Path, *, resolution_m: float = hm.RESOLUTION_M,
               threshold: int = hm.THRESHOLD, epsilon_px: float = hm.EPSILON_PX,
               limits: WorldLimits | None = None) -> World:
    """Load and validate a world file: a JSON world / EMC vector map, or an EMC heightmap image.

    ``resolution_m`` [m/px], ``threshold`` (pixel values below it are obstacles)
    and ``epsilon_px`` apply to heightmap images; ``limits`` bound the file
    size, the number of segments and the image size. Anything that does not
    fit raises :class:`WorldError` with ``FILE: KEY: what is wrong``.
    """
    path = Path(path)
    source = str(path)
    check = _Checker(source)
    limits = limits or WorldLimits()
    hm_args = dict(resolution_m=resolution_m, threshold=threshold, epsilon_px=epsilon_px, limits=limits)
    if not path.is_file():
        check.fail("file", "no such file" if not path.exists() else "not a regular file")
    try:
        size = path.stat().st_size
    except OSError as exc:
        check.fail("file", f"cannot read: {exc.strerror}")
    if size > limits.max_file_bytes:
        check.fail("file", f"{size} bytes is more than the {limits.max_file_bytes} a world may have "
                           "([sim.limits] max_file_bytes)")
    if path.suffix.lower() in IMAGE_SUFFIXES:
        segs, solid = _heightmap(path, check, "heightmap", **hm_args)
        world = World(name=_display_stem(path), segments=segs, n_walls=len(segs), source=source,
                      start=Pose(0.0, 0.0, 0.0), solid_mask=solid)
        _check_start(world, check)
        return world
    try:
        with path.open("rb") as fh:
            raw = fh.read(limits.max_file_bytes + 1)
        text = raw.decode("utf-8")
    except OSError as exc:
        check.fail("file", f"cannot read: {exc.strerror}")
    except UnicodeDecodeError as exc:
        check.fail("file", f"not UTF-8 text (byte {exc.start}: {raw[exc.start:exc.start + 1]!r})")
    if len(raw) > limits.max_file_bytes:
        check.fail("file", f"more than the {limits.max_file_bytes} bytes a world may have")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        check.fail(f"line {exc.lineno}", f"invalid JSON: {exc.msg} (column {exc.colno})")
    except RecursionError:
        check.fail("file", "JSON nested too deeply")
    except ValueError as exc:            # Python's digit limit on integers (over 4300 digits)
        check.fail("file", f"invalid JSON number: {str(exc).split(';')[0]}")
    if not isinstance(data, dict):
        check.fail("top level", f"must be a JSON object, not {type(data).__name__}")
    _check_sizes(data, check, limits)
    bad = _bad_text(data, "")
    if bad is not None:
        check.fail(bad[0] or "text", f"'{bad[1][:40]}' is not valid Unicode text (a lone surrogate)")
    return _from_dict(data, path, check, hm_args)


def _check_sizes(data: dict, check: _Checker, limits: WorldLimits) -> None:
    """Refuse, before any per-item work, more walls, cabinet edges or points than ``limits`` allow."""
    limit = limits.max_segments
    n_edges = len(data["walls"]) if isinstance(data.get("walls"), list) else 0
    if isinstance(data.get("cabinets"), list):
        n_edges += sum(len(c) for c in data["cabinets"] if isinstance(c, list))
    if n_edges > limit:
        check.fail("walls", f"{n_edges} segments (walls and cabinet edges) are more than the {limit} a world "
                            "may have ([sim.limits] max_segments)")
    n_points = len(data["points"]) if isinstance(data.get("points"), list) else 0
    if n_points > 2 * limit:
        check.fail("points", f"{n_points} points are more than the {2 * limit} a world may have "
                             "(twice [sim.limits] max_segments)")


def _from_dict(data: dict, path: Path, check: _Checker, hm_args: dict) -> World:
    points = _points(data, check)
    wall_rows = []
    if "walls" in data:
        if not isinstance(data["walls"], list):
            check.fail("walls", f"must be a list of index pairs, not {_show(data['walls'])}")
        for k, pair in enumerate(data["walls"]):
            i, j = check.index_pair(pair, f"walls[{k}]", len(points))
            if np.all(points[i] == points[j]):
                check.fail(f"walls[{k}]", f"zero-length wall (points {i} and {j} coincide)")
            wall_rows.append(np.concatenate([points[i], points[j]]))
    solid = None
    start_default = None
    if "heightmap" in data:
        rel = data["heightmap"]
        if not isinstance(rel, str) or not rel:
            check.fail("heightmap", f"must be an image path, not {_show(rel)}")
        img_path = path.parent / rel
        if not img_path.is_file():
            check.fail("heightmap", f"no such image '{rel}' (looked at {img_path})")
        segs, solid = _heightmap(img_path, check, "heightmap", **hm_args)
        wall_rows.extend(segs)
        start_default = Pose(0.0, 0.0, 0.0)          # EMC 2018 convention
    cabinets = []
    if "cabinets" in data:
        if not isinstance(data["cabinets"], list):
            check.fail("cabinets", f"must be a list of polygons, not {_show(data['cabinets'])}")
        cabinets = [check.simple_polygon(check.edge_ring(c, f"cabinets[{k}]", points), f"cabinets[{k}]")
                    for k, c in enumerate(data["cabinets"])]
    rows = wall_rows + [r for c in cabinets for r in polygon_edges(c)]
    if not rows:
        check.fail("walls", "the world has no walls, cabinets or heightmap obstacles")
    if len(rows) > hm_args["limits"].max_segments:
        check.fail("walls", f"{len(rows)} segments (walls, cabinet edges, outlines) are more than the "
                            f"{hm_args['limits'].max_segments} a world may have ([sim.limits] max_segments)")
    world = World(name=str(data.get("name", _display_stem(path))),
                  segments=np.array(rows, dtype=np.float64).reshape(-1, 4),
                  n_walls=len(wall_rows), source=str(path), cabinets=cabinets, solid_mask=solid)
    if "name" in data and not isinstance(data["name"], str):
        check.fail("name", f"must be a string, not {_show(data['name'])}")
    if "description" in data:
        if not isinstance(data["description"], str):
            check.fail("description", f"must be a string, not {_show(data['description'])}")
        world.description = data["description"]
    if "task" in data:
        if data["task"] not in TASKS:
            check.fail("task", f"must be one of {', '.join(TASKS)}, not {_show(data['task'])}")
        world.task = data["task"]
    world.start = _start(data["start"], check, points) if "start" in data else start_default
    if "finish" in data:
        world.finish = check.segment(data["finish"], "finish")
    if "parking_wall" in data:
        world.parking_wall = check.segment(data["parking_wall"], "parking_wall")
    if "rooms" in data:
        world.rooms = _rooms(data["rooms"], check)
    if "doors" in data:
        world.doors = _doors(data["doors"], check)
    if "object" in data:
        obj = data["object"]
        if not isinstance(obj, dict) or "polygon" not in obj:
            check.fail("object", f"must be an object {{\"polygon\": [[x, y], ...]}}, not {_show(obj)}")
        world.object_polygon = check.simple_polygon(check.polygon(obj["polygon"], "object.polygon"),
                                                    "object.polygon")
    if "hint" in data:
        if not isinstance(data["hint"], dict):
            check.fail("hint", f"must be an object such as {{\"room\": NAME}}, not {_show(data['hint'])}")
        world.hint = dict(data["hint"])
    # Extra keys are allowed (the format is a superset, and users add their own), but a
    # misspelt one would silently change nothing: say which were not used.
    world.unknown_keys = sorted(k for k in data if k not in KNOWN_KEYS and not k.startswith("_"))
    _check_start(world, check)
    return world


def _points(data: dict, check: _Checker) -> np.ndarray:
    raw = data.get("points", [])
    if not isinstance(raw, list):
        check.fail("points", f"must be a list of {{\"x\": .., \"y\": ..}}, not {_show(raw)}")
    pts = np.zeros((len(raw), 2))
    for k, p in enumerate(raw):
        if not isinstance(p, dict):
            check.fail(f"points[{k}]", f"must be an object {{\"x\": .., \"y\": ..}}, not {_show(p)}")
        for c, name in enumerate(("x", "y")):
            if name not in p:
                check.fail(f"points[{k}]", f"missing '{name}'")
            pts[k, c] = check.number(p[name], f"points[{k}].{name}")
    return pts


def _start(raw: Any, check: _Checker, points: np.ndarray) -> Pose:
    """A pose {x, y, a} (a defaults to 0), or EMC's polygon of index-pair edges: its centroid, a = 0."""
    if isinstance(raw, dict):
        for name in ("x", "y"):
            if name not in raw:
                check.fail("start", f"missing '{name}' (a pose is {{\"x\": .., \"y\": .., \"a\": ..}})")
        return Pose(check.number(raw["x"], "start.x"), check.number(raw["y"], "start.y"),
                    check.number(raw.get("a", 0.0), "start.a", limit=MAX_HEADING_RAD))
    if isinstance(raw, list) and raw:
        edges = raw[0] if isinstance(raw[0], list) and raw[0] and isinstance(raw[0][0], list) else raw
        key = "start[0]" if edges is not raw else "start"
        if edges is not raw and len(raw) != 1:
            check.fail("start", f"the polygon form holds exactly one polygon, got {len(raw)}")
        c = polygon_centroid(check.edge_ring(edges, key, points))
        return Pose(float(c[0]), float(c[1]), 0.0)
    check.fail("start", f"must be a pose {{\"x\", \"y\", \"a\"}} or a polygon of index-pair edges, not {_show(raw)}")
    raise AssertionError  # unreachable


def _rooms(raw: Any, check: _Checker) -> list[Room]:
    """Ground-truth rooms: entries with a polygon. Entries without one (the robot's saved map
    describes its rooms by corner nodes and doors) are not ground truth and are skipped."""
    if not isinstance(raw, list):
        check.fail("rooms", f"must be a list of {{\"name\", \"polygon\"}}, not {_show(raw)}")
    rooms = []
    for k, r in enumerate(raw):
        if not isinstance(r, dict):
            check.fail(f"rooms[{k}]", f"must be an object {{\"name\", \"polygon\"}}, not {_show(r)}")
        if "polygon" not in r:
            continue
        name = r.get("name", f"room {k}")
        if not isinstance(name, (str, int)) or isinstance(name, bool):
            check.fail(f"rooms[{k}].name", f"must be a string, not {_show(name)}")
        rooms.append(Room(str(name), check.polygon(r["polygon"], f"rooms[{k}].polygon")))
    return rooms


def _doors(raw: Any, check: _Checker) -> list[Door]:
    if not isinstance(raw, list):
        check.fail("doors", f"must be a list of {{\"rooms\": [A, B], \"segment\": ..}}, not {_show(raw)}")
    doors = []
    for k, d in enumerate(raw):
        if not isinstance(d, dict) or "segment" not in d or "rooms" not in d:
            check.fail(f"doors[{k}]", f"must be an object {{\"rooms\": [A, B], \"segment\": ..}}, not {_show(d)}")
        names = d["rooms"]
        if not isinstance(names, list) or len(names) != 2 or not all(isinstance(n, str) for n in names):
            check.fail(f"doors[{k}].rooms", f"must be two room names, not {_show(names)}")
        doors.append(Door((names[0], names[1]), check.segment(d["segment"], f"doors[{k}].segment")))
    return doors


def _heightmap(path: Path, check: _Checker, key: str, resolution_m: float, threshold: int,
               epsilon_px: float, limits: WorldLimits) -> tuple[np.ndarray, tuple[np.ndarray, float]]:
    """Wall segments and the solid mask of a heightmap image, within ``limits`` (size read from the header first)."""
    name = _display_stem(path) + path.suffix
    try:
        size = path.stat().st_size
        shape = hm.image_size(path)
    except OSError as exc:
        check.fail(key, f"cannot read image {name}: {exc.strerror}")
    if size > limits.max_file_bytes:
        check.fail(key, f"image {name}: {size} bytes is more than the {limits.max_file_bytes} allowed "
                        "([sim.limits] max_file_bytes)")
    if shape is None:
        check.fail(key, f"cannot read image {name} (expected a grayscale PGM or PNG)")
    width, height = shape
    if width <= 0 or height <= 0 or width * height > limits.max_image_pixels:
        check.fail(key, f"image {name} is {width} x {height} px: at most {limits.max_image_pixels} pixels "
                        "are allowed ([sim.limits] max_image_pixels)")
    img = hm.read_image(str(path))
    if img is None:
        check.fail(key, f"cannot read image {name} (expected a grayscale PGM or PNG)")
    mask = hm.obstacle_mask(img, threshold)
    try:
        segs = hm.mask_segments(mask, resolution_m, epsilon_px, max_segments=limits.max_segments)
    except hm.TooManySegments as exc:
        check.fail(key, f"image {name} has {exc} outline segments or more: at most {limits.max_segments} "
                        "are allowed ([sim.limits] max_segments)")
    if len(segs) == 0:
        check.fail(key, f"image {name} has no obstacles (no pixel below {threshold})")
    return segs, (mask, resolution_m)


def start_problem(world: World, start: Pose) -> str | None:
    """Why ``start`` cannot be a start pose in ``world`` (None: it can).

    Refused: a coordinate or heading that is not a finite number, on a wall
    (within ``START_ON_WALL_TOL_M``), inside a cabinet or obstacle, or outside
    the bounding box of the walls (the robot would see nothing).
    """
    for name, value in (("x", start.x), ("y", start.y), ("heading", start.a)):
        if not (isinstance(value, (int, float)) and math.isfinite(value)):
            return f"{name} {value!r} is not a finite number"
    xy = (start.x, start.y)
    where = f"({start.x:g}, {start.y:g})"
    x0, y0, x1, y1 = world.bounds()
    if not (x0 <= start.x <= x1 and y0 <= start.y <= y1):
        return f"{where} lies outside the world (x {x0:g} to {x1:g}, y {y0:g} to {y1:g})"
    d = world.clearance(xy)
    if d < START_ON_WALL_TOL_M:
        return f"{where} lies on a wall ({d:.3f} m from it)"
    if world.inside_solid(xy):
        return f"{where} lies inside a cabinet or obstacle"
    return None


def _check_start(world: World, check: _Checker) -> None:
    if world.start is not None:
        problem = start_problem(world, world.start)
        if problem:
            check.fail("start", problem)


# --------------------------------------------------------------------------- saving


def world_to_dict(world: World) -> dict:
    """The world as a JSON world dict: points/walls/cabinets rebuilt from the segments, plus the optional keys.

    Equal points are shared; loading the dict back gives the same segments in the same order.
    Heightmap outlines are written as plain walls.
    """
    index: dict[tuple[float, float], int] = {}
    points: list[dict] = []

    def pid(x: float, y: float) -> int:
        key = (float(x), float(y))
        if key not in index:
            index[key] = len(points)
            points.append({"x": key[0], "y": key[1]})
        return index[key]

    walls = [[pid(s[0], s[1]), pid(s[2], s[3])] for s in world.segments[:world.n_walls]]
    cabinets = []
    for poly in world.cabinets:
        ids = [pid(x, y) for x, y in poly]
        cabinets.append([[ids[k], ids[(k + 1) % len(ids)]] for k in range(len(ids))])
    out: dict[str, Any] = {"name": world.name}
    if world.description:
        out["description"] = world.description
    if world.task:
        out["task"] = world.task
    out.update(points=points, walls=walls)
    if cabinets:
        out["cabinets"] = cabinets
    if world.start is not None:
        out["start"] = {"x": world.start.x, "y": world.start.y, "a": world.start.a}
    if world.finish is not None:
        out["finish"] = np.asarray(world.finish, dtype=float).tolist()
    if world.rooms:
        out["rooms"] = [{"name": r.name, "polygon": np.asarray(r.polygon, dtype=float).tolist()} for r in world.rooms]
    if world.doors:
        out["doors"] = [{"rooms": list(d.rooms), "segment": np.asarray(d.segment, dtype=float).tolist()}
                        for d in world.doors]
    if world.parking_wall is not None:
        out["parking_wall"] = np.asarray(world.parking_wall, dtype=float).tolist()
    if world.object_polygon is not None:
        out["object"] = {"polygon": np.asarray(world.object_polygon, dtype=float).tolist()}
    if world.hint is not None:
        out["hint"] = dict(world.hint)
    return out


def save_world(world: World, path: str | Path) -> Path:
    """Write ``world_to_dict(world)`` as JSON to ``path``; returns the path."""
    path = Path(path)
    path.write_text(json.dumps(world_to_dict(world), indent=1) + "\n", encoding="utf-8")
    return path
