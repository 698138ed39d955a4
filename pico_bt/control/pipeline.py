"""Control, one pipeline per tick: the tree's order -> drive law -> guard -> limiter -> the command sent.

:class:`ControlPipeline` turns what the decision layer asked this tick
(:class:`~pico_bt.control.request.MotionOrder`, and the planning's standing
:class:`~pico_bt.control.request.DriveRequest`) into the velocity the base is
sent, in three stages, each a pure function of its inputs and the pipeline's
own state:

1. **drive law** (:func:`drive_command`): the order's velocity, or the
   planning's request through the 2018 drive-to-point law
   (:mod:`pico_bt.control.drive`) scaled by the sensor watchdog's factor;
2. **guard** (:func:`guard_command`): translation cut towards a direction the
   last good scan knows nothing about, then the swept-footprint check of
   :mod:`pico_bt.control.guard` against the scan and what was seen out of its
   view; the net distance driven into the unseen zone behind the robot is
   the guard's own state (:class:`GuardState`), counted over the time each
   command really held;
3. **limiter** (:mod:`pico_bt.control.limiter`): the velocity caps, then the
   acceleration limits against the last command sent. It brakes at
   ``motion.decel_m_s2``, the braking the guard's speed bound
   ``sqrt(2 a d)`` assumes, so a stop the guard orders is reached within the
   free distance it measured.

The pipeline reads the world model (the beliefs) and never writes it.
Frames: every command in the robot frame [m/s, m/s, rad/s]; targets in the
odometry frame [m].
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from pico_bt.control import drive, guard, limiter
from pico_bt.control.config import MotionConfig, SafetyConfig
from pico_bt.control.guard import Verdict
from pico_bt.control.request import DriveRequest, DriveState, MotionOrder, Order
from pico_bt.robot.io import Command
from pico_bt.worldmodel.core import WorldModel


def drive_command(order: MotionOrder, request: DriveRequest, wm: WorldModel, mc: MotionConfig) -> Command:
    """The drive law's command for this tick's ``order`` (robot frame).

    Stop: zero. Velocity: as the tree asked (recoveries are not slowed).
    Plan: the request through the drive law: rotate at its rate; drive (or
    park, reversing: the law on the mirrored target, the command mirrored
    back, at its set speed right up to the limit) to its target, centred
    sideways between the side walls when asked and the corridor is narrower
    than ``centring_max_width_m``; then scaled by the watchdog's factor. A
    target reached gives zero.
    """
    if order.order is Order.STOP:
        return Command()
    if order.order is Order.VELOCITY:
        return order.velocity
    if request.state is DriveState.ROTATE:
        cmd = drive.rotate(request.rotate_rad_s, mc)
    elif request.state in (DriveState.DRIVE, DriveState.PARK) and request.target is not None:
        x, y = wm.to_robot(request.target)
        if request.state is DriveState.PARK:
            # the park target is a limit, not a goal: creep at the set speed until the touch (a ramp
            # down would bring the push below what the touch is felt by, short of the limit)
            cmd, region = drive.drive_to_point(-x, -y, mc, v_max=request.max_speed_m_s, steady=True)
            cmd = Command(vx=-cmd.vx, vy=-cmd.vy, va=cmd.va)
        else:
            cmd, region = drive.drive_to_point(x, y, mc, v_max=request.max_speed_m_s)
        if region is drive.Region.REACHED:
            return cmd
        if request.centre:
            cl = wm.clearances()
            if cl.left + cl.right < mc.centring_max_width_m:
                cmd.vy += drive.centring_vy(cl.left, cl.right, mc)
    else:
        cmd = Command()
    s = order.speed_scale
    return Command(vx=cmd.vx * s, vy=cmd.vy * s, va=cmd.va * s)


@dataclass
class GuardState:
    """What the guard keeps from tick to tick.

    ``blind_travel_m``: net distance driven into the unseen zone [m];
    ``blind_rate_m_s``: how fast the last command adds to it (< 0: pays it
    back), charged at the next tick over the time that command really held
    (``now - last_s``, longer than a period when a tick ran late), then spent.
    ``fov_config``: the safety settings made for the laser's field of view
    (the same scan after scan: made once per field of view).
    """

    blind_travel_m: float = 0.0
    blind_rate_m_s: float = 0.0
    last_s: float = 0.0
    fov_config: tuple[float, SafetyConfig] | None = None
    verdict: Verdict | None = None       # the guard's last verdict (what it did and why)

    def charge(self, now_s: float) -> None:
        """Count the last command's travel into the unseen zone up to ``now_s`` [s]; the rate is then spent."""
        if self.blind_rate_m_s:
            held = max(now_s - self.last_s, 0.0)
            self.blind_travel_m = max(0.0, self.blind_travel_m + self.blind_rate_m_s * held)
            self.blind_rate_m_s = 0.0
        self.last_s = now_s


