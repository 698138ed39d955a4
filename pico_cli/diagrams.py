"""``pico diagrams``: draw the task trees and planning machines from the objects that run.

For every strategy in :data:`trees.STRATEGIES` the real tree is built with the
default :class:`~pico_bt.config.ControllerConfig` (the module's ``build_tree``)
and drawn with ``py_trees.display.dot_tree``; for every machine in
:data:`fsm.MACHINES` the module's ``build_machine(model, graph=True)`` gives a
``transitions`` GraphMachine, and the same ``STATES``/``TRANSITIONS``
declaration is also written as a Mermaid ``stateDiagram-v2``; every skill
machine in :data:`pico_bt.tasks.hospital.skills.SKILL_MACHINES` is drawn the
same way from its :class:`~pico_bt.common.machines.Declaration`, its final
states marked (a double border; green: success, pink: failure; in Mermaid an
edge to ``[*]`` labelled with the outcome). So the pictures cannot drift from
the code.

Outputs, in ``out_dir``::

    tree-<task>-<strategy>.dot/.svg/.png
    fsm-<name>.dot/.svg/.png/.mmd
    skill-<name>.dot/.svg/.png/.mmd
    README.md

The ``.dot``, ``.mmd`` and ``README.md`` texts are deterministic (no ids,
addresses, timestamps or terminal-dependent symbols), so a test compares them
with the committed files; ``.svg``/``.png`` are rendered with the graphviz
that ships in pygraphviz's wheel and may differ between graphviz versions.
"""
from __future__ import annotations

import argparse
import importlib
import re
import sys
from pathlib import Path
from types import ModuleType
from typing import Any, Callable, Iterable

import fsm
import trees
from pico_bt.common.machines import Declaration
from pico_bt.config import ControllerConfig
from pico_bt.tasks.hospital.skills import SKILL_MACHINES

Warn = Callable[[str], None]

#: file kinds whose text is deterministic (compared by tests/house/test_diagrams.py)
TEXT_SUFFIXES = (".dot", ".mmd")


def _warn_stderr(message: str) -> None:
    print(f"pico diagrams: {message}", file=sys.stderr)


def _import_optional(module_name: str, warn: Warn) -> ModuleType | None:
    """The module, or None (with a warning) if that very module does not exist yet.

    An import error from inside the module (a missing dependency, a bug) is raised.
    """
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name != module_name:
            raise
        warn(f"skipping {module_name}: module not written yet")
        return None


# --- trees -----------------------------------------------------------------------------------

def _ascii_symbols(text: str) -> str:
    """py_trees picks unicode or ASCII marks from the terminal's encoding: always use ASCII."""
    from py_trees.display import ascii_symbols, unicode_symbols

    for key, uni in unicode_symbols.items():
        asc = ascii_symbols.get(key)
        if isinstance(key, str) and uni and asc is not None and uni != asc and not uni.isascii():
            text = text.replace(uni, asc)
    return text


def _normalise(text: str) -> str:
    """Drop what changes between runs: memory addresses and UUIDs; end with one newline."""
    text = re.sub(r" at 0x[0-9a-fA-F]+", "", text)
    text = re.sub(r"\b[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}\b", "<id>", text)
    return text.rstrip() + "\n"


def tree_root(module: ModuleType, config: ControllerConfig) -> Any:
    """The root behaviour a strategy module builds, with the world model it runs on.

    The seed's wall follower builds its own world model (``build_world_model(config)``); every other
    strategy's tree is the one its ``build_controller(config)`` runs.
    """
    if hasattr(module, "build_world_model"):
        root = module.build_tree(config, module.build_world_model(config))
    else:
        root = module.build_controller(config).root
    return getattr(root, "root", root)  # a py_trees.trees.BehaviourTree: its root


def tree_dot(root: Any, name: str = "", title: str = "") -> str:
    """Deterministic DOT text of a py_trees tree (``py_trees.display.dot_tree``), named and labelled."""
    import py_trees

    graph = py_trees.display.dot_tree(root)
    if name:
        graph.set_name(_mermaid_id(name))  # py_trees names every graph "pastafarianism"
    if title:
        graph.set_label(title)
    return _normalise(_ascii_symbols(graph.to_string()))


# --- machines --------------------------------------------------------------------------------

class _DiagramModel:
    """A bare model for drawing a machine: conditions are never evaluated."""


