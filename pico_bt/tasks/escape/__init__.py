"""The escape room: the wall follower and its configuration."""
