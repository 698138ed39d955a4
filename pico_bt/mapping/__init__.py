"""The robot's own map, in its start frame: occupancy grid, merged walls, the saved map and its picture.

* :mod:`pico_bt.mapping.grid`: the log-odds occupancy grid;
* :mod:`pico_bt.mapping.walls`: scan segments merged into straight walls;
* :mod:`pico_bt.tasks.hospital.mapfile.save`: ``HospitalRoom.json`` (a world file) written and read back;
* :mod:`pico_bt.tasks.hospital.mapfile.restore`: a second program's memory rebuilt from it;
* :mod:`pico_bt.tasks.hospital.mapfile.picture`: ``map.png``.
"""
