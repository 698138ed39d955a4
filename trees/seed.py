"""The 2018 seed's escape-room controller: a right-wall follower on three booleans.

Built as the seed group describes it, as the baseline to beat
(``--strategy seed``), with the open details (sector widths, speeds) read
so that it behaves as they reported (:mod:`fsm.seed` gives the readings and
why):

* perception (:func:`sector_flags`): the scan is split into a right, a front
  and a left beam range; in each, the lowest range larger than ROBOT_SIZE is
  compared with MIN_DISTANCE_WALL (TRUE if smaller); no history is kept;
* world model: the three booleans (:class:`fsm.seed.WallFlags`);
* monitoring and planning: the machine in :mod:`fsm.seed`;
* driving (:func:`drive_command`): drive_forward, rotate_clockwise or
  rotate_counterclockwise at FORWARD_SPEED / ROTATE_SPEED.

The tree is one behaviour that steps the machine: no safety guard, no
watchdog, no acceleration limits, because the seed had none. The one thing it
adds is what any real controller must do: a beam outside
``[range_min, range_max]`` (0.0 is "no return") is no reading.
"""
from __future__ import annotations

import numpy as np
import py_trees

from fsm.seed import (
    DRIVE_FORWARD,
    ROTATE_CLOCKWISE,
    ROTATE_COUNTERCLOCKWISE,
    WallFlags,
    build_machine,
)
from pico_bt.config import ControllerConfig
from pico_bt.robot.io import Beliefs, Command, LaserData, OdometryData
from pico_bt.tasks.escape.config import SeedConfig


def sector_masks(angles: np.ndarray, seed: SeedConfig) -> np.ndarray:
    """(3, N) bool: which beams belong to the left, front and right beam ranges.

    With the configured bounds ``[r0, r1)``, ``[f0, f1]``, ``(l0, l1]`` [rad]::

        right = r0 <= a < r1,   front = f0 <= a <= f1,   left = l0 < a <= l1

    so a beam on a shared bound belongs to the front range only.
    """
    (l0, l1), (f0, f1), (r0, r1) = seed.left_sector_rad, seed.front_sector_rad, seed.right_sector_rad
    return np.stack([(angles > l0) & (angles <= l1),
                     (angles >= f0) & (angles <= f1),
                     (angles >= r0) & (angles < r1)])


def sector_flags(ranges: np.ndarray, angles: np.ndarray, range_min: float, range_max: float,
                 seed: SeedConfig) -> tuple[bool, bool, bool]:
    """The seed's perception: (left, front, right), each TRUE if an obstacle is near that side.

    For each beam range ``S``, with the valid beams ``V`` (range in
    ``[range_min, range_max]``, finite)::

        d_S  = min { r_i : i in S, i in V, r_i > ROBOT_SIZE }     (inf if none)
        flag = d_S < MIN_DISTANCE_WALL

    Ranges at or under ROBOT_SIZE are PICO seeing itself and are skipped.
    """
    r = np.asarray(ranges, dtype=float)
    valid = np.isfinite(r) & (r >= range_min) & (r <= range_max) & (r > seed.robot_size_m)
    in_sector = sector_masks(np.asarray(angles, dtype=float), seed) & valid
    nearest = np.where(in_sector, r, np.inf).min(axis=1)
    left, front, right = (bool(v) for v in nearest < seed.min_distance_wall_m)
    return left, front, right


def drive_command(drive: str, seed: SeedConfig) -> Command:
    """The seed's three drive states as a velocity command [m/s, m/s, rad/s] (va > 0: counter-clockwise)."""
    if drive == DRIVE_FORWARD:
        return Command(vx=seed.forward_speed_m_s)
    if drive == ROTATE_CLOCKWISE:
        return Command(va=-seed.rotate_speed_rad_s)
    if drive == ROTATE_COUNTERCLOCKWISE:
        return Command(va=seed.rotate_speed_rad_s)
    raise ValueError(f"unknown drive state {drive!r}")


class FollowRightWall(py_trees.behaviour.Behaviour):
    """Step the seed's wall-follower machine once per tick.

    Reads the three booleans of ``world_model`` (a :class:`WallFlags` with its
    machine attached) and fires the machine's trigger; the new planning state,
    and so the drive state, is written back on the model. Always RUNNING: the
    seed has no notion of being done.
    """

    def __init__(self, world_model: WallFlags, name: str = "Follow Right Wall") -> None:
        super().__init__(name)
        self.world_model = world_model

    def update(self) -> py_trees.common.Status:
        wm = self.world_model
        wm.step()
        self.feedback_message = f"{wm.state}: {wm.drive()} (L={wm.left:d} F={wm.front:d} R={wm.right:d})"
        return py_trees.common.Status.RUNNING


def build_world_model(config: ControllerConfig) -> WallFlags:
    """A fresh seed world model with its planning machine attached (all FALSE, Find_Wall)."""
    model = WallFlags()
    build_machine(model)
    return model


def build_tree(config: ControllerConfig, world_model: WallFlags | None = None) -> py_trees.behaviour.Behaviour:
    """The seed's tree: a single behaviour that ticks the planning machine."""
    if world_model is None:
        world_model = build_world_model(config)
    return FollowRightWall(world_model)


class SeedController:
    """The seed's loop body (a :class:`pico_bt.robot.loop.Controller`): perceive, step, drive.

    A tick without a new scan keeps the booleans and the planning state, so the
    last drive state is sent again, as the seed's loop did.
    """

    def __init__(self, config: ControllerConfig) -> None:
        self.config = config
        self.rate_hz = config.seed.rate_hz  # FREQ: the loop should run the seed at this rate
        self.world_model = build_world_model(config)
        self.root = build_tree(config, self.world_model)
        self._pose = (0.0, 0.0, 0.0)

    def tick(self, laser: LaserData | None, odom: OdometryData | None, now: float) -> Command:
        wm, seed = self.world_model, self.config.seed
        if odom is not None:
            self._pose = (odom.x, odom.y, odom.a)
        if laser is not None:
            wm.left, wm.front, wm.right = sector_flags(laser.ranges, laser.angles(), laser.range_min,
                                                       laser.range_max, seed)
            self.root.tick_once()
        return drive_command(wm.drive(), seed)

    def beliefs(self) -> Beliefs:
        # the seed keeps no map; its pose belief is the raw odometry
        return Beliefs(pose=self._pose, state=self.world_model.state)


def build_controller(config: ControllerConfig) -> SeedController:
    """The seed wall follower, configured by ``config.seed``."""
    return SeedController(config)
