"""Behaviours for the task trees: thin wrappers that read the world model, call a skill, write back.

Every behaviour finds the one :class:`pico_bt.worldmodel.WorldModel` on the
blackboard under ``<namespace>/world_model`` and writes its command of this
tick to ``world_model.command``. Skills live in ``pico_bt.control.drive``,
``pico_bt.control.guard`` and the planning machines in ``fsm/``.
"""
from __future__ import annotations

import math
from dataclasses import replace
from typing import Callable

import numpy as np
import py_trees
from py_trees.common import Access, Status

from fsm.escape import EscapePlanner, build_machine
from pico_bt.common.frames import norm, rotation
from pico_bt.config import ControllerConfig
from pico_bt.control import drive, guard, limiter
from pico_bt.robot.io import Command
from pico_bt.worldmodel import DriveState, WorldModel

WORLD_MODEL_KEY = "world_model"


class WorldModelBehaviour(py_trees.behaviour.Behaviour):
    """Base: a blackboard client with read access to ``world_model``."""

    def __init__(self, name: str, namespace: str, config: ControllerConfig) -> None:
        super().__init__(name)
        self.config = config
        self.bb = self.attach_blackboard_client(name=name, namespace=namespace)
        self.bb.register_key(key=WORLD_MODEL_KEY, access=Access.READ)

    @property
    def wm(self) -> WorldModel:
        return self.bb.world_model


class SensorWatchdog(WorldModelBehaviour):
    """Stop the robot while the laser is stale or too sparse: never drive blind.

    Reads ``world_model.scan_age_s()``, ``world_model.sensor_fault``; writes
    ``world_model.command`` (a stop) and ``world_model.speed_scale``.
    RUNNING (holding the robot) while the scan is older than ``scan_stale_s``;
    otherwise FAILURE, so the next branch decides, with ``speed_scale`` falling
    linearly from 1 at ``scan_slow_s`` to 0 at ``scan_stale_s``.
    """

    def update(self) -> Status:
        wd, wm = self.config.watchdog, self.wm
        age = wm.scan_age_s()
        if age > wd.scan_stale_s:
            wm.command = Command()
            wm.speed_scale = 0.0
            self.feedback_message = f"scan stale ({age:.2f} s) {wm.sensor_fault}: stopped"
            return Status.RUNNING
        span = max(wd.scan_stale_s - wd.scan_slow_s, 1e-9)
        wm.speed_scale = float(np.clip((wd.scan_stale_s - age) / span, 0.0, 1.0)) if age > wd.scan_slow_s else 1.0
        self.feedback_message = f"scan {age:.2f} s old, speed x{wm.speed_scale:.2f}"
        return Status.FAILURE


class IsStandingStill(WorldModelBehaviour):
    """SUCCESS when the robot made no sensible motion for ``standstill_window_s`` while it has a task.

    Reads ``world_model.progress()`` and ``world_model.planning_state``.
    Sensible motion: moved more than ``standstill_move_m`` or turned more than
    ``standstill_turn_rad`` within the window.
    """

    def __init__(self, name: str, namespace: str, config: ControllerConfig, done_states: tuple[str, ...]) -> None:
        super().__init__(name, namespace, config)
        self.done_states = done_states

    def update(self) -> Status:
        wd, wm = self.config.watchdog, self.wm
        if wm.planning_state in self.done_states:
            self.feedback_message = "task done: standing still is fine"
            return Status.FAILURE
        moved, turned, span = wm.progress(wd.standstill_window_s)
        stuck = span >= wd.standstill_window_s * wd.standstill_coverage and moved < wd.standstill_move_m \
            and turned < wd.standstill_turn_rad
        self.feedback_message = f"moved {moved:.2f} m, turned {turned:.2f} rad in {span:.1f} s"
        return Status.SUCCESS if stuck else Status.FAILURE


