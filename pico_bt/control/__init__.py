"""Control: from a drive request to the command the base gets (drive law, guard, limiter)."""
