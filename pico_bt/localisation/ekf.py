"""Pose estimation: an EKF fusing odometry increments with poses from matched corner landmarks.

The 2018 design's "two hypotheses" (odometry, and the pose from three matched
corner nodes) made one filter. The state is the robot pose ``x = (x, y, a)``
in the odometry frame (origin and heading of the start pose, where odometry
starts), so the estimate and raw odometry are comparable and everything the
world model keeps in the odometry frame stays valid.

* predict: each odometry increment ``u = (dx, dy, da)``, measured in the
  previous robot frame, moves the pose by :func:`motion_model`; the
  covariance by ``P <- F P F^T + Q`` with ``F = jacob_f(x, u)`` and ``Q`` from
  :func:`process_noise` (variance growing with the distance and the turn);
* update: the corners of a scan are matched to the landmark map
  (:mod:`pico_bt.localisation.corners`); with at least ``min_matches`` matches the
  least-squares rigid transform (:func:`rigid_transform_2d`) from the robot
  frame into the map frame *is* a pose measurement ``z = (t_x, t_y, angle R)``,
  ``H = I``, with covariance :func:`fit_covariance`. It is gated by its
  Mahalanobis distance before it is fused.

The seed computed the transform as a 3x3 affine inverse from exactly three
nodes; an affine map admits shear and scale and amplifies noise. The rigid fit
takes any number >= 3 and has exactly the three degrees of freedom of a pose.

The filter itself is filterpy's :class:`~filterpy.kalman.ExtendedKalmanFilter`
with ``predict_x`` replaced by the motion model (as filterpy's docs suggest
for a nonlinear prediction), ``F`` and ``Q`` set before each predict, and the
angle residual wrapped.

filterpy is imported when the first filter is built, not with this module:
importing any part of filterpy imports all of it, ``scipy.stats`` included
(about a second of start-up, most of a short run's), and only a localiser
needs it.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from pico_bt.common.frames import columns, norms, rotation, wrap_angle
from pico_bt.localisation.config import EstimationConfig
from pico_bt.localisation.corners import LandmarkMap, associate, landmark_nodes, update_map
from pico_bt.localisation.lines import (
    LineMap,
    MapSegments,
    associate_lines,
    line_measurements,
    segment_lines,
    update_lines,
)


# --------------------------------------------------------------------------- motion
def motion_model(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Pose composition ``x (+) u``: the increment ``u = (dx, dy, da)`` is in the previous robot frame::

        x' = x + cos(a) dx - sin(a) dy
        y' = y + sin(a) dx + cos(a) dy
        a' = wrap_angle(a + da)
    """
    x = np.asarray(x, float).reshape(3)
    u = np.asarray(u, float).reshape(3)
    c, s = np.cos(x[2]), np.sin(x[2])
    return np.array([x[0] + c * u[0] - s * u[1], x[1] + s * u[0] + c * u[1], float(wrap_angle(x[2] + u[2]))])


def jacob_f(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """``F = d motion_model / d x`` at ``(x, u)``::

            [ 1  0  -sin(a) dx - cos(a) dy ]
        F = [ 0  1   cos(a) dx - sin(a) dy ]
            [ 0  0   1                     ]
    """
    a = float(np.asarray(x, float).reshape(3)[2])
    dx, dy = np.asarray(u, float).reshape(3)[:2]
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, -s * dx - c * dy],
                     [0.0, 1.0, c * dx - s * dy],
                     [0.0, 0.0, 1.0]])


def jacob_u(x: np.ndarray) -> np.ndarray:
    """``G = d motion_model / d u`` at ``x``: the increment rotated into the odometry frame::

            [ cos a  -sin a  0 ]
        G = [ sin a   cos a  0 ]
            [ 0       0      1 ]
    """
    a = float(np.asarray(x, float).reshape(3)[2])
    g = np.eye(3)
    g[:2, :2] = rotation(a)
    return g


