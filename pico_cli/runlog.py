"""A run as Foxglove sees it: the channels of ``run.mcap`` and of the live view, written with the Foxglove SDK.

:class:`FoxgloveLog` is an observer of the control loop
(:class:`pico_bt.robot.loop.TickObserver`): it turns each tick into messages on
the channels below, on a ``foxglove.Context`` of its own, and whatever sinks
that context has get them: an MCAP file (:func:`open_run_log`, ``run.mcap``)
or the SDK's WebSocket server (:mod:`pico_cli.live`). Every message is
protobuf in the SDK's own schema except ``/cmd``, for which Foxglove has no type.

Channels (topic: schema); a message's log time is its own stamp [ns], plus the log's ``epoch_ns``
(0 for a file: the run's clock from its start; the wall clock's epoch of the run's start when live):

============  ========================  =====================================================================
``/tf``       foxglove.FrameTransforms  each tick and once at the end: ``odom -> base_link`` (the controller's
                                        pose belief), ``odom -> odometry`` (the raw odometry it read); with
                                        ground truth also ``world -> odom`` (where the controller's frame, its
                                        start, lies in the world) and ``world -> truth`` (the true pose)
``/scan``     foxglove.LaserScan        every scan the controller read, in ``base_link``, at its own
                                        timestamp, along the laser's true beam directions when known
``/world``    foxglove.SceneUpdate      with ground truth: the true walls, cabinets, walls added in the run,
                                        object, finish line, parking wall, rooms and start in ``world`` (the
                                        world's name and the robot's footprint as metadata); at the start and
                                        when the walls change
``/beliefs``  foxglove.SceneUpdate      what the controller believes, in ``odom``: wall segments of the scan,
                                        corner nodes by kind, gaps, landmarks, mapped walls, doors with entry
                                        and exit points, rooms, frontiers, the object, the drive target; at
                                        ``sim.render.log_scene_hz`` and once at the end
``/log``      foxglove.Log              planning state changes (name ``planning``), tree status changes
                                        (``tree``: root status and the running leaf), speech (``speech``), the
                                        end of the run (``run``)
``/cmd``      pico.Command (JSON)       the command of each tick [m/s, m/s, rad/s] and what it said
============  ========================  =====================================================================

The file's metadata record ``pico.report`` holds report.json (key ``json``).
Entity ids on ``/world`` and ``/beliefs`` are fixed (``walls``, ``segments``,
``nodes``, ...): each update replaces the entity of the same id, so the 3D
panel shows the newest belief, and :mod:`pico_cli.replay` reads them back.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import foxglove
import numpy as np
from foxglove.channels import FrameTransformsChannel, LaserScanChannel, LogChannel, SceneUpdateChannel

from pico_bt.robot.io import Beliefs, OdometryData
from pico_bt.robot.loop import RunEnd, TickRecord
from pico_cli import foxglove as fg
from sim import render as colours
from sim.config import FootprintConfig
from sim.world import Pose, World

TOPICS = {"/tf": "foxglove.FrameTransforms", "/scan": "foxglove.LaserScan", "/world": "foxglove.SceneUpdate",
          "/beliefs": "foxglove.SceneUpdate", "/log": "foxglove.Log", "/cmd": "pico.Command"}
WORLD, ODOM, BASE, ODOMETRY, TRUTH = "world", "odom", "base_link", "odometry", "truth"
#: Line thicknesses [m] and marker sizes [m] in the 3D panel.
WALL_M, SEGMENT_M, THIN_M, NODE_M, TARGET_M = 0.04, 0.03, 0.015, 0.08, 0.12
NODE_KIND_NAMES = {0: "open", 1: "inward", 2: "outward"}
REPORT_METADATA = "pico.report"


@dataclass
class GroundTruth:
    """What a simulated run knows that a robot does not: the world, the true start pose (where the controller's
    frame lies), the footprint, and the true pose and walls now."""

    world: World
    start: Pose
    footprint: FootprintConfig
    pose: Callable[[], Pose]
    segments: Callable[[], np.ndarray]


def _segs(a) -> np.ndarray:
    return np.asarray(a, float).reshape(-1, 4)


def world_entities(t_ns: int, world: World, segments: np.ndarray, start: Pose,
                   footprint: FootprintConfig) -> list:
    """The true world in ``world``: walls (the world's name and the robot's footprint as metadata), cabinets,
    the object, walls added during the run, start, finish, parking wall, rooms."""
    n_fixed = len(world.segments)
    robot = {"world": world.name, "footprint_shape": footprint.shape, "radius_m": repr(footprint.radius_m),
             "box_length_m": repr(footprint.box_length_m), "box_width_m": repr(footprint.box_width_m)}
    ents = [
        fg.entity(t_ns, WORLD, "walls", [fg.line_list(_segs(segments[:world.n_walls]), colours.WALL, WALL_M)],
                  metadata=robot),
        fg.entity(t_ns, WORLD, "cabinets", [fg.line_list(_segs(segments[world.n_walls:n_fixed]),
                                                         colours.CABINET, WALL_M)]),
        fg.entity(t_ns, WORLD, "added_walls", [fg.line_list(_segs(segments[n_fixed:]), colours.OBJECT, WALL_M)]),
        fg.entity(t_ns, WORLD, "start", spheres=[fg.sphere(start.x, start.y, NODE_M, colours.START)],
                  metadata={"x": repr(start.x), "y": repr(start.y), "a": repr(start.a),
                            "world_start": "yes" if world.start is not None else "no"}),
    ]
    if world.object_polygon is not None:
        ents.append(fg.entity(t_ns, WORLD, "object", [fg.line_list(np.asarray(world.object_polygon, float),
                                                                   colours.OBJECT, SEGMENT_M, fg.LINE_LOOP)]))
    if world.finish is not None:
        ents.append(fg.entity(t_ns, WORLD, "finish", [fg.line_list(_segs(world.finish), colours.FINISH, WALL_M)]))
    if world.parking_wall is not None:
        ents.append(fg.entity(t_ns, WORLD, "parking_wall",
                              [fg.line_list(_segs(world.parking_wall), colours.PARKING, WALL_M)]))
    for room in world.rooms:
        poly = np.asarray(room.polygon, float)
        c = poly.mean(axis=0)
        ents.append(fg.entity(t_ns, WORLD, f"room/{room.name}",
                              [fg.line_list(poly, colours.ROOM_FILLS[0], THIN_M, fg.LINE_LOOP)],
                              texts=[fg.text(c[0], c[1], room.name, (150, 150, 150))]))
    return ents


def belief_entities(t_ns: int, b: Beliefs) -> list:
    """The controller's beliefs in ``odom``, one entity per kind (always all of them, so none goes stale)."""
    def ent(ident, lines=None, spheres=None, texts=None, metadata=None):
        return fg.entity(t_ns, ODOM, ident, lines, spheres, texts, metadata)

    kinds = np.asarray(b.node_kinds, int).reshape(-1)
    nodes = np.asarray(b.nodes, float).reshape(-1, 2)
    door_points = np.asarray(b.door_points, float).reshape(-1, 2)
    ents = [
        ent("segments", [fg.line_list(_segs(b.segments), colours.BELIEF_SEG, SEGMENT_M)]),
        ent("gaps", [fg.line_list(_segs(b.gaps), colours.GAP, THIN_M)]),
        ent("map_walls", [fg.line_list(_segs(b.map_walls), colours.MAP_WALL, THIN_M)]),
        ent("doors", [fg.line_list(_segs(b.doors), colours.DOOR, SEGMENT_M)],
            [fg.sphere(x, y, NODE_M / 2, colours.ENTRY if k % 2 == 0 else colours.EXIT)
             for k, (x, y) in enumerate(door_points)]),
        ent("landmarks", spheres=[fg.sphere(x, y, NODE_M * 1.5, colours.LANDMARK)
                                  for x, y in np.asarray(b.landmarks, float).reshape(-1, 2)]),
        ent("frontiers", spheres=[fg.sphere(x, y, NODE_M, colours.FRONTIER)
                                  for x, y in np.asarray(b.frontiers, float).reshape(-1, 2)]),
        ent("rooms", texts=[fg.text(seed[0], seed[1], f"{name}{'' if explored else ' ?'}", colours.DOOR)
                            for name, seed, explored in b.rooms],
            metadata={"rooms": json.dumps([[n, [float(seed[0]), float(seed[1])], bool(e)] for n, seed, e in b.rooms])}),
        ent("target", spheres=[] if b.target is None else [fg.sphere(*b.target, TARGET_M, colours.TARGET)]),
        ent("object", spheres=[] if b.object_xy is None else [fg.sphere(*b.object_xy, TARGET_M, colours.OBJECT)]),
        ent("pose", metadata={"state": b.state, "pose": json.dumps([float(v) for v in _finite(b.pose)])}),
    ]
    for kind, name in NODE_KIND_NAMES.items():
        ents.append(ent(f"nodes/{name}", spheres=[fg.sphere(x, y, NODE_M, colours.NODE_COLOURS[kind])
                                                  for x, y in nodes[kinds == kind]]))
    return ents


