"""Every tunable of the hospital task: door and room monitoring, exploration, parking and the object search."""
from __future__ import annotations

import math
from dataclasses import dataclass

from pico_bt.common.params import param


@dataclass
class HospitalConfig:
    """The hospital's monitoring (doors, rooms, explored flags) and planning machine (:mod:`fsm.hospital`)."""

    # --- doors --------------------------------------------------------------------------------
    door_min_width_m: float = param(0.42, "m", "narrowest confirmed opening that becomes a door", lo=0.0)
    door_max_width_m: float = param(1.65, "m", "widest confirmed opening that becomes a door", lo=0.0)
    hallway_door_two_posts: bool = param(True, "-", "in the hallway a door is an opening with a wall end on both "
                                         "sides: an opening where one side is a wall that goes on looks exactly "
                                         "like the bend of an L hallway (in a room, a rectangle, it is a door flush "
                                         "with a corner)")
    room_door_one_post: bool = param(True, "-", "in a room (not the hallway) an opening bounded by one wall end "
                                     "and a wall that goes on (a door flush with a room corner) is a door too; "
                                     "off: such doors are lost (hand-made hospital-flush-doors); it relies on "
                                     "seal_regions_with_walls and the hallway's two-post rule, without which "
                                     "openings seen from a doorway were taken for doors of the wrong room")
    seal_regions_with_walls: bool = param(True, "-", "a room's region (its frontiers, the room a new door "
                                          "belongs to) is bounded by the merged walls as well as by the doors: a "
                                          "thin wall worn to free cells in the grid (at a corner where two rooms' "
                                          "walls meet) lets a room's region leak into the hallway, and with "
                                          "room_door_one_post an opening there became a door of that room "
                                          "(generated seed 0)")
    door_associate_m: float = param(0.45, "m", "an opening whose midpoint is this close to a door's is that door "
                                    "(seen again, maybe from its other side)", lo=0.01)
    door_smoothing: float = param(0.2, "-", "weight of a new sighting in a door's posts (0..1)", lo=0.0, hi=1.0)
    door_line_wall_m: float = param(0.2, "m", "an opening whose line runs this far on a merged wall (its ends' "
                                    "post_probe_near_m aside) was seen across a wall the map holds (a grazing "
                                    "view, a cabinet's shadow): it moves no door's posts and makes no door",
                                    lo=0.0)
    door_side_probe_m: float = param(0.3, "m", "a door belongs to the room the point this far before it (on "
                                     "the robot's side) lies in", lo=0.05)
    entry_offset_m: float = param(0.45, "m", "entry point: this far before the door's midpoint, along its normal",
                                  lo=0.25)
    exit_offset_m: float = param(0.6, "m", "exit point: this far past the door's midpoint, along its normal",
                                 lo=0.25)
    furniture: bool = param(True, "-", "tell furniture from the building: closed boxes in the map, and openings "
                            "that are no doors (pico_bt.tasks.hospital.monitoring.furniture)")
    furniture_min_side_m: float = param(0.25, "m", "a closed box is at least this across (smaller closed pockets "
                                        "are where walls meet)", lo=0.05)
    furniture_max_side_m: float = param(1.6, "m", "... and at most this (furniture is 0.3-1.2 m a side; a larger "
                                        "closed pocket is not taken for furniture)", lo=0.1)
    furniture_leak_cells: int = param(4, "cells", "a closed box may touch free cells at this many of its cells "
                                      "(a face seen at a grazing angle keeps a hole or two); an area not entered "
                                      "yet touches them all along a door or a frontier", lo=0)
    furniture_free_around: float = param(0.3, "-", "share of the ring around a closed box that must be free: "
                                         "furniture stands in a room (a closed pocket among walls does not)",
                                         lo=0.0, hi=1.0)
    furniture_min_faces: int = param(2, "-", "a closed box shows at least this many faces: merged walls lying on "
                                     "it (one in a corner shows two, one against a wall three; a pocket that the "
                                     "building's own walls close, outside a notch of it, shows none)", lo=0)
    furniture_face_cells: int = param(2, "cells", "a box is its closed pocket grown by this many map cells: its "
                                      "faces", lo=0, hi=5)
    furniture_way_m: float = param(0.2, "m", "a way round a door at least this wide shows its two sides meet "
                                   "(narrower gaps are holes in walls seen at grazing angles)", lo=0.05)
    post_probe_near_m: float = param(0.1, "m", "an opening's end is probed for walls from this far from it "
                                     "(pico_bt.tasks.hospital.monitoring.posts)", lo=0.0)
    post_probe_far_m: float = param(0.26, "m", "... to this far: a face this long from a post into the far side "
                                    "makes it a solid's corner (furniture is at least 0.3 m a side; a door's "
                                    "jamb is as thick as its wall)", lo=0.05)
    post_wall_tolerance_m: float = param(0.06, "m", "a probe point this close to a merged wall lies on it",
                                         lo=0.01)
    solid_post_no_door: bool = param(True, "-", "a one-post opening whose post is a solid's corner (a wall runs "
                                     "from it into the far side: a cabinet, a convex corner of the building) is "
                                     "no door")
    doors_behind_openings: bool = param(True, "-", "the perception keeps an opening seen through a nearer one "
                                        "(perception.gap_behind_kept): a door at the hallway's far end, behind "
                                        "the gap between a cabinet and the wall across, is seen from along the "
                                        "hallway")
    hallway_corner_doors: bool = param(True, "-", "in the hallway a one-post opening is a door when the map "
                                       "shows a room behind it: its post no solid's corner, no wall on the "
                                       "perpendicular through it, and the far side's free space running on "
                                       "behind the post's wall (a door at a corner of the hallway; an L's bend "
                                       "has its second leg's inner wall there)")
    corner_edge_wall_m: float = param(1.5, "m", "a wall this long on the perpendicular through a one-post "
                                      "opening's post, on its far side, makes it an L's bend (the second leg's "
                                      "inner wall; a cabinet by a door's post has a face of 1.2 m at most)", lo=0.1)
    corner_post_wall_m: float = param(1.3, "m", "a one-post opening of the hallway whose post has a face running "
                                      "into the far side is a cabinet's gap when the post's own wall runs on less "
                                      "than this along it (a cabinet is 1.2 m a side at most)", lo=0.1)
    corner_behind_m: float = param(2.0, "m", "the room behind a one-post opening is looked for this far from its "
                                   "middle", lo=0.3)
    corner_behind_lateral_m: float = param(0.15, "m", "... this far past its post along its line, behind the "
                                           "post's wall", lo=0.05)
    corner_behind_cells: int = param(8, "cells", "... in at least this many free cells", lo=1)
    corner_view_m: float = param(0.6, "m", "an undecided one-post opening of the hallway is looked through from "
                                 "this far before it (a quarter of its width from its middle, away from its post), "
                                 "facing as far past its middle", lo=0.2)
    corner_close_view_m: float = param(0.3, "m", "... and, still undecided after that look, once more from this far "
                                       "before its middle, where the view through it fans out widest behind its "
                                       "post", lo=0.1)
    corner_door_checks: int = param(3, "-", "checks in a row that must show a room behind a one-post opening in "
                                    "the hallway before it is a door", lo=1)
    door_no_door_checks: int = param(3, "-", "checks in a row that must find an opening no door (its sides meet "
                                     "round it, or it is a niche) before the door is dropped", lo=1)
    door_barrier_extend_m: float = param(0.15, "m", "a door drawn as a barrier of its room reaches this far past "
                                         "each post into the wall, so no gap is left at the jambs", lo=0.0)
    exit_clearance_m: float = param(0.1, "m", "crossing a door, the robot stops with its footprint this far short "
                                    "of the first occupied cell or other door's line on the door's axis, if "
                                    "that is nearer than exit_offset_m", lo=0.0)
    exit_min_m: float = param(0.25, "m", "... but goes at least this far past the door line", lo=0.05)
    entry_search_m: float = param(0.3, "m", "a door's entry point the planner cannot reach moves to the nearest "
                                  "reachable place this close to it", lo=0.0)
    cross_lookahead_m: float = param(0.35, "m", "crossing a door, the set-point is this far ahead of the robot's "
                                     "projection on the door's axis (pulls it onto the axis)", lo=0.05)
    cross_align_rad: float = param(0.25, "rad", "before crossing, the heading is turned to within this of the "
                                   "door's normal (the laser then sees both posts)", lo=0.01, hi=math.pi)
    cross_speed_m_s: float = param(0.3, "m/s", "speed cap while crossing a door", lo=0.05, hi=0.5)
    cross_timeout_s: float = param(20.0, "s", "a door crossing gives up after this long", lo=1.0)
    # --- rooms and exploration ---------------------------------------------------------------
    look_turn_rad: float = param(2.6, "rad", "a look-around turns this far (the laser sees 4 rad: 2 pi - 4 = "
                                 "2.28 rad completes the circle)", lo=0.1, hi=2 * math.pi)
    look_rate_rad_s: float = param(1.0, "rad/s", "turn rate while looking around", lo=0.05, hi=1.2)
    frontier_min_cells: int = param(8, "cells", "a frontier (free cells of the room next to unknown ones) "
                                    "smaller than this is noise, not unexplored space", lo=1)
    frontier_view_m: float = param(1.2, "m", "to look at a frontier, the robot goes to a free point about this "
                                   "far from it", lo=0.2)
    frontier_blacklist_m: float = param(0.6, "m", "a frontier still there after the robot looked at it from close "
                                        "by is given up, with every frontier this close to it", lo=0.05)
    frontier_close_view_m: float = param(0.3, "m", "a frontier still there after a look from frontier_view_m is "
                                         "looked at once more, from a free point about this far from it; as far "
                                         "as frontier_view_m or farther: no second look", lo=0.0)
    frontier_clearance_m: float = param(0.35, "m", "a viewpoint keeps at least this clearance", lo=0.2)
    frontier_sight_margin_m: float = param(0.15, "m", "a viewpoint sees its frontier when no occupied cell of the "
                                           "map lies on the line between them, but for this much at the "
                                           "frontier's end (the wall the frontier may run along)", lo=0.0)
    frontier_sight_checks: int = param(400, "cells", "the best-scoring viewpoints checked for a clear line of "
                                       "sight to the frontier; none clear, the best is taken as it is", lo=1)
    room_min_corners: int = param(3, "-", "a room hypothesis needs this many inward corners (the seed: three, "
                                  "as a door can take a corner's place)", lo=0)
    max_room_looks: int = param(4, "-", "frontier looks in one room before what is left is given up", lo=0)
    max_hallway_looks: int = param(8, "-", "... in the hallway (its corners, the furniture against its walls and "
                                   "the openings not decided yet hide more than a room's)", lo=0)
    door_attempts: int = param(2, "-", "a door the robot failed to pass this many times (facing or crossing it) "
                               "is given up", lo=1)
    door_no_path_attempts: int = param(6, "-", "a door no way to was found this many times is given up", lo=1)
    door_retry_s: float = param(8.0, "s", "after no way to a door was found, it is tried again this much later "
                                "(the map grows meanwhile)", lo=0.0)
    explore_budget_s: float = param(380.0, "s", "exploring longer than this parks with the map there is (the "
                                    "hospital's limit is 600 s, and the object search needs time too)", lo=1.0)
    # --- parking ------------------------------------------------------------------------------
    parking_speed_m_s: float = param(0.1, "m/s", "reversing speed into the parking wall (the rules want a slow "
                                     "touch)", lo=0.01, hi=0.25)
    parking_align_rad: float = param(0.05, "rad", "before reversing, the heading is turned to within this of "
                                     "the start heading (the wall was behind the start)", lo=0.005)
    parking_stand_off_m: float = param(0.45, "m", "the reverse starts this far (centre to wall) in front of the "
                                       "mapped parking wall", lo=0.25)
    parking_extra_m: float = param(0.3, "m", "reversing goes on at most this far past where the map says the "
                                   "wall is, waiting for the touch", lo=0.0)
    touch_window_s: float = param(0.4, "s", "reversing with (almost) no odometry progress for this long is the "
                                  "touch", lo=0.05)
    touch_progress_m: float = param(0.01, "m", "... less than this progress over the window", lo=0.0)
    parking_leave_m: float = param(0.08, "m", "after the touch, the robot drives this far straight ahead, off the "
                                   "wall, before anything turns or slides it (with the footprint on the wall, "
                                   "either scrapes it)", lo=0.0, hi=0.5)
    parking_attempts: int = param(3, "-", "tries at parking before the robot gives up on it", lo=1)
    parking_search_m: float = param(1.5, "m", "the parking wall is looked for in the map this far behind the "
                                    "start (the rules put it within 1 m)", lo=0.3)


