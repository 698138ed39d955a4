"""Every tunable of the simulated robot and of the rules that score a run.

One :class:`SimConfig` holds sections ``laser``, ``faults``, ``timing``, ``base``,
``odometry``, ``footprint`` and ``rules``; each field is declared with
:func:`pico_bt.common.params.param` (unit, meaning, valid range), so a TOML file can
override any of them through :func:`pico_bt.common.params.apply_overrides`.

Defaults follow PICO and the EMC 2018 rules (see shared/reference/emc.md).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from pico_bt.common.params import param, section


@dataclass
class LaserConfig:
    """The laser range finder at the robot centre, looking forward (robot frame)."""

    n_beams: int = param(1000, "-", "number of beams in one scan", lo=10, hi=2000)
    angle_min_rad: float = param(-2.0, "rad", "direction of beam 0 in the robot frame", lo=-math.pi, hi=math.pi)
    beam_step_rad: float = param(0.004, "rad", "true angle between neighbouring beams", lo=1e-6, hi=1.0)
    reported_increment_rad: float = param(4.0 / 999.0, "rad",
                                          "angle_increment the message reports (PICO: 4/999, not the true step)",
                                          lo=1e-6, hi=1.0)
    range_min_m: float = param(0.01, "m", "shortest valid range the message reports", lo=0.0, hi=1.0)
    range_max_m: float = param(10.0, "m", "longest range: beyond it a beam returns nothing", lo=0.1, hi=1000.0)
    noise_m: float = param(0.01, "m", "half-width of the uniform range noise", lo=0.0, hi=1.0)
    rate_hz: float = param(30.0, "Hz", "scan publishing rate on the sim clock", lo=0.1, hi=1000.0)
    no_return_value_m: float = param(0.0, "m", "range a beam reports when it hits nothing (2018 sim: 0.0)",
                                     lo=0.0, hi=1000.0)

    def angle_max_rad(self) -> float:
        """Direction of the last beam [rad]: ``angle_min + (n_beams - 1) beam_step``."""
        return self.angle_min_rad + (self.n_beams - 1) * self.beam_step_rad

    def validate(self) -> str | None:
        if self.angle_max_rad() > math.pi + 1e-9:
            return (f"the beams span {self.angle_min_rad:g} to {self.angle_max_rad():.4g} rad "
                    "(angle_min_rad + (n_beams - 1) beam_step_rad must not pass pi)")
        return None


@dataclass
class FaultConfig:
    """Sensor faults; all off by default."""

    drop_scan_prob: float = param(0.0, "-", "probability that a scan is never published", lo=0.0, hi=1.0)
    nan_prob: float = param(0.0, "-", "probability, per beam, of a NaN range", lo=0.0, hi=1.0)
    spike_prob: float = param(0.0, "-", "probability, per beam, of a random range in [range_min, range_max]",
                              lo=0.0, hi=1.0)
    self_hit_beams: int = param(0, "-", "beams at the end(s) of the scan (self_hit_ends) that see the robot itself",
                                lo=0, hi=500)
    self_hit_ends: str = param("both", "-", "which ends of the scan see the robot: both, first (from beam 0) or "
                               "last", choices=("both", "first", "last"))
    self_hit_min_m: float = param(0.05, "m", "shortest self-hit reading", lo=0.0, hi=1.0)
    self_hit_max_m: float = param(0.15, "m", "longest self-hit reading", lo=0.0, hi=1.0)
    burst_rate_hz: float = param(0.0, "1/s", "scan bursts dropped: bursts start at this mean rate (a Poisson "
                                 "process, tested at each scan; 0: off); during one no scan is published",
                                 lo=0.0, hi=100.0)
    burst_s: float = param(1.0, "s", "length of one dropped-scan burst", lo=0.0, hi=60.0)
    blackout_s: float = param(0.0, "s", "laser blackout: once per run, for this long, every beam of every scan "
                                 "reads NaN (scans still arrive; 0: off)", lo=0.0, hi=60.0)
    odom_jump_m: float = param(0.0, "m", "odometry jump: once per run the odometry pose leaps this far in a "
                               "random direction (0: off)", lo=0.0, hi=10.0)
    once_earliest_s: float = param(1.0, "s", "the one-off faults (blackout, odometry jump) each start at a time "
                                   "drawn uniformly from [once_earliest_s, once_latest_s]", lo=0.0, hi=1e4)
    once_latest_s: float = param(10.0, "s", "latest start of a one-off fault", lo=0.0, hi=1e4)

    def validate(self) -> str | None:
        if self.self_hit_min_m > self.self_hit_max_m:
            return "self_hit_min_m must not exceed self_hit_max_m"
        if self.once_earliest_s > self.once_latest_s:
            return "once_earliest_s must not exceed once_latest_s"
        return None


@dataclass
class TimingConfig:
    """When messages are stamped, delivered and obeyed; all off by default (every delay 0).

    Delays are realised in whole physics steps (``base.physics_step_s``): a
    message is delivered at the first step at or after its due time. Messages
    of one kind are delivered in order (a later one never overtakes an earlier
    one); only the newest delivered is read, as before.
    """

    scan_latency_s: float = param(0.0, "s", "a scan cast at time t is delivered at t + latency, stamped t",
                                  lo=0.0, hi=2.0)
    odometry_latency_s: float = param(0.0, "s", "odometry measured at time t is delivered at t + latency, "
                                      "stamped t", lo=0.0, hi=2.0)
    jitter_max_s: float = param(0.0, "s", "extra delay of each scan and odometry message, drawn uniformly from "
                                "[0, jitter_max_s] (the stamp stays the measuring time)", lo=0.0, hi=1.0)
    command_latency_s: float = param(0.0, "s", "the base applies a send_base_reference this long after it was sent",
                                     lo=0.0, hi=2.0)


@dataclass
class BaseConfig:
    """The holonomic base: velocity caps, acceleration limits, physics step."""

    max_v_m_s: float = param(0.5, "m/s", "cap on |vx| and on |vy| (each axis, robot frame)", lo=0.01, hi=10.0)
    max_va_rad_s: float = param(1.2, "rad/s", "cap on |va|", lo=0.01, hi=20.0)
    accel_m_s2: float = param(1.0, "m/s^2", "acceleration limit per translation axis (robot frame)",
                              lo=1e-3, hi=1000.0)
    accel_a_rad_s2: float = param(3.0, "rad/s^2", "angular acceleration limit", lo=1e-3, hi=1000.0)
    physics_step_s: float = param(1.0 / 120.0, "s", "integration step of the base and the contact check",
                                  lo=1e-4, hi=0.1)


@dataclass
class OdometryConfig:
    """Odometry from three omni-wheels with slightly wrong gains."""

    rate_hz: float = param(30.0, "Hz", "odometry publishing rate on the sim clock", lo=0.1, hi=1000.0)
    phase_s: float = param(0.0, "s", "time of the first odometry message (then every 1 / rate_hz); scans start "
                           "at 0, so a phase puts odometry between scans", lo=0.0, hi=10.0)
    wheel_radius_m: float = param(0.1, "m", "distance of each wheel from the robot centre", lo=0.01, hi=1.0)
    gain_spread: float = param(0.002, "-", "wheel gain is 1 + U(-spread, spread), drawn once per run",
                               lo=0.0, hi=0.5)
    slip_noise: float = param(0.0, "-", "std of per-step wheel slip, relative to wheel speed (0: off)",
                              lo=0.0, hi=1.0)


@dataclass
class FootprintConfig:
    """The robot's shape for contact: a circle, or a box (x length by y width) around the centre."""

    shape: str = param("circle", "-", "footprint shape", choices=("circle", "box"))
    radius_m: float = param(0.2, "m", "circle radius", lo=0.01, hi=2.0)
    box_length_m: float = param(0.16, "m", "box extent along robot x", lo=0.01, hi=2.0)
    box_width_m: float = param(0.36, "m", "box extent along robot y", lo=0.01, hi=2.0)

    def bounding_radius_m(self) -> float:
        """Radius of the smallest centred circle holding the footprint [m]."""
        if self.shape == "circle":
            return self.radius_m
        return math.hypot(self.box_length_m / 2.0, self.box_width_m / 2.0)


