"""The simulator driven by hand: walls of a box, a command held for a while.

World frame, metres, radians; walls are (W, 4) rows ``(x1, y1, x2, y2)``.
"""
from __future__ import annotations

import numpy as np

from sim.simulator import Simulator


def box(w: float, h: float) -> np.ndarray:
    """The four walls of a ``w`` x ``h`` [m] box with a corner at the origin."""
    return np.array([[0, 0, w, 0], [w, 0, w, h], [w, h, 0, h], [0, h, 0, 0]], float)


def drive(sim: Simulator, cmd: tuple[float, float, float], seconds: float, dt: float = 0.05) -> None:
    """Send ``cmd`` (vx, vy, va in the robot frame) every ``dt`` [s] for ``seconds``, or until the run ends."""
    for _ in range(int(round(seconds / dt))):
        if not sim.ok():
            return
        sim.send_base_reference(*cmd)
        sim.clock.sleep(dt)
