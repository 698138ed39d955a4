"""A generic tree controller: perception -> world model -> tree -> motion limits.

Each tick (:meth:`TreeController.tick`):

1. odometry updates the pose; a new scan goes through perception into the
   world model, placed at the pose of its own timestamp (the odometry
   history in the world model), when it has at least ``min_informative_beams`` informative
   beams: readings, and no-returns (the 2018 simulator's 0.0 for nothing
   within range: open space is information). NaN and -inf are no
   information: a scan with too few informative beams is a sensor fault,
   recorded, not used. No scan at all this tick (None, e.g. a dropped scan)
   is no fault: nothing new. Either way the world model keeps the age of
   the last good scan, and the tree's sensor watchdog slows and then stops
   the robot as it grows stale;
2. the task's monitoring (if any) turns the world model's features into the
   task's own model (the hospital's map, rooms and doors);
3. the py_trees root ticks once and leaves its command in the world model
   (no command: stop); the tree's safety guard, last in the tree, has the
   last word on it and cuts translation towards directions the last good
   scan knows nothing about;
4. the command passes the motion limits (velocity caps, acceleration
   limiter) and is returned. The limiter only ever brakes at ``decel_m_s2``,
   the braking the guard's speed bound ``sqrt(2 a d)`` assumes, so a stop the
   guard orders is reached within the free distance it measured.

The tree is built by a strategy's ``build_tree(config, world_model)``; the
escape-room tree runs in this controller (the 2018 seed wall follower has a
small controller of its own, as its group built it).
"""
from __future__ import annotations

import math
import time
from typing import Callable

import numpy as np
import py_trees

from pico_bt.config import ControllerConfig
from pico_bt.control import drive, limiter
from pico_bt.localisation.ekf import CornerLocaliser
from pico_bt.perception.scan import classify_ranges, geometry_problem
from pico_bt.perception.types import Features
from pico_bt.robot.io import Beliefs, Command, LaserData, OdometryData
from pico_bt.worldmodel import WorldModel, robot_to_odom

TreeBuilder = Callable[[ControllerConfig, WorldModel], py_trees.behaviour.Behaviour]
Perceive = Callable[[LaserData, object], Features]
Monitor = Callable[[WorldModel], None]


def count_beams(laser: LaserData) -> tuple[int, int]:
    """(readings, informative) beams of a scan: informative = readings + no-returns.

    See :func:`pico_bt.perception.scan.classify_ranges`: a reading is finite
    within ``[range_min, range_max]``; a no-return is +inf or finite outside
    that window (nothing within range); NaN and -inf are neither.
    """
    reading, no_return = classify_ranges(laser.ranges, laser.range_min, laser.range_max)
    n_read = int(np.count_nonzero(reading))
    return n_read, n_read + int(np.count_nonzero(no_return))


def _stamp(timestamp: float, now: float) -> float:
    """A message's timestamp [s] as the world model uses it: a non-finite one is taken as ``now``."""
    t = float(timestamp)
    return t if math.isfinite(t) else now


def _default_perceive(laser: LaserData, cfg: object) -> Features:
    from pico_bt.perception.pipeline import extract_features
    return extract_features(laser, cfg)


