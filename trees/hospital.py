"""The hospital task tree (``--strategy default``).

::

    Hospital (Parallel: every child every tick, in order)
    +-- Decide (Selector: the first branch that holds the robot wins)
    |   +-- Sensor Watchdog         stale or sparse scan -> stop
    |   +-- Recover From Standstill (Sequence, memory)
    |   |   +-- Is Standing Still?  no sensible motion for standstill_window_s
    |   |   +-- BackUp              move away from the nearest wall
    |   |   +-- Spin                rotate in place
    |   +-- Hospital (Selector)
    |       +-- Find Object (Sequence)
    |       |   +-- Is Parked?      the map is saved: the object search is the task
    |       |   +-- Plan Search     step the planning machine (fsm.hospital: Object_Detection)
    |       |   +-- Drive           drive request -> command (pico_bt.control.drive)
    |       +-- Explore, Map And Park (Sequence)
    |           +-- Plan Exploration  step the planning machine (Initialize ... Parking)
    |           +-- Drive
    +-- Safety Guard                filters whatever command was chosen

Both task branches step the one planning machine (only one runs in a tick):
the tree decides which task it is, the machine what to do about it.

The safety guard is last, so it always has the final word on the command.
Each tick, before the tree, the controller's monitoring step
(:class:`pico_bt.tasks.hospital.monitoring.monitor.HospitalMonitor`) turns the newest scan
into the map, the rooms and the doors the machine reads.
"""
from __future__ import annotations

import itertools
from pathlib import Path
from typing import Callable

import numpy as np
import py_trees
from py_trees.common import Access

from fsm.hospital import HospitalPlanner
from pico_bt.config import ControllerConfig
from pico_bt.controller import TreeController
from pico_bt.localisation.ekf import CornerLocaliser
from pico_bt.mapping.grid import OccupancyGrid
from pico_bt.mapping.walls import WallMap
from pico_bt.navigation.planner import Planner
from pico_bt.perception.types import Gaps
from pico_bt.robot.io import Beliefs
from pico_bt.tasks.hospital.mapfile.restore import model_from_saved, seed_landmarks
from pico_bt.tasks.hospital.mapfile.save import SavedMap, reference_of
from pico_bt.tasks.hospital.model import HALLWAY, HospitalModel
from pico_bt.tasks.hospital.monitoring.monitor import HospitalMonitor
from pico_bt.worldmodel.core import WorldModel
from trees.behaviours import (
    HOSPITAL_KEY,
    WORLD_MODEL_KEY,
    BackUp,
    Drive,
    IsParked,
    IsStandingStill,
    PlanHospital,
    SafetyGuard,
    SensorWatchdog,
    Spin,
)

_instances = itertools.count()

#: planning states in which standing still is the task, not a fault
DONE_STATES = ("Finished",)


def two_post_gaps(gaps: Gaps) -> np.ndarray:
    """Which gaps have a post on both sides (:meth:`Gaps.two_posts`): in the hallway only these are openings,
    in rooms too unless ``room_door_one_post`` (see ``HospitalConfig``)."""
    return gaps.two_posts()


def new_hospital_model(config: ControllerConfig) -> HospitalModel:
    """An empty hospital model: an unknown map of the size the configuration gives."""
    return HospitalModel(OccupancyGrid(config.mapping), WallMap(config.mapping))


def build_tree(config: ControllerConfig, world_model: WorldModel, hospital: HospitalModel | None = None,
               on_map_done: Callable[[], None] | None = None, planners: list | None = None,
               hint: str | dict | None = None) -> py_trees.behaviour.Behaviour:
    """The hospital tree over ``world_model`` and ``hospital`` (a fresh one if None), on the blackboard in a
    namespace of its own. ``planners`` (optional) receives the planning machine's model once it is set up."""
    hospital = hospital if hospital is not None else new_hospital_model(config)
    ns = f"/hospital_{next(_instances)}"
    writer = py_trees.blackboard.Client(name="Hospital", namespace=ns)
    writer.register_key(key=WORLD_MODEL_KEY, access=Access.WRITE)
    writer.register_key(key=HOSPITAL_KEY, access=Access.WRITE)
    writer.world_model = world_model
    writer.hospital = hospital
    path_planner = Planner(hospital.grid, config.navigation)

    made: list[HospitalPlanner] = []

    def make_planner(wm: WorldModel, hm: HospitalModel) -> HospitalPlanner:
        """The one planning machine of this tree (made at the first call, shared by both branches)."""
        if not made:
            made.append(HospitalPlanner(wm, hm, path_planner, config, on_map_done, hint))
            if planners is not None:
                planners.append(made[0])
        return made[0]

    recover = py_trees.composites.Sequence("Recover From Standstill", memory=True, children=[
        IsStandingStill("Is Standing Still?", ns, config, done_states=DONE_STATES),
        BackUp("BackUp", ns, config),
        Spin("Spin", ns, config),
    ])
    # both task branches step the one planning machine; only one of them runs in a tick
    find = py_trees.composites.Sequence("Find Object", memory=False, children=[
        IsParked("Is Parked?", ns, config),
        PlanHospital("Plan Search", ns, config, make_planner),
        Drive("Drive", ns, config),
    ])
    explore = py_trees.composites.Sequence("Explore, Map And Park", memory=False, children=[
        PlanHospital("Plan Exploration", ns, config, make_planner),
        Drive("Drive", ns, config),
    ])
    task = py_trees.composites.Selector("Hospital", memory=False, children=[find, explore])
    decide = py_trees.composites.Selector("Decide", memory=False, children=[
        SensorWatchdog("Sensor Watchdog", ns, config),
        recover,
        task,
    ])
    root = py_trees.composites.Parallel(
        "Hospital Task", policy=py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=False),
        children=[decide, SafetyGuard("Safety Guard", ns, config)])
    root.blackboard_writer = writer
    root.blackboard_keys = [f"{ns}/{WORLD_MODEL_KEY}", f"{ns}/{HOSPITAL_KEY}"]
    return root