def state_name(state: Any) -> str:
    """The name of a state declared as a string, a dict, an Enum or a ``transitions.State``."""
    if isinstance(state, str):
        return state
    if isinstance(state, dict):
        return str(state["name"])
    return str(getattr(state, "name", state))


def _names(value: Any) -> list[str]:
    """Conditions or sources as a list of names (strings, callables, or a list of them)."""
    if value is None:
        return []
    if isinstance(value, (str, bytes)) or callable(value):
        value = [value]
    return [v if isinstance(v, str) else getattr(v, "__name__", str(v)) for v in value]


def transition_label(t: dict) -> str:
    """``trigger [c1 & c2 & !u1]``, the label transitions' GraphMachine draws."""
    conds = _names(t.get("conditions")) + [f"!{u}" for u in _names(t.get("unless"))]
    return f"{t['trigger']} [{' & '.join(conds)}]" if conds else str(t["trigger"])


def _mermaid_id(name: str) -> str:
    return re.sub(r"\W", "_", name)


def machine_mermaid(module: ModuleType, title: str) -> str:
    """A Mermaid ``stateDiagram-v2`` of a machine module's STATES / TRANSITIONS / INITIAL."""
    return declaration_mermaid(module.STATES, module.TRANSITIONS, module.INITIAL, title)


def declaration_mermaid(states: list, transitions: list, initial: Any, title: str,
                        outcomes: dict[str, str] | None = None) -> str:
    """A Mermaid ``stateDiagram-v2`` of a declaration; each final state of ``outcomes`` ends in ``[*]``."""
    states = [state_name(s) for s in states]
    lines = ["---", f"title: {title}", "---", "stateDiagram-v2"]
    for s in states:
        ident = _mermaid_id(s)
        lines.append(f"    {ident}" if ident == s else f'    state "{s}" as {ident}')
    lines.append(f"    [*] --> {_mermaid_id(state_name(initial))}")
    for t in transitions:
        if isinstance(t, (list, tuple)):  # transitions' short form: [trigger, source, dest, ...]
            t = dict(zip(("trigger", "source", "dest", "conditions", "unless"), t))
        sources = _names(t["source"])
        if sources == ["*"]:
            sources = states
        label = transition_label(t).replace(":", "#58;")
        for src in sources:
            dest = t.get("dest")
            dest = src if dest in (None, "=") else state_name(dest)
            lines.append(f"    {_mermaid_id(src)} --> {_mermaid_id(dest)} : {label}")
    for final, outcome in (outcomes or {}).items():
        lines.append(f"    {_mermaid_id(final)} --> [*] : {outcome}")
    return "\n".join(lines) + "\n"


def machine_dot(module: ModuleType) -> tuple[str, Any]:
    """Deterministic DOT text of the module's GraphMachine, and the pygraphviz graph."""
    model = _DiagramModel()
    module.build_machine(model, graph=True)
    graph = model.get_graph()
    return _normalise(graph.string()), graph


#: the fill of a final state, by its outcome
OUTCOME_FILL = {"success": "palegreen", "failure": "lightpink"}


def declaration_dot(declaration: Declaration) -> tuple[str, Any]:
    """Deterministic DOT text of a declaration's GraphMachine (final states marked), and the pygraphviz graph."""
    model = _DiagramModel()
    declaration.build(model, graph=True)
    graph = model.get_graph()
    for final, outcome in declaration.outcomes.items():
        node = graph.get_node(final)
        node.attr["peripheries"] = 2
        node.attr["fillcolor"] = OUTCOME_FILL.get(outcome, "lightgrey")
    return _normalise(graph.string()), graph


def skill_declaration(target: str) -> tuple[str, Declaration]:
    """The module and the :class:`Declaration` a ``"module:NAME"`` entry of ``SKILL_MACHINES`` names."""
    module_name, _, attr = target.partition(":")
    return module_name, getattr(importlib.import_module(module_name), attr)


# --- writing ---------------------------------------------------------------------------------

def _render(dot_text: str, stem: Path) -> list[Path]:
    """Lay out ``dot_text`` with graphviz' dot and write ``stem``.svg and .png."""
    import pygraphviz

    graph = pygraphviz.AGraph(string=dot_text)
    graph.layout("dot")
    written = []
    for suffix in (".svg", ".png"):
        path = stem.with_suffix(suffix)
        graph.draw(str(path), format=suffix[1:])
        written.append(path)
    return written


