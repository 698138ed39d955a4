"""The escape-room planning machine, declared as data.

States (what the robot is doing about the task):

* ``Scan``: rotate in place to look around (the laser sees +-2 rad, so a turn
  of ``2 pi - 4`` rad covers everything; the machine gives up at
  ``scan_turn_rad``). Leaves as soon as an exit is confirmed.
* ``Go_To_Exit``: drive to the entry set-point, ``entry_offset_m`` in front
  of the confirmed gap's midpoint on the room side:
  ``entry = m - entry_offset n`` (``m`` midpoint, ``n`` inward normal).
* ``Traverse_Corridor``: one long set-point far down the corridor,
  ``far = m + traverse_distance n``; drive there, centred sideways between
  the corridor walls. No reaction to individual walls: only the safety guard
  and a dead-end check remain (the seed's lesson).
* ``Follow_Wall``: the fallback when a full turn found no exit: drive along
  the room to a new vantage point (the centre of what was seen, or the most
  open direction), then ``Scan`` again.
* ``Finished``: far down the corridor: stop.

Every condition is a named method of :class:`EscapePlanner` that reads the
world model; each state's ``plan_<State>`` writes the world model's drive
request, which the tree's ``Drive`` behaviour turns into a command.
All positions are in the odometry frame [m].
"""
from __future__ import annotations

import math

import numpy as np
from transitions import Machine

from pico_bt.config import EscapeConfig, WorldModelConfig
from pico_bt.worldmodel import DriveRequest, DriveState, ExitCandidate, WorldModel

STATES: list[str] = ["Scan", "Go_To_Exit", "Traverse_Corridor", "Follow_Wall", "Finished"]
INITIAL = "Scan"
TRIGGER = "step"

TRANSITIONS: list[dict] = [
    {"trigger": TRIGGER, "source": "Scan", "dest": "Go_To_Exit", "conditions": ["exit_confirmed"]},
    {"trigger": TRIGGER, "source": "Scan", "dest": "Follow_Wall", "conditions": ["scan_complete"]},
    {"trigger": TRIGGER, "source": "Go_To_Exit", "dest": "Scan", "unless": ["exit_confirmed"]},
    {"trigger": TRIGGER, "source": "Go_To_Exit", "dest": "Traverse_Corridor", "conditions": ["at_entry_point"]},
    {"trigger": TRIGGER, "source": "Traverse_Corridor", "dest": "Finished", "conditions": ["far_down_corridor"]},
    {"trigger": TRIGGER, "source": "Traverse_Corridor", "dest": "Scan", "conditions": ["dead_end"],
     "after": "reject_exit"},
    {"trigger": TRIGGER, "source": "Follow_Wall", "dest": "Go_To_Exit", "conditions": ["exit_confirmed"]},
    {"trigger": TRIGGER, "source": "Follow_Wall", "dest": "Scan", "conditions": ["vantage_done"]},
]


def entry_point(c: ExitCandidate, cfg: EscapeConfig) -> np.ndarray:
    """entry = m - entry_offset n: in front of the gap, room side [m, odometry frame]."""
    return c.midpoint - cfg.entry_offset_m * c.inward


def far_point(c: ExitCandidate, cfg: EscapeConfig) -> np.ndarray:
    """far = m + traverse_distance n: the corridor set-point [m, odometry frame]."""
    return c.midpoint + cfg.traverse_distance_m * c.inward


def along_corridor(c: ExitCandidate, xy: np.ndarray) -> float:
    """Signed distance of ``xy`` past the gap line along its inward normal: (p - m) . n [m]."""
    return float(np.dot(np.asarray(xy) - c.midpoint, c.inward))


def vantage_point(points_odom: np.ndarray, pose: np.ndarray, cfg: EscapeConfig) -> np.ndarray:
    """Where to look from next, given the points seen while scanning (odometry frame).

    The centre of the seen points' bounding box (a rectangle is centrally
    symmetric, so this is the room's centre in any frame; from there every
    wall is seen at a good angle) when it is more than ``vantage_wall_m``
    away; otherwise a step of
    at most ``vantage_step_m`` towards the farthest point seen, stopping
    ``vantage_wall_m`` short of it.
    """
    here = pose[:2]
    if len(points_odom) == 0:
        return here + cfg.vantage_step_m * np.array([math.cos(pose[2]), math.sin(pose[2])])
    centre = 0.5 * (points_odom.min(axis=0) + points_odom.max(axis=0))
    if np.linalg.norm(centre - here) > cfg.vantage_wall_m:
        return centre
    d = np.linalg.norm(points_odom - here, axis=1)
    far = points_odom[int(np.argmax(d))]
    u = (far - here) / max(float(d.max()), 1e-9)
    return here + u * max(0.0, min(cfg.vantage_step_m, float(d.max()) - cfg.vantage_wall_m))


