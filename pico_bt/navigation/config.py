"""Every tunable of path planning on the robot's own map."""
from __future__ import annotations

from dataclasses import dataclass

from pico_bt.common.params import param


@dataclass
class NavigationConfig:
    """The grid planner (:mod:`pico_bt.navigation.planner`) and the path follower (:mod:`pico_bt.tasks.hospital.skills.goto`)."""

    cell_m: float = param(0.1, "m", "side of a planning cell (a whole number of map cells)", lo=0.02, hi=1.0)
    min_clearance_m: float = param(0.25, "m", "a planned path keeps the robot's centre at least this far from "
                                   "anything not known free (the footprint is 0.2 m)", lo=0.05)
    preferred_clearance_m: float = param(0.5, "m", "below this clearance a planning cell costs more: paths keep "
                                         "to the middle of free space", lo=0.05)
    clearance_cost: float = param(4.0, "-", "extra cost per metre of a cell with no spare clearance, "
                                  "falling linearly to 0 at preferred_clearance_m", lo=0.0)
    margin_m: float = param(1.0, "m", "the planning window reaches this far beyond the start, the goal and "
                            "the region it plans in", lo=0.0)
    waypoint_reached_m: float = param(0.25, "m", "a waypoint on the way is passed when the robot is this close",
                                      lo=0.01)
    goal_reached_m: float = param(0.12, "m", "the goal of a path is reached this close", lo=0.01)
    replan_s: float = param(1.5, "s", "a path is planned again after this long (the map grows)", lo=0.1)
    timeout_per_m_s: float = param(6.0, "s/m", "a drive gives up after this long per metre of its first plan "
                                   "(plus goto_timeout_min_s)", lo=0.5)
    timeout_min_s: float = param(10.0, "s", "shortest time a drive is given", lo=1.0)
