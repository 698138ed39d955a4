"""The house rules: the controller never imports the simulator, the simulator never the controller."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest
from paths import REPO

ROOT = REPO

#: what sim/ may use of the controller side: the robot interface (with its records), neutral helpers, and the
#: ROS 2 robot interface's wire side (messages, names, QoS, settings, the DDS link) so that pico sim serve can
#: serve as a ROS 2 robot; never the bridge the controller drives through, never the controller
SIM_MAY_IMPORT = {"pico_bt.robot.io", "pico_bt.common.params", "pico_bt.common.errors",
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


@pytest.mark.slow
@pytest.mark.parametrize("package", ["pico_bt", "trees", "fsm"])
def test_controller_never_imports_the_simulator(package):
    offenders = [f"{p.relative_to(ROOT)} imports {m}" for p in sources(package)
                 for m in imported_modules(p) if m == "sim" or m.startswith("sim.") or m.startswith("pico_cli")]
    assert not offenders, "\n".join(offenders)


@pytest.mark.slow
def test_simulator_uses_only_the_robot_interface():
    offenders = []
    for p in sources("sim"):
        for m in imported_modules(p):
            top = m.split(".")[0]
            if top in {"trees", "fsm", "pico_cli"} or (top == "pico_bt" and m not in SIM_MAY_IMPORT):
                offenders.append(f"{p.relative_to(ROOT)} imports {m}")
    assert not offenders, "\n".join(offenders)


@pytest.mark.slow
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


#: the controller's stages, lowest first: a module may import its own stage and the ones below, never above.
#: Every module of pico_bt, trees and fsm is in exactly one (the longest prefix that matches).
LAYERS = [
    ("common", ["pico_bt.common"]),
    ("configuration", ["pico_bt.config"]),     # and every stage's own ``config`` module (see config_module)
    ("robot", ["pico_bt.robot"]),
    ("perception", ["pico_bt.perception"]),
    ("localisation", ["pico_bt.localisation"]),
    ("world model", ["pico_bt.worldmodel", "pico_bt.mapping"]),
    ("navigation", ["pico_bt.navigation"]),
    ("control", ["pico_bt.control"]),
    ("task models", ["pico_bt.tasks.escape", "pico_bt.tasks.hospital.model", "pico_bt.tasks.hospital.barriers",
                     "pico_bt.tasks.hospital.search.objects", "pico_bt.tasks.hospital", "pico_bt.tasks"]),
    ("monitoring", ["pico_bt.tasks.hospital.monitoring"]),
    ("saved map", ["pico_bt.tasks.hospital.mapfile"]),
    ("skills", ["pico_bt.tasks.hospital.skills", "pico_bt.tasks.hospital.search"]),
    ("the tick", ["pico_bt.controller"]),
    ("decision", ["fsm", "trees"]),
]


def config_module(module: str) -> bool:
    """A stage's own configuration section (``pico_bt.<stage>.config``) or their assembly (``pico_bt.config``)."""
    return module == "pico_bt.config" or (module.startswith("pico_bt.") and module.endswith(".config"))


def layer_of(module: str) -> int | None:
    if config_module(module) or module in ROS2_SETTINGS:     # the ROS 2 names: string rules the settings check by
        return 1
    best = None
    for k, (_name, prefixes) in enumerate(LAYERS):
        for p in prefixes:
            if module == p or module.startswith(p + "."):
                if best is None or len(p) > best[1]:
                    best = (k, len(p))
    return None if best is None else best[0]


def controller_modules() -> list[tuple[str, Path]]:
    out = []
    for package in ("pico_bt", "fsm", "trees"):
        for p in sources(package):
            out.append((".".join(p.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__"), p))
    return out


def test_every_module_of_the_controller_is_in_a_stage():
    unplaced = [mod for mod, _ in controller_modules() if mod not in ("pico_bt", "fsm", "trees")
                and layer_of(mod) is None]
    assert not unplaced, "modules in no stage: " + ", ".join(unplaced)


def test_no_loose_modules_at_the_top_of_pico_bt():
    """The top of ``pico_bt`` holds only its stages' folders, the tick and the configuration's assembly."""
    loose = sorted(p.name for p in (ROOT / "pico_bt").glob("*.py") if p.name not in
                   ("__init__.py", "controller.py", "config.py"))
    assert not loose, f"loose modules at the top of pico_bt: {loose}"


def test_configuration_imports_only_configuration_and_common():
    """Every stage owns its section; the sections and their assembly import nothing but each other and
    the common helpers, so any stage may read its configuration without reaching up."""
    offenders = []
    for mod, p in controller_modules():
        if not config_module(mod):
            continue
        for m in imported_modules(p):
            if m.split(".")[0] == "pico_bt" and not (config_module(m) or m.startswith("pico_bt.common")
                                                     or m in ROS2_SETTINGS):
                offenders.append(f"{mod} imports {m}")
    assert not offenders, "\n".join(offenders)


@pytest.mark.slow
def test_data_flows_one_way_through_the_stages():
    offenders = []
    for mod, p in controller_modules():
        own = layer_of(mod)
        if own is None:
            continue
        for m in imported_modules(p):
            other = layer_of(m)
            if other is not None and other > own:
                offenders.append(f"{mod} ({LAYERS[own][0]}) imports {m} ({LAYERS[other][0]})")
    assert not offenders, "\n".join(offenders)


def test_the_world_model_holds_beliefs_only():
    """No tick output and no guard state on the beliefs: the decision's outputs are control's records, the
    guard's state is the pipeline's own."""
    from pico_bt.worldmodel.core import WorldModel

    fields = set(WorldModel.__dataclass_fields__)
    outputs = {"drive", "command", "say", "planning_state", "speed_scale", "safety_verdict", "blind_travel_m",
               "blind_rate_m_s", "previous_command", "gap_filter"}
    assert not fields & outputs, f"tick outputs or guard state on the world model: {sorted(fields & outputs)}"
