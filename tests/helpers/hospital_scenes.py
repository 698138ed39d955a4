"""Small hospitals for tests, and a harness that feeds a controller's world models with real scans of them.

Worlds are built with the simulator's own builder (``sim.generate.build_hospital``,
axis-parallel, unwarped) so they are legal hospitals in the world frame;
the harness drives the controller's parts (world model, monitoring) with
the PICO laser's scans of them (``scenes.laser_from``), in the start frame.
"""
from __future__ import annotations

import math

import numpy as np
from scenes import laser_from

from pico_bt.config import ControllerConfig
from pico_bt.localisation.ekf import CornerLocaliser
from pico_bt.perception.pipeline import extract_features
from pico_bt.robot.config import PICO_MAX_ROTATION_RAD_S, PICO_MAX_TRANSLATION_M_S
from pico_bt.tasks.hospital.monitoring.monitor import HospitalMonitor
from pico_bt.worldmodel.core import WorldModel
from sim.generate import DoorSpec, RectRoom, build_hospital
from sim.world import Pose, World
from trees.hospital import hospital_perception, new_hospital_model


def tiny_hospital(object_xy: tuple[float, float] = (3.0, -2.0)) -> World:
    """A 5 x 1.4 m hallway (parking wall at x = 0), one 3 x 3 m room below it through a 0.8 m door."""
    hallway = RectRoom("hallway", 0.0, 0.0, 5.0, 1.4)
    room = RectRoom("room 1", 1.5, -3.0, 4.5, 0.0)
    door = DoorSpec(("hallway", "room 1"), False, 0.0, 2.6, 3.4)
    x, y = object_xy
    obj = np.array([[x - 0.15, y - 0.15], [x + 0.15, y - 0.15], [x + 0.15, y + 0.15], [x - 0.15, y + 0.15]])
    return build_hospital([hallway, room], [door], Pose(0.5, 0.7, 0.0), np.array([[0.0, 0.0], [0.0, 1.4]]), obj,
                          name="tiny-hospital")


def nested_hospital() -> World:
    """A hallway, room 1 below it, room 2 only through room 1 (2 doors deep), room 3 above the hallway."""
    hallway = RectRoom("hallway", 0.0, 0.0, 8.0, 1.4)
    r1 = RectRoom("room 1", 1.0, -3.0, 4.0, 0.0)
    r2 = RectRoom("room 2", 4.0, -3.0, 7.0, 0.0)
    r3 = RectRoom("room 3", 2.0, 1.4, 5.0, 4.4)
    doors = [DoorSpec(("hallway", "room 1"), False, 0.0, 2.0, 2.9),
             DoorSpec(("room 1", "room 2"), True, 4.0, -2.0, -1.1),
             DoorSpec(("hallway", "room 3"), False, 1.4, 3.0, 3.9)]
    obj = np.array([[5.4, -2.4], [5.7, -2.4], [5.7, -2.1], [5.4, -2.1]])
    return build_hospital([hallway, r1, r2, r3], doors, Pose(0.5, 0.7, 0.0), np.array([[0.0, 0.0], [0.0, 1.4]]),
                          obj, name="nested-hospital")


class Harness:
    """A world model, a hospital model and its monitoring, fed with scans of ``world`` taken at world poses.

    Odometry is exact (the truth in the start frame); ``localise`` turns the EKF on; ``one_post``: openings
    with a post at one side only are tracked in the hallway too, as the hospital task does. The clock runs at
    least one 0.05 s tick per scan, longer when the pose moved farther than PICO's base could in a tick
    (the world model drops odometry that moves faster than the base can, as a jump).
    """

    def __init__(self, world: World, config: ControllerConfig | None = None, localise: bool = False,
                 rng: np.random.Generator | None = None, one_post: bool = False) -> None:
        self.world = world
        self.cfg = config or ControllerConfig()
        loc = CornerLocaliser(self.cfg.estimation) if localise else None
        self.wm = WorldModel(cfg=self.cfg.worldmodel, watchdog=self.cfg.watchdog, localiser=loc)
        self.hm = new_hospital_model(self.cfg)
        self.hm.add_room(np.zeros(2), None)
        self.monitor = HospitalMonitor(self.hm, self.cfg.hospital, self.cfg.mapping, self.cfg.search,
                                       self.cfg.safety.fov_half_rad)
        self.perception = hospital_perception(self.cfg)
        self.rng = rng
        self.one_post = one_post        # track one-post openings everywhere (the hospital task's opening mask)
        self.t = 0.0
        s = world.start
        self.start = (s.x, s.y, s.a)

    def to_start(self, pose: tuple[float, float, float]) -> tuple[float, float, float]:
        """A world pose in the start frame."""
        x0, y0, a0 = self.start
        c, s = math.cos(a0), math.sin(a0)
        dx, dy = pose[0] - x0, pose[1] - y0
        return c * dx + s * dy, -s * dx + c * dy, pose[2] - a0

    def see(self, pose: tuple[float, float, float], segments: np.ndarray | None = None) -> None:
        """One tick at world ``pose``: odometry, the scan of the walls (or ``segments``), the monitoring."""
        wm = self.wm
        odom = self.to_start(pose)
        if wm.have_odometry:
            step = math.hypot(odom[0] - wm.odom_pose[0], odom[1] - wm.odom_pose[1])
            turn = abs(math.remainder(odom[2] - wm.odom_pose[2], 2 * math.pi))
            self.t += max(0.05, step / PICO_MAX_TRANSLATION_M_S, turn / PICO_MAX_ROTATION_RAD_S)
        else:
            self.t += 0.05
        wm.begin_tick(self.t)
        wm.update_odometry(*odom)
        walls = self.world.segments if segments is None else segments
        features = extract_features(laser_from(walls, pose, self.rng), self.perception)
        # the hallway's rule was two posts; the task now tracks one-post openings there too (corner doors)
        wm.update_scan(features, 1000, openings=None if self.one_post else features.gaps.two_posts())
        self.monitor.update(wm)

    def turn(self, xy: tuple[float, float], a0: float = 0.0, turn_rad: float = 2 * math.pi, steps: int = 60,
             segments: np.ndarray | None = None) -> None:
        """Look all round from world point ``xy``, in ``steps`` scans."""
        for a in np.linspace(a0, a0 + turn_rad, steps):
            self.see((xy[0], xy[1], float(a)), segments)


