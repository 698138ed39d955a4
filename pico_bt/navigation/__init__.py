"""Path planning on the robot's own map (:mod:`pico_bt.navigation.planner`)."""
