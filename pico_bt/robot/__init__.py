"""The robot: the interface the controller drives it through (the Python face of emc::IO) and the loop."""
