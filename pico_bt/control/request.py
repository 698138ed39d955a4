"""What the decision layer hands to control: the planning's drive request, and the tree's order of the tick.

Two records, both written by the decision layer and read by the control
pipeline (:mod:`pico_bt.control.pipeline`):

* :class:`PlanOutput`: what the planning (a task's machine and its skills)
  says. Its ``drive`` request stands until the planning writes another (the
  seed's drive states: stop, drive to a point, park, rotate); ``state`` is
  the planning state; ``say`` holds what to say this tick and ``events`` what
  the planning announces to its task (the controller hands both on and
  clears them).
* :class:`MotionOrder`: what the tree decided this tick about motion:
  stop (the sensor watchdog holds the robot), a velocity of its own (a
  recovery backs off or spins), or follow the planning's drive request
  (the task branch ran), with the watchdog's speed factor. It is reset at
  the start of every tick, so a tick in which no branch chose stops the
  robot.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from pico_bt.robot.io import Command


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
    blind_extra_m: float | None = None   # parking: net travel into the unseen zone allowed beyond what was
                                         # already driven blind [m] (None: the guard's own limit)


@dataclass
class PlanOutput:
    """What the planning hands on: its standing drive request, its state, and what to say this tick."""

    drive: DriveRequest = field(default_factory=DriveRequest)
    state: str = ""
    say: list[str] = field(default_factory=list)
    events: list[str] = field(default_factory=list)   # what the planning announces this tick (e.g. MAP_FINAL)


#: a planning event: the map is final (parked, or parking given up): the task saves it after this tick's decision
MAP_FINAL = "map final"


class Order(str, Enum):
    """The tree's choice of motion for one tick."""

    STOP = "stop"            # hold the robot (nothing chose, or the sensor watchdog holds it)
    VELOCITY = "velocity"    # the tree's own velocity (a recovery), as it is
    PLAN = "plan"            # the planning's drive request through the drive law, at the watchdog's speed factor


@dataclass
class MotionOrder:
    """This tick's motion, as the tree decided it (reset before every tick)."""

    order: Order = Order.STOP
    velocity: Command = field(default_factory=Command)
    speed_scale: float = 1.0        # the sensor watchdog's slow-down factor (0..1), applied to the drive law's command

    def reset(self) -> None:
        """A new tick: nothing chosen yet (stop), full speed."""
        self.order, self.velocity, self.speed_scale = Order.STOP, Command(), 1.0

    def stop(self) -> None:
        self.order, self.velocity = Order.STOP, Command()

    def move(self, velocity: Command) -> None:
        """Drive at ``velocity`` [m/s, m/s, rad/s], robot frame, as it is."""
        self.order, self.velocity = Order.VELOCITY, velocity

    def follow_plan(self) -> None:
        """Drive the planning's request."""
        self.order = Order.PLAN
