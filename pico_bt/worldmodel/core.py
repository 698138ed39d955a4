"""The world model core: the one object on the blackboard.

Perception writes the newest features into it; the opening tracker
(:mod:`pico_bt.worldmodel.openings`) turns gaps seen scan after scan into
exit and door hypotheses with hysteresis; task monitoring (:mod:`pico_bt.tasks.hospital.monitoring`)
gives them meaning;
nothing else writes it: the decision layer's outputs (drive request, the tick's
order, speech, planning state) and the guard's state live in
:mod:`pico_bt.control`, not here.

Frames: ``pose`` and everything named ``*_odom`` are in the odometry frame
(origin at the start pose); ``features`` is in the robot frame at scan time.
With a ``localiser`` (:class:`pico_bt.localisation.ekf.CornerLocaliser`),
``pose`` is its EKF estimate, in that same start frame, and raw odometry
stays available as ``odom_pose``; everything kept in the frame (exit
candidates, targets, scan points) is placed with the estimate.

Time: odometry and scans carry the timestamps of their messages (when they
were measured), and the world model uses them: each scan is placed at the
pose of its own timestamp (:mod:`pico_bt.worldmodel.odomhistory`: odometry
interpolated there, and with a localiser the estimate carried back to that
time for the scan's correction and forward again); the scan's age for the
sensor watchdog is measured from its timestamp, and the standstill history
is kept in odometry time. A scan stamped with the newest odometry's time (the
simulator with its timing options off) is placed at the pose as it is, with
no interpolation at all.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pico_bt.common.frames import odom_to_robot, robot_to_odom, wrap_angle
from pico_bt.localisation.ekf import CornerLocaliser, motion_model, odometry_increment
from pico_bt.perception.types import Features
from pico_bt.robot.io import Command
from pico_bt.worldmodel.config import WatchdogConfig, WorldModelConfig
from pico_bt.worldmodel.odomhistory import OdometryHistory, PoseLog, pose_before
from pico_bt.worldmodel.openings import ExitCandidate, gap_arrays_to_odom, track_gaps
from pico_bt.worldmodel.unseen import ViewLog, remember_unseen


# --------------------------------------------------------------------------- clearances
@dataclass
class Clearances:
    """Nearest valid scan point per direction, robot frame [m] (inf: nothing seen).

    ``front``: range of the nearest point within the front sector; ``left`` /
    ``right``: lateral distance |y| of the nearest point beside the robot
    (|x| below the side window); ``nearest``: range of the nearest point overall.
    """

    front: float = np.inf
    left: float = np.inf
    right: float = np.inf
    nearest: float = np.inf


def clearances(xy: np.ndarray, cfg: WorldModelConfig) -> Clearances:
    """Clearances from valid points ``xy`` (N, 2) in the robot frame."""
    if len(xy) == 0:
        return Clearances()
    r = np.hypot(xy[:, 0], xy[:, 1])
    ang = np.arctan2(xy[:, 1], xy[:, 0])
    front = r[np.abs(ang) <= cfg.front_sector_rad]
    side = np.abs(xy[:, 0]) <= cfg.side_window_m
    left = xy[side & (xy[:, 1] > 0), 1]
    right = -xy[side & (xy[:, 1] < 0), 1]
    return Clearances(front=float(front.min()) if len(front) else np.inf,
                      left=float(left.min()) if len(left) else np.inf,
                      right=float(right.min()) if len(right) else np.inf,
                      nearest=float(r.min()))


# --------------------------------------------------------------------------- the model
@dataclass
class WorldModel:
    """The controller's memory. One instance per controller, on the blackboard."""

    cfg: WorldModelConfig = field(default_factory=WorldModelConfig)
    watchdog: WatchdogConfig = field(default_factory=WatchdogConfig)
    now_s: float = 0.0
    pose: np.ndarray = field(default_factory=lambda: np.zeros(3))        # estimate (x, y, a): odometry if no localiser
    odom_pose: np.ndarray = field(default_factory=lambda: np.zeros(3))   # raw odometry (x, y, a)
    localiser: CornerLocaliser | None = None                             # None: pose is raw odometry
    have_odometry: bool = False
    features: Features | None = None                                      # robot frame at scan time
    scan_pose: np.ndarray = field(default_factory=lambda: np.zeros(3))   # pose the features were seen from
    points_odom: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    unseen_odom: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))    # seen, now out of view
    unseen_t: np.ndarray = field(default_factory=lambda: np.zeros(0))            # ... and when [s]
    views: ViewLog | None = None                                         # where recent scans looked from
    last_good_scan_s: float | None = None
    valid_beams: int = 0            # readings in the last scan that arrived
    sensor_fault: str = ""          # why the last scan that arrived was not used ("" if it was)
    faulty_scans: int = 0           # scans that arrived but were unusable (too few informative beams)
    candidates: list[ExitCandidate] = field(default_factory=list)
    origin: np.ndarray | None = None   # pose of the odometry's origin in the working frame (None: they are one)
    next_candidate_id: int = 0
    sent: Command = field(default_factory=Command)   # what the last tick sent the base [m/s, m/s, rad/s]
    scans: int = 0
    # (t, x, y, unwrapped a) of odometry; trimmed to twice the standstill window by time, the
    # length cap only bounds memory should the clock stall
    progress_log: PoseLog = field(default_factory=lambda: PoseLog(4000))
    _a_unwrapped: float = 0.0
    _points_t: float = 0.0                                                # when points_odom was seen [s]
    faulty_odometry: int = 0                                              # odometry messages ignored or dropped
    odom_jumps: int = 0                                                   # ... of them, increments too fast
    # carries odometry past its jumps (odometry used = correction (+) odometry seen); identity until one
    odom_correction: np.ndarray = field(default_factory=lambda: np.zeros(3))
    _odom_rate: np.ndarray = field(default_factory=lambda: np.zeros(3))   # last plausible increment per second
    odom_stamp_s: float | None = None       # timestamp of the newest odometry used [s]
    odom_history: OdometryHistory | None = None   # the last odom_history_s of odometry, to place scans

    def __post_init__(self) -> None:
        if self.odom_history is None:
            self.odom_history = OdometryHistory(self.cfg.odom_history_s, self.cfg.odom_extrapolation_s)

    # ----------------------------------------------------------------- updates
    def begin_tick(self, now_s: float, sent: Command | None = None) -> None:
        """A new tick at ``now_s`` [s] (the interface's clock); ``sent``: the command the last tick sent the base
        (the controller's own memory of what it asked, read like a sensor)."""
        self.now_s = now_s
        if sent is not None:
            self.sent = sent

    def update_odometry(self, x: float, y: float, a: float, stamp_s: float | None = None) -> None:
        """New odometry [m, m, rad] measured at ``stamp_s`` (None: now); keeps the odometry histories,
        for placing scans and for the standstill watchdog.

        With a localiser, the increment since the last odometry predicts the
        estimate (the first odometry starts it) and ``pose`` is the estimate.
        With an ``origin`` (a second program working in a saved map's frame)
        odometry is first placed in that frame, ``origin (+) odom``.
        Non-finite odometry is a sensor fault: it is recorded and ignored, so it
        can never poison the pose (and with it every point the guard checks).
        So is a jump: an increment faster than the base can move
        (``odom_max_speed_m_s`` or ``odom_max_turn_rate_rad_s`` since the last
        odometry, over at least ``odom_gate_min_dt_s``). The step is filled in
        at the speed of the last plausible one, and the later odometry is
        carried by the same correction (``odom_correction``), so the jump
        never reaches the pose; what is lost is how the robot's speed changed
        in that one step.
        The history and the unwrapped heading follow odometry, not the estimate:
        they measure the robot's own motion, which a filter correction is not.
        """
        odom = np.array([x, y, a], float)
        if not np.isfinite(odom).all():
            self.sensor_fault = f"odometry not finite ({x}, {y}, {a})"
            self.faulty_odometry += 1
            return
        if self.origin is not None:          # the working frame is not where odometry starts
            odom = motion_model(self.origin, odom)
        stamp = self.now_s if stamp_s is None else float(stamp_s)
        u = None                        # the increment from the last odometry, once the gate has passed it
        if self.have_odometry:
            seen = odom
            odom = motion_model(self.odom_correction, seen)
            u = odometry_increment(self.odom_pose, odom)
            dt = self._odom_dt(stamp)
            jump = self._implausible(u, dt)
            if jump:
                self.sensor_fault = f"odometry jumped ({jump}): the step is replaced by the last speed"
                self.faulty_odometry += 1
                self.odom_jumps += 1
                odom = motion_model(self.odom_pose, self._odom_rate * dt)
                self.odom_correction = pose_before(odom, seen)      # correction (+) seen = the pose filled in
                u = None                                             # the step filled in has its own increment
            elif stamp > (self.odom_stamp_s or 0.0):
                self._odom_rate = u / dt
        if self.have_odometry:
            self._a_unwrapped += float(wrap_angle(odom[2] - self.odom_pose[2]))
        else:
            self._a_unwrapped = float(odom[2])
        if self.localiser is not None:
            if self.have_odometry:
                self.localiser.predict(u if u is not None else odometry_increment(self.odom_pose, odom))
            else:
                self.localiser.reset(odom)
            self._set_pose(self.localiser.pose)
        else:
            self._set_pose(odom)
        self.odom_pose = odom
        self.have_odometry = True
        self.odom_stamp_s = stamp
        self.odom_history.add(stamp, float(odom[0]), float(odom[1]), self._a_unwrapped)
        self.progress_log.append(stamp, float(odom[0]), float(odom[1]), self._a_unwrapped)
        self.progress_log.forget_before(stamp - 2 * self.watchdog.standstill_window_s)

    def _odom_dt(self, stamp_s: float) -> float:
        """Time [s] since the last odometry used, at least ``odom_gate_min_dt_s``."""
        last = stamp_s if self.odom_stamp_s is None else self.odom_stamp_s
        return max(stamp_s - last, self.cfg.odom_gate_min_dt_s)

    def _implausible(self, u: np.ndarray, dt: float) -> str:
        """Why the odometry increment ``u`` over ``dt`` [s] is faster than the base can move ("" if it is not)."""
        cfg = self.cfg
        step, turn = float(np.hypot(u[0], u[1])), abs(float(u[2]))
        if step > cfg.odom_max_speed_m_s * dt:
            return f"{step:.3f} m in {dt:.3f} s"
        if turn > cfg.odom_max_turn_rate_rad_s * dt:
            return f"{turn:.3f} rad in {dt:.3f} s"
        return ""

    def update_scan(self, features: Features, valid_beams: int, stamp_s: float | None = None,
                    openings: np.ndarray | None = None) -> None:
        """A good scan's features (robot frame, seen from the pose at ``stamp_s``; None: now): track the exit.

        ``openings`` (optional, one bool per gap): which of the scan's gaps the task counts as openings at
        all (the hospital's hallway: only gaps with a post on both sides); the width window applies to all.

        With a localiser, the scan's corner nodes first correct the estimate:
        the estimate is carried back by the odometry increment ``u`` from the
        scan's time to the newest odometry (``x_scan = x - u``, see
        :func:`~pico_bt.worldmodel.odomhistory.pose_before`), corrected there,
        and carried forward again (``x = x_scan (+) u``).
        """
        stamp = self.now_s if stamp_s is None else float(stamp_s)
        u = self._motion_since(stamp)
        if self.localiser is not None and self.have_odometry:
            seg = features.segments
            if u is not None:
                self.localiser.carry(pose_before(self.localiser.pose, u))
            self.localiser.observe(features.nodes.xy, features.nodes.kind, seg.p0, seg.p1)
            scan_pose = self.localiser.pose
            if u is not None:
                self.localiser.carry(motion_model(scan_pose, u))
            self._set_pose(self.localiser.pose)
            self.scan_pose = scan_pose
        else:
            self.scan_pose = self.pose.copy() if u is None else pose_before(self.pose, u)
        self.features = features
        self.valid_beams = valid_beams
        # a stamp ahead of the clock (another time base) must not make a scan look fresh for ever
        self.last_good_scan_s = min(stamp, self.now_s)
        self.sensor_fault = ""
        self.scans += 1
        pts = features.points.xy[features.points.valid]
        ang = features.points.angles
        if len(ang) >= 2:                # what this scan cannot see of what was seen before: kept for the guard
            if self.views is None:
                self.views = ViewLog(self.cfg)
            self.views.add(self.now_s, self.scan_pose, float(ang[0]), float(ang[-1]))
            self.unseen_odom, self.unseen_t = remember_unseen(
                self.unseen_odom, self.unseen_t, self.points_odom, self._points_t, self.scan_pose,
                float(ang[0]), float(ang[-1]), self.now_s, self.cfg)
        self.points_odom = robot_to_odom(pts, self.scan_pose)
        self._points_t = self.now_s
        g = features.gaps
        width_ok = (g.width >= self.cfg.min_gap_width_m) & (g.width <= self.cfg.max_gap_width_m)
        if openings is not None:
            width_ok &= openings
        ga, gb, gn = gap_arrays_to_odom(g.a[width_ok], g.b[width_ok], g.inward[width_ok], self.scan_pose)
        self.candidates, self.next_candidate_id = track_gaps(
            self.candidates, ga, gb, gn, self.scan_pose, self.cfg, self.next_candidate_id, self.scan_fov_half_rad(),
            two_posts=g.two_posts()[width_ok])

    def _motion_since(self, stamp_s: float) -> np.ndarray | None:
        """The odometry increment from the pose at ``stamp_s`` to the newest odometry (robot frame at
        ``stamp_s``); None when the scan is stamped with the newest odometry's time (nothing to carry)."""
        if self.odom_stamp_s is None or stamp_s == self.odom_stamp_s:
            return None
        then = self.odom_history.at(stamp_s)
        return None if then is None else odometry_increment(then, self.odom_pose)

    def _set_pose(self, new: np.ndarray) -> None:
        """``pose <- new`` (the estimate, or odometry without a localiser)."""
        self.pose = np.asarray(new, float)

    def note_sensor_fault(self, why: str, valid_beams: int = 0) -> None:
        """A scan arrived but is unusable (too few informative beams): keep the old one, let it age.

        A scan that did not arrive at all (None) is no fault: there is simply
        no new data, and :meth:`scan_age_s` grows until the watchdog slows and
        then stops the robot.
        """
        self.sensor_fault = why
        self.valid_beams = valid_beams
        self.faulty_scans += 1

    # ----------------------------------------------------------------- queries
    @property
    def heading_unwrapped(self) -> float:
        """Odometry heading [rad] counted continuously since the start (turns add up, no wrap)."""
        return self._a_unwrapped

    def scan_age_s(self) -> float:
        """Seconds since the last good scan was taken, by its timestamp (inf if none yet)."""
        return np.inf if self.last_good_scan_s is None else self.now_s - self.last_good_scan_s

    def known_fraction(self, bearing_rad: float, half_width_rad: float) -> float | None:
        """Fraction of the last good scan's beams within ``half_width_rad`` of a robot-frame bearing that are known.

        Known: a reading or a no-return (nothing within range, free space);
        NaN, dropped spikes, self-hits are not. The bearing is carried into
        the scan's frame by the turn since the scan, ``b_scan = b + a - a_scan``
        (the translation since is ignored: it is small between scans). No
        good scan yet: 0.0. None when fewer than half the sector's beams lie
        inside the scan's field of view (motion there is the safety guard's
        blind zone, not this question).
        """
        f = self.features
        if f is None:
            return 0.0
        pts = f.points
        if len(pts) < 2:
            return 0.0
        step = abs(float(pts.angles[1] - pts.angles[0])) or 1.0
        rel = float(wrap_angle(bearing_rad + self.pose[2] - self.scan_pose[2]))
        sel = np.abs(wrap_angle(pts.angles - rel)) <= half_width_rad
        n = int(sel.sum())
        if n < 0.5 * 2.0 * half_width_rad / step:   # less than half the sector lies in the scan's view
            return None
        return float(np.count_nonzero((pts.valid | pts.no_return)[sel])) / n

    def scan_fov_half_rad(self) -> float | None:
        """Half the last good scan's field of view [rad]: ``min(|phi_first|, |phi_last|)`` of its beams
        (the bearing seen on both sides; the message's count and range decide), None before any scan."""
        if self.features is None or len(self.features.points.angles) < 2:
            return None
        ang = self.features.points.angles
        return float(min(abs(ang[0]), abs(ang[-1])))

    def points_robot(self) -> np.ndarray:
        """The last good scan's valid points in the robot frame at the current pose (N, 2)."""
        return odom_to_robot(self.points_odom, self.pose)

    def guard_points_robot(self) -> np.ndarray:
        """What the safety guard checks against (N, 2), robot frame at the current pose: the last good
        scan's points and the points seen before that are out of its view (:mod:`pico_bt.worldmodel.unseen`)."""
        return odom_to_robot(np.concatenate([self.points_odom, self.unseen_odom]), self.pose)

    def looked_towards(self, ux: float, uy: float, reach_m: float, half_width_m: float) -> bool:
        """Did recent scans look at all of the strip ahead of robot-frame direction ``(ux, uy)`` (unit), ``reach_m``
        long and ``2 half_width_m`` wide? Only then does the memory of what they saw (:meth:`guard_points_robot`)
        stand for that strip; a place never in view (behind the robot at the start) is unknown, not free."""
        if self.views is None:
            return False
        s = np.linspace(0.0, reach_m, 5)
        w = np.array([-half_width_m, 0.0, half_width_m])
        strip = (s[:, None, None] * np.array([ux, uy]) + w[None, :, None] * np.array([-uy, ux])).reshape(-1, 2)
        return bool(self.views.looked_at(robot_to_odom(strip, self.pose), self.now_s).all())

    def segments_odom(self) -> np.ndarray:
        """The last good scan's fitted wall segments (M, 4) as rows x0, y0, x1, y1, odometry frame."""
        if self.features is None or len(self.features.segments) == 0:
            return np.zeros((0, 4))
        seg = self.features.segments
        return np.hstack([robot_to_odom(seg.p0, self.scan_pose), robot_to_odom(seg.p1, self.scan_pose)])

    def clearances(self) -> Clearances:
        """Nearest points per sector, from the current pose."""
        return clearances(self.points_robot(), self.cfg)

    def exit(self) -> ExitCandidate | None:
        """The confirmed, not rejected candidate with most evidence (None: no exit known)."""
        ok = [c for c in self.candidates if c.confirmed and not c.rejected]
        return max(ok, key=lambda c: c.hits) if ok else None

    def to_robot(self, xy_odom: np.ndarray) -> np.ndarray:
        """An odometry-frame point in the current robot frame."""
        return odom_to_robot(xy_odom, self.pose)

    def progress(self, window_s: float) -> tuple[float, float, float]:
        """(largest distance moved [m], net turn [rad], span covered [s]) over the last ``window_s``
        of odometry time (the window ends at the newest odometry's timestamp)."""
        if not len(self.progress_log):
            return 0.0, 0.0, 0.0
        h = self.progress_log.array()
        end = h[-1, 0]
        h = h[h[:, 0] >= end - window_s]
        if len(h) == 0:
            return 0.0, 0.0, 0.0
        moved = float(np.hypot(h[:, 1] - h[-1, 1], h[:, 2] - h[-1, 2]).max())
        turn = float(np.abs(h[:, 3] - h[-1, 3]).max())
        return moved, turn, float(end - h[0, 0])

    def reset_progress(self) -> None:
        """Forget the pose history (after a recovery, so it is judged afresh)."""
        self.progress_log.clear()
        stamp = self.now_s if self.odom_stamp_s is None else self.odom_stamp_s
        self.progress_log.append(stamp, float(self.odom_pose[0]), float(self.odom_pose[1]), self._a_unwrapped)