def two_room_hospital(object_room: int = 2, closed_door: int | None = None) -> World:
    """A 7 x 1.4 m hallway with two 3 x 3 m rooms below it, doors 0.8 m; the object in room ``object_room``.

    ``closed_door`` (1 or 2): a wall across that room's door, as if someone shut it after the map was made.
    """
    hallway = RectRoom("hallway", 0.0, 0.0, 7.0, 1.4)
    r1 = RectRoom("room 1", 0.5, -3.0, 3.5, 0.0)
    r2 = RectRoom("room 2", 3.5, -3.0, 6.5, 0.0)
    doors = [DoorSpec(("hallway", "room 1"), False, 0.0, 1.6, 2.4), DoorSpec(("hallway", "room 2"), False, 0.0, 4.6, 5.4)]
    cx = 2.0 if object_room == 1 else 5.0
    obj = np.array([[cx - 0.15, -2.15], [cx + 0.15, -2.15], [cx + 0.15, -1.85], [cx - 0.15, -1.85]])
    w = build_hospital([hallway, r1, r2], doors, Pose(0.5, 0.7, 0.0), np.array([[0.0, 0.0], [0.0, 1.4]]), obj,
                       name="two-room-hospital")
    if closed_door is not None:
        d = doors[closed_door - 1]
        w.segments = np.vstack([w.segments, [[d.lo, 0.0, d.hi, 0.0]]])
        w.n_walls = len(w.segments)
    return w


def saved_map_by_looking(world: World, cfg: ControllerConfig | None = None) -> dict:
    """The saved map (as :func:`pico_bt.tasks.hospital.mapfile.save.map_dict` gives it) of a hospital whose rooms all open
    off the hallway, made by looking: round at the start, along the hallway, round inside each room."""
    from pico_bt.tasks.hospital.mapfile.save import map_dict

    h = mapped_by_looking(world, cfg)
    return map_dict(h.hm, h.wm, h.cfg)


def mapped_by_looking(world: World, cfg: ControllerConfig | None = None) -> Harness:
    """The harness after mapping a hospital whose rooms all open off the hallway by looking (see
    :func:`saved_map_by_looking`), every room explored, ready to save."""
    h = Harness(world, cfg)
    h.turn((world.start.x, world.start.y))
    xs = np.linspace(world.start.x, world.segments[:, [0, 2]].max() - 0.8, 25)
    for x in xs:
        h.see((float(x), world.start.y, 0.0))
    h.turn((float(xs[-1]), world.start.y))
    for d in list(h.hm.doors):
        room = h.hm.add_room(d.exit(0.6), d.ident)
        d.room_to, d.door_in, d.door_out = room.ident, True, True
        h.hm.current_room = room.ident
        x0, y0, a0 = h.start
        inside = d.exit(1.2)
        c, s = math.cos(a0), math.sin(a0)
        h.turn((x0 + c * inside[0] - s * inside[1], y0 + s * inside[0] + c * inside[1]), steps=80)
        h.hm.current_room = 0
    for r in h.hm.rooms:
        r.looked = r.explored = True
    h.hm.parking.parked_pose = np.array([-0.3, 0.0, 0.0])
    return h
