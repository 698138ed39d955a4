"""The house rules: the controller never imports the simulator, the simulator never the controller."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: what sim/ may use of the controller side: the robot interface (with its records) and neutral helpers
SIM_MAY_IMPORT = {"pico_bt.io", "pico_bt.params", "pico_bt.errors"}


def imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
    return found


def sources(package: str) -> list[Path]:
    return sorted((ROOT / package).rglob("*.py"))


@pytest.mark.parametrize("package", ["pico_bt", "trees", "fsm"])
def test_controller_never_imports_the_simulator(package):
    offenders = [f"{p.relative_to(ROOT)} imports {m}" for p in sources(package)
                 for m in imported_modules(p) if m == "sim" or m.startswith("sim.") or m.startswith("pico_cli")]
    assert not offenders, "\n".join(offenders)


def test_simulator_uses_only_the_robot_interface():
    offenders = []
    for p in sources("sim"):
        for m in imported_modules(p):
            top = m.split(".")[0]
            if top in {"trees", "fsm", "pico_cli"} or (top == "pico_bt" and m not in SIM_MAY_IMPORT):
                offenders.append(f"{p.relative_to(ROOT)} imports {m}")
    assert not offenders, "\n".join(offenders)