class FoxgloveLog:
    """A loop observer that sends the run to every sink of its own ``foxglove.Context`` (see the module).

    ``beam_angles`` (optional) are the laser's true beam directions [rad] (PICO 2018 reports a wrong
    increment); without them a scan is drawn as its message says. ``truth`` adds the world and the true
    pose; ``tree_status`` (optional) names the tree's running branch each tick. ``epoch_ns`` is added to
    every time (0: the run's own clock).
    """

    def __init__(self, context: foxglove.Context, scene_hz: float, beam_angles: np.ndarray | None = None,
                 truth: GroundTruth | None = None, tree_status: Callable[[], str | None] | None = None,
                 epoch_ns: int = 0, mcap: "foxglove.MCAPWriter | None" = None) -> None:
        self.context, self.truth, self.epoch_ns = context, truth, int(epoch_ns)
        self._beams = None if beam_angles is None else np.asarray(beam_angles, float)
        self._tree_status = tree_status
        self._scene_period_s = 1.0 / scene_hz
        self._mcap = mcap
        self._tf = FrameTransformsChannel("/tf", context=context)
        self._scan = LaserScanChannel("/scan", context=context)
        self._world = SceneUpdateChannel("/world", context=context) if truth is not None else None
        self._beliefs = SceneUpdateChannel("/beliefs", context=context)
        self._log_channel = LogChannel("/log", context=context)
        self._cmd = foxglove.Channel("/cmd", message_encoding="json", context=context,
                                     schema=foxglove.Schema(name="pico.Command", encoding="jsonschema",
                                                            data=json.dumps(fg.COMMAND_SCHEMA).encode()))
        self._next_scene_s = -math.inf
        self._n_world_segments = -1
        self._state: str | None = None
        self._tree: str | None = None
        self._odometry: OdometryData | None = None
        self.counts = {topic: 0 for topic in TOPICS}

    def _ns(self, t_s: float) -> int:
        return self.epoch_ns + fg.to_ns(t_s)

    def _put(self, channel, topic: str, t_ns: int, message) -> None:
        channel.log(message, log_time=t_ns)
        self.counts[topic] += 1

    def _log(self, t_ns: int, level, message: str, name: str) -> None:
        self._put(self._log_channel, "/log", t_ns, fg.log(t_ns, level, message, name))

    # -- the loop's observer ------------------------------------------------------------------------------------
    def on_tick(self, r: TickRecord) -> None:
        """The scan read, frames, the command, state and tree changes, speech; the scenes when due."""
        t_ns = self._ns(r.t_s)
        if r.laser is not None:
            self.scan(r.laser.ranges, r.laser.timestamp, r.laser.angle_min, r.laser.angle_max)
        if r.odom is not None:
            self._odometry = r.odom
        if self.truth is not None:
            segments = self.truth.segments()
            if len(segments) != self._n_world_segments:
                self._n_world_segments = len(segments)
                self._put(self._world, "/world", t_ns, fg.scene_update(
                    world_entities(t_ns, self.truth.world, segments, self.truth.start, self.truth.footprint)))
        self._transforms(t_ns, r.beliefs)
        c = r.command
        self._put(self._cmd, "/cmd", t_ns, json.dumps(
            {"timestamp": fg.stamp_dict(t_ns), "vx": float(c.vx), "vy": float(c.vy), "va": float(c.va),
             "say": list(c.say)}, allow_nan=False, separators=(",", ":")).encode())
        if r.beliefs.state != self._state:
            self._log(t_ns, fg.INFO, f"{self._state or '(none)'} -> {r.beliefs.state}", "planning")
            self._state = r.beliefs.state
        status = self._tree_status() if self._tree_status is not None else None
        if status is not None and status != self._tree:
            self._log(t_ns, fg.INFO, status, "tree")
            self._tree = status
        for said in c.say:
            self._log(t_ns, fg.INFO, said, "speech")
        if r.t_s + 1e-9 >= self._next_scene_s:
            self._next_scene_s = r.t_s + self._scene_period_s
            self._put(self._beliefs, "/beliefs", t_ns, fg.scene_update(belief_entities(t_ns, r.beliefs)))

    def on_end(self, end: RunEnd) -> None:
        """The pose where the run ended, the final beliefs, the outcome, report.json as the file's metadata; then
        the file is finished. ``end.beliefs`` None: the log ends with the last beliefs it had."""
        t_ns = self._ns(end.t_s)
        if end.beliefs is not None:
            self._transforms(t_ns, end.beliefs)
            self._put(self._beliefs, "/beliefs", t_ns, fg.scene_update(belief_entities(t_ns, end.beliefs)))
        if end.report is not None:
            level = fg.INFO if end.report.get("success") else fg.WARNING
            self._log(t_ns, level, f"run ended: {end.report.get('outcome')}", "run")
            if self._mcap is not None:
                self._mcap.write_metadata(REPORT_METADATA, {"json": json.dumps(end.report, allow_nan=False)})
        self.close()

    def close(self) -> None:
        """Finish the file, if this log writes one (the summary and index); idempotent."""
        if self._mcap is not None:
            self._mcap.close()
            self._mcap = None

    # -- messages -----------------------------------------------------------------------------------------------
    def scan(self, ranges: np.ndarray, t_s: float, angle_min: float, angle_max: float) -> None:
        """A scan in ``base_link`` at its own time, along the laser's true beam directions when known."""
        n = len(ranges)
        if self._beams is not None and len(self._beams) >= n > 0:
            angle_min, angle_max = float(self._beams[0]), float(self._beams[n - 1])
        t_ns = self._ns(t_s if math.isfinite(t_s) else 0.0)
        self._put(self._scan, "/scan", t_ns, fg.laser_scan(t_ns, BASE, ranges, angle_min, angle_max))

    def _transforms(self, t_ns: int, beliefs: Beliefs) -> None:
        tfs = [fg.frame_transform(t_ns, ODOM, BASE, *_finite(beliefs.pose))]
        odo = beliefs.odometry_pose
        if odo is None and self._odometry is not None:
            odo = (self._odometry.x, self._odometry.y, self._odometry.a)
        if odo is not None:
            tfs.append(fg.frame_transform(t_ns, ODOM, ODOMETRY, *_finite(odo)))
        if self.truth is not None:
            s, p = self.truth.start, self.truth.pose()
            tfs.insert(0, fg.frame_transform(t_ns, WORLD, ODOM, s.x, s.y, s.a))
            tfs.append(fg.frame_transform(t_ns, WORLD, TRUTH, p.x, p.y, p.a))
        self._put(self._tf, "/tf", t_ns, fg.frame_transforms(tfs))


def open_run_log(path: str | Path, scene_hz: float, **kwargs) -> FoxgloveLog:
    """A :class:`FoxgloveLog` writing ``path`` (``run.mcap``, overwritten if it exists); ``kwargs`` as there."""
    context = foxglove.Context()
    writer = foxglove.open_mcap(Path(path), allow_overwrite=True, context=context)
    return FoxgloveLog(context, scene_hz, mcap=writer, **kwargs)


def _finite(p) -> tuple[float, float, float]:
    """A pose with no NaN (a belief that has none yet is drawn at the origin)."""
    return tuple(float(v) if math.isfinite(float(v)) else 0.0 for v in p)


def tree_status(controller) -> str | None:
    """The tree's root status and the branch each selector chose (``RUNNING: Decide -> Escape``), or None
    without a tree (py_trees: ``Selector.current_child``)."""
    import py_trees

    root = getattr(controller, "root", None)
    if not isinstance(root, py_trees.behaviour.Behaviour):
        return None
    chosen = [f"{b.name} -> {b.current_child.name}" for b in root.iterate()
              if isinstance(b, py_trees.composites.Selector) and b.current_child is not None]
    return f"{root.status.name}: {', '.join(chosen)}" if chosen else root.status.name
