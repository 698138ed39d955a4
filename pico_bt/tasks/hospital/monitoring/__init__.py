"""Monitoring: features over time turned into meaning, with hysteresis.

* :mod:`pico_bt.tasks.hospital.monitoring.doors`: confirmed openings become doors of the room the robot is in;
* :mod:`pico_bt.tasks.hospital.monitoring.rooms`: a room's region, its frontiers, its nodes, explored or not;
* :mod:`pico_bt.tasks.hospital.search.objects`: what the scan sees that the saved map does not explain;
* :mod:`pico_bt.tasks.hospital.monitoring.monitor`: the hospital's monitoring step, once per tick.

(The escape room's exit is an opening of room 0: :mod:`pico_bt.worldmodel.openings` tracks both.)
"""
