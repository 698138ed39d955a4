"""Behaviours for the task trees: thin wrappers that read the beliefs, step the planning, choose the motion.

Every behaviour finds three objects on the blackboard under its tree's
namespace: the :class:`~pico_bt.worldmodel.WorldModel` (``world_model``,
the beliefs, read only), the planning's
:class:`~pico_bt.control.request.PlanOutput` (``plan``: the drive request,
state and speech the planning machine and its skills write) and this tick's
:class:`~pico_bt.control.request.MotionOrder` (``order``: what the tree
decided about motion: stop, a velocity of its own, or the planning's
request). Control (:mod:`pico_bt.control.pipeline`: drive law, guard,
limiter) runs after the tree on what they chose; the planning machines
live in ``fsm/``.
"""
from __future__ import annotations

import numpy as np
import py_trees
from py_trees.common import Access, Status

from fsm.escape import EscapePlanning, build_machine
from pico_bt.common.frames import norm, rotation
from pico_bt.config import ControllerConfig
from pico_bt.control import drive
from pico_bt.control.request import MotionOrder, PlanOutput
from pico_bt.robot.io import Command
from pico_bt.worldmodel import WorldModel

WORLD_MODEL_KEY = "world_model"
PLAN_KEY = "plan"
ORDER_KEY = "order"
HOSPITAL_KEY = "hospital"


def put_on_blackboard(name: str, namespace: str, **values: object) -> py_trees.blackboard.Client:
    """A client that owns ``values`` (key -> object) under ``namespace``; keep it alive with the tree."""
    writer = py_trees.blackboard.Client(name=name, namespace=namespace)
    for key, value in values.items():
        writer.register_key(key=key, access=Access.WRITE)
        setattr(writer, key, value)
    return writer


class WorldModelBehaviour(py_trees.behaviour.Behaviour):
    """Base: a blackboard client reading ``world_model``, ``plan`` and ``order`` (objects it may update).

    The three are objects that live as long as the tree (one world model, one planning output, one order per
    controller: their keys are written once, by :func:`put_on_blackboard`), so each is looked up on the
    blackboard once, on its first read, and kept: a blackboard read checks access and namespace each time
    (about 5 us, a few dozen a tick).
    """

    def __init__(self, name: str, namespace: str, config: ControllerConfig) -> None:
        super().__init__(name)
        self.config = config
        self.bb = self.attach_blackboard_client(name=name, namespace=namespace)
        for key in (WORLD_MODEL_KEY, PLAN_KEY, ORDER_KEY):
            self.bb.register_key(key=key, access=Access.READ)
        self._wm: WorldModel | None = None
        self._plan: PlanOutput | None = None
        self._order: MotionOrder | None = None

    @property
    def wm(self) -> WorldModel:
        if self._wm is None:
            self._wm = self.bb.world_model
        return self._wm

    @property
    def plan(self) -> PlanOutput:
        if self._plan is None:
            self._plan = self.bb.plan
        return self._plan

    @property
    def order(self) -> MotionOrder:
        if self._order is None:
            self._order = self.bb.order
        return self._order


class SensorWatchdog(WorldModelBehaviour):
    """Stop the robot while the laser is stale or too sparse: never drive blind.

    Reads ``world_model.scan_age_s()``, ``world_model.sensor_fault``; writes
    ``order`` (a stop, and the speed factor). RUNNING (holding the robot) while
    the scan is older than ``scan_stale_s``; otherwise FAILURE, so the next
    branch decides, with the speed factor falling linearly from 1 at
    ``scan_slow_s`` to 0 at ``scan_stale_s``.
    """

    def update(self) -> Status:
        wd, wm, order = self.config.watchdog, self.wm, self.order
        age = wm.scan_age_s()
        if age > wd.scan_stale_s:
            order.stop()
            order.speed_scale = 0.0
            self.feedback_message = f"scan stale ({age:.2f} s) {wm.sensor_fault}: stopped"
            return Status.RUNNING
        span = max(wd.scan_stale_s - wd.scan_slow_s, 1e-9)
        order.speed_scale = float(np.clip((wd.scan_stale_s - age) / span, 0.0, 1.0)) if age > wd.scan_slow_s else 1.0
        self.feedback_message = f"scan {age:.2f} s old, speed x{order.speed_scale:.2f}"
        return Status.FAILURE


class IsStandingStill(WorldModelBehaviour):
    """SUCCESS when the robot made no sensible motion for ``standstill_window_s`` while it has a task.

    Reads ``world_model.progress()`` and the planning state (``plan.state``).
    Sensible motion: moved more than ``standstill_move_m`` or turned more than
    ``standstill_turn_rad`` within the window.
    """

    def __init__(self, name: str, namespace: str, config: ControllerConfig, done_states: tuple[str, ...]) -> None:
        super().__init__(name, namespace, config)
        self.done_states = done_states

    def update(self) -> Status:
        wd, wm = self.config.watchdog, self.wm
        if self.plan.state in self.done_states:
            self.feedback_message = "task done: standing still is fine"
            return Status.FAILURE
        moved, turned, span = wm.progress(wd.standstill_window_s)
        stuck = span >= wd.standstill_window_s * wd.standstill_coverage and moved < wd.standstill_move_m \
            and turned < wd.standstill_turn_rad
        self.feedback_message = f"moved {moved:.2f} m, turned {turned:.2f} rad in {span:.1f} s"
        return Status.SUCCESS if stuck else Status.FAILURE