@dataclass
class SearchConfig:
    """The object search (:class:`pico_bt.tasks.hospital.search.skill.Search`) and the object monitoring
    (:mod:`pico_bt.tasks.hospital.search.objects`)."""

    hint: str = param("", "-", "what the search is told: 'most-doors-from-hallway', 'room:NAME' (a room of the "
                      "saved map), or '' (nothing: every room, in the order that drives least)")
    tolerance_m: float = param(0.2, "m", "a scan point farther than this from every mapped wall, in a mapped "
                               "room, is not explained by the map", lo=0.02)
    gap_m: float = param(0.15, "m", "unexplained points farther apart than this (neighbours in beam order) "
                         "belong to different things", lo=0.01)
    min_points: int = param(5, "points", "an object sighting has at least this many unexplained points", lo=1)
    min_size_m: float = param(0.05, "m", "an object sighting spans at least this much", lo=0.0)
    max_size_m: float = param(1.0, "m", "... and at most this much (a wall the map lacks is longer)", lo=0.05)
    door_clearance_m: float = param(0.35, "m", "a sighting this close to a door line is the doorway, not an "
                                    "object", lo=0.0)
    associate_m: float = param(0.4, "m", "a sighting joins an object track whose centre is this close", lo=0.01)
    confirm_hits: int = param(5, "-", "sightings that confirm an object", lo=1)
    drop_misses: int = param(10, "-", "misses in a row (while in view) that drop an unconfirmed track", lo=1)
    view_range_m: float = param(5.0, "m", "a track nearer than this and in the field of view should be seen",
                                lo=0.1)
    stand_off_m: float = param(0.45, "m", "the robot stops about this far (centre to the object's surface) from "
                               "the object; the rules count 'close' within 0.8 m", lo=0.25)
    reach_m: float = param(0.65, "m", "... or, where that point cannot be reached, at the reachable place nearest "
                           "to the object's surface, if one is this close to it", lo=0.2)
    stand_off_refresh_m: float = param(0.15, "m", "... at a stand-off point recomputed from the object's latest "
                                       "seen surface; the drive there starts again when it moved more than this",
                                       lo=0.01)
    still_s: float = param(1.0, "s", "standing still this long before saying it found the object", lo=0.0)
    rounds: int = param(2, "-", "times every room is searched before the search gives up", lo=1)
    search_hallway_end: bool = param(True, "-", "after the rooms, each round also looks round at the hallway's "
                                     "far end (round an L's bend, or past an opening that was never a door)")
