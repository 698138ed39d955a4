"""The hospital task tree (``--strategy default``).

::

    Hospital (Selector: the first branch that holds the robot wins)
    +-- Sensor Watchdog         stale or sparse scan -> stop
    +-- Recover From Standstill (Sequence, memory)
    |   +-- Is Standing Still?  no sensible motion for standstill_window_s
    |   +-- BackUp              move away from the nearest wall
    |   +-- Spin                rotate in place
    +-- Hospital Task (Selector)
        +-- Find Object (Sequence)
        |   +-- Is Parked?      the map is saved: the object search is the task
        |   +-- Plan Search     step the planning machine (fsm.hospital: Object_Detection)
        |   +-- Drive           drive the planning's request
        +-- Explore, Map And Park (Sequence)
            +-- Plan Exploration  step the planning machine (Initialize ... Parking)
            +-- Drive

Both task branches step the one planning machine, built with the tree (only
one of them runs in a tick): the tree decides which task it is, the machine
what to do about it. Control runs after the tree on what it chose (drive law
-> safety guard -> limiter, :class:`~pico_bt.control.pipeline.ControlPipeline`).

The hospital's hooks on the tick (:class:`HospitalTask`): before the tree,
the monitoring step (:class:`~pico_bt.tasks.hospital.monitoring.monitor.HospitalMonitor`)
turns the newest scan into the map, the rooms and the doors the machine
reads; after it, a map the planning announced final is saved.
"""
from __future__ import annotations

import itertools
from dataclasses import replace
from pathlib import Path

import numpy as np
import py_trees

from fsm.hospital import HospitalPlanning, build_machine
from pico_bt.config import ControllerConfig
from pico_bt.control.request import MAP_FINAL, MotionOrder, PlanOutput
from pico_bt.controller import Task, TreeController
from pico_bt.localisation.ekf import CornerLocaliser
from pico_bt.mapping.grid import OccupancyGrid
from pico_bt.mapping.walls import WallMap
from pico_bt.navigation.planner import PathPlanner
from pico_bt.perception.config import PerceptionConfig
from pico_bt.perception.types import Features, Gaps
from pico_bt.robot.io import Beliefs, LaserData
from pico_bt.tasks.hospital.mapfile.restore import model_from_saved, seed_landmarks
from pico_bt.tasks.hospital.mapfile.save import SavedMap, map_dict, reference_of, save_map, saved_map_from_dict
from pico_bt.tasks.hospital.model import HALLWAY, HospitalModel
from pico_bt.tasks.hospital.monitoring.monitor import HospitalMonitor
from pico_bt.worldmodel.core import WorldModel
from trees.behaviours import (
    HOSPITAL_KEY,
    ORDER_KEY,
    PLAN_KEY,
    WORLD_MODEL_KEY,
    BackUp,
    Drive,
    IsParked,
    IsStandingStill,
    PlanHospital,
    SensorWatchdog,
    Spin,
    put_on_blackboard,
)

_instances = itertools.count()

#: planning states in which standing still is the task, not a fault
DONE_STATES = ("Finished",)


def hospital_perception(config: ControllerConfig) -> PerceptionConfig:
    """The perception's settings as the hospital runs it: ``config.perception`` with the hospital's own
    choices (``hospital.doors_behind_openings``)."""
    return replace(config.perception, gap_behind_kept=config.hospital.doors_behind_openings)


def new_hospital_model(config: ControllerConfig) -> HospitalModel:
    """An empty hospital model: an unknown map of the size the configuration gives."""
    return HospitalModel(OccupancyGrid(config.mapping), WallMap(config.mapping))


