"""Seeded world generators for the 2018 challenges, and the checks that a world keeps the rules.

* :mod:`sim.generate.escape`: escape rooms (:func:`generate_escape_room`, :func:`check_escape_room`);
* :mod:`sim.generate.hospital`: hospitals (:func:`generate_hospital`, :func:`check_hospital`), empty or furnished;
* :mod:`sim.generate.furniture`: the furnished style's furniture, in the plan frame;
* :mod:`sim.generate.survey`: check_hospital over many seeds of both styles (``python -m sim.generate.survey``);
* :mod:`sim.generate.checks`: the grid checks both use (leaks, passability).
"""
from sim.generate.checks import CheckConfig, Grid
from sim.generate.escape import EscapeRoomRules, build_escape_room, check_escape_room, generate_escape_room
from sim.generate.hospital import (DoorSpec, HospitalRules, RectRoom, build_hospital, check_hospital,
                                   generate_hospital)

__all__ = ["CheckConfig", "Grid", "EscapeRoomRules", "build_escape_room", "check_escape_room",
           "generate_escape_room", "DoorSpec", "HospitalRules", "RectRoom", "build_hospital", "check_hospital",
           "generate_hospital"]
