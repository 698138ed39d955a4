"""Pose estimation: the rigid fit, the motion model, the corner-landmark EKF and its world-model hook."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from pico_bt.common.frames import wrap_angle as wrap
from pico_bt.config import load_controller_config
from pico_bt.localisation.config import EstimationConfig
from pico_bt.localisation.ekf import (
    CornerLocaliser,
    Ekf,
    jacob_f,
    motion_model,
    odometry_increment,
    rigid_transform_2d,
)
from pico_bt.perception.types import (
    Features,
    Gaps,
    NodeKind,
    Nodes,
    ScanPoints,
    Segments,
)
from pico_bt.worldmodel import WorldModel

CFG = EstimationConfig()
INWARD, OUTWARD, OPEN = int(NodeKind.INWARD), int(NodeKind.OUTWARD), int(NodeKind.OPEN)

#: a 4.5 m square room around the start (the start pose is the odometry frame's origin); facing
#: (1, 1) from the origin the laser sees three of its corners
SQUARE_ROOM = np.array([[-2.5, -1.5], [2.0, -1.5], [2.0, 3.0], [-2.5, 3.0]])


def rot(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s], [s, c]])


def sightings(corners: np.ndarray, pose: np.ndarray, rng: np.random.Generator | None = None,
              noise_m: float = 0.0, fov_rad: float = 2.0, range_m: float = 5.0) -> np.ndarray:
    """The corners (world = odometry frame) the laser sees from the true ``pose``, in the robot frame."""
    xy = (corners - pose[:2]) @ rot(pose[2])
    keep = (np.abs(np.arctan2(xy[:, 1], xy[:, 0])) <= fov_rad) & (np.hypot(xy[:, 0], xy[:, 1]) <= range_m)
    xy = xy[keep]
    if rng is not None:
        xy = xy + rng.normal(0.0, noise_m, xy.shape)
    return xy


# --------------------------------------------------------------------------- rigid fit
def test_rigid_fit_recovers_a_known_rotation_and_translation_from_noisy_corners():
    rng = np.random.default_rng(1)
    src = rng.uniform(-3, 3, (8, 2))
    angle, t = 0.7, np.array([1.5, -2.0])
    dst = src @ rot(angle).T + t + rng.normal(0, 0.01, src.shape)
    r, t_fit, rms = rigid_transform_2d(src, dst)
    assert abs(np.arctan2(r[1, 0], r[0, 0]) - angle) < 0.01
    assert np.linalg.norm(t_fit - t) < 0.02
    assert 0.003 < rms < 0.02
    assert np.allclose(r.T @ r, np.eye(2)) and np.linalg.det(r) == pytest.approx(1.0)   # rigid: no shear


def test_rigid_fit_is_exact_for_three_collinear_corners_where_an_affine_inverse_fails():
    src = np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0]])           # corners along one wall
    dst = src @ rot(-0.4).T + np.array([0.3, 0.2])
    assert abs(np.linalg.det(np.column_stack([src, np.ones(3)]))) < 1e-12   # the seed's 3x3 is singular
    r, t, rms = rigid_transform_2d(src, dst)
    assert np.arctan2(r[1, 0], r[0, 0]) == pytest.approx(-0.4) and t == pytest.approx([0.3, 0.2])
    assert rms < 1e-12


def test_rigid_fit_refuses_fewer_than_three_points():
    with pytest.raises(ValueError, match="at least 3"):
        rigid_transform_2d(np.zeros((2, 2)), np.zeros((2, 2)))


# --------------------------------------------------------------------------- motion model
def test_jacob_f_matches_a_numerical_jacobian():
    rng = np.random.default_rng(2)
    for _ in range(5):
        x = np.array([*rng.uniform(-3, 3, 2), rng.uniform(-3, 3)])
        u = np.array([*rng.uniform(-0.2, 0.2, 2), rng.uniform(-0.1, 0.1)])
        eps = 1e-6
        num = np.column_stack([(motion_model(x + eps * e, u) - motion_model(x - eps * e, u)) / (2 * eps)
                               for e in np.eye(3)])
        num[2] = wrap(num[2] * 2 * eps) / (2 * eps)
        assert np.allclose(jacob_f(x, u), num, atol=1e-6)


def test_odometry_increment_inverts_the_motion_model():
    prev, new = np.array([1.0, -2.0, 3.0]), np.array([1.3, -1.8, -3.0])    # heading wraps past pi
    assert motion_model(prev, odometry_increment(prev, new)) == pytest.approx(new)


# --------------------------------------------------------------------------- the filter
def drive_circle(loc: CornerLocaliser | None, scale: float, heading_bias_rad_per_m: float, laps: float = 2.0,
                 rate_hz: float = 30.0, scan_every: int = 3, seed: int = 3):
    """Drive a 1 m circle (0.3 m/s, 0.3 rad/s) in the square room with biased odometry.

    The robot starts at the origin facing (1, 1), the odometry frame's
    heading; the truth and odometry both start at (0, 0, pi/4).

    Odometry increments are the true ones with translation scaled by ``scale``
    and the heading increment biased by ``heading_bias_rad_per_m`` per metre.
    Returns (true pose, dead-reckoned odometry pose, estimate) at the end.
    """
    rng = np.random.default_rng(seed)
    dth = 0.3 / rate_hz
    u_true = np.array([np.sin(dth), 1 - np.cos(dth), dth])             # radius 1 m
    d = float(np.hypot(*u_true[:2]))
    u_odo = np.array([scale * u_true[0], scale * u_true[1], dth + heading_bias_rad_per_m * d])
    truth, odo = np.array([0.0, 0.0, np.pi / 4]), np.array([0.0, 0.0, np.pi / 4])
    if loc is not None:
        loc.reset(truth)
    for k in range(int(laps * 2 * np.pi / dth)):
        truth, odo = motion_model(truth, u_true), motion_model(odo, u_odo)
        if loc is not None:
            loc.predict(u_odo)
            if k % scan_every == 0:
                xy = sightings(SQUARE_ROOM, truth, rng, 0.01)
                loc.observe(xy, np.full(len(xy), INWARD))
    return truth, odo, (loc.pose if loc is not None else odo)


@pytest.mark.slow
def test_ekf_with_corner_sightings_ends_far_closer_to_the_truth_than_biased_odometry():
    """2 % scale error and 0.05 rad/m heading bias over two laps (12.6 m): odometry is lost, the EKF is not."""
    loc = CornerLocaliser(CFG)
    truth, odo, est = drive_circle(loc, scale=1.02, heading_bias_rad_per_m=0.05)
    odo_err = np.linalg.norm(odo[:2] - truth[:2])
    est_err = np.linalg.norm(est[:2] - truth[:2])
    assert odo_err > 0.5                                   # dead reckoning is off by over half a metre
    assert est_err < 0.05                                  # the estimate within 5 cm
    assert abs(wrap(est[2] - truth[2])) < 0.02
    assert loc.fused > 50 and int(loc.landmarks.confirmed.sum()) == 4


def test_a_corner_seen_only_a_few_times_is_no_landmark_yet():
    loc = CornerLocaliser(replace(CFG, confirm_sightings=5))
    xy = sightings(SQUARE_ROOM, np.zeros(3))
    for _ in range(4):
        loc.observe(xy, np.full(len(xy), INWARD))
    assert len(loc.landmarks) == len(xy) and not loc.landmarks.confirmed.any()
    loc.observe(xy, np.full(len(xy), INWARD))
    assert loc.landmarks.confirmed.all()


def test_a_corner_seen_once_is_forgotten_and_open_ends_never_become_landmarks():
    loc = CornerLocaliser(replace(CFG, forget_scans=3))
    loc.observe(np.array([[1.0, 1.0], [2.0, -1.0]]), np.array([INWARD, OPEN]))
    assert len(loc.landmarks) == 1
    for _ in range(4):
        loc.observe(np.zeros((0, 2)), np.zeros(0, int))
    assert len(loc.landmarks) == 0


def confirmed_localiser(corners: np.ndarray, cfg: EstimationConfig) -> CornerLocaliser:
    """A localiser at the origin that has confirmed ``corners`` (seen from the origin)."""
    loc = CornerLocaliser(cfg)
    for _ in range(cfg.confirm_sightings):
        loc.observe(corners, np.full(len(corners), INWARD))
    assert loc.landmarks.confirmed.sum() == len(corners)
    return loc


def test_a_pose_measurement_one_metre_off_is_gated_out():
    ekf = Ekf(CFG)
    ekf.predict(np.array([0.2, 0.0, 0.0]))
    before = ekf.x
    assert not ekf.update(np.array([1.2, 0.0, 0.0]), np.diag([1e-3, 1e-3, 1e-4]))
    assert ekf.x == pytest.approx(before) and ekf.last_d2 > CFG.gate_chi2
    assert ekf.update(np.array([0.21, 0.0, 0.0]), np.diag([1e-3, 1e-3, 1e-4]))    # a near one is fused


def test_a_wrongly_associated_corner_moved_one_metre_is_dropped_from_the_fit():
    """Five corners known; in the next scan one of them appears 1 m off (a wide gate lets it associate)."""
    cfg = replace(CFG, associate_gate_m=1.5)
    corners = np.array([[3.0, -2.0], [3.0, 2.0], [-1.0, 3.0], [0.5, -3.5], [4.5, 0.0]])
    loc = confirmed_localiser(corners, cfg)
    seen = corners.copy()
    seen[1] += [0.0, 1.0]
    obs = loc.observe(seen, np.full(len(seen), INWARD))
    assert obs.matched == 5 and obs.fitted == 4 and obs.fused
    assert np.linalg.norm(loc.pose[:2]) < 0.01 and abs(loc.pose[2]) < 0.005
    assert loc.landmarks.misfits.sum() == 1


def test_with_only_three_corners_a_wrong_one_spoils_the_fit_and_nothing_is_fused():
    cfg = replace(CFG, associate_gate_m=1.5)
    corners = np.array([[3.0, -2.0], [3.0, 2.0], [-1.0, 3.0]])
    loc = confirmed_localiser(corners, cfg)
    seen = corners.copy()
    seen[2] += [1.0, 0.0]
    obs = loc.observe(seen, np.full(3, INWARD))
    assert not obs.fused and "rigid fit" in obs.why
    assert loc.pose == pytest.approx(np.zeros(3))


def test_without_landmarks_the_estimate_is_pure_odometry():
    loc = CornerLocaliser(CFG)
    truth, odo, est = drive_circle(None, 1.02, 0.05, laps=0.5)
    odo_only = np.zeros(3)
    rng = np.random.default_rng(0)
    for _ in range(50):
        u = np.array([*rng.uniform(-0.02, 0.02, 2), rng.uniform(-0.05, 0.05)])
        odo_only = motion_model(odo_only, u)
        loc.predict(u)
        loc.observe(np.array([[1.0, 0.5]]), np.array([OPEN]))          # open ends only: no landmark
    assert loc.pose == pytest.approx(odo_only) and len(loc.landmarks) == 0
    assert np.all(np.diag(loc.ekf.P) > np.diag(Ekf(CFG).P))            # but it knows it is less sure


# --------------------------------------------------------------------------- the world-model hook
def corner_features(xy: np.ndarray) -> Features:
    nodes = Nodes(xy=np.asarray(xy, float), kind=np.full(len(xy), INWARD), segment=np.zeros(len(xy), int))
    empty = ScanPoints(ranges=np.zeros(0), angles=np.zeros(0), xy=np.zeros((0, 2)), valid=np.zeros(0, bool))
    return Features(points=empty, segments=Segments.empty(), nodes=nodes, gaps=Gaps.empty())


def test_world_model_pose_is_the_estimate_and_raw_odometry_stays_available():
    """Odometry overstates a 1 m drive by 10 cm; the room's corners pull the pose back, odom_pose keeps it."""
    wm = WorldModel(localiser=CornerLocaliser(CFG))
    heading = np.array([np.cos(np.pi / 4), np.sin(np.pi / 4)])      # facing three of the room's corners
    for k in range(41):
        wm.begin_tick(0.05 * k)
        truth = np.array([*(0.025 * k * heading), np.pi / 4])
        wm.update_odometry(*(1.1 * truth[:2]), np.pi / 4)
        wm.update_scan(corner_features(sightings(SQUARE_ROOM, truth)), 1000)
    assert wm.odom_pose[:2] == pytest.approx(1.1 * truth[:2])
    assert np.linalg.norm(wm.pose[:2] - truth[:2]) < 0.02 and wm.scan_pose == pytest.approx(wm.pose)


def test_estimation_is_on_by_default_and_off_by_config():
    from trees import build_controller
    assert build_controller("escape-room", "default", load_controller_config()).world_model.localiser is not None
    off = load_controller_config({"estimation": {"enabled": False}})
    assert build_controller("escape-room", "default", off).world_model.localiser is None
