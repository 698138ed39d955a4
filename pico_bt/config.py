"""The controller's configuration: every tunable, with its unit (the seed's config.h).

One :class:`ControllerConfig` aggregates a section per part of the controller.
Each field is declared with :func:`pico_bt.params.param`; a TOML file overrides
any of them through :func:`load_controller_config`, which validates ranges and
the cross-field checks below.

Frames: robot frame x forward, y left; angles counter-clockwise [rad].
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from pico_bt.hospital_config import HospitalConfig, SearchConfig
from pico_bt.mapping.config import MappingConfig
from pico_bt.navigation.config import NavigationConfig
from pico_bt.params import apply_overrides, param, section
from pico_bt.perception.config import PerceptionConfig

#: PICO's hardware velocity caps (emc.md): |vx|, |vy| [m/s] and |va| [rad/s].
PICO_MAX_TRANSLATION_M_S = 0.5
PICO_MAX_ROTATION_RAD_S = 1.2


@dataclass
class LoopConfig:
    """The control loop."""

    rate_hz: float = param(20.0, "Hz", "controller tick rate (the seed's FREQ)", lo=1.0, hi=100.0)


@dataclass
class MotionConfig:
    """Motion primitives: the seed's drive-to-point regions, caps and acceleration limits."""

    max_vx_m_s: float = param(0.5, "m/s", "cap on |vx| (PICO: 0.5)", lo=0.01, hi=PICO_MAX_TRANSLATION_M_S)
    max_vy_m_s: float = param(0.5, "m/s", "cap on |vy| (PICO: 0.5)", lo=0.01, hi=PICO_MAX_TRANSLATION_M_S)
    max_va_rad_s: float = param(1.2, "rad/s", "cap on |va| (PICO: 1.2)", lo=0.01, hi=PICO_MAX_ROTATION_RAD_S)
    accel_m_s2: float = param(1.0, "m/s^2", "largest increase of |vx|, |vy| per second", lo=0.01)
    decel_m_s2: float = param(1.0, "m/s^2", "largest decrease of |vx|, |vy| per second (braking)", lo=0.01)
    accel_rad_s2: float = param(3.0, "rad/s^2", "largest change of va per second", lo=0.01)
    close_m: float = param(0.05, "m", "target reached when |x| and |y| are below this (CLOSE_VALUE)", lo=0.001)
    align_rad: float = param(0.05, "rad", "bearing below which the robot just drives (ALLIGN_VALUE)", lo=0.0)
    safe_align_rad: float = param(1.0, "rad", "bearing above which the robot rotates in place (SAFE_ALLIGN)",
                                  lo=0.0, hi=math.pi / 2)
    heading_gain_1_s: float = param(2.0, "1/s", "va = gain * bearing while turning towards a target", lo=0.0)
    min_rotate_rad_s: float = param(0.3, "rad/s", "smallest rotation speed while rotating in place", lo=0.0)
    slow_down_m: float = param(0.6, "m", "distance to the target below which speed ramps down", lo=0.01)
    min_speed_m_s: float = param(0.05, "m/s", "smallest driving speed before the target is reached", lo=0.0)
    centring_gain_1_s: float = param(2.0, "1/s", "vy = gain * offset from the corridor centre", lo=0.0)
    max_centring_m_s: float = param(0.25, "m/s", "cap on the lateral centring speed", lo=0.0)
    centring_max_width_m: float = param(3.6, "m", "centre sideways only between side walls closer together "
                                        "than this (a corridor, not the room)", lo=0.1)

    def validate(self) -> str | None:
        if self.align_rad >= self.safe_align_rad:
            return "align_rad must be below safe_align_rad"
        return None


