"""The tests' own house rules (tests/conftest.py says them): every test file in a folder of its kind, no test
module importing another, and the quick subset (not slow) keeping a test of every kind."""
from __future__ import annotations

import ast

import pytest
from paths import REPO

TESTS = REPO / "tests"
KINDS = ("unit", "scenarios", "sim", "end_to_end", "cli", "house")


def test_every_test_file_lives_in_the_folder_of_its_kind():
    misplaced = sorted(str(p.relative_to(TESTS)) for p in TESTS.rglob("test_*.py")
                       if p.relative_to(TESTS).parts[0] not in KINDS)
    assert not misplaced, f"move these into one of {', '.join(KINDS)} (tests/conftest.py says which): {misplaced}"


@pytest.mark.slow
def test_no_test_module_imports_another_shared_code_lives_in_helpers():
    offenders = []
    for p in TESTS.rglob("*.py"):
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ""] if isinstance(node, ast.ImportFrom) else []
            offenders += [f"{p.relative_to(TESTS)} imports {n}" for n in names if n.split(".")[0].startswith("test_")]
    assert not offenders, "\n".join(offenders)


@pytest.mark.slow
def test_each_kind_keeps_a_quick_test():
    """``python -m pytest -m "not slow"`` still runs every folder (a folder all slow says nothing in seconds)."""
    quick = {}
    for kind in KINDS:
        for p in (TESTS / kind).glob("test_*.py"):
            tree = ast.parse(p.read_text(encoding="utf-8"))
            file_slow = any(isinstance(n, ast.Assign) and any(getattr(t, "id", "") == "pytestmark" for t in n.targets)
                            and "slow" in ast.unparse(n.value) for n in tree.body)
            for n in tree.body:
                if isinstance(n, ast.FunctionDef) and n.name.startswith("test_") and not file_slow and \
                        not any("slow" in ast.unparse(d) for d in n.decorator_list):
                    quick.setdefault(kind, []).append(n.name)
    assert set(quick) == set(KINDS), f"folders without a quick test: {set(KINDS) - set(quick)}"