@dataclass
class RulesConfig:
    """The challenge rules and the thresholds that score them."""

    standstill_limit_s: float = param(30.0, "s", "standing still this long ends the run as stalled",
                                      lo=0.1, hi=1e6)
    standstill_rule: str = param("motion", "-", "what ends a run as stalled: 'motion' (no sensible motion: "
                                 "still_move_m / still_turn_rad, turning counts) or 'progress' (no net progress: "
                                 "the centre stays within progress_m of where the stretch began, turning does "
                                 "not count, so spinning or rocking in place stalls)",
                                 choices=("motion", "progress"))
    progress_m: float = param(0.3, "m", "net progress: getting this far from where the stretch began "
                              "(both rules measure it; report: max_no_progress_s)", lo=0.0, hi=100.0)
    still_move_m: float = param(0.05, "m",
                                "sensible motion: the centre moved at least this far from where standing began",
                                lo=0.0, hi=10.0)
    still_turn_rad: float = param(0.1, "rad",
                                  "sensible motion: the heading turned at least this much from where standing began",
                                  lo=0.0, hi=math.pi)
    time_limit_escape_s: float = param(300.0, "s", "escape-room time limit", lo=1.0, hi=1e6)
    time_limit_hospital_s: float = param(600.0, "s", "hospital time limit", lo=1.0, hi=1e6)
    end_on_bump: bool = param(True, "-", "a bump ends the run (false: count bumps and go on)")
    parking_max_speed_m_s: float = param(0.25, "m/s",
                                         "reversing into the parking wall slower than this is a parking touch",
                                         lo=0.01, hi=10.0)
    parking_tolerance_m: float = param(0.05, "m",
                                       "the wall touched is the parking wall if its contact point is this close; "
                                       "'I am parked!' counts within this distance of the wall",
                                       lo=0.0, hi=1.0)
    object_found_distance_m: float = param(0.8, "m", "'I found the object!' counts within this distance of it",
                                           lo=0.0, hi=10.0)
    still_speed_m_s: float = param(0.02, "m/s", "standing still for the object: translation speed below this",
                                   lo=0.001, hi=1.0)
    still_speed_rad_s: float = param(0.05, "rad/s", "standing still for the object: turn rate below this",
                                     lo=0.001, hi=10.0)
    parked_phrase: str = param("I am parked!", "-", "what the robot says when parked")
    found_phrase: str = param("I found the object!", "-", "what the robot says at the object")
    path_sample_hz: float = param(10.0, "Hz", "rate at which the true path is recorded", lo=0.1, hi=1000.0)


