"""Pictures of worlds and runs (OpenCV): PNGs and MP4 videos.

The picture has x to the right and y up, at a fixed scale [px/m] chosen from
the world's bounds (:class:`View`). Ground truth (walls, the true path) is
drawn in the world frame; the controller's :class:`pico_bt.robot.loop.Beliefs` are
in the odometry frame and are placed in the world through the start pose
``p_w = R(a0) p_o + (x0, y0)`` (ground truth, fine for pictures).
"""
from __future__ import annotations

import math
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from pico_bt.robot.io import Beliefs
from sim.config import FootprintConfig
from sim.world import Pose, World

# Colours (BGR).
WHITE = (255, 255, 255)
WALL = (30, 30, 30)
CABINET = (40, 90, 140)
START = (40, 160, 40)
FINISH = (40, 40, 220)
PARKING = (200, 120, 0)
OBJECT = (180, 0, 180)
PATH = (220, 140, 40)
ROBOT = (0, 110, 255)
LASER = (90, 0, 170)
BELIEF_SEG = (0, 170, 255)
GAP = (200, 200, 0)
TARGET = (255, 0, 200)
LANDMARK = (120, 60, 0)
TEXT = (20, 20, 20)
MAP_WALL = (60, 120, 200)
DOOR = (40, 170, 40)
ENTRY = (200, 80, 0)
EXIT = (0, 0, 210)
FRONTIER = (200, 0, 200)
TOUR = (0, 0, 230)
# Corner-node kinds as pico_bt.perception.types.NodeKind numbers them: open, inward, outward.
NODE_COLOURS = {0: (0, 200, 230), 1: (0, 160, 0), 2: (0, 0, 220)}
ROOM_FILLS = [(235, 225, 245), (225, 245, 230), (245, 235, 220), (220, 235, 250), (240, 240, 215), (230, 230, 230)]


@dataclass(frozen=True)
class View:
    """World-to-pixel mapping: ``u = m + (x - xmin) s``, ``v = m + (ymax - y) s`` (y up)."""

    xmin: float
    ymax: float
    scale_px_per_m: float
    margin_px: int
    width: int
    height: int

    @classmethod
    def fit(cls, bounds: tuple[float, float, float, float], max_px: int = 900, margin_px: int = 30,
            max_scale_px_per_m: float = 120.0) -> "View":
        """The view showing ``bounds`` (xmin, ymin, xmax, ymax) [m] within ``max_px`` pixels."""
        xmin, ymin, xmax, ymax = bounds
        span = max(xmax - xmin, ymax - ymin, 1e-6)
        s = min((max_px - 2 * margin_px) / span, max_scale_px_per_m)
        w = int(math.ceil((xmax - xmin) * s)) + 2 * margin_px
        h = int(math.ceil((ymax - ymin) * s)) + 2 * margin_px
        return cls(xmin, ymax, s, margin_px, w + w % 2, h + h % 2)   # even sizes suit video codecs

    def px(self, xy: np.ndarray) -> np.ndarray:
        """Pixel coordinates (..., 2) int32 of world points (..., 2) [m]."""
        xy = np.asarray(xy, dtype=float)
        u = self.margin_px + (xy[..., 0] - self.xmin) * self.scale_px_per_m
        v = self.margin_px + (self.ymax - xy[..., 1]) * self.scale_px_per_m
        return np.rint(np.stack([u, v], axis=-1)).astype(np.int32)

    def blank(self) -> np.ndarray:
        return np.full((self.height, self.width, 3), WHITE, np.uint8)


def world_bounds(world: World) -> tuple[float, float, float, float]:
    """Bounds [m] of the walls, the object, the start and the finish."""
    pts = [world.segments.reshape(-1, 2)]
    if world.object_polygon is not None:
        pts.append(np.asarray(world.object_polygon, float))
    if world.finish is not None:
        pts.append(np.asarray(world.finish, float))
    if world.start is not None:
        pts.append(np.array([[world.start.x, world.start.y]]))
    p = np.vstack(pts)
    return float(p[:, 0].min()), float(p[:, 1].min()), float(p[:, 0].max()), float(p[:, 1].max())