class TreeController:
    """Implements :class:`pico_bt.robot.loop.Controller` around a py_trees tree and a :class:`WorldModel`."""

    def __init__(self, config: ControllerConfig, build_tree: TreeBuilder,
                 perceive: Perceive | None = None, monitor: Monitor | None = None,
                 world_model: WorldModel | None = None) -> None:
        self.config = config
        if world_model is None:
            localiser = CornerLocaliser(config.estimation) if config.estimation.enabled else None
            world_model = WorldModel(cfg=config.worldmodel, watchdog=config.watchdog, localiser=localiser)
        self.world_model = world_model
        self.monitor = monitor
        self.root = build_tree(config, self.world_model)
        self.tree = py_trees.trees.BehaviourTree(self.root)
        self.tree.setup()
        self._perceive = perceive or _default_perceive
        self._last_tick_s: float | None = None
        #: set to a dict to have each tick add the thread CPU time [ms] of its stages to it (for benchmarks):
        #: perception, world model, monitoring, tree, motion limits
        self.stage_cpu_ms: dict[str, float] | None = None
        self._lap_s = 0.0

    def _lap(self, stage: str) -> None:
        """When stages are timed: add the thread CPU time since the last lap to ``stage``."""
        if self.stage_cpu_ms is not None:
            t = time.thread_time()
            self.stage_cpu_ms[stage] = self.stage_cpu_ms.get(stage, 0.0) + 1e3 * (t - self._lap_s)
            self._lap_s = t

    def tick(self, laser: LaserData | None, odom: OdometryData | None, now: float) -> Command:
        """One loop period: sense, decide, limit (robot-frame command)."""
        self._lap_s = time.thread_time() if self.stage_cpu_ms is not None else 0.0
        wm = self.world_model
        wm.begin_tick(now)
        if odom is not None:
            wm.update_odometry(odom.x, odom.y, odom.a, _stamp(odom.timestamp, now))
            self._lap("world model")
        if laser is not None:
            n_read, n_info = count_beams(laser)
            bad_geometry = geometry_problem(laser, self.config.perception)
            if bad_geometry is not None:       # a message whose beams cannot be placed: a sensor fault
                wm.note_sensor_fault(bad_geometry, n_read)
            elif n_info >= self.config.watchdog.min_informative_beams:
                features = self._perceive(laser, self.config.perception)
                self._lap("perception")
                wm.update_scan(features, n_read, _stamp(laser.timestamp, now))
            else:
                wm.note_sensor_fault(f"scan has {n_info} informative beams "
                                     f"(< {self.config.watchdog.min_informative_beams})", n_read)
        self._lap("world model")
        if self.monitor is not None:
            self.monitor(wm)
            self._lap("monitoring")
        self.tree.tick()
        self._lap("tree")
        wanted = wm.command if wm.command is not None else Command()
        if wm.say:
            wanted = Command(wanted.vx, wanted.vy, wanted.va, say=[*wanted.say, *wm.say])
            wm.say = []
        # A clock that did not advance (or went back) must not freeze the last command:
        # the limiter then works over one nominal period.
        period = 1.0 / self.config.loop.rate_hz
        dt = period if self._last_tick_s is None or now <= self._last_tick_s else now - self._last_tick_s
        self._last_tick_s = now
        sent = limiter.limit(wanted, wm.previous_command, dt, self.config.motion)
        wm.previous_command = Command(sent.vx, sent.vy, sent.va)
        self._lap("motion limits")
        return sent

    def close(self) -> None:
        """Shut the tree down and take this controller's keys off py_trees' (process-wide) blackboard."""
        self.tree.shutdown()
        for key in getattr(self.root, "blackboard_keys", ()):
            py_trees.blackboard.Blackboard.unset(key)

    def beliefs(self) -> Beliefs:
        """Segments, nodes and gaps of the last scan and the tracked exit, target and state.

        All in the odometry (start) frame, placed with ``world_model.pose``: the EKF estimate when
        ``estimation.enabled``, raw odometry otherwise.
        """
        wm = self.world_model
        b = Beliefs(pose=tuple(float(v) for v in wm.pose), state=wm.planning_state)
        f = wm.features
        if f is not None:
            b.segments = wm.segments_odom()
            if len(f.nodes.xy):
                b.nodes = robot_to_odom(f.nodes.xy, wm.scan_pose)
                b.node_kinds = np.asarray(f.nodes.kind, int)
        if wm.candidates:
            b.gaps = np.array([[*c.a, *c.b] for c in wm.candidates if c.confirmed] or np.zeros((0, 4)))
        loc = wm.localiser
        if loc is not None:
            b.landmarks = loc.landmarks.xy[loc.landmarks.confirmed].copy()
            b.odometry_pose = tuple(float(v) for v in wm.odom_pose)
        if wm.drive.target is not None:
            b.target = (float(wm.drive.target[0]), float(wm.drive.target[1]))
        return b