class BackUp(WorldModelBehaviour):
    """Recovery: move ``recovery_backoff_m`` away from the nearest scan point.

    Reads ``world_model.points_robot()`` and ``pose``; writes ``order`` (its own velocity).
    RUNNING until the distance is covered (odometry) or ``recovery_timeout_s``.
    """

    def initialise(self) -> None:
        self.start = self.wm.pose[:2].copy()
        self.since = self.wm.now_s
        pts = self.wm.points_robot()
        if len(pts):
            near = pts[int(np.argmin(np.hypot(pts[:, 0], pts[:, 1])))]
            self.away_odom = -(near / max(np.hypot(*near), 1e-9))
        else:
            self.away_odom = np.array([-1.0, 0.0])
        self.away_odom = rotation(self.wm.pose[2]) @ self.away_odom

    def update(self) -> Status:
        wd, wm = self.config.watchdog, self.wm
        done = norm(wm.pose[:2] - self.start)
        if done >= wd.recovery_backoff_m or wm.now_s - self.since > wd.recovery_timeout_s:
            self.order.stop()
            self.feedback_message = f"backed off {done:.2f} m"
            return Status.SUCCESS
        ux, uy = rotation(wm.pose[2]).T @ self.away_odom
        v = self.config.safety.backoff_speed_m_s
        self.order.move(Command(vx=v * ux, vy=v * uy))
        self.feedback_message = f"backing off, {done:.2f} of {wd.recovery_backoff_m:.2f} m"
        return Status.RUNNING


class Spin(WorldModelBehaviour):
    """Recovery: rotate ``recovery_spin_rad`` in place, then forget the stale progress history.

    Reads ``world_model.heading_unwrapped``; writes ``order`` (its own velocity);
    calls ``world_model.reset_progress()`` on success (the watchdog's view of progress starts afresh).
    """

    def initialise(self) -> None:
        self.start = self.wm.heading_unwrapped
        self.since = self.wm.now_s

    def update(self) -> Status:
        wd, wm = self.config.watchdog, self.wm
        turned = abs(wm.heading_unwrapped - self.start)
        if turned >= wd.recovery_spin_rad or wm.now_s - self.since > wd.recovery_timeout_s:
            self.order.stop()
            wm.reset_progress()
            self.feedback_message = f"spun {turned:.2f} rad"
            return Status.SUCCESS
        self.order.move(drive.rotate(self.config.motion.max_va_rad_s, self.config.motion))
        self.feedback_message = f"spinning, {turned:.2f} of {wd.recovery_spin_rad:.2f} rad"
        return Status.RUNNING


class PlanEscape(WorldModelBehaviour):
    """Step the escape planning machine (:mod:`fsm.escape`) once.

    Reads the world model (exit candidates, pose, clearances); writes ``plan``
    (the drive request and the planning state). Always SUCCESS, so that
    ``Drive`` runs after it in the sequence.
    """

    def __init__(self, name: str, namespace: str, config: ControllerConfig) -> None:
        super().__init__(name, namespace, config)
        self.planning: EscapePlanning | None = None

    def setup(self, **kwargs) -> None:
        self.planning = EscapePlanning(self.wm, self.config.escape, self.config.worldmodel, self.plan)
        build_machine(self.planning)
        self.planning.on_enter_Scan()

    def update(self) -> Status:
        self.planning.plan()
        self.feedback_message = f"{self.planning.state}: {self.plan.drive.state.value}"
        return Status.SUCCESS


class Drive(WorldModelBehaviour):
    """Drive the planning's request this tick (the seed's ``driving``): ``order`` follows ``plan.drive``.

    Control's drive law (:func:`pico_bt.control.pipeline.drive_command`) turns
    the request into a command after the tree: drive to point (with corridor
    centring if asked), park (the same, reversing), rotate, stop. RUNNING.
    """

    def update(self) -> Status:
        self.order.follow_plan()
        req = self.plan.drive
        self.feedback_message = f"{req.state.value}" + ("" if req.target is None else
                                                        f" to ({req.target[0]:.2f}, {req.target[1]:.2f})")
        return Status.RUNNING


class PlanHospital(WorldModelBehaviour):
    """Step the hospital planning machine (:mod:`fsm.hospital`) once.

    ``planning`` is the one machine model of the tree (both task branches step
    it; only one of them runs in a tick); it reads the world model and the
    hospital model (rooms, doors, the map) and writes ``plan`` (drive request,
    planning state, speech, events). Always SUCCESS, so that ``Drive`` runs
    after it in the sequence.
    """

    def __init__(self, name: str, namespace: str, config: ControllerConfig, planning) -> None:
        super().__init__(name, namespace, config)
        self.planning = planning

    def update(self) -> Status:
        self.planning.plan()
        self.feedback_message = f"{self.planning.state}: {self.planning.hm.skill}"
        return Status.SUCCESS


class IsParked(WorldModelBehaviour):
    """SUCCESS once the robot has parked and saved its map (or started from a saved one): the object search is
    the task now. Reads ``hospital.parking.parked``."""

    def __init__(self, name: str, namespace: str, config: ControllerConfig) -> None:
        super().__init__(name, namespace, config)
        self.bb.register_key(key=HOSPITAL_KEY, access=Access.READ)

    def update(self) -> Status:
        parked = self.bb.hospital.parking.parked
        self.feedback_message = "parked: searching" if parked else "not parked yet"
        return Status.SUCCESS if parked else Status.FAILURE
