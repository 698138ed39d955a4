"""The tick, in one direction: IO -> perception -> world model -> monitoring -> decision -> control -> IO.

Each tick (:meth:`TreeController.tick`):

1. **world model**: odometry updates the pose; a new scan goes through
   perception into the world model, placed at the pose of its own
   timestamp (the odometry history in the world model), when it has at
   least ``min_informative_beams`` informative beams: readings, and
   no-returns (the 2018 simulator's 0.0 for nothing within range: open space
   is information). NaN and -inf are no information: a scan with too few
   informative beams is a sensor fault, recorded, not used. No scan at all
   this tick (None, e.g. a dropped scan) is no fault: nothing new. Either
   way the world model keeps the age of the last good scan, and the tree's
   sensor watchdog slows and then stops the robot as it grows stale. The
   task may say which gaps count as openings at all (:meth:`Task.opening_mask`);
2. **monitoring**: the task's monitoring (if any) turns the world model's
   features into the task's own model (the hospital's map, rooms and doors);
3. **decision**: the py_trees root ticks once: the planning (machine and
   skills) writes its drive request, state and speech into a
   :class:`~pico_bt.control.request.PlanOutput`, and the tree's branches
   choose this tick's :class:`~pico_bt.control.request.MotionOrder` (stop,
   a velocity of their own, or the planning's request); then the task acts
   on what the planning announced (:meth:`Task.after_decision`: the
   hospital saves its map);
4. **control**: :class:`~pico_bt.control.pipeline.ControlPipeline`, drive
   law -> guard -> limiter, makes the command; the planning's speech goes
   with it.

Nothing flows back: the world model holds beliefs only, the decision's
outputs are the two records above, the guard's state is the pipeline's own,
and the tick returns the command it made.

The tree is built by a strategy's ``build_tree(config, world_model, plan,
order)``; the escape-room tree runs in this controller with no task hooks
(the 2018 seed wall follower has a small controller of its own, as its group
built it).
"""
from __future__ import annotations

import math
import time
from typing import Callable

import numpy as np
import py_trees

from pico_bt.config import ControllerConfig
from pico_bt.control.pipeline import ControlPipeline
from pico_bt.control.request import MotionOrder, PlanOutput
from pico_bt.localisation.ekf import CornerLocaliser
from pico_bt.perception.scan import classify_ranges, geometry_problem
from pico_bt.perception.types import Features, Gaps
from pico_bt.robot.io import Beliefs, Command, LaserData, OdometryData
from pico_bt.worldmodel import WorldModel, robot_to_odom

TreeBuilder = Callable[[ControllerConfig, WorldModel, PlanOutput, MotionOrder], py_trees.behaviour.Behaviour]
Perceive = Callable[[LaserData, object], Features]

#: the stages of a tick, in the order they run (their thread CPU time is kept per stage when asked)
STAGES = ("world model", "perception", "monitoring", "decision", "control")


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


class Task:
    """What a task adds to the generic tick; every hook is optional (the escape room needs none).

    A task's hooks see the beliefs and the planning's output, in the tick's
    order: :meth:`opening_mask` while a scan enters the world model,
    :meth:`monitor` after it, :meth:`after_decision` after the tree, and
    :meth:`beliefs` when a picture is drawn.
    """

    def opening_mask(self, gaps: Gaps) -> np.ndarray | None:
        """Which of a scan's gaps count as openings at all (one bool per gap); None: every gap."""
        return None

    def monitor(self, wm: WorldModel) -> None:
        """The task's monitoring: features over time into the task's own model."""

    def after_decision(self, wm: WorldModel, plan: PlanOutput) -> None:
        """Act on what the planning announced this tick (``plan.events``)."""

    def beliefs(self, b: Beliefs, wm: WorldModel) -> Beliefs:
        """The task's own beliefs added to the picture's."""
        return b


class TreeController:
    """Implements :class:`pico_bt.robot.loop.Controller`: the tick above around a py_trees tree.

    ``task``: the task's hooks (None: none). ``origin``: a second program's working frame, the pose of the
    odometry's origin in it (None: they are one). ``seed_localiser``: called with the fresh localiser before the
    first tick (a second program seeds it with the saved map's landmarks).
    """

    def __init__(self, config: ControllerConfig, build_tree: TreeBuilder, perceive: Perceive | None = None,
                 task: Task | None = None, origin: np.ndarray | None = None,
                 seed_localiser: Callable[[CornerLocaliser], None] | None = None) -> None:
        self.config = config
        localiser = CornerLocaliser(config.estimation) if config.estimation.enabled else None
        if localiser is not None and seed_localiser is not None:
            seed_localiser(localiser)
        self.world_model = WorldModel(cfg=config.worldmodel, watchdog=config.watchdog, localiser=localiser)
        if origin is not None:
            self.world_model.origin = np.asarray(origin, float)
        self.task = task if task is not None else Task()
        self.plan = PlanOutput()
        self.order = MotionOrder()
        self.control = ControlPipeline(config.motion, config.safety, 1.0 / config.loop.rate_hz)
        self.root = build_tree(config, self.world_model, self.plan, self.order)
        self.tree = py_trees.trees.BehaviourTree(self.root)
        self.tree.setup()
        self._perceive = perceive or _default_perceive
        #: set to a dict to have each tick add the thread CPU time [ms] of its stages (:data:`STAGES`) to it
        #: (for benchmarks)
        self.stage_cpu_ms: dict[str, float] | None = None
        self._lap_s = 0.0

    def _lap(self, stage: str) -> None:
        """When stages are timed: add the thread CPU time since the last lap to ``stage``."""
        if self.stage_cpu_ms is not None:
            t = time.thread_time()
            self.stage_cpu_ms[stage] = self.stage_cpu_ms.get(stage, 0.0) + 1e3 * (t - self._lap_s)
            self._lap_s = t

    def tick(self, laser: LaserData | None, odom: OdometryData | None, now: float) -> Command:
        """One loop period: sense, decide, control (robot-frame command)."""
        self._lap_s = time.thread_time() if self.stage_cpu_ms is not None else 0.0
        wm = self.world_model
        wm.begin_tick(now, self.control.last_sent)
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
                wm.update_scan(features, n_read, _stamp(laser.timestamp, now), self.task.opening_mask(features.gaps))
            else:
                wm.note_sensor_fault(f"scan has {n_info} informative beams "
                                     f"(< {self.config.watchdog.min_informative_beams})", n_read)
        self._lap("world model")
        self.task.monitor(wm)
        self._lap("monitoring")
        self.order.reset()
        self.tree.tick()
        self.task.after_decision(wm, self.plan)
        self._lap("decision")
        sent = self.control.step(self.order, self.plan.drive, wm, now)
        said, self.plan.say, self.plan.events = self.plan.say, [], []
        self._lap("control")
        return Command(sent.vx, sent.vy, sent.va, say=said)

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
        b = Beliefs(pose=tuple(float(v) for v in wm.pose), state=self.plan.state)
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
        target = self.plan.drive.target
        if target is not None:
            b.target = (float(target[0]), float(target[1]))
        return self.task.beliefs(b, wm)