def process_noise(x: np.ndarray, u: np.ndarray, cfg: EstimationConfig) -> np.ndarray:
    """``Q = G M G^T``: the increment's noise ``M`` (robot frame) carried into the odometry frame.

    With ``d = |(dx, dy)|`` and the variances growing linearly with the
    motion (so that the sum over many small increments does not depend on the
    odometry rate)::

        M = diag(k_t d, k_t d, k_ra |da| + k_rt d)

    ``k_t`` = ``trans_noise_m2_per_m``, ``k_ra`` = ``rot_noise_rad2_per_rad``,
    ``k_rt`` = ``rot_noise_rad2_per_m``. Standing still adds no noise.
    """
    u = np.asarray(u, float).reshape(3)
    d = float(np.hypot(u[0], u[1]))
    m = np.diag([cfg.trans_noise_m2_per_m * d, cfg.trans_noise_m2_per_m * d,
                 cfg.rot_noise_rad2_per_rad * abs(float(u[2])) + cfg.rot_noise_rad2_per_m * d])
    g = jacob_u(x)
    return g @ m @ g.T


def odometry_increment(prev: np.ndarray, new: np.ndarray) -> np.ndarray:
    """The increment ``u`` with ``motion_model(prev, u) = new`` (the inverse of the composition)::

        (dx, dy) = R(a_prev)^T (p_new - p_prev),   da = wrap_angle(a_new - a_prev)
    """
    prev = np.asarray(prev, float).reshape(3)
    new = np.asarray(new, float).reshape(3)
    d = rotation(prev[2]).T @ (new[:2] - prev[:2])
    return np.array([d[0], d[1], float(wrap_angle(new[2] - prev[2]))])


