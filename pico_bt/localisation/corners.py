"""A map of corner landmarks in the odometry (start) frame, with hysteresis and association.

Landmarks are the corner nodes of perception that stay put as the robot
moves: INWARD and OUTWARD corners (the intersection of two fitted walls).
OPEN nodes are not landmarks: a wall end seen as OPEN moves with the view.

Life of a landmark (:func:`update_map`):

* a corner seen for the first time, farther than the association gate from
  every landmark, starts a *tentative* landmark at its predicted position,
  if that prediction is *mappable*: the estimate is sure enough of it
  (see :meth:`pico_bt.localisation.ekf.CornerLocaliser.observe`);
* each consistent mappable sighting (associated within the gate) adds one and
  moves a tentative landmark to the running mean of its sightings;
* after ``confirm_sightings`` sightings it is *confirmed* and frozen: only
  confirmed landmarks yield pose measurements, and a frozen position is what
  anchors the estimate against odometry drift;
* a tentative landmark not seen for ``forget_scans`` scans is forgotten; a
  confirmed one that is an outlier of the pose fit ``drop_misfits`` times
  is dropped.

Everything is small numpy arrays (a few tens of landmarks), no per-point Python
loops except the greedy one-to-one assignment over candidate pairs.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pico_bt.common.frames import norms
from pico_bt.localisation.config import EstimationConfig
from pico_bt.perception.types import NodeKind

#: Node kinds that are landmarks (fixed in the world, whatever the view).
LANDMARK_KINDS = (int(NodeKind.INWARD), int(NodeKind.OUTWARD))


@dataclass
class LandmarkMap:
    """L landmarks, odometry frame [m].

    ``xy``: positions; ``kind``: NodeKind values; ``sightings``: consistent
    sightings so far; ``confirmed``: frozen and used for measurements;
    ``last_seen``: scan counter of the last sighting; ``misfits``: times it
    was the outlier of a pose fit.
    """

    xy: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    kind: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    sightings: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    confirmed: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    last_seen: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    misfits: np.ndarray = field(default_factory=lambda: np.zeros(0, int))

    def __len__(self) -> int:
        return len(self.xy)

    def select(self, keep: np.ndarray) -> "LandmarkMap":
        """The landmarks where boolean mask ``keep`` is True."""
        return LandmarkMap(self.xy[keep], self.kind[keep], self.sightings[keep], self.confirmed[keep],
                           self.last_seen[keep], self.misfits[keep])


def landmark_nodes(xy: np.ndarray, kind: np.ndarray, max_range_m: float) -> tuple[np.ndarray, np.ndarray]:
    """The nodes that may be landmarks: INWARD/OUTWARD corners within ``max_range_m`` of the robot.

    ``xy`` (K, 2) in the robot frame; returns (xy, kind) of the kept rows.
    """
    xy = np.asarray(xy, float).reshape(-1, 2)
    kind = np.asarray(kind, int).reshape(-1)
    keep = ((kind == LANDMARK_KINDS[0]) | (kind == LANDMARK_KINDS[1])) & (np.hypot(xy[:, 0], xy[:, 1]) <= max_range_m)
    return xy[keep], kind[keep]


def associate(obs_xy: np.ndarray, obs_kind: np.ndarray, lm: LandmarkMap, gate_m: float) -> np.ndarray:
    """One-to-one nearest-neighbour pairs (P, 2) of (observation index, landmark index).

    ``obs_xy`` are the observed corners already predicted into the map frame.
    A pair needs the same kind and a distance ``|o_i - l_j| <= gate_m``.
    Mutual exclusivity: candidate pairs are taken greedily by increasing
    distance, each observation and each landmark at most once (so two corners
    near one landmark cannot both claim it).
    """
    if len(obs_xy) == 0 or len(lm) == 0:
        return np.zeros((0, 2), int)
    d = norms(obs_xy[:, None, :] - lm.xy[None, :, :])      # (K, L)
    d[obs_kind[:, None] != lm.kind[None, :]] = np.inf
    cand = np.argwhere(d <= gate_m)
    if len(cand) == 0:
        return np.zeros((0, 2), int)
    cand = cand[np.argsort(d[cand[:, 0], cand[:, 1]], kind="stable")]
    used_o = np.zeros(len(obs_xy), bool)
    used_l = np.zeros(len(lm), bool)
    pairs = []
    for i, j in cand:
        if not used_o[i] and not used_l[j]:
            used_o[i] = used_l[j] = True
            pairs.append((i, j))
    return np.asarray(pairs, int).reshape(-1, 2)


def update_map(lm: LandmarkMap, obs_xy: np.ndarray, obs_kind: np.ndarray, pairs: np.ndarray,
               scan: int, cfg: EstimationConfig, mappable: np.ndarray | None = None) -> LandmarkMap:
    """The map after one scan: sightings counted, tentative landmarks averaged, new ones started.

    ``obs_xy`` (K, 2): observed corners in the map frame (predicted with the
    current estimate); ``pairs`` from :func:`associate`; ``scan`` the scan
    counter. A tentative landmark seen for the ``n``-th time moves to the
    running mean ``l <- l + (o - l) / n``; confirmed landmarks do not move.
    Unmatched observations farther than the gate from every landmark start
    new tentative landmarks while there is room (``max_landmarks``).
    ``mappable`` (K,) bool (None: all): only those observations start or
    average landmarks; the others just count as seen (not forgotten).
    """
    mappable = np.ones(len(obs_xy), bool) if mappable is None else np.asarray(mappable, bool)
    xy, sightings = lm.xy.copy(), lm.sightings.copy()
    confirmed, last_seen = lm.confirmed.copy(), lm.last_seen.copy()
    if len(pairs):
        last_seen[pairs[:, 1]] = scan
        good = pairs[mappable[pairs[:, 0]]]
        i, j = good[:, 0], good[:, 1]
        sightings[j] += 1
        moving = ~confirmed[j]
        jm = j[moving]
        xy[jm] += (obs_xy[i[moving]] - xy[jm]) / sightings[jm, None]
        confirmed[j] |= sightings[j] >= cfg.confirm_sightings
    out = LandmarkMap(xy, lm.kind.copy(), sightings, confirmed, last_seen, lm.misfits.copy())
    keep = out.confirmed | (scan - out.last_seen <= cfg.forget_scans)
    keep &= out.misfits < cfg.drop_misfits
    out = out.select(keep)

    unmatched = np.ones(len(obs_xy), bool)
    if len(pairs):
        unmatched[pairs[:, 0]] = False
    unmatched &= mappable
    new_xy, new_kind = obs_xy[unmatched], obs_kind[unmatched]
    if len(new_xy) and len(out):
        near = norms(new_xy[:, None, :] - out.xy[None, :, :]).min(axis=1)
        new_xy, new_kind = new_xy[near > cfg.associate_gate_m], new_kind[near > cfg.associate_gate_m]
    room = max(cfg.max_landmarks - len(out), 0)
    new_xy, new_kind = new_xy[:room], new_kind[:room]
    n = len(new_xy)
    if n == 0:
        return out
    return LandmarkMap(np.vstack([out.xy, new_xy]), np.concatenate([out.kind, new_kind]),
                       np.concatenate([out.sightings, np.ones(n, int)]),
                       np.concatenate([out.confirmed, np.full(n, cfg.confirm_sightings <= 1)]),
                       np.concatenate([out.last_seen, np.full(n, scan)]),
                       np.concatenate([out.misfits, np.zeros(n, int)]))