def odom_to_world(start: Pose, xy: np.ndarray) -> np.ndarray:
    """Points (..., 2) from the odometry frame to the world frame: ``R(a0) p + (x0, y0)``."""
    xy = np.asarray(xy, dtype=float)
    c, s = math.cos(start.a), math.sin(start.a)
    return np.stack([start.x + c * xy[..., 0] - s * xy[..., 1],
                     start.y + s * xy[..., 0] + c * xy[..., 1]], axis=-1)


def _segments(img: np.ndarray, view: View, segs: np.ndarray, colour, thickness: int) -> None:
    for (u1, v1), (u2, v2) in view.px(np.asarray(segs, float).reshape(-1, 2, 2)):
        cv2.line(img, (int(u1), int(v1)), (int(u2), int(v2)), colour, thickness, cv2.LINE_AA)


def _arrow(img: np.ndarray, view: View, pose: Pose, length_m: float, colour, thickness: int = 2) -> None:
    a = view.px([pose.x, pose.y])
    b = view.px([pose.x + length_m * math.cos(pose.a), pose.y + length_m * math.sin(pose.a)])
    cv2.arrowedLine(img, (int(a[0]), int(a[1])), (int(b[0]), int(b[1])), colour, thickness, cv2.LINE_AA,
                    tipLength=0.35)


def drawable_text(text: str) -> str:
    """``text`` as OpenCV's Hershey fonts can draw it: printable ASCII, anything else as '?'.

    cv2.putText takes UTF-8 and crashes the process on a string it cannot
    encode (a lone surrogate, from a JSON escape or a file name that is not UTF-8).
    """
    return "".join(c if " " <= c <= "~" else "?" for c in str(text))


#: text is drawn only with its origin within this many pixels of the image (off-image text is not seen)
TEXT_REACH_PX = 10_000


def _text(img: np.ndarray, text: str, org: tuple[int, int], colour=TEXT, scale: float = 0.5) -> None:
    u, v = org
    if not (abs(u) <= TEXT_REACH_PX and abs(v) <= TEXT_REACH_PX):
        return
    cv2.putText(img, drawable_text(text), (int(u), int(v)), cv2.FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv2.LINE_AA)


def draw_world(world: World, view: View | None = None, img: np.ndarray | None = None,
               show_object: bool = True) -> tuple[np.ndarray, View]:
    """Draw rooms (faint), walls, cabinets, start arrow, finish line, parking wall and object; returns (image, view)."""
    view = view or View.fit(world_bounds(world))
    img = view.blank() if img is None else img
    for i, room in enumerate(world.rooms):
        poly = view.px(room.polygon)
        cv2.fillPoly(img, [poly], ROOM_FILLS[i % len(ROOM_FILLS)], cv2.LINE_AA)
        c = poly.mean(axis=0).astype(int)
        _text(img, room.name, (int(c[0]) - 4 * len(room.name), int(c[1])), (150, 150, 150), 0.4)
    _segments(img, view, world.segments[:world.n_walls], WALL, 2)
    _segments(img, view, world.segments[world.n_walls:], CABINET, 2)
    if world.parking_wall is not None:
        _segments(img, view, world.parking_wall, PARKING, 4)
    if world.finish is not None:
        _segments(img, view, world.finish, FINISH, 2)
    if show_object and world.object_polygon is not None:
        cv2.polylines(img, [view.px(world.object_polygon)], True, OBJECT, 2, cv2.LINE_AA)
    if world.start is not None:
        _arrow(img, view, world.start, 0.4, START, 2)
    return img, view


