"""The world model: what is kept of each scan, and the watchdog's view of the sensors and of progress."""
from __future__ import annotations

import math
from dataclasses import dataclass

from pico_bt.common.params import param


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
