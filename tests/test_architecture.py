"""The house rules: the controller never imports the simulator, the simulator never the controller."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: what sim/ may use of the controller side: the robot interface (with its records), neutral helpers, and the
#: ROS 2 robot interface's wire side (messages, names, QoS, settings, the DDS link) so that pico sim serve can
#: serve as a ROS 2 robot; never the bridge the controller drives through, never the controller
SIM_MAY_IMPORT = {"pico_bt.io", "pico_bt.params", "pico_bt.errors",
                  "pico_bt.robot.ros2", "pico_bt.robot.ros2.msgs", "pico_bt.robot.ros2.names",
                  "pico_bt.robot.ros2.qos", "pico_bt.robot.ros2.config", "pico_bt.robot.ros2.convert",
                  "pico_bt.robot.ros2.dds"}

#: the only places that may talk DDS: the ROS 2 robot interface, the simulator serving as a robot, the command line
DDS_MAY_LIVE = ("pico_bt/robot/ros2/", "sim/serve.py", "pico_cli/")
#: the ROS 2 interface's settings and names: plain data, no DDS (the configuration assembles them)
ROS2_SETTINGS = {"pico_bt.robot.ros2.config", "pico_bt.robot.ros2.names"}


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


def test_nothing_in_the_controller_imports_dds():
    """The controller's code stays as it is: cyclonedds and the bridge only in the robot interface's own package,
    the simulator's server and the command line."""
    offenders = []
    for package in ("pico_bt", "trees", "fsm", "sim"):
        for p in sources(package):
            rel = p.relative_to(ROOT).as_posix()
            if rel.startswith(DDS_MAY_LIVE):
                continue
            for m in imported_modules(p):
                if m.split(".")[0] == "cyclonedds" or (m.startswith("pico_bt.robot.ros2") and m not in ROS2_SETTINGS):
                    offenders.append(f"{rel} imports {m}")
    assert not offenders, "\n".join(offenders)


#: the controller's layers, lowest first: a module may import its own layer and the ones below, never above
LAYERS = [
    ("perception", ["pico_bt.perception"]),
    ("world model", ["pico_bt.worldmodel", "pico_bt.mapping.grid", "pico_bt.mapping.walls", "pico_bt.mapping.config",
                     "pico_bt.estimation", "pico_bt.landmarks", "pico_bt.linemarks"]),
    ("monitoring", ["pico_bt.monitoring", "pico_bt.mapping"]),
    ("skills", ["pico_bt.skills", "pico_bt.navigation"]),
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