def draw_footprint(img: np.ndarray, view: View, pose: Pose, footprint: FootprintConfig, colour=ROBOT) -> None:
    """The footprint (circle or box) at ``pose`` and its heading."""
    c = view.px([pose.x, pose.y])
    if footprint.shape == "circle":
        cv2.circle(img, (int(c[0]), int(c[1])), max(1, int(round(footprint.radius_m * view.scale_px_per_m))),
                   colour, 2, cv2.LINE_AA)
    else:
        hx, hy = footprint.box_length_m / 2, footprint.box_width_m / 2
        corners = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
        cv2.polylines(img, [view.px(odom_to_world(pose, corners))], True, colour, 2, cv2.LINE_AA)
    _arrow(img, view, pose, footprint.bounding_radius_m() * 1.4, colour, 2)


def draw_beliefs(img: np.ndarray, view: View, beliefs: Beliefs, start: Pose) -> None:
    """The controller's beliefs (start frame) in the world: its map (walls, doors with entry and exit points,
    rooms, frontiers), this scan's segments, gaps and corner nodes, landmarks, target, pose, state."""
    if len(beliefs.map_walls):
        _segments(img, view, odom_to_world(start, np.asarray(beliefs.map_walls).reshape(-1, 2)), MAP_WALL, 1)
    if len(beliefs.doors):
        _segments(img, view, odom_to_world(start, np.asarray(beliefs.doors).reshape(-1, 2)), DOOR, 2)
        pts = view.px(odom_to_world(start, np.asarray(beliefs.door_points).reshape(-1, 2)))
        for k, (u, v) in enumerate(pts):
            cv2.circle(img, (int(u), int(v)), 3, ENTRY if k % 2 == 0 else EXIT, -1, cv2.LINE_AA)
    for name, seed, explored in beliefs.rooms:
        u, v = view.px(odom_to_world(start, np.asarray(seed, float)))
        _text(img, f"{name}{'' if explored else ' ?'}", (int(u) - 20, int(v) + 14), DOOR, 0.4)
    for u, v in view.px(odom_to_world(start, np.asarray(beliefs.frontiers).reshape(-1, 2))):
        cv2.drawMarker(img, (int(u), int(v)), FRONTIER, cv2.MARKER_DIAMOND, 10, 2)
    if beliefs.object_xy is not None:
        u, v = view.px(odom_to_world(start, np.asarray(beliefs.object_xy, float)))
        cv2.drawMarker(img, (int(u), int(v)), OBJECT, cv2.MARKER_TILTED_CROSS, 16, 2)
    if len(beliefs.segments):
        _segments(img, view, odom_to_world(start, np.asarray(beliefs.segments).reshape(-1, 2)), BELIEF_SEG, 2)
    if len(beliefs.gaps):
        _segments(img, view, odom_to_world(start, np.asarray(beliefs.gaps).reshape(-1, 2)), GAP, 1)
    for (u, v), kind in zip(view.px(odom_to_world(start, np.asarray(beliefs.nodes).reshape(-1, 2))),
                            np.asarray(beliefs.node_kinds).reshape(-1)):
        cv2.circle(img, (int(u), int(v)), 4, NODE_COLOURS.get(int(kind), TEXT), -1, cv2.LINE_AA)
    for u, v in view.px(odom_to_world(start, np.asarray(beliefs.landmarks).reshape(-1, 2))):
        cv2.rectangle(img, (int(u) - 5, int(v) - 5), (int(u) + 5, int(v) + 5), LANDMARK, 1, cv2.LINE_AA)
    if beliefs.target is not None:
        u, v = view.px(odom_to_world(start, np.asarray(beliefs.target)))
        cv2.drawMarker(img, (int(u), int(v)), TARGET, cv2.MARKER_CROSS, 14, 2)
    px, py = odom_to_world(start, np.asarray(beliefs.pose[:2]))
    _arrow(img, view, Pose(float(px), float(py), start.a + beliefs.pose[2]), 0.3, BELIEF_SEG, 1)
    if beliefs.state:
        _text(img, beliefs.state, (8, view.height - 10))


