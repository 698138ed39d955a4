"""The house rules: the controller never imports the simulator, the simulator never the controller."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: what sim/ may use of the controller side: the robot interface (with its records) and neutral helpers
SIM_MAY_IMPORT = {"pico_bt.robot.io", "pico_bt.common.params", "pico_bt.common.errors"}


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


#: the controller's layers, lowest first: a module may import its own layer and the ones below, never above
LAYERS = [
    ("perception", ["pico_bt.perception"]),
    ("world model", ["pico_bt.worldmodel", "pico_bt.mapping.grid", "pico_bt.mapping.walls", "pico_bt.mapping.config",
                     "pico_bt.localisation.ekf", "pico_bt.localisation.corners", "pico_bt.localisation.lines"]),
    ("monitoring", ["pico_bt.tasks.hospital.monitoring", "pico_bt.mapping"]),
    ("skills", ["pico_bt.tasks.hospital.skills", "pico_bt.navigation"]),
    ("decision", ["fsm", "trees"]),
]


def layer_of(module: str) -> int | None:
    best = None
    for k, (_name, prefixes) in enumerate(LAYERS):
        for p in prefixes:
            if module == p or module.startswith(p + "."):
                if best is None or len(p) > best[1]:
                    best = (k, len(p))
    return None if best is None else best[0]


def test_data_flows_one_way_perception_world_model_monitoring_skills_decision():
    offenders = []
    for package in ("pico_bt", "fsm", "trees"):
        for p in sources(package):
            mod = ".".join(p.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
            own = layer_of(mod)
            if own is None:
                continue
            for m in imported_modules(p):
                other = layer_of(m)
                if other is not None and other > own:
                    offenders.append(f"{mod} ({LAYERS[own][0]}) imports {m} ({LAYERS[other][0]})")
    assert not offenders, "\n".join(offenders)
