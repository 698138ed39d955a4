"""The drive request: what the planning asks of the motion layer (the seed's drive states)."""
from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np


class DriveState(str, Enum):
    """The seed's drive states: what the planning asks of the motion layer."""

    STOP = "Stop"
    DRIVE = "Drive"      # drive to point
    ROTATE = "Rotate"    # rotate in place at ``rotate_rad_s``
    PARK = "Park"        # drive to point, reversing


@dataclass
class DriveRequest:
    """Planning's order to the motion layer. ``target`` is in the odometry frame [m]."""

    state: DriveState = DriveState.STOP
    target: np.ndarray | None = None
    rotate_rad_s: float = 0.0
    centre: bool = False            # centre sideways between the side walls (corridor)
    max_speed_m_s: float | None = None
    blind_allowance_m: float | None = None   # parking: net travel into the unseen zone allowed [m] (None: the guard's)