class BackUp(WorldModelBehaviour):
    """Recovery: move ``recovery_backoff_m`` away from the nearest scan point.

    Reads ``world_model.points_robot()`` and ``pose``; writes ``world_model.command``.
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
            wm.command = Command()
            self.feedback_message = f"backed off {done:.2f} m"
            return Status.SUCCESS
        ux, uy = rotation(wm.pose[2]).T @ self.away_odom
        v = self.config.safety.backoff_speed_m_s
        wm.command = Command(vx=v * ux, vy=v * uy)
        self.feedback_message = f"backing off, {done:.2f} of {wd.recovery_backoff_m:.2f} m"
        return Status.RUNNING


class Spin(WorldModelBehaviour):
    """Recovery: rotate ``recovery_spin_rad`` in place, then forget the stale progress history.

    Reads ``world_model.heading_unwrapped``; writes ``world_model.command``;
    calls ``world_model.reset_progress()`` on success.
    """

    def initialise(self) -> None:
        self.start = self.wm.heading_unwrapped
        self.since = self.wm.now_s

    def update(self) -> Status:
        wd, wm = self.config.watchdog, self.wm
        turned = abs(wm.heading_unwrapped - self.start)
        if turned >= wd.recovery_spin_rad or wm.now_s - self.since > wd.recovery_timeout_s:
            wm.command = Command()
            wm.reset_progress()
            self.feedback_message = f"spun {turned:.2f} rad"
            return Status.SUCCESS
        wm.command = drive.rotate(self.config.motion.max_va_rad_s, self.config.motion)
        self.feedback_message = f"spinning, {turned:.2f} of {wd.recovery_spin_rad:.2f} rad"
        return Status.RUNNING


class PlanEscape(WorldModelBehaviour):
    """Step the escape planning machine (:mod:`fsm.escape`) once.

    Reads the world model (exit candidates, pose, clearances); writes
    ``world_model.drive`` and ``world_model.planning_state``. Always SUCCESS,
    so that ``Drive`` runs after it in the sequence.
    """

    def __init__(self, name: str, namespace: str, config: ControllerConfig) -> None:
        super().__init__(name, namespace, config)
        self.planner: EscapePlanner | None = None

    def setup(self, **kwargs) -> None:
        self.planner = EscapePlanner(self.wm, self.config.escape, self.config.worldmodel)
        build_machine(self.planner)
        self.planner.on_enter_Scan()

    def update(self) -> Status:
        self.planner.plan()
        self.feedback_message = f"{self.planner.state}: {self.wm.drive.state.value}"
        return Status.SUCCESS


class Drive(WorldModelBehaviour):
    """Turn the drive request into a velocity command (the seed's ``driving``).

    Reads ``world_model.drive`` (state, odometry-frame target), ``pose``,
    ``clearances()`` and ``speed_scale``; writes ``world_model.command``.
    Drive -> drive to point (with corridor centring if asked), Park -> the
    same mirrored (reversing), Rotate -> rotate, Stop or unknown -> stop.
    RUNNING while moving, SUCCESS when stopped at the target.
    """

    def update(self) -> Status:
        wm, mc = self.wm, self.config.motion
        req = wm.drive
        if req.state is DriveState.ROTATE:
            cmd = drive.rotate(req.rotate_rad_s, mc)
            self.feedback_message = f"rotating at {cmd.va:.2f} rad/s"
        elif req.state in (DriveState.DRIVE, DriveState.PARK) and req.target is not None:
            x, y = wm.to_robot(req.target)
            if req.state is DriveState.PARK:
                # the park target is a limit, not a goal: creep at the set speed until the touch (a ramp
                # down would bring the push below what the touch is felt by, short of the limit)
                cmd, region = drive.drive_to_point(-x, -y, mc, v_max=req.max_speed_m_s, steady=True)
                cmd = Command(vx=-cmd.vx, vy=-cmd.vy, va=cmd.va)
            else:
                cmd, region = drive.drive_to_point(x, y, mc, v_max=req.max_speed_m_s)
            if req.centre and region is not drive.Region.REACHED:
                cl = wm.clearances()
                if cl.left + cl.right < mc.centring_max_width_m:
                    cmd.vy += drive.centring_vy(cl.left, cl.right, mc)
            self.feedback_message = f"{req.state.value} to ({x:.2f}, {y:.2f}): {region.value}"
            if region is drive.Region.REACHED:
                wm.command = cmd
                return Status.SUCCESS
        else:
            cmd = Command()
            self.feedback_message = "stopped"
        scale = getattr(wm, "speed_scale", 1.0)
        wm.command = Command(vx=cmd.vx * scale, vy=cmd.vy * scale, va=cmd.va * scale)
        return Status.RUNNING


class SafetyGuard(WorldModelBehaviour):
    """Filter the tick's final command through the swept-footprint check (:func:`pico_bt.control.guard.guard`).

    First cuts translation towards a direction the last good scan knows
    nothing about (:func:`pico_bt.control.guard.stop_if_unknown_ahead`): never drive
    blind. Reads ``world_model.command`` (None: stop), ``points_robot()``,
    ``guard_points_robot()`` (the scan and what was seen out of its view; parking: the scan only),
    ``known_fraction()``, ``scan_fov_half_rad()`` (the blind zone lies beyond the last scan's own
    field of view), ``blind_travel_m`` and the drive request's ``blind_allowance_m`` (parking
    reverses further into the unseen zone than ``blind_distance_m``, as far as the map says the wall
    is); writes the safe ``world_model.command`` and ``blind_rate_m_s``, by which the world model
    counts ``blind_travel_m`` (net distance driven into the unseen zone). Always RUNNING:
    it never ends and never yields.
    """

    _fov_config: tuple[float, object] | None = None      # (field of view, the safety config made for it)

    def update(self) -> Status:
        wm, sc = self.wm, self.config.safety
        allowance = getattr(wm.drive, "blind_allowance_m", None)
        if allowance is not None:        # parking: the request knows how far the wall behind is
            sc = replace(sc, blind_distance_m=max(sc.blind_distance_m, allowance))
        fov = wm.scan_fov_half_rad()
        if fov is not None:              # the laser's own field of view decides where the robot is blind
            if allowance is not None:
                sc = replace(sc, fov_half_rad=fov)
            else:                        # the same laser scan after scan: made once per field of view
                if self._fov_config is None or self._fov_config[0] != fov:
                    self._fov_config = (fov, replace(sc, fov_half_rad=fov))
                sc = self._fov_config[1]
        cmd = wm.command if wm.command is not None else Command()
        cmd = guard.stop_if_unknown_ahead(cmd, wm.known_fraction, sc)
        # parking reverses onto a wall on purpose: then only the scan counts, not what was seen behind
        points = wm.points_robot() if allowance is not None else wm.guard_points_robot()
        reach, half = sc.blind_distance_m + sc.footprint_radius_m, sc.footprint_radius_m + sc.side_margin_m

        def looked_at(ux: float, uy: float) -> bool:
            return wm.looked_towards(ux, uy, reach, half)
        # blind moves only into what recent scans looked at (at the start nothing behind); parking knows the map
        seen = looked_at if allowance is None else None
        safe, verdict = guard.guard(cmd, points, sc, self.config.motion.decel_m_s2, wm.blind_travel_m, seen)
        speed = math.hypot(safe.vx, safe.vy)
        # Net travel into the unseen zone, counted at the next tick over the time the command held
        # (WorldModel.begin_tick): driving where the laser looks pays it back metre for metre, so
        # alternating commands cannot add up to a long blind drive.
        wm.blind_rate_m_s = speed if speed > 0 and guard.is_blind(safe.vx, safe.vy, sc) else -speed
        wm.command = safe
        wm.safety_verdict = verdict
        self.feedback_message = f"{verdict.action} (free {verdict.free_m:.2f} m, x{verdict.scale:.2f})"
        return Status.RUNNING


HOSPITAL_KEY = "hospital"


class PlanHospital(WorldModelBehaviour):
    """Step the hospital planning machine (:mod:`fsm.hospital`) once.

    Reads the world model and the hospital model (``hospital`` on the
    blackboard: rooms, doors, the map); writes ``world_model.drive``,
    ``world_model.planning_state`` and ``world_model.say``. Always SUCCESS, so
    that ``Drive`` runs after it in the sequence.
    """

    def __init__(self, name: str, namespace: str, config: ControllerConfig,
                 make_planner: Callable[[WorldModel, object], object]) -> None:
        super().__init__(name, namespace, config)
        self.bb.register_key(key=HOSPITAL_KEY, access=Access.READ)
        self.make_planner = make_planner
        self.planner = None

    def setup(self, **kwargs) -> None:
        from fsm.hospital import build_machine
        self.planner = self.make_planner(self.wm, self.bb.hospital)
        if not hasattr(self.planner, "state"):           # the first of the branches to set up builds it
            build_machine(self.planner)
            self.planner.on_enter_Initialize()

    def update(self) -> Status:
        self.planner.plan()
        self.feedback_message = f"{self.planner.state}: {self.bb.hospital.skill}"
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