def _write_text(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def _readme(entries: Iterable[tuple[str, str]]) -> str:
    lines = ["# Diagrams", "",
             "Generated by `pico diagrams` from the trees and machines that run; do not edit by hand.",
             "Re-run `pico diagrams` after changing a tree or a machine (tests/house/test_diagrams.py checks",
             "that the `.dot` and `.mmd` files here are current).", "",
             "`tree-*`: the task trees; `fsm-*`: the planning machines; `skill-*`: the phases of the skills the",
             "planning machines run, with the final states double-bordered (green: the skill succeeded, pink: it",
             "failed). A skill's edges are labelled with when they are tried in a tick: `check` before the",
             "phase's work, `done` after it (the new phase runs in the same tick), `next_tick` after it (the new",
             "phase starts on the next tick).", "",
             "| file | what |", "| --- | --- |"]
    lines += [f"| [{name}]({name}) | {what} |" for name, what in sorted(entries)]
    return "\n".join(lines) + "\n"


def write_diagrams(out_dir: Path, config: ControllerConfig | None = None, warn: Warn = _warn_stderr,
                   render: bool = True) -> list[Path]:
    """Write every tree and machine diagram into ``out_dir``; the paths written, README last.

    Strategy or machine modules that do not exist yet are skipped with a warning.
    ``render=False`` writes only the deterministic text files (.dot, .mmd, README.md).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    config = config if config is not None else ControllerConfig()
    written: list[Path] = []
    entries: list[tuple[str, str]] = []

    for (task, strategy), module_name in sorted(trees.STRATEGIES.items()):
        module = _import_optional(module_name, warn)
        if module is None:
            continue
        stem = out_dir / f"tree-{task}-{strategy}"
        dot = tree_dot(tree_root(module, config), stem.name, f"{task} / {strategy} ({module_name})")
        written.append(_write_text(stem.with_suffix(".dot"), dot))
        if render:
            written += _render(dot, stem)
        for suffix in (".dot", ".svg", ".png"):
            entries.append((stem.name + suffix, f"task tree `{task}` / strategy `{strategy}` ({module_name})"))

    for name, module_name in sorted(fsm.MACHINES.items()):
        module = _import_optional(module_name, warn)
        if module is None:
            continue
        stem = out_dir / f"fsm-{name}"
        dot, _graph = machine_dot(module)
        written.append(_write_text(stem.with_suffix(".dot"), dot))
        if render:
            written += _render(dot, stem)
        written.append(_write_text(stem.with_suffix(".mmd"), machine_mermaid(module, f"{name} ({module_name})")))
        for suffix in (".dot", ".svg", ".png"):
            entries.append((stem.name + suffix, f"planning machine `{name}` ({module_name}), graphviz"))
        entries.append((stem.name + ".mmd", f"planning machine `{name}` ({module_name}), Mermaid stateDiagram-v2"))

    for name, target in sorted(SKILL_MACHINES.items()):
        module_name, declaration = skill_declaration(target)
        stem = out_dir / f"skill-{name}"
        dot, _graph = declaration_dot(declaration)
        written.append(_write_text(stem.with_suffix(".dot"), dot))
        if render:
            written += _render(dot, stem)
        written.append(_write_text(stem.with_suffix(".mmd"), declaration_mermaid(
            declaration.states, declaration.transitions, declaration.initial, f"{name} ({module_name})",
            declaration.outcomes)))
        for suffix in (".dot", ".svg", ".png"):
            entries.append((stem.name + suffix, f"skill machine `{name}` ({module_name}), graphviz"))
        entries.append((stem.name + ".mmd", f"skill machine `{name}` ({module_name}), Mermaid stateDiagram-v2"))

    if not render:
        entries = [(n, w) for n, w in entries if n.endswith(TEXT_SUFFIXES)]
    written.append(_write_text(out_dir / "README.md", _readme(entries)))
    return written


def main(argv: list[str] | None = None) -> int:
    """``pico diagrams [--out DIR]``: write the diagrams and print each path."""
    parser = argparse.ArgumentParser(prog="pico diagrams", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("diagrams"), help="output folder (default: diagrams)")
    args = parser.parse_args(argv)
    for path in write_diagrams(args.out):
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
