"""The escape room: the default strategy's planning and wall following, and the 2018 seed's wall follower."""
from __future__ import annotations

import math
from dataclasses import dataclass

from pico_bt.common.params import param
from pico_bt.robot.config import PICO_MAX_ROTATION_RAD_S, PICO_MAX_TRANSLATION_M_S


@dataclass
class EscapeConfig:
    """The escape-room planning machine."""

    scan_rotate_rad_s: float = param(1.2, "rad/s", "rotation speed while scanning the room", lo=0.05,
                                     hi=PICO_MAX_ROTATION_RAD_S)
    scan_turn_rad: float = param(4.0, "rad", "turn after which Scan gives up (the laser sees 4 rad)",
                                 lo=0.5)
    entry_offset_m: float = param(0.45, "m", "entry set-point: this far in front of the gap, room side", lo=0.0)
    entry_reached_m: float = param(0.2, "m", "closer than this to the entry point starts the corridor", lo=0.01)
    corridor_lookahead_m: float = param(1.2, "m", "Traverse_Corridor: set-point this far ahead on the centre "
                                        "line of the side walls seen now", lo=0.2)
    corridor_axis_tol_rad: float = param(0.9, "rad", "a side wall runs within this of the corridor's direction "
                                         "as last measured (a corridor that turns is followed bend by bend)",
                                         lo=0.0, hi=1.5)
    corridor_wall_min_m: float = param(0.3, "m", "shortest fitted segment that counts as a corridor side wall",
                                       lo=0.05)
    corridor_side_m: float = param(1.5, "m", "side walls whose line passes farther than this from the robot "
                                   "do not count (the widest corridor is 1.5 m)", lo=0.1)
    corridor_max_width_m: float = param(1.7, "m", "walls on both sides at most this far apart make a corridor "
                                        "(the widest legal one, 1.5 m, and a margin; a room is 2 m or more)",
                                        lo=0.5)
    out_side_m: float = param(1.5, "m", "out of the corridor: no scan point within this to either side ...",
                              lo=0.3)
    out_ahead_m: float = param(1.5, "m", "... nor within this ahead (from out_behind_m behind the robot) ...",
                               lo=0.0)
    out_behind_m: float = param(0.3, "m", "... counted from this far behind the robot's centre", lo=0.0)
    out_hold_s: float = param(0.5, "s", "... for this long, with at least half the last scan's beams known "
                              "(readings or no-returns): only then is the robot out, and stops", lo=0.0)
    dead_end_m: float = param(0.45, "m", "a fitted wall across the corridor closer than this ahead: dead end",
                              lo=0.0)
    dead_end_angle_rad: float = param(0.5, "rad", "a wall 'across' the corridor: its direction within this of "
                                      "square to the corridor axis", lo=0.0, hi=math.pi / 2)
    dead_end_hold_s: float = param(0.5, "s", "the wall across must be seen this long before the exit is "
                                   "rejected (rejection is final: no single scan decides it)", lo=0.0)
    vantage_step_m: float = param(1.5, "m", "Go_To_Vantage_Point: longest drive to a new vantage point", lo=0.1)
    vantage_wall_m: float = param(0.7, "m", "Go_To_Vantage_Point: stay this far from the wall ahead", lo=0.2)
    vantage_timeout_s: float = param(10.0, "s", "Go_To_Vantage_Point gives up on a vantage point after this",
                                     lo=0.5)
    scan_memory_points: int = param(50, "points", "points kept from each scan while scanning, to choose the "
                                    "next vantage point", lo=4)
    follow_after_scans: int = param(2, "-", "Follow_Wall after this many Scans found no exit (the start and "
                                    "each vantage point count one)", lo=1)
    follow_side: str = param("right", "-", "Follow_Wall keeps the followed wall on this side",
                             choices=("right", "left"))
    follow_distance_m: float = param(0.5, "m", "Follow_Wall: set distance to the followed wall", lo=0.25)
    follow_lookahead_m: float = param(1.0, "m", "Follow_Wall: set-point this far ahead along the wall", lo=0.1)
    follow_corner_m: float = param(1.2, "m", "Follow_Wall: a wall this close ahead on the path is an inward "
                                   "corner: follow it next", lo=0.1)
    follow_min_wall_m: float = param(0.3, "m", "Follow_Wall: shortest fitted segment that counts as a wall",
                                     lo=0.0)
    follow_passage_min_m: float = param(0.4, "m", "Follow_Wall: a wall this close to the followed one leaves "
                                        "no way between (it meets it); farther, the free space between is a "
                                        "passage whose middle is kept when narrower than twice the set "
                                        "distance (the narrowest legal exit is 0.5 m; its posts are seen a few cm off)", lo=0.0)
    follow_wall_tol_m: float = param(0.08, "m", "Follow_Wall: within this of the followed wall's line is on "
                                     "it (its continuation, its own corner wall)", lo=0.0)
    follow_passage_behind_m: float = param(0.3, "m", "Follow_Wall: walls are placed against the followed one "
                                           "from this far behind the robot to follow_corner_m + "
                                           "follow_lookahead_m ahead", lo=0.0)
    follow_max_turn_rad: float = param(2.0, "rad", "Follow_Wall: a wall whose direction turns more than this "
                                       "from the current one is not taken (no turning back)", lo=0.0, hi=math.pi)
    follow_keep_rad: float = param(0.35, "rad", "Follow_Wall: a wall within this of the current direction that "
                                   "still runs on ahead is kept, even with another wall nearer", lo=0.0,
                                   hi=math.pi / 2)
    follow_pivot_rad: float = param(0.8, "rad", "Follow_Wall, outward corner: the set-point leads the robot by "
                                    "this angle on the circle of set distance about the wall's end", lo=0.05,
                                    hi=math.pi / 2)
    follow_budget_s: float = param(60.0, "s", "Follow_Wall scans again after this long", lo=1.0)
    follow_budget_m: float = param(25.0, "m", "Follow_Wall scans again after driving this far", lo=0.5)

    def validate(self) -> str | None:
        if self.follow_corner_m <= self.follow_distance_m:
            return "follow_corner_m must exceed follow_distance_m"
        return None

