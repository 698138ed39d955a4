"""``pico run --log``: the run as ``run.mcap``, JSON messages in Foxglove's schemas, stamped in simulated time.

Channels (topic: schema), every message's log time its own timestamp [ns of simulated time]:

==========  ========================  ========================================================================
``/tf``     foxglove.FrameTransforms  each tick and once at the end: ``world -> odom`` (where the controller's odometry frame, its
                                      start, lies in the world), ``odom -> base_link`` (the controller's pose
                                      belief), ``odom -> odometry`` (the raw odometry it read),
                                      ``world -> truth`` (the true pose; scoring and pictures only)
``/scan``   foxglove.LaserScan        every scan the controller read, in ``base_link``, at its own timestamp,
                                      with the laser's true beam directions; a range that is not finite is null
``/world``  foxglove.SceneUpdate      the true walls, cabinets, walls added in the run, object, finish line,
                                      parking wall, rooms and start in ``world`` (the world's name and the
                                      robot's footprint as metadata); at the start and when the walls change
``/beliefs`` foxglove.SceneUpdate     what the controller believes, in ``odom``: wall segments of the scan,
                                      corner nodes by kind, gaps, landmarks, mapped walls, doors with entry and
                                      exit points, rooms, frontiers, the object, the drive target; at
                                      ``sim.render.log_scene_hz`` and once at the end
``/log``    foxglove.Log              planning state changes (name ``planning``), tree status changes
                                      (``tree``: root status and the running leaf), speech (``speech``), the
                                      end of the run (``run``)
``/cmd``    pico.Command              the command of each tick [m/s, m/s, rad/s] and what it said
==========  ========================  ========================================================================

The file's metadata record ``pico.report`` holds report.json (key ``json``).
Entity ids on ``/world`` and ``/beliefs`` are fixed (``walls``, ``segments``,
``nodes``, ...): each update replaces the entity of the same id, so the 3D
panel shows the newest belief, and :mod:`pico_cli.replay` reads them back.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from mcap.writer import Writer

from pico_bt.robot.io import Beliefs, Command, LaserData, OdometryData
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


def _segs(a) -> np.ndarray:
    return np.asarray(a, float).reshape(-1, 4)


def world_entities(t_s: float, world: World, segments: np.ndarray, start: Pose,
                   footprint: FootprintConfig) -> list[dict]:
    """The true world in ``world``: walls (the world's name and the robot's footprint as metadata), cabinets,
    the object, walls added during the run, start, finish, parking wall, rooms."""
    n_fixed = len(world.segments)
    robot = {"world": world.name, "footprint_shape": footprint.shape, "radius_m": repr(footprint.radius_m),
             "box_length_m": repr(footprint.box_length_m), "box_width_m": repr(footprint.box_width_m)}
    ents = [
        fg.entity(t_s, WORLD, "walls", [fg.line_list(_segs(segments[:world.n_walls]), colours.WALL, WALL_M)],
                  metadata=robot),
        fg.entity(t_s, WORLD, "cabinets", [fg.line_list(_segs(segments[world.n_walls:n_fixed]),
                                                        colours.CABINET, WALL_M)]),
        fg.entity(t_s, WORLD, "added_walls", [fg.line_list(_segs(segments[n_fixed:]), colours.OBJECT, WALL_M)]),
        fg.entity(t_s, WORLD, "start", spheres=[fg.sphere(start.x, start.y, NODE_M, colours.START)],
                  metadata={"x": repr(start.x), "y": repr(start.y), "a": repr(start.a),
                            "world_start": "yes" if world.start is not None else "no"}),
    ]
    if world.object_polygon is not None:
        ents.append(fg.entity(t_s, WORLD, "object", [fg.line_list(np.asarray(world.object_polygon, float),
                                                                  colours.OBJECT, SEGMENT_M, fg.LINE_LOOP)]))
    if world.finish is not None:
        ents.append(fg.entity(t_s, WORLD, "finish", [fg.line_list(_segs(world.finish), colours.FINISH, WALL_M)]))
    if world.parking_wall is not None:
        ents.append(fg.entity(t_s, WORLD, "parking_wall",
                              [fg.line_list(_segs(world.parking_wall), colours.PARKING, WALL_M)]))
    for room in world.rooms:
        poly = np.asarray(room.polygon, float)
        c = poly.mean(axis=0)
        ents.append(fg.entity(t_s, WORLD, f"room/{room.name}",
                              [fg.line_list(poly, colours.ROOM_FILLS[0], THIN_M, fg.LINE_LOOP)],
                              texts=[fg.text(c[0], c[1], room.name, (150, 150, 150))]))
    return ents


def belief_entities(t_s: float, b: Beliefs) -> list[dict]:
    """The controller's beliefs in ``odom``, one entity per kind (always all of them, so none goes stale)."""
    def ent(ident, lines=None, spheres=None, texts=None, metadata=None):
        return fg.entity(t_s, ODOM, ident, lines, spheres, texts, metadata)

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
        ent("pose", metadata={"state": b.state, "pose": json.dumps([float(v) for v in b.pose])}),
    ]
    for kind, name in NODE_KIND_NAMES.items():
        ents.append(ent(f"nodes/{name}", spheres=[fg.sphere(x, y, NODE_M, colours.NODE_COLOURS[kind])
                                                  for x, y in nodes[kinds == kind]]))
    return ents