class EscapePlanner:
    """The machine's model: conditions and per-state plans over a :class:`WorldModel`."""

    state: str

    def __init__(self, world_model: WorldModel, cfg: EscapeConfig, wm_cfg: WorldModelConfig) -> None:
        self.wm = world_model
        self.cfg = cfg
        self.wm_cfg = wm_cfg
        self.scan_start_heading = 0.0
        self.scan_seen: list[np.ndarray] = []
        self.vantage: np.ndarray | None = None
        self.vantage_since_s = 0.0
        self.exit_id: int | None = None

    # ----------------------------------------------------------------- conditions
    def exit_confirmed(self) -> bool:
        """A confirmed, not rejected exit candidate exists."""
        return self.wm.exit() is not None

    def scan_complete(self) -> bool:
        """Scan has turned ``scan_turn_rad`` without confirming an exit."""
        return abs(self.wm.heading_unwrapped - self.scan_start_heading) >= self.cfg.scan_turn_rad

    def at_entry_point(self) -> bool:
        """Within ``entry_reached_m`` of the entry set-point, or already past the gap line."""
        c = self.wm.exit()
        if c is None:
            return False
        here = self.wm.pose[:2]
        return bool(np.linalg.norm(entry_point(c, self.cfg) - here) < self.cfg.entry_reached_m
                    or along_corridor(c, here) > -self.cfg.entry_reached_m)

    def far_down_corridor(self) -> bool:
        """Within ``entry_reached_m`` of the far set-point (or past it)."""
        c = self.current_exit()
        return c is not None and along_corridor(c, self.wm.pose[:2]) >= \
            self.cfg.traverse_distance_m - self.cfg.entry_reached_m

    def dead_end(self) -> bool:
        """Inside the corridor with a wall ``dead_end_m`` ahead: the exit was not one."""
        c = self.current_exit()
        if c is None:
            return False
        inside = along_corridor(c, self.wm.pose[:2]) > 0.0
        return inside and self.wm.clearances().front < self.cfg.dead_end_m

    def vantage_done(self) -> bool:
        """The vantage point is reached, or it took longer than ``vantage_timeout_s``."""
        if self.vantage is None:
            return True
        near = np.linalg.norm(self.vantage - self.wm.pose[:2]) < self.cfg.entry_reached_m
        return bool(near or self.wm.now_s - self.vantage_since_s > self.cfg.vantage_timeout_s)

    # ----------------------------------------------------------------- helpers
    def current_exit(self) -> ExitCandidate | None:
        """The exit being driven to: the one chosen on entering Go_To_Exit, if still tracked."""
        for c in self.wm.candidates:
            if c.ident == self.exit_id and not c.rejected:
                return c
        return self.wm.exit()

    def reject_exit(self) -> None:
        """The chosen exit was a dead end: never choose it again."""
        c = self.current_exit()
        if c is not None:
            c.rejected = True
        self.exit_id = None

    # ----------------------------------------------------------------- state entry
    def on_enter_Scan(self) -> None:
        self.scan_start_heading = self.wm.heading_unwrapped
        self.scan_seen = []

    def on_enter_Go_To_Exit(self) -> None:
        c = self.wm.exit()
        self.exit_id = None if c is None else c.ident

    def on_enter_Follow_Wall(self) -> None:
        seen = np.vstack(self.scan_seen) if self.scan_seen else np.zeros((0, 2))
        self.vantage = vantage_point(seen, self.wm.pose, self.cfg)
        self.vantage_since_s = self.wm.now_s

    # ----------------------------------------------------------------- per-tick plans
    def plan(self) -> None:
        """Fire the first transition whose conditions hold, then write this state's drive request."""
        self.step()
        getattr(self, f"plan_{self.state}")()
        self.wm.planning_state = self.state

    def plan_Scan(self) -> None:
        pts = self.wm.points_odom
        if len(pts):
            self.scan_seen.append(pts[:: max(1, len(pts) // 50)])
        self.wm.drive = DriveRequest(DriveState.ROTATE, rotate_rad_s=self.cfg.scan_rotate_rad_s)

    def plan_Go_To_Exit(self) -> None:
        c = self.current_exit()
        self.wm.drive = DriveRequest(DriveState.DRIVE, target=entry_point(c, self.cfg))

    def plan_Traverse_Corridor(self) -> None:
        c = self.current_exit()
        self.wm.drive = DriveRequest(DriveState.DRIVE, target=far_point(c, self.cfg), centre=True)

    def plan_Follow_Wall(self) -> None:
        self.wm.drive = DriveRequest(DriveState.DRIVE, target=self.vantage)

    def plan_Finished(self) -> None:
        self.wm.drive = DriveRequest(DriveState.STOP)


def build_machine(model: EscapePlanner, graph: bool = False) -> Machine:
    """The escape planning machine on ``model``; ``graph=True``: a GraphMachine from the same data."""
    kwargs = dict(model=model, states=STATES, transitions=TRANSITIONS, initial=INITIAL,
                  auto_transitions=False, ignore_invalid_triggers=True)
    if graph:
        from transitions.extensions import GraphMachine

        return GraphMachine(**kwargs, title="escape room planning", show_conditions=True,
                            graph_engine="pygraphviz")
    return Machine(**kwargs)