@dataclass
class SeedConfig:
    """The 2018 seed wall follower's constants (config.h): three beam sectors and two circles."""

    robot_size_m: float = param(0.2, "m", "ROBOT_SIZE: circle that just encloses PICO", lo=0.01)
    min_distance_wall_m: float = param(0.25, "m", "MIN_DISTANCE_WALL: a sector is TRUE inside this circle",
                                       lo=0.01)
    rate_hz: float = param(20.0, "Hz", "FREQ: scan and planning rate", lo=1.0, hi=100.0)
    # FORWARD_SPEED and ROTATE_SPEED were set by experiment, the sectors are not given: the readings that
    # reproduce what the group reported (fsm/seed.py says why each).
    forward_speed_m_s: float = param(0.1, "m/s", "FORWARD_SPEED", lo=0.01, hi=PICO_MAX_TRANSLATION_M_S)
    rotate_speed_rad_s: float = param(0.6, "rad/s", "ROTATE_SPEED", lo=0.01, hi=PICO_MAX_ROTATION_RAD_S)
    right_sector_rad: list = param([-(math.pi / 2 + 0.1), -1.0], "rad", "right beam range [from, to)")
    front_sector_rad: list = param([-1.0, 1.0], "rad", "front beam range [from, to]")
    left_sector_rad: list = param([1.0, math.pi / 2 + 0.1], "rad", "left beam range (from, to]")

    def validate(self) -> str | None:
        if self.min_distance_wall_m <= self.robot_size_m:
            return "min_distance_wall_m must exceed robot_size_m"
        sectors = (self.right_sector_rad, self.front_sector_rad, self.left_sector_rad)
        if any(len(s) != 2 or not s[0] < s[1] for s in sectors):
            return "each sector must be [from, to] with from < to"
        return None
