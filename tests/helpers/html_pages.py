"""A report page read as a file: its images, its links, its table cells, and which links leave its folder."""
from __future__ import annotations

from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import urlsplit


class _Links(HTMLParser):
    """Every ``<img src>`` and ``<a href>`` of a page, and the text of its table cells."""

    def __init__(self) -> None:
        super().__init__()
        self.images: list[str] = []
        self.links: list[str] = []
        self.cells: list[str] = []
        self._in_cell = False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            self.images.append(a["src"])
        elif tag == "a":
            self.links.append(a["href"])
        self._in_cell = tag in ("td", "th")

    def handle_endtag(self, tag):
        self._in_cell = False

    def handle_data(self, data):
        if self._in_cell and data.strip():
            self.cells.append(data.strip())


def read_page(index: Path) -> _Links:
    page = _Links()
    page.feed(index.read_text(encoding="utf-8"))
    return page


def outside_links(index: Path) -> list[str]:
    """The page's links and images that are not relative paths to a file inside the page's folder."""
    page = read_page(index)
    root = index.parent.resolve()
    bad = []
    for ref in page.images + page.links:
        parts = urlsplit(ref)
        target = (index.parent / parts.path).resolve()
        if parts.scheme or parts.netloc or ref.startswith("/") or not target.is_relative_to(root) \
                or not target.is_file():
            bad.append(ref)
    return bad
