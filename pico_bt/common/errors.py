"""Errors a user can cause: they end in one clear line and exit status 2."""
from __future__ import annotations


class UserError(Exception):
    """Bad input (a world file, an option, a config): one line, exit status 2."""


class ConfigError(UserError):
    """A configuration file or value that does not fit."""


class WorldError(UserError):
    """A world file that does not fit: the message names the file, the key and what is wrong."""
