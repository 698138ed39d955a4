"""A page as a person sees it: opened in headless Chromium, its console read, its images checked, a screenshot.

Debian's ``chromium`` and ``chromium-driver`` packages give the browser and
its driver (``/usr/bin/chromium``, ``/usr/bin/chromedriver``; ``.ci/run``
installs them); Selenium drives it through that driver, so nothing is
downloaded. Without them :func:`missing` says why, and the tests skip.

Also the tool for a page's screenshot in the docs::

    python tests/browser.py DIR/index.html docs/sweep-report.png [--height PX]
"""
from __future__ import annotations

import argparse
import base64
import shutil
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")

#: no sandbox (root in a container), no GPU, and nothing that talks to the network on its own
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-dev-shm-usage")

#: what the page says of each image once loaded: its address, whether it finished loading, its pixel width
IMAGES_JS = """return Array.from(document.images).map(i => ({src: i.getAttribute('src'), complete: i.complete,
                                                            naturalWidth: i.naturalWidth}));"""


def missing() -> str | None:
    """Why no page can be opened here (for a skip), or None."""
    for path, package in ((CHROMIUM, "chromium"), (CHROMEDRIVER, "chromium-driver")):
        if not path.exists():
            return f"no {path} (Debian package {package}: apt-get install -y chromium chromium-driver)"
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "no selenium (pip install -e '.[test]')"
    return None


@dataclass
class PageView:
    """What the browser made of a page."""

    title: str
    ready_state: str                                     # document.readyState: "complete" once loaded
    console: list[dict] = field(default_factory=list)    # the browser's console entries (level, message)
    images: list[dict] = field(default_factory=list)     # src, complete, naturalWidth of every <img>

    @property
    def console_errors(self) -> list[str]:
        return [e["message"] for e in self.console if e.get("level") == "SEVERE"]

    @property
    def broken_images(self) -> list[str]:
        """The images that did not resolve to a picture (not loaded, or no pixels)."""
        return [i["src"] for i in self.images if not i["complete"] or i["naturalWidth"] == 0]


def view(page: Path | str, screenshot: Path | None = None, width_px: int = 1280,
         height_px: int | None = None) -> PageView:
    """Open ``page`` (a file, or a URL) in a fresh headless Chromium; what it shows.

    ``screenshot``: also save the page as PNG, the whole page or its top ``height_px`` pixels, ``width_px`` wide.
    """
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    url = page if isinstance(page, str) and "://" in page else Path(page).resolve().as_uri()
    profile = tempfile.mkdtemp(prefix="pico-chromium-")
    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for flag in (*FLAGS, f"--user-data-dir={profile}", f"--window-size={width_px},900"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(executable_path=str(CHROMEDRIVER)), options=options)
    try:
        driver.get(url)                  # returns once the load event has fired: every image loaded or failed
        seen = PageView(title=driver.title, ready_state=driver.execute_script("return document.readyState"),
                        console=driver.get_log("browser"), images=driver.execute_script(IMAGES_JS))
        if screenshot is not None:
            size = driver.execute_cdp_cmd("Page.getLayoutMetrics", {})["cssContentSize"]
            height = size["height"] if height_px is None else min(size["height"], height_px)
            shot = driver.execute_cdp_cmd("Page.captureScreenshot", {
                "format": "png", "captureBeyondViewport": True,
                "clip": {"x": 0, "y": 0, "width": width_px, "height": height, "scale": 1}})
            screenshot.parent.mkdir(parents=True, exist_ok=True)
            screenshot.write_bytes(base64.b64decode(shot["data"]))
        return seen
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description="Screenshot a page in headless Chromium; report console errors "
                                "and images that did not resolve.")
    p.add_argument("page", help="the page: a file (index.html) or a URL")
    p.add_argument("png", type=Path, help="the screenshot to write")
    p.add_argument("--width", type=int, default=1280, help="page width [px] (default 1280)")
    p.add_argument("--height", type=int, help="keep only the top of the page [px] (default: the whole page)")
    args = p.parse_args(argv)
    why = missing()
    if why:
        print(f"browser: {why}", file=sys.stderr)
        return 2
    seen = view(args.page, args.png, args.width, args.height)
    for message in seen.console_errors:
        print(f"console error: {message}", file=sys.stderr)
    for src in seen.broken_images:
        print(f"image not resolved: {src}", file=sys.stderr)
    print(f"{args.png}: {seen.title!r}, {len(seen.images)} images, {len(seen.broken_images)} broken, "
          f"{len(seen.console_errors)} console errors")
    return 1 if seen.console_errors or seen.broken_images else 0


if __name__ == "__main__":
    sys.exit(main())