@dataclass
class SafetyConfig:
    """The safety guard: a circular footprint swept along the commanded motion."""

    footprint_radius_m: float = param(0.2, "m", "radius of the circle that covers PICO (ROBOT_SIZE)", lo=0.05)
    side_margin_m: float = param(0.02, "m", "extra clearance across the swept path (a 0.5 m corridor leaves 0.05)",
                                 lo=0.0)
    stop_gap_m: float = param(0.04, "m", "free distance along the motion at which the guard stops", lo=0.0)
    horizon_s: float = param(1.0, "s", "how far ahead the swept footprint is predicted", lo=0.05)
    backoff_margin_m: float = param(0.015, "m", "a point closer than footprint + this makes the robot back off",
                                    lo=0.0)
    backoff_speed_m_s: float = param(0.1, "m/s", "speed of the back-off move, away from the nearest point", lo=0.01)
    fov_half_rad: float = param(2.0, "rad", "half the laser's field of view until a scan arrives; then each "
                                "scan's own beams decide (the smaller of |first|, |last| beam direction); "
                                "beyond it the robot is blind", lo=0.1,
                                hi=math.pi)
    blind_margin_rad: float = param(0.3, "rad", "motion closer than this to the blind zone counts as blind", lo=0.0)
    blind_speed_m_s: float = param(0.1, "m/s", "speed cap when moving into the unseen zone behind", lo=0.0)
    blind_distance_m: float = param(0.25, "m", "longest travel into the unseen zone before stopping", lo=0.0)
    known_sector_rad: float = param(0.3, "rad", "half-width of the sector around the direction of motion that "
                                    "must hold information (a reading or a no-return) in the last scan", lo=0.01)
    min_known_fraction: float = param(0.25, "-", "translation stops when fewer of the last scan's beams in that "
                                      "sector are known (NaN, spikes and self-hits are not)", lo=0.0, hi=1.0)


@dataclass
class WorldModelConfig:
    """Exit-hypothesis tracking (hysteresis) and clearance sectors."""

    associate_m: float = param(0.35, "m", "a gap joins a candidate when their midpoints are this close", lo=0.01)
    confirm_hits: int = param(4, "-", "consistent sightings that confirm a candidate", lo=1)
    drop_misses: int = param(8, "-", "missed sightings (while it should be visible) that drop a candidate", lo=1)
    smoothing: float = param(0.3, "-", "weight of a new sighting in the smoothed posts (0..1)", lo=0.0, hi=1.0)
    min_gap_width_m: float = param(0.42, "m", "narrowest opening that counts as an exit", lo=0.0)
    max_gap_width_m: float = param(1.8, "m", "widest opening that counts as an exit", lo=0.0)
    visible_range_m: float = param(6.0, "m", "a candidate nearer than this and in view should be seen", lo=0.1)
    visible_fov_rad: float = param(1.7, "rad", "a candidate within this bearing should be seen (and within the "
                                   "scan's own half field of view less visible_edge_margin_rad)", lo=0.1, hi=math.pi)
    unseen_radius_m: float = param(1.0, "m", "scan points within this of the robot are remembered while out "
                                   "of the laser's view, for the safety guard (0: off)", lo=0.0, hi=5.0)
    unseen_max_age_s: float = param(20.0, "s", "... for at most this long (odometry drift grows)", lo=0.0,
                                    hi=120.0)
    unseen_cell_m: float = param(0.02, "m", "one remembered point per square of this side", lo=0.005, hi=0.2)
    unseen_edge_rad: float = param(0.05, "rad", "a point this close inside the edge of a scan's view still "
                                   "counts as unseen (the far-end beams are dropped)", lo=0.0, hi=0.5)
    visible_edge_margin_rad: float = param(0.3, "rad", "a candidate this close to the edge of the scan's field of "
                                           "view (its first or last beam) is not expected to be seen", lo=0.0,
                                           hi=1.0)
    min_post_separation_rad: float = param(0.06, "rad", "both posts must be this far apart in bearing to be "
                                           "visible (a gap seen edge-on is not a miss)", lo=0.0)
    front_sector_rad: float = param(0.5, "rad", "half-width of the front clearance sector", lo=0.01)
    side_window_m: float = param(0.4, "m", "points with |x| below this count for the side clearances", lo=0.01)
    odom_history_s: float = param(1.0, "s", "odometry kept, timestamped, to place each scan at the pose of its "
                                  "own timestamp (must cover the laser's latency)", lo=0.05, hi=30.0)
    odom_extrapolation_s: float = param(0.1, "s", "a scan newer than the newest odometry: the last two odometry "
                                        "poses extrapolate for at most this long, then the pose holds",
                                        lo=0.0, hi=1.0)
    odom_max_speed_m_s: float = param(1.5, "m/s", "odometry that moved faster than this since the last message is "
                                      "implausible for the base (a jump): the increment is dropped", lo=0.1,
                                      hi=20.0)
    odom_max_turn_rate_rad_s: float = param(4.0, "rad/s", "... or turned faster than this", lo=0.1, hi=50.0)
    odom_gate_min_dt_s: float = param(0.02, "s", "the speeds above are taken over at least this long (messages "
                                      "closer in time are not told apart)", lo=0.001, hi=1.0)

    def validate(self) -> str | None:
        if self.min_gap_width_m >= self.max_gap_width_m:
            return "min_gap_width_m must be below max_gap_width_m"
        return None