def build_tree(config: ControllerConfig, world_model: WorldModel, plan: PlanOutput, order: MotionOrder,
               hospital: HospitalModel | None = None, hint: str | dict | None = None) -> py_trees.behaviour.Behaviour:
    """The hospital tree over the beliefs (``world_model``, ``hospital``: a fresh one if None), writing ``plan``
    and ``order``, on the blackboard in a namespace of its own. The planning machine's model is
    ``root.planning``."""
    hospital = hospital if hospital is not None else new_hospital_model(config)
    ns = f"/hospital_{next(_instances)}"
    keys = {WORLD_MODEL_KEY: world_model, PLAN_KEY: plan, ORDER_KEY: order, HOSPITAL_KEY: hospital}
    writer = put_on_blackboard("Hospital", ns, **keys)
    planning = HospitalPlanning(world_model, hospital, PathPlanner(hospital.grid, config.navigation), config, hint, plan)
    build_machine(planning)
    planning.on_enter_Initialize()

    recover = py_trees.composites.Sequence("Recover From Standstill", memory=True, children=[
        IsStandingStill("Is Standing Still?", ns, config, done_states=DONE_STATES),
        BackUp("BackUp", ns, config),
        Spin("Spin", ns, config),
    ])
    # both task branches step the one planning machine; only one of them runs in a tick
    find = py_trees.composites.Sequence("Find Object", memory=False, children=[
        IsParked("Is Parked?", ns, config),
        PlanHospital("Plan Search", ns, config, planning),
        Drive("Drive", ns, config),
    ])
    explore = py_trees.composites.Sequence("Explore, Map And Park", memory=False, children=[
        PlanHospital("Plan Exploration", ns, config, planning),
        Drive("Drive", ns, config),
    ])
    task = py_trees.composites.Selector("Hospital Task", memory=False, children=[find, explore])
    root = py_trees.composites.Selector("Hospital", memory=False, children=[
        SensorWatchdog("Sensor Watchdog", ns, config),
        recover,
        task,
    ])
    root.blackboard_writer = writer
    root.blackboard_keys = [f"{ns}/{k}" for k in keys]
    root.planning = planning
    return root


class HospitalTask(Task):
    """The hospital's hooks on the tick (:class:`pico_bt.controller.Task`).

    * which gaps are openings: in the hallway only gaps with a post on both
      sides (an L's bend has one), in rooms every gap too when
      ``room_door_one_post`` (see ``HospitalConfig``);
    * the monitoring step, once per tick, until the map is final;
    * the map saved when the planning announces it final (``MAP_FINAL``:
      parked, or parking given up): kept as ``saved_map`` (HospitalRoom.json's
      content), written into ``map_dir`` if there is one, the monitoring
      frozen and the saved map made the object search's reference;
    * the map's beliefs for pictures.
    """

    def __init__(self, config: ControllerConfig, hospital: HospitalModel, map_dir: Path | None,
                 frozen: bool) -> None:
        self.config = config
        self.hospital = hospital
        self.map_dir = map_dir
        self.hospital_monitor = HospitalMonitor(hospital, config.hospital, config.mapping, config.search,
                                                config.safety.fov_half_rad, config.safety.footprint_radius_m)
        self.hospital_monitor.frozen = frozen
        self.saved_map: dict | None = None       # the map as saved on parking (HospitalRoom.json's content)
        self.planning: HospitalPlanning | None = None

    def opening_mask(self, gaps: Gaps) -> np.ndarray | None:
        hc = self.config.hospital
        if not hc.hallway_door_two_posts:
            return None
        two = gaps.two_posts()
        if hc.room_door_one_post and (self.hospital.current_room != HALLWAY or hc.hallway_corner_doors):
            # one-post openings are tracked in the hallway too: the map decides whether one is a door at a
            # corner of the hallway (pico_bt.tasks.hospital.monitoring.corners); until then it is refused
            return np.ones(len(two), bool)
        return two

    def monitor(self, wm: WorldModel) -> None:
        self.hospital_monitor.update(wm)

    def after_decision(self, wm: WorldModel, plan: PlanOutput) -> None:
        for _ in range(plan.events.count(MAP_FINAL)):
            self._save_map(wm)

    def _save_map(self, wm: WorldModel) -> None:
        """The map is final: keep it as saved (and write it, if there is a place)."""
        self.hospital_monitor.frozen = True
        self.saved_map = map_dict(self.hospital, wm, self.config)
        self.hospital.reference = reference_of(saved_map_from_dict(self.saved_map), self.config.mapping.cell_m)
        if self.map_dir is not None:
            self.hospital.map_file = str(save_map(self.hospital, wm, self.config, self.map_dir))

    def beliefs(self, b: Beliefs, wm: WorldModel) -> Beliefs:
        """Plus the map: merged walls, doors with their entry and exit points, rooms and the frontiers of the
        current room (start frame), the object once tracked, and the skill running."""
        hm, hc = self.hospital, self.config.hospital
        b.map_walls = hm.walls.walls()
        if hm.doors:
            b.doors = np.array([[*d.a, *d.b] for d in hm.doors])
            b.door_points = np.array([[*d.entry(hc.entry_offset_m), *d.exit(hc.exit_offset_m)] for d in hm.doors])
        b.rooms = [(r.name, (float(r.seed[0]), float(r.seed[1])), r.explored) for r in hm.live_rooms()]
        room = hm.room(hm.current_room) if hm.rooms else None
        if room is not None and room.frontiers:
            b.frontiers = np.asarray(room.frontiers, float)
        best = hm.objects.best() if hm.objects is not None else None
        if best is not None:
            b.object_xy = (float(best.xy[0]), float(best.xy[1]))
        b.gaps = np.zeros((0, 4))
        if self.planning is not None and self.planning.skill is not None:
            b.state = f"{b.state} / {self.planning.skill.name} ({hm.room(hm.current_room).name})"
        return b


