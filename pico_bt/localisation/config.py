"""Localisation: the EKF, its corner landmarks and its wall-line landmarks."""
from __future__ import annotations

import math
from dataclasses import dataclass

from pico_bt.common.params import param


@dataclass
class EstimationConfig:
    """The pose filter (pico_bt.localisation.ekf): an EKF fusing odometry with poses from matched corner landmarks."""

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