@dataclass
class WatchdogConfig:
    """Sensor and standstill watchdogs."""

    scan_slow_s: float = param(0.15, "s", "scan age above which the robot slows down", lo=0.0)
    scan_stale_s: float = param(0.4, "s", "scan age above which the robot stops", lo=0.05)
    min_informative_beams: int = param(100, "-", "a scan with fewer informative beams is a sensor fault: "
                                       "readings and no-returns (nothing within range: free space) count, "
                                       "NaN and -inf do not", lo=1)
    standstill_window_s: float = param(6.0, "s", "window over which progress is checked (well under 30 s)",
                                       lo=0.5, hi=25.0)
    standstill_move_m: float = param(0.1, "m", "moving more than this within the window is progress", lo=0.0)
    standstill_turn_rad: float = param(0.5, "rad", "turning more than this within the window is progress", lo=0.0)
    standstill_coverage: float = param(0.95, "-", "judge standstill only once the pose history covers this "
                                       "share of the window", lo=0.1, hi=1.0)
    recovery_backoff_m: float = param(0.15, "m", "Recovery: distance to move away from the nearest wall", lo=0.0)
    recovery_spin_rad: float = param(1.5, "rad", "Recovery: angle to spin in place", lo=0.0)
    recovery_timeout_s: float = param(5.0, "s", "Recovery gives up after this long", lo=0.1)

    def validate(self) -> str | None:
        if self.scan_slow_s > self.scan_stale_s:
            return "scan_slow_s must not exceed scan_stale_s"
        return None


