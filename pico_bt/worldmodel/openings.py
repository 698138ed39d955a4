"""Openings: gaps in the walls tracked over many scans, with hysteresis (exit and door hypotheses).

A gap that perception finds in one scan (:class:`pico_bt.perception.types.Gaps`)
becomes a tracked :class:`ExitCandidate` in the odometry (start) frame; it is
confirmed after several consistent sightings and dropped only after several
misses while in view. The escape room's exit and the hospital's doors are both
confirmed openings.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pico_bt.common.frames import (
    norm,
    norms,
    odom_to_robot,
    robot_to_odom,
    rotation,
    wrap_angle,
)
from pico_bt.worldmodel.config import WorldModelConfig


@dataclass
class ExitCandidate:
    """A tracked opening, in the odometry frame, with its evidence.

    ``a``, ``b``: posts [m]; ``inward``: unit normal into the opening (away
    from the room); ``hits``: sightings; ``misses``: consecutive scans in which
    it should have been seen and was not; ``two_post_hits``: the sightings with
    a post (a corner or a wall end) on both sides, not a wall that goes on at
    one of them, and ``two_posts_confirmed`` once those alone confirm it.
    """

    ident: int
    a: np.ndarray
    b: np.ndarray
    inward: np.ndarray
    hits: int = 1
    misses: int = 0
    confirmed: bool = False
    rejected: bool = False          # planning found it a dead end
    two_post_hits: int = 1
    two_posts_confirmed: bool = True   # track_gaps counts it; one made by hand is taken as seen with two posts

    @property
    def midpoint(self) -> np.ndarray:
        return 0.5 * (self.a + self.b)

    @property
    def width(self) -> float:
        return float(norm(self.b - self.a))


def gap_arrays_to_odom(a: np.ndarray, b: np.ndarray, inward: np.ndarray,
                       pose: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Robot-frame gaps (posts a, b and normal) into the odometry frame at ``pose``."""
    return robot_to_odom(a, pose), robot_to_odom(b, pose), np.asarray(inward, float) @ rotation(pose[2]).T


def candidate_visible(cand: ExitCandidate, pose: np.ndarray, cfg: WorldModelConfig,
                      fov_half_rad: float | None = None) -> bool:
    """Should a scan from ``pose`` have seen ``cand``?

    Yes when its midpoint is within ``visible_range_m``, both posts lie within
    ``visible_fov_rad`` of the heading (and, given the scan's half field of
    view ``fov_half_rad``, within ``fov_half_rad - visible_edge_margin_rad``:
    a narrower laser sees less), and the posts are at least
    ``min_post_separation_rad`` apart in bearing (an opening seen edge-on
    shows no gap, and that is not evidence against it).
    """
    posts = odom_to_robot(np.array([cand.a, cand.b]), pose)
    if norm(0.5 * (posts[0] + posts[1])) > cfg.visible_range_m:
        return False
    b0, b1 = np.arctan2(posts[:, 1], posts[:, 0]).tolist()
    limit = cfg.visible_fov_rad
    if fov_half_rad is not None:
        limit = min(limit, fov_half_rad - cfg.visible_edge_margin_rad)
    if abs(b0) > limit or abs(b1) > limit:
        return False
    return abs(float(wrap_angle(b1 - b0))) >= cfg.min_post_separation_rad


def track_gaps(cands: list[ExitCandidate], a: np.ndarray, b: np.ndarray, inward: np.ndarray,
               pose: np.ndarray, cfg: WorldModelConfig, next_id: int,
               fov_half_rad: float | None = None,
               two_posts: np.ndarray | None = None) -> tuple[list[ExitCandidate], int]:
    """One scan's gaps (odometry frame, rows) against the tracked candidates.

    Association: a gap joins the nearest candidate whose midpoint is within
    ``associate_m`` (each candidate takes at most one gap); its posts are
    ordered to match (a<->a or a<->b, whichever is closer) and blended in with
    weight ``smoothing``: ``x <- (1 - w) x + w x_new``. Unmatched gaps start
    new candidates. An unmatched candidate that should have been visible gets
    a miss; a hit resets the misses. Confirmed at ``confirm_hits`` hits,
    dropped at ``drop_misses`` consecutive misses (hysteresis: confirmation is
    not revoked by one bad scan). A rejected candidate (a dead end) is never
    dropped, so the same opening seen again joins it and stays rejected.
    ``two_posts`` (G,) tells which gaps had a post on both sides (None: all);
    a candidate counts those sightings apart (``two_post_hits``).
    """
    w = cfg.smoothing
    two_posts = np.ones(len(a), bool) if two_posts is None else np.asarray(two_posts, bool)
    mids = 0.5 * (a + b)
    matched: set[int] = set()
    taken = np.zeros(len(a), bool)
    if cands and len(a):
        cmid = np.array([c.midpoint for c in cands])
        dist = norms(cmid[:, None, :] - mids[None, :, :])   # (C, G)
        for flat in np.argsort(dist, axis=None):
            ci, gi = np.unravel_index(flat, dist.shape)
            if dist[ci, gi] > cfg.associate_m:
                break
            if ci in matched or taken[gi]:
                continue
            c = cands[ci]
            ga, gb = a[gi], b[gi]
            if norm(c.a - gb) + norm(c.b - ga) < norm(c.a - ga) + norm(c.b - gb):
                ga, gb = gb, ga
            c.a = (1 - w) * c.a + w * ga
            c.b = (1 - w) * c.b + w * gb
            n = (1 - w) * c.inward + w * inward[gi]
            c.inward = n / max(norm(n), 1e-9)
            c.hits += 1
            c.misses = 0
            c.two_post_hits += int(two_posts[gi])
            c.two_posts_confirmed = c.two_posts_confirmed or c.two_post_hits >= cfg.confirm_hits
            c.confirmed = c.confirmed or c.hits >= cfg.confirm_hits
            matched.add(int(ci))
            taken[gi] = True
    kept = []
    for i, c in enumerate(cands):
        if i not in matched and candidate_visible(c, pose, cfg, fov_half_rad):
            c.misses += 1
        if c.misses < cfg.drop_misses or c.rejected:   # a known dead end is remembered, never re-proposed
            kept.append(c)
    for gi in (~taken).nonzero()[0]:
        kept.append(ExitCandidate(next_id, a[gi].copy(), b[gi].copy(), inward[gi].copy(),
                                  confirmed=cfg.confirm_hits <= 1, two_post_hits=int(two_posts[gi]),
                                  two_posts_confirmed=bool(two_posts[gi]) and cfg.confirm_hits <= 1))
        next_id += 1
    return kept, next_id
