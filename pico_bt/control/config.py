"""Control: the drive law and the limiter (motion), the safety guard."""
from __future__ import annotations

import math
from dataclasses import dataclass

from pico_bt.common.params import param
from pico_bt.robot.config import PICO_MAX_ROTATION_RAD_S, PICO_MAX_TRANSLATION_M_S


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