@dataclass
class EscapeConfig:
    """The escape-room planning machine."""

    scan_rotate_rad_s: float = param(1.2, "rad/s", "rotation speed while scanning the room", lo=0.05,
                                     hi=PICO_MAX_ROTATION_RAD_S)
    scan_turn_rad: float = param(4.0, "rad", "turn after which Scan gives up (the laser sees 4 rad)",
                                 lo=0.5)
    entry_offset_m: float = param(0.45, "m", "entry set-point: this far in front of the gap, room side", lo=0.0)
    entry_reached_m: float = param(0.2, "m", "closer than this to the entry point starts the corridor", lo=0.01)
    corridor_lookahead_m: float = param(1.2, "m", "Traverse_Corridor: set-point this far ahead on the centre "
                                        "line of the side walls seen now", lo=0.2)
    corridor_axis_tol_rad: float = param(0.9, "rad", "a side wall runs within this of the corridor's direction "
                                         "as last measured (a corridor that turns is followed bend by bend)",
                                         lo=0.0, hi=1.5)
    corridor_wall_min_m: float = param(0.3, "m", "shortest fitted segment that counts as a corridor side wall",
                                       lo=0.05)
    corridor_side_m: float = param(1.5, "m", "side walls whose line passes farther than this from the robot "
                                   "do not count (the widest corridor is 1.5 m)", lo=0.1)
    corridor_max_width_m: float = param(1.7, "m", "walls on both sides at most this far apart make a corridor "
                                        "(the widest legal one, 1.5 m, and a margin; a room is 2 m or more)",
                                        lo=0.5)
    out_side_m: float = param(1.5, "m", "out of the corridor: no scan point within this to either side ...",
                              lo=0.3)
    out_ahead_m: float = param(1.5, "m", "... nor within this ahead (from out_behind_m behind the robot) ...",
                               lo=0.0)
    out_behind_m: float = param(0.3, "m", "... counted from this far behind the robot's centre", lo=0.0)
    out_hold_s: float = param(0.5, "s", "... for this long, with at least half the last scan's beams known "
                              "(readings or no-returns): only then is the robot out, and stops", lo=0.0)
    dead_end_m: float = param(0.45, "m", "a fitted wall across the corridor closer than this ahead: dead end",
                              lo=0.0)
    dead_end_angle_rad: float = param(0.5, "rad", "a wall 'across' the corridor: its direction within this of "
                                      "square to the corridor axis", lo=0.0, hi=math.pi / 2)
    dead_end_hold_s: float = param(0.5, "s", "the wall across must be seen this long before the exit is "
                                   "rejected (rejection is final: no single scan decides it)", lo=0.0)
    vantage_step_m: float = param(1.5, "m", "Go_To_Vantage_Point: longest drive to a new vantage point", lo=0.1)
    vantage_wall_m: float = param(0.7, "m", "Go_To_Vantage_Point: stay this far from the wall ahead", lo=0.2)
    vantage_timeout_s: float = param(10.0, "s", "Go_To_Vantage_Point gives up on a vantage point after this",
                                     lo=0.5)
    scan_memory_points: int = param(50, "points", "points kept from each scan while scanning, to choose the "
                                    "next vantage point", lo=4)
    follow_after_scans: int = param(2, "-", "Follow_Wall after this many Scans found no exit (the start and "
                                    "each vantage point count one)", lo=1)
    follow_side: str = param("right", "-", "Follow_Wall keeps the followed wall on this side",
                             choices=("right", "left"))
    follow_distance_m: float = param(0.5, "m", "Follow_Wall: set distance to the followed wall", lo=0.25)
    follow_lookahead_m: float = param(1.0, "m", "Follow_Wall: set-point this far ahead along the wall", lo=0.1)
    follow_corner_m: float = param(1.2, "m", "Follow_Wall: a wall this close ahead on the path is an inward "
                                   "corner: follow it next", lo=0.1)
    follow_min_wall_m: float = param(0.3, "m", "Follow_Wall: shortest fitted segment that counts as a wall",
                                     lo=0.0)
    follow_passage_min_m: float = param(0.4, "m", "Follow_Wall: a wall this close to the followed one leaves "
                                        "no way between (it meets it); farther, the free space between is a "
                                        "passage whose middle is kept when narrower than twice the set "
                                        "distance (the narrowest legal exit is 0.5 m; its posts are seen a few cm off)", lo=0.0)
    follow_wall_tol_m: float = param(0.08, "m", "Follow_Wall: within this of the followed wall's line is on "
                                     "it (its continuation, its own corner wall)", lo=0.0)
    follow_passage_behind_m: float = param(0.3, "m", "Follow_Wall: walls are placed against the followed one "
                                           "from this far behind the robot to follow_corner_m + "
                                           "follow_lookahead_m ahead", lo=0.0)
    follow_max_turn_rad: float = param(2.0, "rad", "Follow_Wall: a wall whose direction turns more than this "
                                       "from the current one is not taken (no turning back)", lo=0.0, hi=math.pi)
    follow_keep_rad: float = param(0.35, "rad", "Follow_Wall: a wall within this of the current direction that "
                                   "still runs on ahead is kept, even with another wall nearer", lo=0.0,
                                   hi=math.pi / 2)
    follow_pivot_rad: float = param(0.8, "rad", "Follow_Wall, outward corner: the set-point leads the robot by "
                                    "this angle on the circle of set distance about the wall's end", lo=0.05,
                                    hi=math.pi / 2)
    follow_budget_s: float = param(60.0, "s", "Follow_Wall scans again after this long", lo=1.0)
    follow_budget_m: float = param(25.0, "m", "Follow_Wall scans again after driving this far", lo=0.5)

    def validate(self) -> str | None:
        if self.follow_corner_m <= self.follow_distance_m:
            return "follow_corner_m must exceed follow_distance_m"
        return None


