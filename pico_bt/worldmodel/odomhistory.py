"""A short, timestamped odometry history: where was the robot when the scan was taken?

On PICO the laser and the odometry come from different drivers, at their own
rates and with their own latency; a scan's ``timestamp`` is when it was
taken, not when it arrived. The world model keeps the last second or so of
odometry poses ``(t_k, x_k, y_k, a_k)`` (odometry frame, heading unwrapped so
that it interpolates through +-pi) and asks for the pose at a scan's time::

    t_k <= t <= t_{k+1}:  p(t) = p_k + (t - t_k) / (t_{k+1} - t_k) (p_{k+1} - p_k)

past the newest sample the last two extrapolate linearly for at most
``max_extrapolation_s`` (then the pose holds); before the oldest it holds
the oldest. Between odometry messages the robot moves smoothly (the base's
acceleration is limited), so a linear interpolation over 1/30 s is exact to
well under a millimetre.

:func:`pose_before` undoes an increment, so a pose known now is carried back
to the scan's time: ``pose_before(x, u) (+) u = x``.
"""
from __future__ import annotations

import math
from collections import deque

import numpy as np

from pico_bt.common.frames import wrap_angle


def interpolate_pose(t: float, t0: float, p0: tuple[float, float, float], t1: float,
                     p1: tuple[float, float, float]) -> tuple[float, float, float]:
    """The pose at ``t`` on the line through ``(t0, p0)`` and ``(t1, p1)`` (unwrapped headings; ``t1 > t0``)."""
    w = (t - t0) / (t1 - t0)
    return (p0[0] + w * (p1[0] - p0[0]), p0[1] + w * (p1[1] - p0[1]), p0[2] + w * (p1[2] - p0[2]))


class OdometryHistory:
    """The newest odometry poses with their timestamps, oldest first; :meth:`at` interpolates between them."""

    def __init__(self, keep_s: float, max_extrapolation_s: float, max_len: int = 256) -> None:
        self.keep_s = keep_s
        self.max_extrapolation_s = max_extrapolation_s
        self._h: deque[tuple[float, float, float, float]] = deque(maxlen=max_len)

    def __len__(self) -> int:
        return len(self._h)

    def clear(self) -> None:
        self._h.clear()

    @property
    def newest_s(self) -> float | None:
        """Timestamp of the newest sample [s] (None: empty)."""
        return self._h[-1][0] if self._h else None

    def add(self, t: float, x: float, y: float, a_unwrapped: float) -> None:
        """A new odometry pose stamped ``t``; a stamp not after the newest replaces nothing and is ignored
        (out of order), and samples older than ``keep_s`` before ``t`` are dropped."""
        h = self._h
        if h and t <= h[-1][0]:
            return
        h.append((t, x, y, a_unwrapped))
        while len(h) > 2 and h[1][0] < t - self.keep_s:
            h.popleft()

    def at(self, t: float) -> np.ndarray | None:
        """The odometry pose (x, y, a) at time ``t``, heading wrapped (None: no odometry yet)."""
        h = self._h
        if not h:
            return None
        if t >= h[-1][0] or len(h) == 1:
            if len(h) == 1 or t == h[-1][0]:
                p = h[-1][1:]
            else:
                (ta, *pa), (tb, *pb) = h[-2], h[-1]
                p = interpolate_pose(min(t, tb + self.max_extrapolation_s), ta, pa, tb, pb)
        elif t <= h[0][0]:
            p = h[0][1:]
        else:
            k = len(h) - 2
            while h[k][0] > t:             # scans are recent: walk back from the newest
                k -= 1
            (ta, *pa), (tb, *pb) = h[k], h[k + 1]
            p = interpolate_pose(t, ta, pa, tb, pb)
        return np.array([p[0], p[1], float(wrap_angle(p[2]))])


class PoseLog:
    """Timestamped poses ``(t, x, y, a_unwrapped)``, oldest first, in one preallocated array.

    Appended at the end, forgotten from the front, read as one array view
    (:meth:`array`) without building an array from the samples each time:
    the standstill watchdog reads the whole window every tick. At most
    ``max_len`` samples are kept (the oldest go first).
    """

    def __init__(self, max_len: int) -> None:
        self.max_len = max_len
        self._a = np.empty((2 * max_len, 4))
        self._lo = self._hi = 0

    def __len__(self) -> int:
        return self._hi - self._lo

    def append(self, t: float, x: float, y: float, a_unwrapped: float) -> None:
        if self._hi == len(self._a):                       # full to the end: move the live part to the front
            n = self._hi - self._lo                        # (n <= max_len <= lo: the slices do not overlap)
            self._a[:n] = self._a[self._lo:self._hi]
            self._lo, self._hi = 0, n
        self._a[self._hi] = (t, x, y, a_unwrapped)
        self._hi += 1
        if self._hi - self._lo > self.max_len:
            self._lo += 1

    def forget_before(self, t: float) -> None:
        """Drop the samples at the front stamped before ``t``."""
        while self._lo < self._hi and self._a[self._lo, 0] < t:
            self._lo += 1

    def clear(self) -> None:
        self._lo = self._hi = 0

    def array(self) -> np.ndarray:
        """The samples (N, 4), oldest first: a view, valid until the next :meth:`append`."""
        return self._a[self._lo:self._hi]


def pose_before(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """The pose ``x0`` with ``x0 (+) u = x``: the increment ``u = (dx, dy, da)`` undone::

        a0 = a - da,   (x0, y0) = (x, y) - R(a0) (dx, dy)
    """
    a0 = float(x[2]) - float(u[2])
    c, s = math.cos(a0), math.sin(a0)
    return np.array([x[0] - (c * u[0] - s * u[1]), x[1] - (s * u[0] + c * u[1]), float(wrap_angle(a0))])