def render_world_png(world: World, out_png: str | Path, tour: np.ndarray | None = None, caption: str = "") -> Path:
    """Write a picture of ``world`` (for ``pico worlds render``); ``tour``, a polyline (K, 2) [m] in the world
    frame (the lower bound's shortest tour), drawn over it, and ``caption`` at the bottom."""
    img, view = draw_world(world)
    if tour is not None and len(tour) > 1:
        cv2.polylines(img, [view.px(np.asarray(tour, dtype=float))], False, TOUR, 2, cv2.LINE_AA)
    _text(img, world.name, (8, 18))
    if caption:
        _text(img, caption, (8, img.shape[0] - 10))
    return _write_png(img, out_png)


def render_run(world: World, path: np.ndarray, final_pose: Pose, beliefs: Beliefs | None, out_png: str | Path,
               caption: str = "", start: Pose | None = None, footprint: FootprintConfig | None = None) -> Path:
    """Write ``run.png``: the world, the path driven (K, 2+) [m], the final footprint and the beliefs overlaid.

    ``start`` is the true start pose (default ``world.start``) that places the
    odometry-frame beliefs; the picture's extent covers the world and the path.
    """
    start = start or world.start or Pose(0.0, 0.0, 0.0)
    footprint = footprint or FootprintConfig()
    path = np.asarray(path, dtype=float)
    bounds = world_bounds(world)
    if path.ndim == 2 and len(path):
        r = footprint.bounding_radius_m()
        bounds = (min(bounds[0], float(path[:, 0].min()) - r), min(bounds[1], float(path[:, 1].min()) - r),
                  max(bounds[2], float(path[:, 0].max()) + r), max(bounds[3], float(path[:, 1].max()) + r))
    img, view = draw_world(world, View.fit(bounds))
    if world.start is None:                              # a start the runner chose: show it too
        _arrow(img, view, start, 0.4, START, 2)
    if beliefs is not None:
        draw_beliefs(img, view, beliefs, start)
    if path.ndim == 2 and len(path) > 1:
        cv2.polylines(img, [view.px(path[:, :2])], False, PATH, 2, cv2.LINE_AA)
    draw_footprint(img, view, final_pose, footprint)
    _text(img, f"{world.name}: {caption}" if caption else world.name, (8, 18))
    return _write_png(img, out_png)


def caption(report: dict) -> str:
    """One line from a report: outcome, sim time, bumps."""
    parts = [str(report.get("outcome"))]
    if "sim_time_s" in report:
        parts.append(f"after {report['sim_time_s']:.1f} s")
    if "bumps" in report:
        parts.append(f"{report['bumps']} bump{'' if report['bumps'] == 1 else 's'}")
    return ", ".join(parts)


def _write_png(img: np.ndarray, out_png: str | Path) -> Path:
    """Encode ``img`` as PNG in memory and write it with Python (any path name works, no cv2 traceback)."""
    out = Path(out_png)
    if out.is_dir():
        raise OSError(0, "is a folder, not a PNG file", str(out))
    if out.suffix.lower() != ".png":
        raise OSError(0, "a picture is written as PNG: the file name must end in .png", str(out))
    ok, data = cv2.imencode(".png", img)
    if not ok:
        raise OSError(0, "could not encode the picture as PNG", str(out))
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_bytes(data.tobytes())
    return out


def _utf8(path: Path) -> bool:
    try:
        str(path).encode("utf-8")
    except UnicodeEncodeError:
        return False
    return True