# --------------------------------------------------------------------------- pose from matched points
def rigid_transform_2d(src: np.ndarray, dst: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """The least-squares rotation and translation ``dst ~ R src + t`` of matched rows (N >= 3, 2).

    Kabsch/Umeyama without scale, in 2D. With the centroids ``s0``, ``d0``,
    the centred points ``p_i = src_i - s0``, ``q_i = dst_i - d0`` and their
    cross-covariance ``H = sum p_i q_i^T``, the rotation that maximises
    ``sum q_i . R p_i`` has the angle::

        theta = atan2(H_xy - H_yx, H_xx + H_yy) = atan2(sum p_i x q_i, sum p_i . q_i)

    (the 2D closed form of ``R = V diag(1, det V U^T) U^T`` from the SVD of
    ``H``: always a proper rotation, never a reflection); then
    ``t = d0 - R s0``. ``rms = sqrt(mean |R src_i + t - dst_i|^2)`` [m].
    Raises ValueError for fewer than three pairs or mismatched shapes.
    """
    src = np.asarray(src, float)
    dst = np.asarray(dst, float)
    if src.ndim != 2 or src.shape[1] != 2 or src.shape != dst.shape:
        raise ValueError(f"rigid_transform_2d: need two (N, 2) arrays of equal shape, got {src.shape}, {dst.shape}")
    if len(src) < 3:
        raise ValueError(f"rigid_transform_2d: need at least 3 matched points, got {len(src)}")
    s0, d0 = src.mean(axis=0), dst.mean(axis=0)
    p, q = src - s0, dst - d0
    h = p.T @ q
    theta = np.arctan2(h[0, 1] - h[1, 0], h[0, 0] + h[1, 1])
    r = rotation(theta)
    t = d0 - r @ s0
    res = src @ r.T + t - dst
    return r, t, float(np.sqrt(np.mean(np.sum(res * res, axis=1))))


def principal_spread(points: np.ndarray) -> float:
    """The smaller principal standard deviation [m] of points (N, 2): 0 for collinear points.

    ``sqrt(lambda_min(C))`` with ``C = (1/N) sum (p_i - p0)(p_i - p0)^T``.
    """
    p = np.asarray(points, float)
    c = np.cov(p.T, bias=True) if len(p) > 1 else np.zeros((2, 2))
    return float(np.sqrt(max(np.linalg.eigvalsh(c)[0], 0.0)))


def fit_covariance(src: np.ndarray, r: np.ndarray, rms: float, cfg: EstimationConfig) -> np.ndarray:
    """Covariance (3, 3) of the pose ``z = (t, theta)`` from :func:`rigid_transform_2d`.

    Model ``dst_i = R src_i + t + e_i``, ``e_i ~ N(0, s^2 I)``. The per-point
    variance is the fit's residual variance, unbiased for 3 fitted parameters
    over ``2N`` coordinates and floored by ``point_sigma_m`` (landmark and
    corner noise)::

        s^2 = max(rms^2 2N / (2N - 3), sigma_p^2)
        var(theta) = s^2 / sum |src_i - s0|^2

    ``t = d0 - R(theta) s0``, so with ``q = d(R s0)/d theta = (-(R s0)_y, (R s0)_x)``
    and the mean independent of the rotation::

        cov(t) = s^2 / N I + var(theta) q q^T,   cov(t, theta) = -var(theta) q
    """
    src = np.asarray(src, float)
    n = len(src)
    s2 = max(rms * rms * 2 * n / (2 * n - 3), cfg.point_sigma_m ** 2)
    s0 = src.mean(axis=0)
    var_a = s2 / max(float(np.sum((src - s0) ** 2)), 1e-12)
    rs0 = r @ s0
    q = np.array([-rs0[1], rs0[0]])
    cov = np.zeros((3, 3))
    cov[:2, :2] = s2 / n * np.eye(2) + var_a * np.outer(q, q)
    cov[:2, 2] = cov[2, :2] = -var_a * q
    cov[2, 2] = var_a
    return cov


def pose_residual(z: np.ndarray, hx: np.ndarray) -> np.ndarray:
    """``z - h(x)`` for poses (3, 1), the angle wrapped into [-pi, pi)."""
    y = np.asarray(z, float) - np.asarray(hx, float)
    y[2] = wrap_angle(y[2])
    return y


def line_residual(z: np.ndarray, hx: np.ndarray) -> np.ndarray:
    """``z - h(x)`` for stacked lines ``(phi_1, e_1, phi_2, e_2, ...)`` (2K, 1), the angles wrapped into [-pi, pi)."""
    y = np.asarray(z, float) - np.asarray(hx, float)
    y[0::2] = wrap_angle(y[0::2])
    return y


# --------------------------------------------------------------------------- the filter
@functools.cache
def _pose_filter_class() -> type:
    """filterpy's :class:`~filterpy.kalman.ExtendedKalmanFilter` with the state prediction replaced by
    :func:`motion_model`; filterpy is imported on the first call (see the module's docstring)."""
    from filterpy.kalman import ExtendedKalmanFilter

    class PoseFilter(ExtendedKalmanFilter):
        """filterpy's EKF with the state prediction replaced by :func:`motion_model`."""

        def predict_x(self, u=0) -> None:
            self.x = motion_model(self.x[:, 0], u).reshape(3, 1)

    return PoseFilter


def _identity_h(x: np.ndarray) -> np.ndarray:
    return np.eye(3)


def _pose_h(x: np.ndarray) -> np.ndarray:
    return x


class Ekf:
    """The pose filter: odometry increments predict, pose measurements (``H = I``) update, gated.

    State (3,) and covariance (3, 3) in the odometry frame [m, m, rad].
    """

    def __init__(self, cfg: EstimationConfig, x0: np.ndarray | None = None) -> None:
        self.cfg = cfg
        self.f = _pose_filter_class()(dim_x=3, dim_z=3)
        self.reset(np.zeros(3) if x0 is None else x0)
        self.last_d2: float | None = None
        self.last_line_d2: float | None = None

    def reset(self, x0: np.ndarray) -> None:
        """Start at ``x0`` with the initial uncertainty (``initial_sigma_m``, ``initial_sigma_rad``)."""
        self.f.x = np.asarray(x0, float).reshape(3, 1).copy()
        self.f.P = np.diag([self.cfg.initial_sigma_m ** 2, self.cfg.initial_sigma_m ** 2,
                            self.cfg.initial_sigma_rad ** 2])

    @property
    def x(self) -> np.ndarray:
        """The pose estimate (x, y, a) [m, m, rad]."""
        return self.f.x[:, 0].copy()

    @property
    def P(self) -> np.ndarray:
        """Its covariance (3, 3)."""
        return self.f.P.copy()

    def predict(self, u: np.ndarray) -> None:
        """``x <- motion_model(x, u)``, ``P <- F P F^T + Q`` (``F``, ``Q`` at the prior ``x``)."""
        u = np.asarray(u, float).reshape(3)
        x = self.f.x[:, 0]
        self.f.F = jacob_f(x, u)
        self.f.Q = process_noise(x, u, self.cfg)
        self.f.predict(u=u)

    def mahalanobis2(self, z: np.ndarray, r: np.ndarray) -> float:
        """``d^2 = y^T S^-1 y`` with ``y = z - x`` (angle wrapped) and ``S = P + R``."""
        y = pose_residual(np.asarray(z, float).reshape(3, 1), self.f.x)
        s = self.f.P + r
        return float(y[:, 0] @ np.linalg.solve(s, y[:, 0]))

    def update_lines(self, z: np.ndarray, h: np.ndarray, jac: np.ndarray, r: np.ndarray) -> np.ndarray:
        """Fuse wall-line measurements ``z`` (K, 2) = ``(phi, e)`` predicted as ``h`` (K, 2) at the current
        estimate with Jacobians ``jac`` (K, 2, 3) (:func:`pico_bt.localisation.lines.line_measurements`) and covariance
        ``r`` (2, 2) each, as one stacked measurement; a line whose own Mahalanobis
        ``d^2 = y^T (H P H^T + R)^-1 y`` exceeds ``line_gate_chi2`` is left out (``y = z - h``, angle wrapped).
        Returns the mask of the lines fused; ``last_line_d2`` keeps their ``d^2``."""
        z, h = np.asarray(z, float).reshape(-1, 2), np.asarray(h, float).reshape(-1, 2)
        y = z - h
        y[:, 0] = wrap_angle(y[:, 0])
        s = np.einsum("kij,jl,kml->kim", jac, self.f.P, jac) + r                # (K, 2, 2)
        d2 = np.einsum("ki,kij,kj->k", y, np.linalg.inv(s), y)
        self.last_line_d2 = d2
        ok = d2 <= self.cfg.line_gate_chi2
        k = int(ok.sum())
        if k == 0:
            return ok
        big_h = jac[ok].reshape(2 * k, 3)
        hz = h[ok].reshape(2 * k, 1)
        big_r = np.zeros((2 * k, 2 * k))                                           # block-diagonal: k copies of r
        i = np.arange(k)
        big_r.reshape(k, 2, k, 2)[i, :, i, :] = r
        self.f.update(z[ok].reshape(2 * k, 1), HJacobian=lambda _x: big_h, Hx=lambda _x: hz, R=big_r,
                      residual=line_residual)
        self.f.x[2, 0] = wrap_angle(self.f.x[2, 0])
        return ok

    def update(self, z: np.ndarray, r: np.ndarray) -> bool:
        """Fuse the pose measurement ``z`` (3,) with covariance ``r`` unless ``d^2 > gate_chi2``.

        Returns whether it was fused; ``last_d2`` keeps its Mahalanobis ``d^2``.
        """
        z = np.asarray(z, float).reshape(3, 1)
        self.last_d2 = self.mahalanobis2(z, r)
        if self.last_d2 > self.cfg.gate_chi2:
            return False
        self.f.update(z, HJacobian=_identity_h, Hx=_pose_h, R=r, residual=pose_residual)
        self.f.x[2, 0] = wrap_angle(self.f.x[2, 0])
        return True


# --------------------------------------------------------------------------- landmarks + filter
@dataclass
class Observation:
    """What one scan did to the estimate (for logs and tests).

    ``corners``: corner nodes used; ``matched``: of them associated with a
    landmark; ``fitted``: matched to confirmed landmarks and kept by the fit;
    ``rms``: the fit's residual [m]; ``d2``: Mahalanobis distance squared of the
    pose innovation; ``fused``: the measurement updated the filter; ``why``:
    why not, if it did not.
    """

    corners: int = 0
    matched: int = 0
    fitted: int = 0
    rms: float = float("nan")
    d2: float = float("nan")
    fused: bool = False
    why: str = ""
    lines: int = 0              # wall-line measurements fused


def robust_fit(src: np.ndarray, dst: np.ndarray,
               cfg: EstimationConfig) -> tuple[np.ndarray, np.ndarray, float, np.ndarray] | None:
    """:func:`rigid_transform_2d` that drops the worst pair while the fit is too poor.

    While ``rms > max_fit_rms_m`` and more than ``min_matches`` pairs remain,
    the pair with the largest residual is dropped and the fit repeated.
    Returns ``(R, t, rms, kept mask)``, or None when no fit within
    ``max_fit_rms_m`` remains.
    """
    keep = np.ones(len(src), bool)
    while True:
        r, t, rms = rigid_transform_2d(src[keep], dst[keep])
        if rms <= cfg.max_fit_rms_m:
            return r, t, rms, keep
        if keep.sum() <= cfg.min_matches:
            return None
        res = norms(src @ r.T + t - dst)
        res[~keep] = -np.inf
        keep[int(res.argmax())] = False


class CornerLocaliser:
    """The pose filter together with its landmark maps, corners and wall lines: the skill the world model calls.

    ``predict(u)`` for every odometry increment, ``observe(xy, kind, p0, p1)``
    for every good scan's nodes and wall segments (robot frame); ``pose`` is
    the estimate, ``landmarks`` the corner map and ``lines`` the wall-line map
    (:mod:`pico_bt.localisation.lines`), all in the odometry frame.
    """

    def __init__(self, cfg: EstimationConfig, x0: np.ndarray | None = None) -> None:
        self.cfg = cfg
        self.ekf = Ekf(cfg, x0)
        self.landmarks = LandmarkMap()
        self.lines = LineMap()
        self.scans = 0
        self.fused = 0
        self.lines_fused = 0
        self.last = Observation()

    def reset(self, x0: np.ndarray) -> None:
        """Restart the estimate at ``x0`` (the map is kept)."""
        self.ekf.reset(x0)

    @property
    def pose(self) -> np.ndarray:
        return self.ekf.x

    def predict(self, u: np.ndarray) -> None:
        self.ekf.predict(u)

    def carry(self, x: np.ndarray) -> None:
        """Set the estimate to ``x``, its covariance unchanged: the estimate carried along odometry the
        filter has predicted already (back to a scan's timestamp and forward again), which adds no
        uncertainty of its own. Over a scan's latency (tenths of a second) the covariance's rotation
        is neglected."""
        self.ekf.f.x = np.asarray(x, float).reshape(3, 1).copy()

    def observe(self, node_xy: np.ndarray, node_kind: np.ndarray, seg_p0: np.ndarray | None = None,
                seg_p1: np.ndarray | None = None) -> Observation:
        """One scan's nodes (robot frame, at the current pose): maybe a pose update, then the map update.

        1. keep the INWARD/OUTWARD corners within ``max_node_range_m``;
        2. predict them into the map with the estimate, ``m_i = R(a) n_i + t``,
           and associate (:func:`pico_bt.localisation.corners.associate`);
        3. with >= ``min_matches`` pairs on confirmed landmarks whose robot-frame
           points are not nearly collinear (``principal_spread >=
           min_spread_m``): :func:`robust_fit`, then the gated EKF update; pairs
           the fit dropped count as misfits of their landmarks, and do not
           count as sightings;
        4. the corners predicted again with the (new) estimate update the map,
           those the estimate is sure enough of (mappable) start and average
           landmarks: a corner at robot-frame range ``r`` has the predicted
           position variance ``var(x) + var(y) + r^2 var(a)`` (from ``P``, the
           two axes summed), which must be below ``map_sigma_m^2``. So a
           landmark is not frozen with the drift of a long stretch unaided.
        """
        cfg = self.cfg
        self.scans += 1
        xy, kind = landmark_nodes(node_xy, node_kind, cfg.max_node_range_m)
        obs = Observation(corners=len(xy))
        lm = self.landmarks
        x = self.ekf.x
        pairs = associate(xy @ rotation(x[2]).T + x[:2], kind, lm, cfg.associate_gate_m)
        obs.matched = len(pairs)
        fit_pairs = pairs[lm.confirmed[pairs[:, 1]]] if len(pairs) else pairs
        if len(fit_pairs) < cfg.min_matches:
            obs.why = f"{len(fit_pairs)} matches on confirmed landmarks (< {cfg.min_matches})"
        elif cfg.min_spread_m > 0 and principal_spread(xy[fit_pairs[:, 0]]) < cfg.min_spread_m:
            obs.why = "matched corners nearly collinear"
        else:
            src, dst = xy[fit_pairs[:, 0]], lm.xy[fit_pairs[:, 1]]
            fit = robust_fit(src, dst, cfg)
            if fit is None:
                obs.why = f"no rigid fit within {cfg.max_fit_rms_m} m"
            else:
                r, t, rms, keep = fit
                lm.misfits[fit_pairs[~keep, 1]] += 1
                if not keep.all():
                    pairs = pairs[~np.isin(pairs[:, 0], fit_pairs[~keep, 0])]
                obs.fitted, obs.rms = int(keep.sum()), rms
                z = np.array([t[0], t[1], np.arctan2(r[1, 0], r[0, 0])])
                obs.fused = self.ekf.update(z, fit_covariance(src[keep], r, rms, cfg))
                obs.d2 = float(self.ekf.last_d2)
                if obs.fused:
                    self.fused += 1
                else:
                    obs.why = f"Mahalanobis d^2 {obs.d2:.1f} > {cfg.gate_chi2}"
        x, p = self.ekf.x, self.ekf.P
        var = p[0, 0] + p[1, 1] + np.sum(xy * xy, axis=1) * p[2, 2]
        self.landmarks = update_map(lm, xy @ rotation(x[2]).T + x[:2], kind, pairs, self.scans, cfg,
                                    mappable=var <= cfg.map_sigma_m ** 2)
        if cfg.lines_enabled and seg_p0 is not None and len(seg_p0):
            obs.lines = self.observe_lines(np.asarray(seg_p0, float), np.asarray(seg_p1, float))
        self.last = obs
        return obs

    def observe_lines(self, p0: np.ndarray, p1: np.ndarray) -> int:
        """One scan's wall segments (robot frame): updates on the confirmed lines they match, then the line map.

        5. keep segments at least ``line_min_length_m`` long whose midpoint is within ``line_max_range_m``;
        6. carry them into the map with the estimate and associate them (:func:`pico_bt.localisation.lines.associate_lines`);
        7. each match on a confirmed line is a measurement ``z = (phi, e)``, the segment's own line in the
           robot frame (normal angle, distance), with ``R = diag(line_sigma_rad^2, line_sigma_m^2)``; they are
           fused together, each gated on its own (:meth:`Ekf.update_lines`);
        8. the segments, carried again with the new estimate, update the line map where it is sure enough of
           them (the corners' mappability test, at the segment's midpoint).

        Returns the number of line measurements fused.
        """
        cfg = self.cfg
        length = norms(p1 - p0)
        mid = 0.5 * (p0 + p1)
        keep = (length >= cfg.line_min_length_m) & (norms(mid) <= cfg.line_max_range_m)
        p0, p1, mid, length = p0[keep], p1[keep], mid[keep], length[keep]
        if len(p0) == 0:
            return 0

        def to_map(x: np.ndarray) -> MapSegments:
            ends = np.concatenate([p0, p1]) @ rotation(x[2]).T + x[:2]
            return MapSegments.of(ends[:len(p0)], ends[len(p0):], length)

        x = self.ekf.x
        seg = to_map(x)
        pairs = associate_lines(seg, self.lines, cfg.line_angle_gate_rad, cfg.line_offset_gate_m,
                                cfg.line_extent_gap_m)
        fused = 0
        conf = pairs[self.lines.confirmed[pairs[:, 1]]] if len(pairs) else pairs
        if len(conf):
            n_r, e_r = segment_lines(p0[conf[:, 0]], p1[conf[:, 0]])
            r = np.diag([cfg.line_sigma_rad ** 2, cfg.line_sigma_m ** 2])
            h, jac = line_measurements(self.lines.normal[conf[:, 1]], self.lines.offset[conf[:, 1]], x)
            z = columns(np.arctan2(n_r[:, 1], n_r[:, 0]), e_r)
            fused = int(self.ekf.update_lines(z, h, jac, r).sum())
        self.lines_fused += fused
        x, p = self.ekf.x, self.ekf.P
        var = p[0, 0] + p[1, 1] + np.sum(mid * mid, axis=1) * p[2, 2]
        if fused:                                   # the estimate moved: carry the segments again
            seg = to_map(x)
        self.lines = update_lines(self.lines, seg, pairs, self.scans,
                                  cfg.line_confirm_sightings, cfg.forget_scans, cfg.max_lines,
                                  var <= cfg.map_sigma_m ** 2)
        return fused
