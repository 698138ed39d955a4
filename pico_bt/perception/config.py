"""Every tunable of the perception pipeline, with its unit.

The defaults are starting values inspired by the 2018 design (a split
threshold that grows with range, door openings of 0.5-1.5 m, corner nodes at
wall intersections), chosen for the simulated PICO laser: 1000 beams,
0.004 rad apart, range 0.01-10 m, uniform noise of +-0.01 m. They are
starting points to tune, not truths.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from pico_bt.common.params import param


@dataclass
class PerceptionConfig:
    """Scan filtering, split-and-merge, corner nodes and gap (door) detection."""

    # --- scan_to_points: which beams are readings -----------------------------------------
    range_min_margin_m: float = param(
        0.0, "m", "a beam counts only if its range is at least range_min + this", lo=0.0)
    range_max_margin_m: float = param(
        0.01, "m", "a beam counts only if its range is at most range_max - this "
        "(later simulators report range_max for no return)", lo=0.0)
    self_hit_m: float = param(
        0.2, "m", "ranges below this are the robot seeing itself, not the world", lo=0.0, hi=1.0)
    edge_beams: int = param(
        5, "beams", "beams dropped at each end of the scan (the unreliable far ends)", lo=0, hi=250)
    edge_angle_margin_rad: float = param(
        0.0, "rad", "beams within this angle of either end of the scan are dropped too", lo=0.0, hi=1.0)

    beam_step_rule: str = param(
        "range", "-", "where the angle between beams comes from: 'range' (each message's count and range: "
        "(angle_max - angle_min) / (count - 1); PICO 2018 reports -2 to 1.996 over 1000 beams, the true "
        "0.004 rad, while its angle_increment says 4/999), 'increment' (the message's angle_increment) or "
        "'fixed' (beam_step_rad, whatever the message says)", choices=("range", "increment", "fixed"))
    beam_step_rad: float = param(
        0.004, "rad", "the angle between beams under beam_step_rule = 'fixed'", lo=1e-5, hi=0.1)

    # --- drop_outliers and bridging (unknown beams are not breaks) ------------------------
    drop_outliers: bool = param(
        True, "-", "a valid beam whose range agrees with neither neighbour (a spike) is dropped")
    outlier_residual_m: float = param(
        0.04, "m", "a valid beam between two neighbours on one surface is a spike when its range is off "
        "their chord by more than outlier_residual_m + outlier_residual_rel * r (keep it below the "
        "split threshold; the laser's own noise makes up to twice its amplitude)", lo=0.0)
    outlier_residual_rel: float = param(
        0.005, "-", "relative part of the outlier residual threshold (per metre of range)", lo=0.0)
    bridge_max_beams: int = param(
        3, "beams", "a run of at most this many unknown beams (NaN, dropped spikes) inside a wall "
        "is bridged, not a break; also how far the outlier test looks past them for a neighbour", lo=0)

    # --- split_and_merge --------------------------------------------------------------------
    jump_abs_m: float = param(
        0.15, "m", "a range jump between neighbouring beams breaks a run when "
        "|dr| > jump_abs_m + jump_rel * min(r)", lo=0.0)
    jump_rel: float = param(
        0.05, "-", "relative part of the range-jump threshold (per metre of range)", lo=0.0)
    split_base_m: float = param(
        0.03, "m", "split threshold at zero range: a run splits where a point lies farther "
        "than split_base_m + split_per_m * range from its chord", lo=0.0)
    split_per_m: float = param(
        0.01, "m/m", "growth of the split threshold with the range of the farthest point "
        "(beams spread with distance)", lo=0.0)
    min_points: int = param(
        8, "points", "a segment needs at least this many valid points", lo=2)
    min_length_m: float = param(
        0.15, "m", "a segment shorter than this is dropped", lo=0.0)
    merge_angle_rad: float = param(
        math.radians(4.0), "rad", "neighbouring segments merge when their normals differ by less", lo=0.0)
    merge_offset_m: float = param(
        0.05, "m", "... and their line offsets differ by less", lo=0.0)
    merge_gap_m: float = param(
        0.25, "m", "... and the gap between their facing ends is at most this", lo=0.0)

    # --- find_nodes -------------------------------------------------------------------------
    corner_max_gap_m: float = param(
        0.2, "m", "two neighbouring segments form a corner when both their facing ends lie "
        "within this of the lines' intersection", lo=0.0)
    corner_angle_min_rad: float = param(
        math.radians(60.0), "rad", "smallest angle between the two walls at a corner", lo=0.0, hi=math.pi)
    corner_angle_max_rad: float = param(
        math.radians(120.0), "rad", "largest angle between the two walls at a corner", lo=0.0, hi=math.pi)

    # --- find_gaps --------------------------------------------------------------------------
    gap_width_min_m: float = param(0.5, "m", "narrowest opening reported as a gap (door, exit)", lo=0.0)
    gap_width_max_m: float = param(1.5, "m", "widest opening reported as a gap", lo=0.0)
    gap_width_tol_m: float = param(
        0.1, "m", "tolerance on both width limits (post positions are a beam or so off)", lo=0.0)
    gap_depth_m: float = param(
        0.3, "m", "a beam between the posts sees 'through' the gap when it travels at least this far "
        "beyond the post-to-post line (and ends more than gap_block_tol_m behind it), or gets no return; "
        "measured along the beam, so an opening seen at a grazing angle, whose beams hit the corridor "
        "wall just behind its mouth, still counts", lo=0.0)
    gap_open_fraction: float = param(
        0.25, "-", "fraction of the beams between the posts that must see through the gap "
        "(seen obliquely, most beams through a narrow exit hit the corridor wall near its mouth)",
        lo=0.0, hi=1.0)
    gap_block_tol_m: float = param(
        0.05, "m", "a valid beam between the posts ending more than this in front of the "
        "post-to-post line means something blocks the opening", lo=0.0)
    gap_align_rad: float = param(
        math.radians(20.0), "rad", "each post must end a wall within this angle of the post-to-post "
        "line (a door sits in a wall)", lo=0.0, hi=math.pi / 2)
    gap_inline_m: float = param(
        0.15, "m", "... and the other post must lie within this of that wall's line", lo=0.0)
    gap_behind_kept: bool = param(
        False, "-", "an opening seen through a nearer one (both its posts gap_behind_m or more beyond the "
        "nearer one's line) is kept too; off, the nearer one alone (the escape room: a corridor's mouth, not "
        "its far end). The hospital sets it from hospital.doors_behind_openings")
    gap_behind_m: float = param(
        0.1, "m", "... an opening this far or more beyond a nearer one's line is seen through it", lo=0.0)
    gap_min_beams: int = param(
        3, "beams", "an opening must span at least this many beams between its posts", lo=1)
    gap_wall_min_m: float = param(
        0.3, "m", "an opening bounded by one post and a wall that continues: the post's wall must be at "
        "least this long for its line to be carried across the opening", lo=0.0)
    gap_hidden_max_m: float = param(
        0.4, "m", "... the opening may run on beyond the edge of the field of view by at most this (shorter "
        "than the narrowest door with its tolerance, so no far post with a door beside it hides there)",
        lo=0.0)
    gap_cross_min_rad: float = param(
        math.radians(45.0), "rad", "... and the wall that continues must cross that line at least at this "
        "angle (a wall along the line is the same wall, not the other side of an opening)",
        lo=0.0, hi=math.pi / 2)

    def validate(self) -> str | None:
        """Cross-field checks: the windows must be windows."""
        if self.corner_angle_min_rad > self.corner_angle_max_rad:
            return "corner_angle_min_rad must not exceed corner_angle_max_rad"
        if self.gap_width_min_m > self.gap_width_max_m:
            return "gap_width_min_m must not exceed gap_width_max_m"
        return None