class VideoRecorder:
    """An MP4 (fourcc 'mp4v') of a run: the true robot, the newest scan's points, the beliefs overlay.

    One :meth:`frame` (or :meth:`frame_from_sim`) per video frame; the caller
    decides when (e.g. every ``1 / fps`` of simulated time).
    """

    def __init__(self, path: str | Path, world: World, fps: float = 10.0,
                 footprint: FootprintConfig | None = None, start: Pose | None = None) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        # OpenCV takes paths as UTF-8: a path that is not (a non-UTF-8 byte) is written in the temporary
        # folder and moved into place on close
        self._tmp = None
        if not _utf8(self.path):
            fd, tmp = tempfile.mkstemp(suffix=".mp4", prefix="pico-run-")
            os.close(fd)
            self._tmp = Path(tmp)
        self.world = world
        self.fps = float(fps)
        self.footprint = footprint or FootprintConfig()
        self.start = start or world.start or Pose(0.0, 0.0, 0.0)
        self._background, self.view = draw_world(world, show_object=False)
        if world.start is None:
            _arrow(self._background, self.view, self.start, 0.4, START, 2)
        self._writer = cv2.VideoWriter(str(self._tmp or self.path), cv2.VideoWriter_fourcc(*"mp4v"), self.fps,
                                       (self.view.width, self.view.height))
        if not self._writer.isOpened():
            raise OSError(f"could not open a video writer for {self.path}")
        self.frames = 0

    def frame(self, pose: Pose, scan_ranges: np.ndarray | None = None, scan_angles: np.ndarray | None = None,
              scan_pose: Pose | None = None, beliefs: Beliefs | None = None, text: str = "",
              segments: np.ndarray | None = None) -> None:
        """Add one frame. The scan is (ranges, robot-frame angles) taken at ``scan_pose`` (default ``pose``);
        ``segments`` (optional) are the walls now (the hospital object once it appeared)."""
        img = self._background.copy()
        if segments is not None and len(segments) > len(self.world.segments):
            _segments(img, self.view, segments[len(self.world.segments):], OBJECT, 2)
        if beliefs is not None:
            draw_beliefs(img, self.view, beliefs, self.start)
        if scan_ranges is not None and scan_angles is not None:   # on top of the beliefs: what the laser sees
            sp = scan_pose or pose
            r = np.asarray(scan_ranges, dtype=float)
            ok = np.isfinite(r) & (r > 0)
            a = sp.a + np.asarray(scan_angles)[ok]
            pts = np.column_stack([sp.x + r[ok] * np.cos(a), sp.y + r[ok] * np.sin(a)])
            uv = self.view.px(pts)
            inside = (uv[:, 0] >= 1) & (uv[:, 0] < self.view.width - 1) & (uv[:, 1] >= 1) & (uv[:, 1] < self.view.height - 1)
            u, v = uv[inside, 0], uv[inside, 1]
            for du, dv in ((0, 0), (1, 0), (0, 1), (1, 1)):      # 2 x 2 px dots, all beams at once
                img[v + dv, u + du] = LASER
        draw_footprint(img, self.view, pose, self.footprint)
        if text:
            _text(img, text, (8, 18))
        self._writer.write(img)
        self.frames += 1

    def frame_from_sim(self, sim, beliefs: Beliefs | None = None, text: str = "") -> None:
        """Add a frame from a :class:`sim.simulator.Simulator` (true pose, newest scan, current walls)."""
        scan = sim.newest_scan()
        ranges = angles = None
        if scan is not None:
            ranges = scan.ranges
            lc = sim.config.laser
            angles = lc.angle_min_rad + lc.beam_step_rad * np.arange(len(ranges))   # true beam directions
        label = text or f"t = {sim.time_s:6.1f} s"
        self.frame(sim.true_pose, ranges, angles, sim.scan_pose(), beliefs, label, sim.segments)

    def close(self) -> None:
        self._writer.release()
        if self._tmp is not None and self._tmp.exists():
            shutil.move(str(self._tmp), self.path)
            self._tmp = None

    def __enter__(self) -> "VideoRecorder":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# --- a recording without ground truth (pico replay BAG) ----------------------------------------------------------