def guard_command(cmd: Command, request: DriveRequest, wm: WorldModel, safety: SafetyConfig, brake_m_s2: float,
                  state: GuardState) -> Command:
    """``cmd`` made safe against what the robot saw (robot frame); updates ``state``.

    Translation towards a direction the last good scan knows too little of is
    cut (:func:`~pico_bt.control.guard.stop_if_unknown_ahead`); then the
    swept-footprint check (:func:`~pico_bt.control.guard.guard`) against the
    last good scan's points and those seen before out of its view. The blind
    zone lies beyond the last scan's own field of view. Parking (a request
    with ``blind_extra_m``) reverses further into the unseen zone than
    ``blind_distance_m``, by as much more as the map says the wall is, and onto the
    wall on purpose: then only the scan counts, not what was seen behind.
    Blind moves go only into what recent scans looked at (at the start
    nothing behind the robot has been seen). Driving where the laser looks
    pays the blind travel back metre for metre, so alternating commands
    cannot add up to a long blind drive.
    """
    extra = request.blind_extra_m
    allowance = None if extra is None else state.blind_travel_m + extra
    if allowance is not None:
        safety = replace(safety, blind_distance_m=max(safety.blind_distance_m, allowance))
    fov = wm.scan_fov_half_rad()
    if fov is not None:
        if allowance is not None:
            safety = replace(safety, fov_half_rad=fov)
        else:
            if state.fov_config is None or state.fov_config[0] != fov:
                state.fov_config = (fov, replace(safety, fov_half_rad=fov))
            safety = state.fov_config[1]
    cmd = guard.stop_if_unknown_ahead(cmd, wm.known_fraction, safety)
    points = wm.points_robot() if allowance is not None else wm.guard_points_robot()
    reach, half = safety.blind_distance_m + safety.footprint_radius_m, safety.footprint_radius_m + safety.side_margin_m

    def looked_at(ux: float, uy: float) -> bool:
        return wm.looked_towards(ux, uy, reach, half)
    seen = looked_at if allowance is None else None
    safe, verdict = guard.guard(cmd, points, safety, brake_m_s2, state.blind_travel_m, seen)
    speed = math.hypot(safe.vx, safe.vy)
    state.blind_rate_m_s = speed if speed > 0 and guard.is_blind(safe.vx, safe.vy, safety) else -speed
    state.verdict = verdict
    return safe


@dataclass
class ControlPipeline:
    """Drive law -> guard -> limiter, with the guard's and the limiter's state (see the module docstring)."""

    motion: MotionConfig
    safety: SafetyConfig
    period_s: float                                    # the loop's nominal period [s]
    guard_state: GuardState = field(default_factory=GuardState)
    last_sent: Command = field(default_factory=Command)   # the limiter's previous command
    last_tick_s: float | None = None

    def step(self, order: MotionOrder, request: DriveRequest, wm: WorldModel, now_s: float) -> Command:
        """The velocity to send this tick [m/s, m/s, rad/s], robot frame (no speech)."""
        self.guard_state.charge(now_s)
        wanted = drive_command(order, request, wm, self.motion)
        safe = guard_command(wanted, request, wm, self.safety, self.motion.decel_m_s2, self.guard_state)
        # A clock that did not advance (or went back) must not freeze the last command:
        # the limiter then works over one nominal period.
        last = self.last_tick_s
        dt = self.period_s if last is None or now_s <= last else now_s - last
        self.last_tick_s = now_s
        sent = limiter.limit(Command(safe.vx, safe.vy, safe.va), self.last_sent, dt, self.motion)
        self.last_sent = sent
        return sent

    @property
    def verdict(self) -> Verdict | None:
        """The guard's last verdict."""
        return self.guard_state.verdict
