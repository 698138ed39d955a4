"""``pico replay LOG_OR_BAG``: a bag goes through a fresh controller (:mod:`pico_cli.openloop`); a run's
``run.mcap`` is redrawn from the log alone (the channels of :mod:`pico_cli.runlog`).

A run log's messages are protobuf in the Foxglove SDK's schemas (decoded with
the schema the file carries, ``mcap_protobuf``), or JSON in logs written
before the SDK; both are read as dicts of the same shape
(:func:`pico_cli.foxglove.as_dict`), so old logs replay as new ones do. Read back: the world from ``/world`` (walls, cabinets, object, finish,
parking wall, rooms, start, footprint), the true path from ``/tf``
(``world -> truth``), the beliefs from ``/beliefs`` (entity by entity), the
scans from ``/scan``, and the caption from the ``pico.report`` metadata
(else from the ``run ended`` log line). The picture is drawn by the same
:func:`sim.render.render_run` as run.png; the video by the same
:class:`sim.render.VideoRecorder`, one frame per belief update.
"""
from __future__ import annotations

import bisect
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from google.protobuf.message import DecodeError
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from pico_bt.common.errors import UserError
from pico_bt.robot.io import Beliefs
from pico_cli import foxglove as fg
from pico_cli.runlog import NODE_KIND_NAMES, REPORT_METADATA, TRUTH, WORLD
from sim.config import FootprintConfig
from sim.render import VideoRecorder, caption, render_run
from sim.world import Pose, Room, World


@dataclass
class Replay:
    """A run as its log tells it."""

    world: World
    start: Pose
    footprint: FootprintConfig
    truth_t: list[float] = field(default_factory=list)            # [s]
    truth: list[tuple[float, float, float]] = field(default_factory=list)
    beliefs: list[tuple[float, Beliefs]] = field(default_factory=list)
    scans: list[tuple[float, np.ndarray, float, float]] = field(default_factory=list)  # t, ranges, start, end
    caption: str = ""

    def truth_at(self, t_s: float) -> Pose:
        """The newest true pose at or before ``t_s``."""
        i = max(bisect.bisect_right(self.truth_t, t_s + 1e-9) - 1, 0)
        return Pose(*self.truth[i])


def _segments(entity: dict | None) -> np.ndarray:
    if entity is None or not entity["lines"]:
        return np.zeros((0, 4))
    pts = [[p["x"], p["y"]] for line in entity["lines"] for p in line["points"]]
    return np.asarray(pts, float).reshape(-1, 4)


def _polygon(entity: dict | None) -> np.ndarray | None:
    if entity is None or not entity["lines"]:
        return None
    return np.asarray([[p["x"], p["y"]] for p in entity["lines"][0]["points"]], float)


def _spheres(entity: dict | None) -> np.ndarray:
    if entity is None:
        return np.zeros((0, 2))
    return np.asarray([[s["pose"]["position"]["x"], s["pose"]["position"]["y"]] for s in entity["spheres"]],
                      float).reshape(-1, 2)


def _meta(entity: dict | None) -> dict[str, str]:
    return {kv["key"]: kv["value"] for kv in entity["metadata"]} if entity is not None else {}


