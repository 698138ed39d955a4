"""The committed diagrams are the ones the code draws, and drawing is deterministic."""
from __future__ import annotations

import importlib
import re
from pathlib import Path

import py_trees
import pytest
from paths import REPO

import fsm
import trees
from pico_cli import diagrams

ROOT = REPO
COMMITTED = ROOT / "diagrams"
STALE = "diagrams are stale: run `pico diagrams`"


@pytest.fixture(scope="module")
def generated(tmp_path_factory) -> tuple[Path, list[str]]:
    out = tmp_path_factory.mktemp("diagrams")
    warnings: list[str] = []
    diagrams.write_diagrams(out, warn=warnings.append)
    return out, warnings


def text_files(folder: Path) -> dict[str, str]:
    return {p.name: p.read_text(encoding="utf-8") for p in sorted(folder.iterdir())
            if p.suffix in diagrams.TEXT_SUFFIXES}


@pytest.mark.slow
def test_committed_diagrams_are_current(generated):
    out, _ = generated
    fresh, committed = text_files(out), text_files(COMMITTED) if COMMITTED.is_dir() else {}
    assert sorted(fresh) == sorted(committed), f"{STALE} (files differ: {sorted(set(fresh) ^ set(committed))})"
    stale = [name for name in fresh if fresh[name] != committed[name]]
    assert not stale, f"{STALE} ({', '.join(stale)} changed)"


@pytest.mark.slow
def test_every_strategy_and_machine_is_drawn(generated):
    out, warnings = generated
    assert not warnings, f"modules missing from the diagrams: {warnings}"
    for task, strategy in trees.STRATEGIES:
        for suffix in (".dot", ".svg", ".png"):
            path = out / f"tree-{task}-{strategy}{suffix}"
            assert path.stat().st_size > 0, path
    for name in fsm.MACHINES:
        for suffix in (".dot", ".svg", ".png", ".mmd"):
            assert (out / f"fsm-{name}{suffix}").stat().st_size > 0
    readme = (out / "README.md").read_text()
    assert all(p.name in readme for p in out.iterdir() if p.name != "README.md")


def mermaid_states(text: str) -> list[str]:
    """State declarations of a stateDiagram-v2 (bare ids or ``state "Name" as id``), in order."""
    body = text.split("stateDiagram-v2", 1)[1].splitlines()
    names = []
    for line in body:
        line = line.strip()
        m = re.fullmatch(r'state "(.+)" as \w+', line)
        if m:
            names.append(m.group(1))
        elif re.fullmatch(r"\w+", line):
            names.append(line)
    return names


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(fsm.MACHINES))
def test_mermaid_states_are_the_declared_states(generated, name):
    out, _ = generated
    path = out / f"fsm-{name}.mmd"
    assert path.exists(), f"{fsm.MACHINES[name]} drew no Mermaid diagram"
    module = importlib.import_module(fsm.MACHINES[name])
    text = path.read_text()
    declared = [diagrams.state_name(s) for s in module.STATES]
    assert mermaid_states(text) == declared
    ids = {re.sub(r"\W", "_", s) for s in declared}
    edges = re.findall(r"^\s*(\S+) --> (\S+)", text, flags=re.M)
    assert edges and all((a in ids or a == "[*]") and b in ids for a, b in edges)


@pytest.mark.slow
def test_seed_machine_edges_carry_their_conditions(generated):
    out, _ = generated
    mmd = (out / "fsm-seed_wall_follower.mmd").read_text()
    assert "[*] --> Find_Wall" in mmd
    assert "Follow_Wall --> Align_To_Wall : step [is_obstacle & !is_wall]" in mmd
    assert "Follow_Wall --> Find_Lost_Wall : step [is_nothing]" in mmd
    dot = (out / "fsm-seed_wall_follower.dot").read_text()
    assert 'Find_Wall -> Follow_Wall\t[label="step [is_only_wall]"]' in dot


def a_tree() -> py_trees.behaviour.Behaviour:
    """Composites of every kind, memory marks and a repeated name: what could make DOT vary."""
    root = py_trees.composites.Selector("Root", memory=False)
    seq = py_trees.composites.Sequence("Do", memory=True)
    par = py_trees.composites.Parallel("Both", policy=py_trees.common.ParallelPolicy.SuccessOnAll())
    seq.add_children([py_trees.behaviours.Success("Step"), py_trees.behaviours.Running("Step")])
    par.add_children([py_trees.behaviours.Running("Watch"), py_trees.behaviours.Success("Guard")])
    root.add_children([seq, par, py_trees.decorators.Inverter("Not", py_trees.behaviours.Failure("Fail"))])
    return root


def test_tree_dot_is_the_same_for_two_builds_and_plain_ascii(monkeypatch):
    first = diagrams.tree_dot(a_tree(), "tree-x-y", "x / y")
    # a terminal without unicode makes py_trees pick other marks: the text must not change
    monkeypatch.setattr(py_trees.display, "unicode_symbols", py_trees.display.ascii_symbols)
    second = diagrams.tree_dot(a_tree(), "tree-x-y", "x / y")
    assert first == second
    assert first.isascii() and "0x" not in first
    assert "digraph tree_x_y" in first and '"M Do"' in first


def test_a_strategy_not_written_yet_is_skipped_with_a_warning(tmp_path, monkeypatch):
    monkeypatch.setitem(trees.STRATEGIES, ("escape-room", "future"), "trees.not_written_yet")
    monkeypatch.setitem(fsm.MACHINES, "future", "fsm.not_written_yet")
    warnings: list[str] = []
    written = diagrams.write_diagrams(tmp_path, warn=warnings.append, render=False)
    assert any("trees.not_written_yet" in w for w in warnings)
    assert any("fsm.not_written_yet" in w for w in warnings)
    assert not any("future" in p.name for p in written)
    assert (tmp_path / "fsm-seed_wall_follower.mmd").exists()