def _recording_bounds(poses: np.ndarray, scans: list[np.ndarray], beliefs: Beliefs | None,
                      margin_m: float = 0.5) -> tuple[float, float, float, float]:
    """Bounds [m] of the believed path, the scans drawn and the mapped walls, in the odometry frame."""
    pts = [np.asarray(poses, float).reshape(-1, 3)[:, :2], *[np.asarray(s, float).reshape(-1, 2) for s in scans]]
    if beliefs is not None:
        pts += [np.asarray(beliefs.map_walls, float).reshape(-1, 2), np.asarray(beliefs.segments, float).reshape(-1, 2)]
    p = np.vstack([q for q in pts if len(q)] or [np.zeros((1, 2))])
    p = p[np.all(np.isfinite(p), axis=1)]
    if not len(p):
        p = np.zeros((1, 2))
    lo, hi = p.min(axis=0) - margin_m, p.max(axis=0) + margin_m
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def _scans_layer(img: np.ndarray, view: View, scans: list[np.ndarray], colour=(200, 200, 200)) -> None:
    for pts in scans:
        pts = np.asarray(pts, float).reshape(-1, 2)
        uv = view.px(pts[np.all(np.isfinite(pts), axis=1)])
        inside = (uv[:, 0] >= 0) & (uv[:, 0] < view.width) & (uv[:, 1] >= 0) & (uv[:, 1] < view.height)
        img[uv[inside, 1], uv[inside, 0]] = colour


def render_recording(poses: np.ndarray, beliefs: Beliefs | None, scans: list[np.ndarray], out_png: str | Path,
                     caption: str = "", footprint: FootprintConfig | None = None) -> Path:
    """What a robot believed over a recording, with no ground truth: in the odometry frame (the start at the
    origin), the scans placed at the poses believed when they came (grey), the last beliefs, the believed
    path (K, 3) [m, m, rad] and the footprint where it ended."""
    footprint = footprint or FootprintConfig()
    poses = np.asarray(poses, float).reshape(-1, 3)
    view = View.fit(_recording_bounds(poses, scans, beliefs))
    img = view.blank()
    _scans_layer(img, view, scans)
    origin = Pose(0.0, 0.0, 0.0)
    _arrow(img, view, origin, 0.4, START, 2)
    if beliefs is not None:
        draw_beliefs(img, view, beliefs, origin)
    if len(poses) > 1:
        cv2.polylines(img, [view.px(poses[:, :2])], False, PATH, 2, cv2.LINE_AA)
    if len(poses):
        draw_footprint(img, view, Pose(*poses[-1]), footprint)
    _text(img, caption, (8, 18))
    return _write_png(img, out_png)


def recording_video(frames: list, poses: np.ndarray, scans: list[np.ndarray], out_mp4: str | Path, fps: float,
                    footprint: FootprintConfig | None = None) -> Path:
    """A video of a recording's ``frames`` (time [s], beliefs, the newest scan or None): the beliefs, the robot
    where it believed it stood and that scan's points from there, over the scans drawn in the picture."""
    footprint = footprint or FootprintConfig()
    last = frames[-1][1] if frames else None
    view = View.fit(_recording_bounds(poses, scans, last))
    background = view.blank()
    _scans_layer(background, view, scans, (225, 225, 225))
    origin = Pose(0.0, 0.0, 0.0)
    _arrow(background, view, origin, 0.4, START, 2)
    out = Path(out_mp4)
    out.parent.mkdir(parents=True, exist_ok=True)
    writer = cv2.VideoWriter(str(out), cv2.VideoWriter_fourcc(*"mp4v"), float(fps), (view.width, view.height))
    if not writer.isOpened():
        raise OSError(0, "could not open a video writer", str(out))
    scan = None
    try:
        for t, beliefs, laser in frames:
            img = background.copy()
            draw_beliefs(img, view, beliefs, origin)
            pose = Pose(*beliefs.pose)
            scan = laser if laser is not None else scan
            if scan is not None:
                r = np.asarray(scan.ranges, float)
                ok = np.isfinite(r) & (r >= scan.range_min) & (r <= scan.range_max)
                a = pose.a + scan.angles()[ok]
                _scans_layer(img, view, [np.column_stack([pose.x + r[ok] * np.cos(a), pose.y + r[ok] * np.sin(a)])],
                             LASER)
            draw_footprint(img, view, pose, footprint)
            _text(img, f"t = {t:6.1f} s  {beliefs.state}", (8, 18))
            writer.write(img)
    finally:
        writer.release()
    return out
