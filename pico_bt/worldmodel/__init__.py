"""The world model: what the controller knows, kept in the odometry (start) frame.

* :mod:`pico_bt.worldmodel.core`: :class:`WorldModel`, the beliefs (pose, the newest features, the
  sensors' freshness, the progress log), on the blackboard for the tree;
* :mod:`pico_bt.worldmodel.openings`: gaps tracked over scans (exit and door hypotheses);
* :mod:`pico_bt.worldmodel.unseen`: points seen before, kept while out of the laser's view (for the guard).
"""
from pico_bt.common.frames import odom_to_robot, robot_to_odom, rotation, wrap_angle
from pico_bt.worldmodel.core import Clearances, WorldModel, clearances
from pico_bt.worldmodel.openings import ExitCandidate, candidate_visible, gap_arrays_to_odom, track_gaps

__all__ = ["Clearances", "ExitCandidate", "WorldModel", "candidate_visible",
           "clearances", "gap_arrays_to_odom", "odom_to_robot", "robot_to_odom", "rotation", "track_gaps",
           "wrap_angle"]
