"""The world model: what the controller knows, kept in the odometry (start) frame.

* :mod:`pico_bt.worldmodel.core`: :class:`WorldModel`, the one object on the
  blackboard (pose, the newest features, watchdog state, the drive request);
* :mod:`pico_bt.control.request`: the drive request planning hands to motion;
* :mod:`pico_bt.worldmodel.openings`: gaps tracked over scans (exit and door hypotheses);
* :mod:`pico_bt.worldmodel.unseen`: points seen before, kept while out of the laser's view (for the guard).
"""
from pico_bt.common.frames import odom_to_robot, robot_to_odom, rotation, wrap_angle
from pico_bt.control.request import DriveRequest, DriveState
from pico_bt.worldmodel.core import Clearances, WorldModel, clearances
from pico_bt.worldmodel.openings import ExitCandidate, candidate_visible, gap_arrays_to_odom, track_gaps

__all__ = ["Clearances", "DriveRequest", "DriveState", "ExitCandidate", "WorldModel", "candidate_visible",
           "clearances", "gap_arrays_to_odom", "odom_to_robot", "robot_to_odom", "rotation", "track_gaps",
           "wrap_angle"]