@dataclass
class RenderConfig:
    """Pictures and videos of runs."""

    video_fps: float = param(10.0, "Hz", "frames per second of simulated time in run.mp4", lo=0.5, hi=60.0)
    log_scene_hz: float = param(10.0, "Hz", "belief scene updates per second of simulated time in run.mcap "
                                "(scans, frames and commands are logged every tick)", lo=0.5, hi=100.0)


@dataclass
class WorldLimits:
    """Bounds on what a world file may ask of memory and time; past a bound the world is refused in one line.

    The coordinate bound (|x|, |y| <= 10 km, |heading| <= 100 rad) is part of the
    world format (sim.world.MAX_COORD_M), not a setting.
    """

    max_file_bytes: int = param(16_000_000, "B", "largest world file (JSON) or heightmap image read",
                                lo=1_000, hi=256_000_000)
    max_segments: int = param(5_000, "-", "most solid segments (walls, cabinet edges, heightmap outlines)",
                              lo=10, hi=50_000)
    max_image_pixels: int = param(4_000_000, "px", "largest heightmap (width x height; 2000 x 2000 px = 50 x 50 m "
                                  "at 0.025 m/px)", lo=10_000, hi=25_000_000)
    start_search_cells: int = param(250_000, "-", "most candidate points of the default-start grid (the grid "
                                    "coarsens from 0.05 m until it fits)", lo=1_000, hi=4_000_000)
    start_search_tries: int = param(2_000, "-", "most candidates the default-start search tests for enclosure",
                                    lo=10, hi=100_000)


@dataclass
class ServeConfig:
    """``pico sim serve``: the simulator as a ROS 2 robot (topics and domain: ``[robot.ros2]``)."""

    speed: float = param(1.0, "-", "simulated seconds per wall-clock second (--speed); /clock carries the "
                         "simulated time, so a controller that follows it keeps up", lo=0.05, hi=50.0)
    clock_rate_hz: float = param(100.0, "Hz", "/clock messages per second of simulated time (sent at the first "
                                 "physics step at or after each period)", lo=1.0, hi=1000.0)
    wait_for_reader: bool = param(True, "-", "the run starts when a reader of the scan topic has matched (a "
                                  "controller is there); false: at once")
    sensor_depth: int = param(5, "-", "history depth of the scan and odometry writers (ROS 2's sensor data QoS)",
                              lo=1, hi=1000)
    linger_wall_s: float = param(1.0, "s", "after the run has ended (and was scored), the robot stands this long "
                                 "(wall clock), still publishing its scans, odometry and /clock, so the controller "
                                 "sees the end as on a real robot and can conclude; what it sends then counts for "
                                 "nothing (0: vanish at once)", lo=0.0, hi=60.0)
    lag_warn_s: float = param(0.5, "s", "simulated time the simulation may fall behind its wall-clock schedule "
                              "before it says so once on stderr (the machine cannot keep up at this speed)",
                              lo=0.01, hi=60.0)


@dataclass
class SimConfig:
    """The whole simulated robot and rule book."""

    laser: LaserConfig = section(LaserConfig)
    faults: FaultConfig = section(FaultConfig)
    timing: TimingConfig = section(TimingConfig)
    base: BaseConfig = section(BaseConfig)
    odometry: OdometryConfig = section(OdometryConfig)
    footprint: FootprintConfig = section(FootprintConfig)
    rules: RulesConfig = section(RulesConfig)
    render: RenderConfig = section(RenderConfig)
    limits: WorldLimits = section(WorldLimits)
    serve: ServeConfig = section(ServeConfig)