class RunLog:
    """Writes ``run.mcap`` while a run goes on; :meth:`close` finishes the file (the summary and index)."""

    def __init__(self, path: str | Path, world: World, start: Pose, beam_angles: np.ndarray,
                 scene_hz: float, footprint: FootprintConfig, library: str = "pico-bt") -> None:
        self.path = Path(path)
        self.world, self.start, self.footprint = world, start, footprint
        self._beams = np.asarray(beam_angles, float)
        self._scene_period_s = 1.0 / scene_hz
        self._file = open(self.path, "wb")
        self._writer = Writer(self._file)
        self._writer.start(profile="", library=library)
        schema_ids = {name: self._writer.register_schema(name=name, encoding="jsonschema",
                                                         data=json.dumps(schema).encode())
                      for name, schema in fg.SCHEMAS.items()}
        self._channels = {topic: self._writer.register_channel(topic=topic, message_encoding="json",
                                                               schema_id=schema_ids[schema])
                          for topic, schema in TOPICS.items()}
        self._next_scene_s = 0.0
        self._n_world_segments = -1
        self._state: str | None = None
        self._tree: str | None = None
        self._odometry: OdometryData | None = None
        self.counts = {topic: 0 for topic in TOPICS}

    # -- writing ----------------------------------------------------------------------------------------------
    def _put(self, topic: str, t_s: float, message: dict) -> None:
        ns = fg.to_ns(t_s)
        self._writer.add_message(channel_id=self._channels[topic], log_time=ns, publish_time=ns,
                                 data=json.dumps(message, allow_nan=False, separators=(",", ":")).encode())
        self.counts[topic] += 1

    def _log(self, t_s: float, level: int, message: str, name: str) -> None:
        self._put("/log", t_s, fg.log(t_s, level, message, name))

    # -- what the robot IO saw (called by LoggedIO) --------------------------------------------------------------
    def scan(self, laser: LaserData) -> None:
        """A scan the controller read, in ``base_link`` at its own time, along the laser's true beam directions."""
        n = len(laser.ranges)
        beams = self._beams[:n] if len(self._beams) >= n else laser.angles()
        self._put("/scan", laser.timestamp, fg.laser_scan(laser.timestamp, BASE, laser.ranges,
                                                          float(beams[0]), float(beams[-1])))

    def odometry(self, odom: OdometryData) -> None:
        self._odometry = odom

    # -- each tick ----------------------------------------------------------------------------------------------
    def tick(self, t_s: float, true_pose: Pose, segments: np.ndarray, beliefs: Beliefs, cmd: Command,
             tree_status: str | None) -> None:
        """Frames, the command, state and tree changes, speech; the scene when due or when the walls changed."""
        if len(segments) != self._n_world_segments:
            self._n_world_segments = len(segments)
            self._put("/world", t_s, fg.scene_update(world_entities(t_s, self.world, segments, self.start, self.footprint)))
        self._transforms(t_s, true_pose, beliefs)
        self._put("/cmd", t_s, {"timestamp": fg.stamp(t_s), "vx": float(cmd.vx), "vy": float(cmd.vy),
                                "va": float(cmd.va), "say": list(cmd.say)})
        if beliefs.state != self._state:
            self._log(t_s, fg.INFO, f"{self._state or '(none)'} -> {beliefs.state}", "planning")
            self._state = beliefs.state
        if tree_status is not None and tree_status != self._tree:
            self._log(t_s, fg.INFO, tree_status, "tree")
            self._tree = tree_status
        for text in cmd.say:
            self._log(t_s, fg.INFO, text, "speech")
        if t_s + 1e-9 >= self._next_scene_s:
            self._next_scene_s = t_s + self._scene_period_s
            self.scene(t_s, beliefs)

    def _transforms(self, t_s: float, true_pose: Pose, beliefs: Beliefs) -> None:
        s = self.start
        tfs = [fg.frame_transform(t_s, WORLD, ODOM, s.x, s.y, s.a),
               fg.frame_transform(t_s, ODOM, BASE, *_finite(beliefs.pose)),
               fg.frame_transform(t_s, WORLD, TRUTH, true_pose.x, true_pose.y, true_pose.a)]
        odo = beliefs.odometry_pose
        if odo is None and self._odometry is not None:
            odo = (self._odometry.x, self._odometry.y, self._odometry.a)
        if odo is not None:
            tfs.insert(2, fg.frame_transform(t_s, ODOM, ODOMETRY, *_finite(odo)))
        self._put("/tf", t_s, {"transforms": tfs})

    def scene(self, t_s: float, beliefs: Beliefs) -> None:
        self._put("/beliefs", t_s, fg.scene_update(belief_entities(t_s, beliefs)))

    def close(self, t_s: float, true_pose: Pose, beliefs: Beliefs | None, report: dict | None) -> None:
        """The pose where the run ended, the final beliefs, the outcome, report.json as metadata; then the
        file's summary and index. ``beliefs`` None (the controller could not give them): the log ends with
        the last beliefs it had."""
        if beliefs is not None:
            self._transforms(t_s, true_pose, beliefs)
            self.scene(t_s, beliefs)
        if report is not None:
            ok = report.get("success")
            self._log(t_s, fg.INFO if ok else fg.WARNING, f"run ended: {report.get('outcome')}", "run")
            self._writer.add_metadata(REPORT_METADATA, {"json": json.dumps(report, allow_nan=False)})
        self._writer.finish()
        self._file.close()


def _finite(p) -> tuple[float, float, float]:
    """A pose with no NaN (a belief that has none yet is drawn at the origin rather than breaking JSON)."""
    return tuple(float(v) if math.isfinite(float(v)) else 0.0 for v in p)


class LoggedIO:
    """A :class:`pico_bt.robot.io.RobotIO` that passes everything through and logs the scans and odometry read."""

    def __init__(self, io, log: RunLog) -> None:
        self._io, self._log = io, log
        self.clock = io.clock

    def read_laser_data(self) -> LaserData | None:
        laser = self._io.read_laser_data()
        if laser is not None:
            self._log.scan(laser)
        return laser

    def read_odometry_data(self) -> OdometryData | None:
        odom = self._io.read_odometry_data()
        if odom is not None:
            self._log.odometry(odom)
        return odom

    def send_base_reference(self, vx: float, vy: float, va: float) -> None:
        self._io.send_base_reference(vx, vy, va)

    def speak(self, text: str) -> None:
        self._io.speak(text)

    def ok(self) -> bool:
        return self._io.ok()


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
