"""Every tunable of the map the robot builds: the occupancy grid, the merged walls and the room nodes."""
from __future__ import annotations

import math
from dataclasses import dataclass

from pico_bt.common.params import param


@dataclass
class MappingConfig:
    """The occupancy grid (:mod:`pico_bt.mapping.grid`), the wall map (:mod:`pico_bt.mapping.walls`)
    and the room nodes, all in the start frame."""

    cell_m: float = param(0.05, "m", "side of one occupancy-grid cell", lo=0.01, hi=0.5)
    size_m: float = param(48.0, "m", "the grid is a square this wide centred on the start pose", lo=4.0, hi=400.0)
    max_range_m: float = param(6.0, "m", "readings farther than this are not mapped as walls (a small heading "
                               "error moves a far point a lot); they still mark free space up to this", lo=0.5)
    free_no_return_m: float = param(4.0, "m", "a beam with no return marks free space up to this range", lo=0.0)
    free_shrink_m: float = param(0.05, "m", "free space ends this much short of a reading, so the wall's own "
                                 "cell is never marked free", lo=0.0)
    hit_logodds: float = param(0.9, "-", "log-odds added to a cell a reading or a fitted wall falls in", lo=0.0)
    miss_logodds: float = param(0.4, "-", "log-odds taken from a cell a beam passes through", lo=0.0)
    clamp_logodds: float = param(4.0, "-", "log-odds are kept within +-this (the map can still change)", lo=0.1)
    occupied_logodds: float = param(0.6, "-", "a cell above this log-odds is occupied", lo=0.0)
    free_logodds: float = param(-0.6, "-", "a cell below this log-odds is free", hi=0.0)
    wall_min_length_m: float = param(0.25, "m", "a fitted wall shorter than this is not added to the wall map",
                                     lo=0.0)
    wall_max_rms_m: float = param(0.03, "m", "a fitted wall with a larger residual is not added", lo=0.001)
    wall_merge_angle_rad: float = param(math.radians(6.0), "rad", "two walls merge when their directions differ "
                                        "by less than this", lo=0.0, hi=math.pi / 2)
    wall_merge_offset_m: float = param(0.08, "m", "... and each lies within this of the other's line", lo=0.0)
    wall_merge_gap_m: float = param(0.25, "m", "... and the gap between them along the line is at most this "
                                    "(a door is wider, so its jambs stay apart)", lo=0.0)
    wall_min_sightings: int = param(3, "-", "a merged wall is mapped once this many scans have seen it", lo=1)
    wall_consolidate_scans: int = param(10, "scans", "every this many scans, walls that have grown into each "
                                        "other are merged", lo=1)
    node_associate_m: float = param(0.2, "m", "a corner node joins a room node of its kind this close", lo=0.01)
    node_min_weight: int = param(5, "-", "a room node is saved once it was seen this many times (its weight)",
                                 lo=1)
    open_node_inside_wall_m: float = param(0.1, "m", "an open node (a wall end) this close to a merged wall that "
                                           "goes on past it by as much on both sides is the end of a partial view, "
                                           "not of a wall: it is not saved", lo=0.0)
