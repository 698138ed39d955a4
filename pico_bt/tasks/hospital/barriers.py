"""Openings that are not doors (yet), as barrier lines: what room regions and planned paths must not cross.

Pure functions of the hospital model and the tracked openings (odometry frame, metres); the monitoring
bounds room regions with them and the skills plan paths with them.
"""
from __future__ import annotations

import numpy as np

from pico_bt.tasks.hospital.config import HospitalConfig
from pico_bt.tasks.hospital.model import HALLWAY, HospitalModel
from pico_bt.worldmodel.openings import ExitCandidate


def hallway_refuses(hm: HospitalModel, c: ExitCandidate, cfg: HospitalConfig) -> bool:
    """In the hallway (with ``hallway_door_two_posts``), an opening not confirmed by its sightings with a
    post on both sides is no door to be: with ``room_door_one_post`` one-post openings are tracked while the
    robot is in a room, and seen from there through its door the bend of an L hallway is one. Unless the map
    has shown a room behind it (``hm.corner_doors``: a door at a corner of the hallway,
    :mod:`pico_bt.tasks.hospital.monitoring.corners`)."""
    return hm.current_room == HALLWAY and cfg.hallway_door_two_posts and not c.two_posts_confirmed \
        and c.ident not in hm.corner_doors


def opening_barriers(hm: HospitalModel, openings: list[ExitCandidate], cfg: HospitalConfig) -> np.ndarray:
    """Every tracked opening of door width that is not a door (yet), as a barrier line (B, 4) [m], stretched
    ``door_barrier_extend_m`` past its posts: space behind one may be another room (not in the hallway for
    an opening it refuses, :func:`hallway_refuses`, nor one the map showed to be no door: found so already, or
    beside furniture, ``hm.solid_openings``, nor one beyond which lies a door passed from the room,
    ``hm.cut_openings``)."""
    known = {d.opening for d in hm.doors}
    rows = []
    for c in openings:
        if c.ident in known or c.rejected or not cfg.door_min_width_m <= c.width <= cfg.door_max_width_m:
            continue
        if hallway_refuses(hm, c, cfg) or hm.near_no_door(c.midpoint, cfg.door_associate_m) or \
                c.ident in hm.solid_openings or c.ident in hm.cut_openings:
            continue
        u = (c.b - c.a) / max(c.width, 1e-9)
        rows.append(np.concatenate([c.a - cfg.door_barrier_extend_m * u, c.b + cfg.door_barrier_extend_m * u]))
    return np.array(rows).reshape(-1, 4)