@dataclass
class SeedConfig:
    """The 2018 seed wall follower's constants (config.h): three beam sectors and two circles."""

    robot_size_m: float = param(0.2, "m", "ROBOT_SIZE: circle that just encloses PICO", lo=0.01)
    min_distance_wall_m: float = param(0.25, "m", "MIN_DISTANCE_WALL: a sector is TRUE inside this circle",
                                       lo=0.01)
    rate_hz: float = param(20.0, "Hz", "FREQ: scan and planning rate", lo=1.0, hi=100.0)
    # FORWARD_SPEED and ROTATE_SPEED were set by experiment, the sectors are not given: the readings that
    # reproduce what the group reported (fsm/seed.py says why each).
    forward_speed_m_s: float = param(0.1, "m/s", "FORWARD_SPEED", lo=0.01, hi=PICO_MAX_TRANSLATION_M_S)
    rotate_speed_rad_s: float = param(0.6, "rad/s", "ROTATE_SPEED", lo=0.01, hi=PICO_MAX_ROTATION_RAD_S)
    right_sector_rad: list = param([-(math.pi / 2 + 0.1), -1.0], "rad", "right beam range [from, to)")
    front_sector_rad: list = param([-1.0, 1.0], "rad", "front beam range [from, to]")
    left_sector_rad: list = param([1.0, math.pi / 2 + 0.1], "rad", "left beam range (from, to]")

    def validate(self) -> str | None:
        if self.min_distance_wall_m <= self.robot_size_m:
            return "min_distance_wall_m must exceed robot_size_m"
        sectors = (self.right_sector_rad, self.front_sector_rad, self.left_sector_rad)
        if any(len(s) != 2 or not s[0] < s[1] for s in sectors):
            return "each sector must be [from, to] with from < to"
        return None