class HospitalController(TreeController):
    """The hospital controller: the tree above in the generic tree controller, with the hospital's hooks.

    ``map_dir`` (optional): where the map is saved when the robot has parked
    (``HospitalRoom.json`` and ``map.png``). ``hint``: what the object search
    is told (None: the configuration's ``search.hint``). ``prior_map``: a
    second program: a saved map as the only memory, the robot starting at
    ``start_pose`` in its frame (the parked pose, or its origin), the search
    all that is left to do.
    """

    def __init__(self, config: ControllerConfig, map_dir: str | Path | None = None, hint: str | dict | None = None,
                 prior_map: SavedMap | None = None, start_pose: np.ndarray | None = None) -> None:
        origin = seed = None
        if prior_map is not None:
            hospital = model_from_saved(prior_map, config)
            hospital.reference = reference_of(prior_map, config.mapping.cell_m)
            here = np.zeros(2) if start_pose is None else start_pose[:2]
            hospital.current_room = hospital.nearest_room(here)
            origin = np.zeros(3) if start_pose is None else np.asarray(start_pose, float)

            def seed(localiser: CornerLocaliser) -> None:
                seed_landmarks(localiser, prior_map, config)
        else:
            hospital = new_hospital_model(config)
        self.hospital = hospital
        self.hospital_task = HospitalTask(config, hospital, Path(map_dir) if map_dir is not None else None,
                                          frozen=prior_map is not None)
        perception = hospital_perception(config)

        def perceive(laser: LaserData, _cfg: object) -> Features:
            from pico_bt.perception.pipeline import extract_features
            return extract_features(laser, perception)

        super().__init__(config, lambda cfg, wm, plan, order: build_tree(cfg, wm, plan, order, hospital, hint),
                         task=self.hospital_task, origin=origin, seed_localiser=seed, perceive=perceive)
        self.planning: HospitalPlanning = self.root.planning
        self.hospital_task.planning = self.planning

    @property
    def saved_map(self) -> dict | None:
        """The map as saved on parking (HospitalRoom.json's content), None before."""
        return self.hospital_task.saved_map

    @property
    def hospital_monitor(self) -> HospitalMonitor:
        return self.hospital_task.hospital_monitor

    @property
    def planning_log(self) -> list[tuple[float, str]]:
        """(time [s], what was decided and why): the planning's and the monitoring's log."""
        return self.hospital.log


def build_controller(config: ControllerConfig, map_dir: str | Path | None = None, hint: str | dict | None = None,
                     prior_map: SavedMap | None = None, start_pose: np.ndarray | None = None) -> HospitalController:
    """The hospital controller (see :class:`HospitalController`)."""
    return HospitalController(config, map_dir=map_dir, hint=hint, prior_map=prior_map, start_pose=start_pose)
