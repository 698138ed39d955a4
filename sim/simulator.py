"""The simulated PICO: a :class:`pico_bt.robot.io.RobotIO` over a :class:`sim.world.World`.

Time advances only through ``clock.sleep(dt)``, in whole physics steps
(``base.physics_step_s``; ``dt`` is rounded up to the next step). Each step:

1. the body velocity moves towards the held command under the acceleration limits;
2. the pose integrates that twist over the step (:func:`sim.base.integrate_twist`);
3. if the footprint would touch a wall, the step is cut at contact (bisection
   on the step fraction), the velocity is zeroed and the contact is judged:
   a parking touch (reversing slowly into the hospital's parking wall) or a bump;
4. odometry integrates the measured twist over the same (possibly cut) time;
5. the rules are checked (finish line, standstill, time limit);
6. scans and odometry are published when due (newest only).

Timing (``[sim.timing]``, ``[sim.odometry] phase_s``; all off by default): a
scan is cast and stamped when it is due and delivered ``scan_latency_s`` (plus
jitter) later; odometry likewise with ``odometry_latency_s``; a command takes
effect ``command_latency_s`` after ``send_base_reference``. Delays are served
in whole physics steps and in order. With every delay zero a message is
delivered the step it is made, as before.

The random draws: sensor noise, the original faults (dropped scans, NaN,
spikes, self-hits), wheel gains and slip come from the one generator seeded
with the run's seed, in the same order as before any timing option existed;
jitter draws from a second generator and the faults added with the timing
work (bursts, blackout, odometry jump) from a third, both seeded from the
same seed. So turning a timing option or one of those faults on leaves every
other draw of the run as it was.

A hospital run started ``parked`` (a second program, after the run that
parked) has the object in place from the start and counts as parked.

A scan's noise and faults are drawn from the one seeded generator when it is
published; the ray casting runs when the scan is first read, from the pose
and walls of its timestamp, so lazy and eager casting give the same ranges.
"""
from __future__ import annotations

import math
import time
from collections import deque

import numpy as np

from pico_bt.common.errors import ConfigError, WorldError
from pico_bt.robot.io import LaserData, OdometryData
from sim import rules
from sim.base import Pose3, Twist, accelerate, clamp_command, compose_pose, integrate_twist
from sim.config import SimConfig
from sim.contact import ContactChecker, footprint_overlaps
from sim.geometry import distance_to_polygon, distances_to_segments, nearest_points_on_segments, polygon_edges
from sim.laser import ScanDraws, beam_angles, cast_rays, draw_scan, measured_ranges, scan_message
from sim.odometry import WheelOdometry
from sim.world import Pose, World

# Bisection steps for the contact point: the cut step is exact to 2^-n of one step's travel.
_CONTACT_BISECTIONS = 14
# Slack [s] when comparing the sim time with a due time, against float rounding of k * dt.
_TIME_EPS_S = 1e-9


class SimClock:
    """The simulator's :class:`pico_bt.robot.io.Clock`: ``sleep(dt)`` runs the simulation for ``dt``."""

    def __init__(self, sim: "Simulator") -> None:
        self._sim = sim

    def now(self) -> float:
        return self._sim.time_s

    def sleep(self, seconds: float) -> None:
        self._sim.advance(seconds)