@dataclass
class EstimationConfig:
    """The pose filter (pico_bt.estimation): an EKF fusing odometry with poses from matched corner landmarks."""

    enabled: bool = param(True, "-", "fuse corner landmarks into the pose (false: the pose is raw odometry)")
    trans_noise_m2_per_m: float = param(0.002, "m^2/m", "process noise: variance of each translation "
                                        "component per metre driven", lo=0.0)
    rot_noise_rad2_per_rad: float = param(0.001, "rad^2/rad", "process noise: heading variance per radian "
                                          "turned", lo=0.0)
    rot_noise_rad2_per_m: float = param(0.0005, "rad^2/m", "process noise: heading variance per metre driven",
                                        lo=0.0)
    initial_sigma_m: float = param(0.001, "m", "standard deviation of the start position (the frame's origin)",
                                   lo=1e-6, hi=10.0)
    initial_sigma_rad: float = param(0.001, "rad", "standard deviation of the start heading", lo=1e-6,
                                   hi=math.pi)
    max_node_range_m: float = param(5.0, "m", "corner nodes farther than this are not used as landmarks", lo=0.1)
    associate_gate_m: float = param(0.3, "m", "a corner matches a landmark of its kind this close to where "
                                    "the estimate predicts it", lo=0.01)
    confirm_sightings: int = param(5, "-", "consistent sightings that confirm (and freeze) a landmark", lo=1)
    map_sigma_m: float = param(0.25, "m", "a corner starts or refines a landmark only while the estimate "
                               "places it this surely (standard deviation, both axes)", lo=0.001)
    forget_scans: int = param(20, "-", "a tentative landmark not seen for this many scans is forgotten", lo=1)
    max_landmarks: int = param(300, "-", "largest number of landmarks kept (a hospital has a few hundred "
                               "corners and door posts)", lo=3)
    drop_misfits: int = param(5, "-", "a landmark that is the outlier of this many pose fits is dropped", lo=1)
    min_matches: int = param(3, "-", "matched confirmed landmarks needed for a pose measurement", lo=3)
    min_spread_m: float = param(0.0, "m", "matched corners whose smaller principal spread is below this are "
                                "nearly collinear: no measurement (0: off; a rigid fit, unlike the seed's "
                                "affine one, is well posed for collinear corners)", lo=0.0)
    point_sigma_m: float = param(0.03, "m", "smallest standard deviation of a matched corner (corner and "
                                 "landmark noise): floor of the fit's residual", lo=1e-4)
    max_fit_rms_m: float = param(0.08, "m", "a rigid fit with a larger RMS residual drops its worst match, "
                                 "or is no measurement", lo=0.001)
    gate_chi2: float = param(11.34, "-", "Mahalanobis gate on the pose innovation, d^2 = y^T S^-1 y "
                             "(chi-square, 3 dof: 11.34 is 99 %)", lo=0.0)
    lines_enabled: bool = param(True, "-", "also correct the pose on long straight walls (wall-line landmarks)")
    line_min_length_m: float = param(0.8, "m", "a fitted wall at least this long is a line measurement or landmark",
                                     lo=0.1)
    line_max_range_m: float = param(5.0, "m", "walls whose midpoint is farther than this are not used", lo=0.1)
    line_angle_gate_rad: float = param(0.1, "rad", "a wall matches a line whose direction is this close "
                                       "(through the estimate)", lo=0.0, hi=1.0)
    line_offset_gate_m: float = param(0.2, "m", "... whose line its midpoint lies this close to ...", lo=0.0)
    line_extent_gap_m: float = param(0.6, "m", "... and whose extent it overlaps or continues across at most "
                                     "this (a door is a gap in a wall: the wall beyond is the same line)", lo=0.0)
    line_confirm_sightings: int = param(8, "-", "consistent sightings that confirm (and freeze) a line", lo=1)
    line_sigma_rad: float = param(0.01, "rad", "standard deviation of a wall's measured direction", lo=1e-5)
    line_sigma_m: float = param(0.02, "m", "standard deviation of a wall's measured distance", lo=1e-5)
    line_gate_chi2: float = param(9.21, "-", "Mahalanobis gate on a line innovation (chi-square, 2 dof: 9.21 is "
                                  "99 %)", lo=0.0)
    max_lines: int = param(300, "-", "largest number of wall lines kept", lo=1)


@dataclass
class ControllerConfig:
    """Every tunable of the controller, one section per part."""

    loop: LoopConfig = section(LoopConfig)
    perception: PerceptionConfig = section(PerceptionConfig)
    worldmodel: WorldModelConfig = section(WorldModelConfig)
    motion: MotionConfig = section(MotionConfig)
    safety: SafetyConfig = section(SafetyConfig)
    watchdog: WatchdogConfig = section(WatchdogConfig)
    escape: EscapeConfig = section(EscapeConfig)
    seed: SeedConfig = section(SeedConfig)
    estimation: EstimationConfig = section(EstimationConfig)
    mapping: MappingConfig = section(MappingConfig)
    navigation: NavigationConfig = section(NavigationConfig)
    hospital: HospitalConfig = section(HospitalConfig)
    search: SearchConfig = section(SearchConfig)


def load_controller_config(overrides: dict[str, Any] | None = None) -> ControllerConfig:
    """The default configuration with ``overrides`` (nested dicts, e.g. from TOML) applied.

    Raises :class:`pico_bt.errors.ConfigError` (one line) on unknown keys or bad values.
    """
    return apply_overrides(ControllerConfig(), overrides or {})
