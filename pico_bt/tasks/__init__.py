"""Each task's own code: its configuration, models, monitoring and skills."""
