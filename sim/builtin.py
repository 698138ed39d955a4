"""The packaged default worlds (sim/worlds/*.json, package data), by task or by world name."""
from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

from pico_bt.common.errors import WorldError

#: task name -> the world ``pico run TASK`` uses when no ``--world`` is given
BUILTIN: dict[str, str] = {"escape-room": "escape-room-2018", "hospital": "hospital-2018"}


def _worlds_dir() -> Path:
    return Path(str(resources.files("sim") / "worlds"))


def builtin_world_path(name: str) -> Path:
    """Path of a built-in world, given a task name ("hospital") or a world name ("hospital-2018")."""
    stem = BUILTIN.get(name, name)
    path = _worlds_dir() / f"{stem}.json"
    if not path.is_file():
        known = ", ".join(sorted(set(BUILTIN) | {p.stem for p in _worlds_dir().glob("*.json")}))
        raise WorldError(f"{name}: world: no such built-in world (known: {known})")
    return path


def list_builtin() -> list[tuple[str, str, str]]:
    """(world name, task, description) of every packaged world, sorted by name."""
    out = []
    for path in sorted(_worlds_dir().glob("*.json")):
        data = json.loads(path.read_text(encoding="utf-8"))
        out.append((str(data.get("name", path.stem)), str(data.get("task", "")), str(data.get("description", ""))))
    return out
