"""The documentation's links: every relative link of README.md and docs/*.md lands on a file of the repository.

A link is parsed as markdown (markdown-it-py, CommonMark with tables), so
code blocks and code spans are not links. A link with a scheme (https:,
mailto:) leaves the repository on purpose and is not followed; every other
link must resolve, from the folder of the page it is in, to a file or folder
inside the repository, and a ``#fragment`` into a markdown page must name one
of its headings (GitHub's anchors: lower case, punctuation dropped, spaces as
hyphens, ``-1``, ``-2`` ... for repeated headings).
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import pytest
from markdown_it import MarkdownIt
from paths import REPO

ROOT = REPO

#: the pages whose links are checked: the README, the docs pages, and the diagrams' index
PAGES = sorted([ROOT / "README.md", ROOT / "diagrams" / "README.md", *(ROOT / "docs").glob("*.md")])

_SCHEME = re.compile(r"^[a-zA-Z][a-zA-Z0-9+.-]*:")


def _parser() -> MarkdownIt:
    return MarkdownIt("commonmark").enable("table")


@dataclass(frozen=True)
class Link:
    """One link or image of a page: its target as written and the line it is on (1-based)."""

    target: str
    line: int


def links_of(text: str) -> list[Link]:
    """Every link and image target of a markdown text, in order (reference-style links resolved)."""
    found = []
    for block in _parser().parse(text):
        if block.type != "inline" or not block.children:
            continue
        line = block.map[0] + 1 if block.map else 0
        for tok in block.children:
            if tok.type == "link_open":
                found.append(Link(str(tok.attrs.get("href", "")), line))
            elif tok.type == "image":
                found.append(Link(str(tok.attrs.get("src", "")), line))
    return found


def slug(heading: str) -> str:
    """GitHub's anchor of a heading's text: lower case, punctuation but ``-`` and ``_`` dropped, spaces as ``-``."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def anchors_of(text: str) -> set[str]:
    """The anchors of a markdown text's headings; a repeated heading gets ``-1``, ``-2``, ... as on GitHub."""
    tokens = _parser().parse(text)
    seen: dict[str, int] = {}
    anchors = set()
    for tok, nxt in zip(tokens, tokens[1:]):
        if tok.type != "heading_open":
            continue
        words = "".join(c.content for c in (nxt.children or []) if c.type in ("text", "code_inline"))
        base = slug(words)
        n = seen.get(base, 0)
        seen[base] = n + 1
        anchors.add(base if n == 0 else f"{base}-{n}")
    return anchors


def broken_links(page: Path, text: str, root: Path = ROOT) -> list[str]:
    """What is wrong with the links of ``text``, the content of ``page``: one line per broken link."""
    problems = []
    for link in links_of(text):
        if _SCHEME.match(link.target):
            continue
        path, _, fragment = link.target.partition("#")
        where = f"{page.relative_to(root)}:{link.line}: {link.target!r}"
        if not path:                      # an anchor into the page itself
            if fragment and fragment not in anchors_of(text):
                problems.append(f"{where}: no heading with the anchor #{fragment}")
            continue
        target = (page.parent / path).resolve()
        if not target.is_relative_to(root.resolve()):
            problems.append(f"{where} points outside the repository")
            continue
        if not target.exists():
            problems.append(f"{where}: no such file")
            continue
        if fragment and target.suffix == ".md" and fragment not in anchors_of(target.read_text(encoding="utf-8")):
            problems.append(f"{where}: no heading with the anchor #{fragment}")
    return problems


# --------------------------------------------------------------------------- the checker itself


def test_a_page_linking_to_a_file_that_is_not_there_is_reported(tmp_path):
    (tmp_path / "here.png").write_bytes(b"")
    page = tmp_path / "page.md"
    text = "![a picture](here.png) and [a page that was never written](gone.md)\n"
    assert broken_links(page, text, root=tmp_path) == ["page.md:1: 'gone.md': no such file"]


def test_a_link_out_of_the_repository_is_reported_even_when_the_file_exists(tmp_path):
    root = tmp_path / "repo"
    (root / "docs").mkdir(parents=True)
    (tmp_path / "shared.md").write_text("# Shared\n")
    page = root / "docs" / "page.md"
    problems = broken_links(page, "[the contract](../../shared.md)\n", root=root)
    assert problems == ["docs/page.md:1: '../../shared.md' points outside the repository"]


def test_an_anchor_must_name_a_heading_of_the_page_it_points_into(tmp_path):
    (tmp_path / "other.md").write_text("# Other\n\n## The `report.json`, field by field\n\n## Notes\n\n## Notes\n")
    page = tmp_path / "page.md"
    good = "[f](other.md#the-reportjson-field-by-field) [n](other.md#notes-1) [self](#top)\n\n# Top\n"
    assert broken_links(page, good, root=tmp_path) == []
    assert broken_links(page, "[x](other.md#no-such-heading)\n", root=tmp_path) == [
        "page.md:1: 'other.md#no-such-heading': no heading with the anchor #no-such-heading"]


def test_code_is_not_a_link_and_web_addresses_are_not_followed(tmp_path):
    page = tmp_path / "page.md"
    text = ("Run `[not](a-link.md)` and\n\n    [nor](this.md)\n\n"
            "[py_trees](https://github.com/splintered-reality/py_trees)\n")
    assert broken_links(page, text, root=tmp_path) == []


def test_reference_style_links_are_checked_too(tmp_path):
    page = tmp_path / "page.md"
    assert broken_links(page, "[the log][log]\n\n[log]: missing.md\n", root=tmp_path) == [
        "page.md:1: 'missing.md': no such file"]


# --------------------------------------------------------------------------- the repository's pages


def test_the_pages_checked_are_the_readme_and_every_docs_page():
    names = {str(p.relative_to(ROOT)) for p in PAGES}
    assert {"README.md", "docs/README.md", "docs/measurements.md", "docs/contracts.md"} <= names


@pytest.mark.slow
@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_link_of_the_page_resolves_inside_the_repository(page):
    problems = broken_links(page, page.read_text(encoding="utf-8"))
    assert not problems, "\n".join(problems)


def test_ci_runs_the_readmes_test_command():
    """The README's second set-up command, byte for byte, is what ``.ci/run`` runs (pip told to be quiet there)."""
    command = "pip install -e '.[test]' && python -m pytest"
    readme_lines = [line.strip() for line in (ROOT / "README.md").read_text(encoding="utf-8").splitlines()]
    ci_lines = [line.strip().replace("pip install -q ", "pip install ")
                for line in (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()]
    assert command in readme_lines
    assert command in ci_lines