def world_from_entities(ents: dict[str, dict]) -> tuple[World, Pose, FootprintConfig]:
    """The world, the start pose and the footprint of a ``/world`` scene (entities by id)."""
    if "walls" not in ents:
        raise UserError("the log's /world scene has no 'walls' entity")
    walls, cabinets = _segments(ents["walls"]), _segments(ents.get("cabinets"))
    meta, start_meta = _meta(ents["walls"]), _meta(ents.get("start"))
    start = Pose(float(start_meta.get("x", 0.0)), float(start_meta.get("y", 0.0)), float(start_meta.get("a", 0.0)))
    rooms = [Room(ident.split("/", 1)[1], _polygon(e)) for ident, e in ents.items()
             if ident.startswith("room/") and _polygon(e) is not None]
    finish, parking = _segments(ents.get("finish")), _segments(ents.get("parking_wall"))
    world = World(name=meta.get("world", "replay"), segments=np.vstack([walls, cabinets]), n_walls=len(walls),
                  start=start if start_meta.get("world_start", "yes") == "yes" else None,
                  finish=finish.reshape(2, 2) if len(finish) else None, rooms=rooms,
                  parking_wall=parking.reshape(2, 2) if len(parking) else None,
                  object_polygon=_polygon(ents.get("object")), source="replay")
    footprint = FootprintConfig(shape=meta.get("footprint_shape", "circle"),
                                radius_m=float(meta.get("radius_m", FootprintConfig.radius_m)),
                                box_length_m=float(meta.get("box_length_m", FootprintConfig.box_length_m)),
                                box_width_m=float(meta.get("box_width_m", FootprintConfig.box_width_m)))
    return world, start, footprint


def beliefs_from_entities(ents: dict[str, dict]) -> Beliefs:
    """The :class:`Beliefs` of a ``/beliefs`` scene (entities by id), in the odometry frame."""
    b = Beliefs()
    pose = _meta(ents.get("pose"))
    if "pose" in pose:
        b.pose = tuple(json.loads(pose["pose"]))
    b.state = pose.get("state", "")
    b.segments, b.gaps = _segments(ents.get("segments")), _segments(ents.get("gaps"))
    b.map_walls, b.doors = _segments(ents.get("map_walls")), _segments(ents.get("doors"))
    b.door_points = _spheres(ents.get("doors")).reshape(-1, 4)
    b.landmarks, b.frontiers = _spheres(ents.get("landmarks")), _spheres(ents.get("frontiers"))
    nodes, kinds = [], []
    for kind, name in NODE_KIND_NAMES.items():
        xy = _spheres(ents.get(f"nodes/{name}"))
        nodes.append(xy)
        kinds.append(np.full(len(xy), kind, int))
    b.nodes, b.node_kinds = np.vstack(nodes), np.concatenate(kinds)
    target, obj = _spheres(ents.get("target")), _spheres(ents.get("object"))
    b.target = tuple(target[0]) if len(target) else None
    b.object_xy = tuple(obj[0]) if len(obj) else None
    rooms = _meta(ents.get("rooms")).get("rooms")
    b.rooms = [(n, tuple(seed), e) for n, seed, e in json.loads(rooms)] if rooms else []
    return b


def read_log(path: str | Path) -> Replay:
    """Everything :func:`replay` draws, from the log at ``path``; UserError if it is not a readable run log."""
    path = Path(path)
    world_ents: dict[str, dict] = {}
    belief_ents: dict[str, dict] = {}
    truth_t, truth, beliefs, scans = [], [], [], []
    ended = ""
    report = None
    try:
        with open(path, "rb") as f:
            reader = make_reader(f)
            decode = _Decoders()
            for schema, channel, message in reader.iter_messages(log_time_order=True):
                t = message.log_time * 1e-9
                data = decode(schema, channel, message)
                if channel.topic == "/world":
                    world_ents.update({e["id"]: e for e in data["entities"]})
                elif channel.topic == "/beliefs":
                    belief_ents.update({e["id"]: e for e in data["entities"]})
                    beliefs.append((t, beliefs_from_entities(belief_ents)))
                elif channel.topic == "/tf":
                    for tf in data["transforms"]:
                        if tf["parent_frame_id"] == WORLD and tf["child_frame_id"] == TRUTH:
                            tr = tf["translation"]
                            truth_t.append(t)
                            truth.append((tr["x"], tr["y"], fg.heading(tf["rotation"])))
                elif channel.topic == "/scan":
                    ranges = np.array([np.nan if r is None else float(r) for r in data["ranges"]], float)
                    scans.append((t, ranges, data["start_angle"], data["end_angle"]))
                elif channel.topic == "/log" and data.get("name") == "run":
                    ended = data["message"]
            for record in reader.iter_metadata():
                if record.name == REPORT_METADATA:
                    report = json.loads(record.metadata["json"])
    except FileNotFoundError:
        raise UserError(f"{path}: no such file") from None
    except (McapError, DecodeError, ValueError, KeyError, TypeError) as exc:
        raise UserError(f"{path}: not a pico run log ({type(exc).__name__}: {exc})") from None
    if not world_ents:
        raise UserError(f"{path}: no /world scene in the log: nothing to draw the run in")
    if not truth:
        raise UserError(f"{path}: no world -> truth transforms on /tf: no path to draw")
    world, start, footprint = world_from_entities(world_ents)
    return Replay(world, start, footprint, truth_t, truth, beliefs, scans,
                  caption(report) if report is not None else ended)