class Simulator:
    """PICO in a world: laser, holonomic base, drifting odometry, contact and the task's rules."""

    def __init__(self, world: World, config: SimConfig, seed: int, task: str,
                 start: Pose | None = None, realtime: bool = False, parked: bool = False) -> None:
        if task not in rules.TASKS:
            raise ConfigError(f"task: {task!r} is not one of {', '.join(rules.TASKS)}")
        start = start if start is not None else world.start
        if start is None:
            raise WorldError(f"{world.source}: start: world {world.name!r} has no start pose")
        self.world, self.config, self.task, self.realtime = world, config, task, realtime
        self.seed = seed
        self.clock = SimClock(self)
        self.rng = np.random.default_rng(seed)
        self._jitter_rng = np.random.default_rng((seed, 1))     # jitter only
        self._fault_rng = np.random.default_rng((seed, 2))      # bursts, blackout, odometry jump
        self._dt = config.base.physics_step_s
        self._steps = 0
        self.time_s = 0.0

        self._segments = np.asarray(world.segments, dtype=np.float64).reshape(-1, 4)
        self._contact = ContactChecker(config.footprint, self._segments)
        self.start_pose: Pose3 = (float(start.x), float(start.y), float(start.a))
        if not self._contact.is_free(self.start_pose):
            raise WorldError(f"{world.source}: start: the robot at ({start.x:g}, {start.y:g}) "
                             f"overlaps a wall (footprint {config.footprint.shape})")
        self._pose: Pose3 = self.start_pose
        self._vel: Twist = (0.0, 0.0, 0.0)
        self._cmd: Twist = (0.0, 0.0, 0.0)
        self._contact_kind: str | None = None   # None, "parking" or "bump": the contact going on
        self.odometry = WheelOdometry(config.odometry, self.rng)   # draws the gains first

        self._beams = beam_angles(config.laser)
        self._scan_period = 1.0 / config.laser.rate_hz
        self._odom_period = 1.0 / config.odometry.rate_hz
        self._path_period = 1.0 / config.rules.path_sample_hz
        self._next_scan = self._next_path = 0.0
        self._next_odom = config.odometry.phase_s
        self._pending: tuple[float, Pose3, np.ndarray, ScanDraws] | None = None
        # messages made, not yet delivered: (due, message) in delivery order
        self._scans_in_flight: deque[tuple[float, tuple[float, Pose3, np.ndarray, ScanDraws]]] = deque()
        self._odom_in_flight: deque[tuple[float, OdometryData]] = deque()
        self._cmd_in_flight: deque[tuple[float, Twist]] = deque()
        f = config.faults
        self._burst_until = -math.inf
        self._blackout_at = self._fault_rng.uniform(f.once_earliest_s, f.once_latest_s)
        self._jump_at = self._fault_rng.uniform(f.once_earliest_s, f.once_latest_s)
        jump_dir = self._fault_rng.uniform(-math.pi, math.pi)
        self._jump = (f.odom_jump_m * math.cos(jump_dir), f.odom_jump_m * math.sin(jump_dir))
        self._jumped = f.odom_jump_m <= 0.0
        self._scan_cache: LaserData | None = None
        self._scan_new = False
        self._odom_msg: OdometryData | None = None
        self._odom_new = False

        self.score = rules.Score()
        self.parked_pose: Pose | None = None      # hospital: the true pose when the parking was scored
        self._standstill = rules.Standstill(self._pose, 0.0)
        self._no_progress = rules.NoProgress(self._pose[:2], 0.0)
        self._time_limit = rules.time_limit_s(task, config.rules)
        self._finish = None
        if task == "escape-room" and world.finish is not None:
            self._finish = rules.finish_line(world.finish, self.start_pose[:2],
                                             config.footprint.bounding_radius_m())
        self.spoken: list[tuple[float, str]] = []
        self._path: list[tuple[float, float, float, float]] = []
        self.path_length_m = 0.0
        self._wall_start = time.monotonic()
        if parked:
            self._place_object_parked()
        self._publish()

    @staticmethod
    def start_is_free(world: World, config: SimConfig, start: Pose) -> bool:
        """Does the footprint at ``start`` stay clear of every wall?"""
        segs = np.asarray(world.segments, dtype=np.float64).reshape(-1, 4)
        return ContactChecker(config.footprint, segs).is_free((float(start.x), float(start.y), float(start.a)))

    # ------------------------------------------------------------------ RobotIO
    def read_laser_data(self) -> LaserData | None:
        """The newest scan, or None when none arrived since the last call."""
        if not self._scan_new:
            return None
        self._scan_new = False
        return self.newest_scan()

    def read_odometry_data(self) -> OdometryData | None:
        """The newest odometry, or None when none arrived since the last call."""
        if not self._odom_new:
            return None
        self._odom_new = False
        return self._odom_msg

    def send_base_reference(self, vx: float, vy: float, va: float) -> None:
        """Hold this velocity (robot frame), clamped to the base's caps, until the next command."""
        if self.score.outcome is None:
            cmd = clamp_command(vx, vy, va, self.config.base)
            latency = self.config.timing.command_latency_s
            if latency > 0.0:
                self._cmd_in_flight.append((self.time_s + latency, cmd))
            else:
                self._cmd = cmd

    def speak(self, text: str) -> None:
        """Record ``text`` with the sim time; in the hospital it may park the robot or find the object."""
        self.spoken.append((self.time_s, str(text)))
        if self.task != "hospital" or self.score.outcome is not None:
            return
        r = self.config.rules
        if rules.phrase_matches(text, r.parked_phrase) and not self.score.parked and self._at_parking_wall():
            self._place_object_parked()
        elif rules.phrase_matches(text, r.found_phrase) and self.score.parked and not self.score.object_found:
            if self._standing_still() and self._near_object():
                self.score.object_found = True
        if rules.hospital_finished(self.score):
            self._end(rules.FINISHED)

    def ok(self) -> bool:
        """True while the run goes on."""
        return self.score.outcome is None

    # ------------------------------------------------------------- ground truth
    @property
    def true_pose(self) -> Pose:
        return Pose(*self._pose)

    @property
    def true_velocity(self) -> Twist:
        """Body twist (robot frame) [m/s, m/s, rad/s]."""
        return self._vel

    @property
    def odometry_pose(self) -> Pose:
        """The odometry's pose, in the odometry frame."""
        return Pose(*self.odometry.pose)

    @property
    def path(self) -> np.ndarray:
        """True poses (K, 3) [m, m, rad], sampled at ``rules.path_sample_hz`` plus the latest pose."""
        rows = [p[1:] for p in self._path]
        if not self._path or self._path[-1][0] < self.time_s:
            rows.append(self._pose)
        return np.asarray(rows, dtype=float)

    @property
    def path_times(self) -> np.ndarray:
        """Sim times [s] of the rows of :attr:`path`."""
        times = [p[0] for p in self._path]
        if not self._path or self._path[-1][0] < self.time_s:
            times.append(self.time_s)
        return np.asarray(times, dtype=float)

    @property
    def outcome(self) -> str | None:
        return self.score.outcome

    @property
    def bumps(self) -> int:
        return self.score.bumps

    @property
    def segments(self) -> np.ndarray:
        """The walls as they are now (the hospital object included once it appeared)."""
        return self._segments

    def newest_scan(self) -> LaserData | None:
        """The newest published scan, without marking it read (for pictures)."""
        if self._scan_cache is None and self._pending is not None:
            stamp, pose, segments, draws = self._pending
            lc = self.config.laser
            true = cast_rays(segments, (pose[0], pose[1]), self._beams + pose[2], lc.range_max_m)
            self._scan_cache = scan_message(measured_ranges(true, draws, lc), stamp, lc)
        return self._scan_cache

    def scan_pose(self) -> Pose | None:
        """The true pose at which the newest scan was taken."""
        return Pose(*self._pending[1]) if self._pending is not None else None

    def sync_wall_clock(self) -> int:
        """A realtime run's pacing starts over now: sim time ``t`` is reached at wall time ``now + (t - time_s)``
        (whatever the set-up took is not caught up in a burst). Returns the wall clock's epoch [ns] of sim
        time 0 on that pacing, to stamp messages in wall time."""
        self._wall_start = time.monotonic() - self.time_s
        return time.time_ns() - int(round(self.time_s * 1e9))

    def end(self, outcome: str) -> None:
        """End the run with ``outcome`` (e.g. the runner's "error") unless it has ended already."""
        self._end(outcome)

    def report_fields(self) -> dict:
        """The simulator's part of report.json (contracts.md)."""
        fields = {
            "outcome": self.score.outcome,
            "success": self.score.outcome == rules.FINISHED,
            "sim_time_s": round(self.time_s, 3),
            "bumps": self.score.bumps,
            "max_standstill_s": round(self._standstill.max_s, 3),
            "max_no_progress_s": round(self._no_progress.max_s, 3),
            "path_length_m": round(self.path_length_m, 3),
            "spoken": [text for _t, text in self.spoken],
            "spoken_at": [[round(t, 3), text] for t, text in self.spoken],
        }
        if self.task == "hospital":
            names = [r.name for r in self.world.rooms]
            visited = [n for n in names if n in self.score.rooms_visited]
            p = self.parked_pose
            fields.update(rooms_visited=visited, explored=bool(names) and len(visited) == len(names),
                          parked=self.score.parked, object_found=self.score.object_found,
                          parked_pose=None if p is None else [round(float(v), 4) for v in (p.x, p.y, p.a)])
        return fields

    # -------------------------------------------------------------- simulation
    def advance(self, seconds: float) -> None:
        """Run the simulation for ``seconds`` (rounded up to whole physics steps), or until the run ends."""
        if not seconds > 0:
            return
        target = self.time_s + seconds - _TIME_EPS_S
        while self.time_s < target and self.score.outcome is None:
            self._step()
        if self.realtime:
            lag = self._wall_start + self.time_s - time.monotonic()
            if lag > 0:
                time.sleep(lag)

    def _step(self) -> None:
        dt = self._dt
        pose = self._pose
        while self._cmd_in_flight and self._cmd_in_flight[0][0] <= self.time_s + _TIME_EPS_S:
            self._cmd = self._cmd_in_flight.popleft()[1]
        vel = accelerate(self._vel, self._cmd, self.config.base, dt)
        moving = vel != (0.0, 0.0, 0.0)
        if moving:
            new = integrate_twist(pose, vel, dt)
            used = dt
            if self._contact.is_free(new):
                self._contact_kind = None
            else:
                lo, hi = 0.0, 1.0
                for _ in range(_CONTACT_BISECTIONS):
                    mid = 0.5 * (lo + hi)
                    if self._contact.is_free(integrate_twist(pose, vel, mid * dt)):
                        lo = mid
                    else:
                        hi = mid
                hit = self._contact.overlapping(integrate_twist(pose, vel, hi * dt))
                used = lo * dt
                new = integrate_twist(pose, vel, used) if lo > 0 else pose
                self._on_contact(hit, vel, new)
            self.odometry.step(vel, used)
            self.path_length_m += math.hypot(new[0] - pose[0], new[1] - pose[1])
            self._pose = new
            if self._contact_kind is not None:
                vel = (0.0, 0.0, 0.0)
        self._vel = vel
        self._steps += 1
        self.time_s = self._steps * dt
        if not self._jumped and self.time_s >= self._jump_at:
            self._jumped = True
            x, y, a = self.odometry.pose
            self.odometry.pose = (x + self._jump[0], y + self._jump[1], a)
        self._check_rules()
        self._publish()

    def _on_contact(self, hit: np.ndarray, vel: Twist, pose: Pose3) -> None:
        kind = "parking" if self._is_parking_touch(hit, vel, pose) else "bump"
        if kind == "parking":
            self.score.parking_touched = True
        elif self._contact_kind != "bump":
            self.score.bumps += 1
            if self.config.rules.end_on_bump:
                self._end(rules.BUMPED)
        self._contact_kind = kind

    def _is_parking_touch(self, hit: np.ndarray, vel: Twist, pose: Pose3) -> bool:
        """Reversing (vx < 0) slowly, in the hospital, and every wall touched is part of the parking wall."""
        r = self.config.rules
        wall = self.world.parking_wall
        if self.task != "hospital" or wall is None or len(hit) == 0:
            return False
        if not (vel[0] < 0.0 and math.hypot(vel[0], vel[1]) <= r.parking_max_speed_m_s):
            return False
        wall_seg = np.asarray(wall, dtype=float).reshape(1, 4)
        touched = nearest_points_on_segments(self._segments[hit], pose[0], pose[1])
        return all(distances_to_segments(wall_seg, px, py)[0] <= r.parking_tolerance_m for px, py in touched)

    def _place_object_parked(self) -> None:
        """The robot has parked (now, or in the run that came before a second program): the object appears."""
        if self.task != "hospital" or self.score.parked:
            return
        self.score.parked = True
        self.parked_pose = self.true_pose
        if self.world.object_polygon is not None:
            self._set_segments(np.vstack([self._segments, polygon_edges(self.world.object_polygon)]))

    def _at_parking_wall(self) -> bool:
        wall = self.world.parking_wall
        if not self.score.parking_touched or wall is None:
            return False
        wall_seg = np.asarray(wall, dtype=float).reshape(1, 4)
        return bool(footprint_overlaps(wall_seg, self._pose, self.config.footprint,
                                       self.config.rules.parking_tolerance_m).any())

    def _standing_still(self) -> bool:
        r = self.config.rules
        vx, vy, va = self._vel
        return math.hypot(vx, vy) < r.still_speed_m_s and abs(va) < r.still_speed_rad_s

    def _near_object(self) -> bool:
        poly = self.world.object_polygon
        if poly is None:
            return False
        d = distance_to_polygon(poly, self._pose[0], self._pose[1])
        return d <= self.config.rules.object_found_distance_m

    def _set_segments(self, segments: np.ndarray) -> None:
        self._segments = segments
        self._contact.set_segments(segments)

    def _check_rules(self) -> None:
        if self.score.outcome is not None:
            return
        x, y, _a = self._pose
        if self._finish is not None and self._finish.passed(x, y):
            self._end(rules.FINISHED)
        elif self._stalled():
            self._end(rules.STALLED)
        elif self.time_s >= self._time_limit - _TIME_EPS_S:
            self._end(rules.TIMEOUT)

    def _stalled(self) -> bool:
        """Both standstill measures updated; the one ``standstill_rule`` names decides."""
        r = self.config.rules
        still = self._standstill.update(self._pose, self.time_s, r)
        stuck = self._no_progress.update(self._pose, self.time_s, r)
        return (stuck if r.standstill_rule == "progress" else still) >= r.standstill_limit_s

    def _end(self, outcome: str) -> None:
        if self.score.outcome is None:
            self.score.outcome = outcome
            self._cmd = self._vel = (0.0, 0.0, 0.0)
            self._cmd_in_flight.clear()
            self._sample_path()

    def _sample_path(self) -> None:
        x, y, a = self._pose
        if self._path and self._path[-1][0] == self.time_s:
            return
        self._path.append((self.time_s, x, y, a))
        if self.task == "hospital":
            for name in rules.rooms_containing(self.world.rooms, x, y):
                if name not in self.score.rooms_visited:
                    self.score.rooms_visited.append(name)

    def _publish(self) -> None:
        t = self.time_s
        if t >= self._next_path - _TIME_EPS_S:
            self._next_path += self._path_period
            self._sample_path()
        faults, timing = self.config.faults, self.config.timing
        if t >= self._next_scan - _TIME_EPS_S:
            self._next_scan += self._scan_period
            draws = draw_scan(self.rng, self.config.laser, faults)
            dropped = faults.drop_scan_prob > 0 and self.rng.random() < faults.drop_scan_prob
            if faults.burst_rate_hz > 0 and t >= self._burst_until \
                    and self._fault_rng.random() < -math.expm1(-faults.burst_rate_hz * self._scan_period):
                self._burst_until = t + faults.burst_s
            dropped = dropped or t < self._burst_until - _TIME_EPS_S
            if faults.blackout_s > 0 and self._blackout_at <= t < self._blackout_at + faults.blackout_s - _TIME_EPS_S:
                draws.nan[:] = True
            if not dropped:
                scan = (t, self._pose, self._segments, draws)
                delay = timing.scan_latency_s + self._jitter()
                if delay > 0.0:
                    self._scans_in_flight.append((self._due(t + delay, self._scans_in_flight), scan))
                else:
                    self._deliver_scan(scan)
        if t >= self._next_odom - _TIME_EPS_S:
            self._next_odom += self._odom_period
            x, y, a = self.odometry.pose
            msg = OdometryData(x=x, y=y, a=a, timestamp=t)
            delay = timing.odometry_latency_s + self._jitter()
            if delay > 0.0:
                self._odom_in_flight.append((self._due(t + delay, self._odom_in_flight), msg))
            else:
                self._odom_msg, self._odom_new = msg, True
        while self._scans_in_flight and self._scans_in_flight[0][0] <= t + _TIME_EPS_S:
            self._deliver_scan(self._scans_in_flight.popleft()[1])
        while self._odom_in_flight and self._odom_in_flight[0][0] <= t + _TIME_EPS_S:
            self._odom_msg, self._odom_new = self._odom_in_flight.popleft()[1], True

    def _jitter(self) -> float:
        """One message's extra delay [s]: U(0, jitter_max_s), from the jitter generator (0 when off)."""
        jmax = self.config.timing.jitter_max_s
        return float(self._jitter_rng.uniform(0.0, jmax)) if jmax > 0.0 else 0.0

    @staticmethod
    def _due(due: float, queue: deque) -> float:
        """A message's delivery time: never before the one queued ahead of it (delivery in order)."""
        return max(due, queue[-1][0]) if queue else due

    def _deliver_scan(self, scan: tuple[float, Pose3, np.ndarray, ScanDraws]) -> None:
        self._pending = scan
        self._scan_cache = None
        self._scan_new = True

    def odometry_in_world(self, pose: tuple[float, float, float]) -> Pose3:
        """A pose in the odometry frame, placed in the world through the true start pose (for pictures)."""
        return compose_pose(self.start_pose, pose)
