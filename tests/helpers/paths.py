"""Where things are, for tests in any folder: the repository's root and the tests' own data files."""
from __future__ import annotations

from pathlib import Path

#: the repository's root (the folder with pyproject.toml)
REPO = Path(__file__).resolve().parents[2]
#: files the tests read (tests/data/)
DATA = REPO / "tests" / "data"