class HospitalController(TreeController):
    """The hospital controller: the tree above, with the monitoring step and the map it builds.

    ``map_dir`` (optional): where the map is saved when the robot has parked
    (``HospitalRoom.json`` and ``map.png``). ``hint``: what the object search
    is told (None: the configuration's ``search.hint``). ``prior_map``: a
    second program: a saved map as the only memory, the robot starting at
    ``start_pose`` in its frame (the parked pose, or its origin), the search
    all that is left to do.
    """

    def __init__(self, config: ControllerConfig, map_dir: str | Path | None = None, hint: str | dict | None = None,
                 prior_map: SavedMap | None = None, start_pose: np.ndarray | None = None) -> None:
        localiser = CornerLocaliser(config.estimation) if config.estimation.enabled else None
        wm = WorldModel(cfg=config.worldmodel, watchdog=config.watchdog, localiser=localiser)
        if prior_map is not None:
            self.hospital = model_from_saved(prior_map, config)
            self.hospital.reference = reference_of(prior_map, config.mapping.cell_m)
            self.hospital.current_room = self.hospital.nearest_room(np.zeros(2) if start_pose is None else start_pose[:2])
            wm.origin = np.zeros(3) if start_pose is None else np.asarray(start_pose, float)
            if localiser is not None:
                seed_landmarks(localiser, prior_map, config)
        else:
            self.hospital = new_hospital_model(config)
        hc = config.hospital
        if hc.hallway_door_two_posts and hc.room_door_one_post:
            hm = self.hospital
            wm.gap_filter = lambda gaps: two_post_gaps(gaps) | (hm.current_room != HALLWAY)
        elif hc.hallway_door_two_posts:
            wm.gap_filter = two_post_gaps
        self.hospital_monitor = HospitalMonitor(self.hospital, config.hospital, config.mapping, config.search,
                                                config.safety.fov_half_rad)
        self.hospital_monitor.frozen = prior_map is not None
        self.map_dir = Path(map_dir) if map_dir is not None else None
        self.planners: list[HospitalPlanner] = []
        self.saved_map: dict | None = None       # the map as saved on parking (HospitalRoom.json's content)
        super().__init__(config, lambda cfg, w: build_tree(cfg, w, self.hospital, self._map_done, self.planners, hint),
                         monitor=self.hospital_monitor.update, world_model=wm)

    @property
    def planner(self) -> HospitalPlanner | None:
        return self.planners[0] if self.planners else None

    def _map_done(self) -> None:
        """Parked (or parking given up): the map is final; keep it as saved (and write it, if there is a place)."""
        from pico_bt.tasks.hospital.mapfile.save import map_dict, save_map, saved_map_from_dict

        self.hospital_monitor.frozen = True
        self.saved_map = map_dict(self.hospital, self.world_model, self.config)
        self.hospital.reference = reference_of(saved_map_from_dict(self.saved_map), self.config.mapping.cell_m)
        if self.map_dir is not None:
            self.hospital.map_file = str(save_map(self.hospital, self.world_model, self.config, self.map_dir))

    def beliefs(self) -> Beliefs:
        """The tree controller's beliefs plus the map: merged walls, doors with their entry and exit points,
        rooms and the frontiers of the current room (start frame)."""
        b = super().beliefs()
        hm, hc = self.hospital, self.config.hospital
        b.map_walls = hm.walls.walls()
        if hm.doors:
            b.doors = np.array([[*d.a, *d.b] for d in hm.doors])
            b.door_points = np.array([[*d.entry(hc.entry_offset_m), *d.exit(hc.exit_offset_m)] for d in hm.doors])
        b.rooms = [(r.name, (float(r.seed[0]), float(r.seed[1])), r.explored) for r in hm.rooms]
        room = hm.room(hm.current_room) if hm.rooms else None
        if room is not None and room.frontiers:
            b.frontiers = np.asarray(room.frontiers, float)
        best = hm.objects.best() if hm.objects is not None else None
        if best is not None:
            b.object_xy = (float(best.xy[0]), float(best.xy[1]))
        b.gaps = np.zeros((0, 4))
        if self.planner is not None and self.planner.skill is not None:
            b.state = f"{b.state} / {self.planner.skill.name} ({hm.room(hm.current_room).name})"
        return b


def build_controller(config: ControllerConfig, map_dir: str | Path | None = None, hint: str | dict | None = None,
                     prior_map: SavedMap | None = None, start_pose: np.ndarray | None = None) -> HospitalController:
    """The hospital controller (see :class:`HospitalController`)."""
    return HospitalController(config, map_dir=map_dir, hint=hint, prior_map=prior_map, start_pose=start_pose)