class _Decoders:
    """Messages as dicts: JSON as it is, protobuf through the schema the file holds (one decoder per channel)."""

    def __init__(self) -> None:
        self._factory = DecoderFactory()
        self._by_channel: dict[int, object] = {}

    def __call__(self, schema, channel, message) -> dict:
        if channel.message_encoding == "json":
            return json.loads(message.data)
        decoder = self._by_channel.get(channel.id)
        if decoder is None:
            decoder = self._factory.decoder_for(channel.message_encoding, schema)
            if decoder is None:
                raise ValueError(f"{channel.topic}: messages in {channel.message_encoding!r}, which this reader "
                                 "cannot decode")
            self._by_channel[channel.id] = decoder
        return fg.as_dict(decoder(message.data))


def replay_png(rp: Replay, out_png: str | Path) -> Path:
    """run.png again: the world, the true path, the last beliefs, the final footprint, the caption."""
    last = rp.beliefs[-1][1] if rp.beliefs else None
    return render_run(rp.world, np.asarray(rp.truth, float), Pose(*rp.truth[-1]), last, out_png, rp.caption,
                      start=rp.start, footprint=rp.footprint)


def replay_video(rp: Replay, out_mp4: str | Path) -> Path:
    """One frame per belief update: the true robot, the newest scan drawn from the true pose it was taken at."""
    times = [t for t, _b in rp.beliefs]
    if len(times) < 2:
        raise UserError("--video: the log has fewer than two belief updates: nothing to animate")
    fps = 1.0 / float(np.median(np.diff(times)))
    scan_t = [s[0] for s in rp.scans]
    with VideoRecorder(out_mp4, rp.world, fps, rp.footprint, rp.start) as video:
        for t, b in rp.beliefs:
            k = bisect.bisect_right(scan_t, t + 1e-9) - 1
            ranges = angles = scan_pose = None
            if k >= 0:
                st, ranges, a0, a1 = rp.scans[k]
                angles = np.linspace(a0, a1, len(ranges))
                scan_pose = rp.truth_at(st)
            video.frame(rp.truth_at(t), ranges, angles, scan_pose, b, f"t = {t:6.1f} s  {b.state}")
    return Path(out_mp4)


def main(args) -> int:
    """A bag (``.bag``, a ROS 2 bag folder or a file in one) open loop; anything else as a run log."""
    from pico_cli.bags import bag_path
    if args.log.exists() and bag_path(args.log) is not None:
        from pico_cli import openloop
        return openloop.main(args)
    given = [flag for flag, value in (("--laser", args.laser), ("--odom", args.odom), ("--cmd", args.cmd),
                                      ("--task", args.task), ("--strategy", args.strategy),
                                      ("--config", args.config), ("--out", args.out)) if value is not None]
    if given:
        raise UserError(f"pico replay: {args.log} is not a bag (a ROS 1 .bag, a ROS 2 bag folder or storage file), "
                        f"and {', '.join(given)} only go with a bag")
    rp = read_log(args.log)
    out = args.png if args.png is not None else args.log.with_name(f"{args.log.stem}-replay.png")
    print(replay_png(rp, out))
    if args.video is not None:
        print(replay_video(rp, args.video))
    return 0
