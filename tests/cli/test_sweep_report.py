"""Sweep reports (``pico bench ... --report DIR``): pages a person opens, self-contained in DIR.

One real escape-room sweep (two short runs of the 2018 wall follower on a
local Dask cluster, one of them a timeout) and three pages from stand-in runs (a fault campaign, a
hospital sweep and its campaign: tests/sweep_fakes.py) are made once; the
tests read them as files, and as headless Chromium shows them.
"""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from markupsafe import escape

import browser
from html_pages import outside_links, read_page
import sweep_fakes
from pico_cli.main import main
from pico_cli.sweep_report import ReportConfig, outcome_figure

#: the pages come from real sweeps and open in a real browser
pytestmark = pytest.mark.slow

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def pages(tmp_path_factory) -> dict[str, Path]:
    """index.html of each kind of sweep: escape (a real sweep), escape faults, hospital, hospital faults."""
    import pico_cli.bench
    import pico_cli.bench_hospital
    import pico_cli.run
    import sim.generate
    import sim.lowerbound

    root = tmp_path_factory.mktemp("reports")
    made = {}
    # a real sweep: the seed strategy times out in room 1 and finishes in room 2
    code = main(["bench", "escape-room", "--seeds", "1:3", "--strategy", "seed", "--jobs", "1",
                 "--out", str(root / "escape-out"), "--report", str(root / "escape")])
    assert code == 0
    made["escape"] = root / "escape" / "index.html"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(pico_cli.bench, "run_sweep", sweep_fakes.sweep_here)
        mp.setattr(pico_cli.bench_hospital, "run_sweep", sweep_fakes.sweep_here)
        mp.setattr(sim.generate, "generate_escape_room", lambda seed: None)
        mp.setattr(sim.generate, "generate_hospital", lambda seed, furnished=False: None)
        mp.setattr(sim.lowerbound, "escape_lower_bound", lambda world, r, v: 10.0)
        mp.setattr(pico_cli.run, "run_task", sweep_fakes.fake_escape_run)
        assert main(["bench", "escape-room", "--faults", "--seeds", "0:3", "--report", str(root / "faults")]) == 0
        mp.setattr(pico_cli.run, "run_task", sweep_fakes.fake_hospital_run)
        assert main(["bench", "hospital", "--seeds", "0:3", "--report", str(root / "hospital")]) == 0
        assert main(["bench", "hospital", "--faults", "--seeds", "0:2", "--report",
                     str(root / "hospital-faults")]) == 0
    made.update({k: root / k / "index.html" for k in ("faults", "hospital", "hospital-faults")})
    return made


def shown_runs(index: Path) -> dict[str, dict]:
    """The report.json of every run the page shows, by its folder under runs/."""
    return {Path(ref).parent.name: json.loads((index.parent / ref).read_text())
            for ref in read_page(index).links if ref.endswith("report.json")}


def test_an_escape_sweep_report_shows_the_table_the_plots_and_the_failed_run_with_its_report(pages):
    index = pages["escape"]
    page = read_page(index)
    assert outside_links(index) == []
    assert {"strategy", "seed", "median ratio", "timeout"} <= set(page.cells)
    for plot in ("plots/times.png", "plots/time-ratios.png"):
        assert plot in page.images
        data = (index.parent / plot).read_bytes()
        assert data.startswith(PNG) and b"Matplotlib" in data         # drawn by the plotting library
    runs = shown_runs(index)
    failed = runs["seed-seed0001"]                                    # the timeout, with its picture
    assert failed["outcome"] == "timeout" and "runs/seed-seed0001/run.png" in page.images
    assert Path(failed["picture"]) == index.parent / "runs" / "seed-seed0001" / "run.png"
    assert set(runs) == {"seed-seed0001", "seed-seed0002"}                # and the slowest that finished
    summary = json.loads((index.parent / "summary.json").read_text())
    assert summary == json.loads((index.parent.parent / "escape-out" / "summary.json").read_text())
    assert summary["strategies"]["seed"]["timeout"] == 1


def test_a_fault_campaign_report_has_a_row_and_the_outcomes_of_every_class_and_each_failed_run(pages):
    from pico_cli.faults import load_fault_classes

    index = pages["faults"]
    page = read_page(index)
    classes = [c.name for c in load_fault_classes()]
    assert outside_links(index) == []
    assert set(classes) <= set(page.cells)
    assert {"plots/outcomes.png", "plots/times.png", "plots/time-ratios.png"} <= set(page.images)
    html = index.read_text()
    assert all(str(escape(f"{c.name}: {c.what}")) in html for c in load_fault_classes())   # each class in words
    failed = {name for name, rep in shown_runs(index).items() if rep["outcome"] != "finished"}
    assert failed == {f"laser-blackout-default-seed000{i}" for i in range(3)}


def test_a_hospital_report_shows_the_failed_mission_and_the_second_program_that_did_not_find_it(pages):
    index = pages["hospital"]
    page = read_page(index)
    assert outside_links(index) == []
    assert {"plots/times.png", "plots/map-scores.png"} <= set(page.images)
    runs = shown_runs(index)
    assert runs["seed0001-mission"]["outcome"] == "bumped"
    assert runs["seed0002-second"]["object_found"] is False
    assert "runs/seed0001-mission/map.png" in page.links
    assert "explored every room and parked" in page.cells


def test_a_hospital_fault_campaign_report_counts_outcomes_per_class(pages):
    index = pages["hospital-faults"]
    assert outside_links(index) == []
    assert "plots/outcomes.png" in read_page(index).images
    summary = json.loads((index.parent / "summary.json").read_text())
    stalled = {c["name"]: c["summary"]["stalled"] for c in summary["classes"]}
    assert stalled["laser-blackout"] == 3 and stalled["none"] == 0      # seeds 0, 1 and the built-in world


def test_the_outcome_plot_stacks_each_class_s_counts():
    counts = {"none": {"finished": 3}, "laser-blackout": {"finished": 1, "bumped": 1, "timeout": 1}}
    fig = outcome_figure(counts, ("finished", "bumped", "stalled", "timeout", "error"), ReportConfig())
    bars = [(round(p.get_y() + p.get_height() / 2), p.get_x(), p.get_width()) for p in fig.axes[0].patches
            if p.get_width() > 0]
    # rows top to bottom: none at y = 1, laser-blackout at y = 0; finished, then bumped, then timeout
    assert sorted(bars) == [(0, 0.0, 1.0), (0, 1.0, 1.0), (0, 2.0, 1.0), (1, 0.0, 3.0)]


@pytest.mark.parametrize("kind", ["escape", "faults", "hospital", "hospital-faults"])
def test_the_report_in_headless_chromium_loads_without_console_errors_and_every_image_resolves(
        pages, kind, tmp_path):
    why = browser.missing()
    if why:
        pytest.skip(f"no browser to open the page in: {why}")
    shot = tmp_path / "page.png"
    seen = browser.view(pages[kind], shot)
    assert seen.ready_state == "complete" and seen.title.startswith("pico bench")
    assert seen.console_errors == []
    assert len(seen.images) >= 2 and seen.broken_images == []
    data = shot.read_bytes()
    assert data.startswith(PNG) and int.from_bytes(data[16:20], "big") == 1280    # the IHDR width


def test_the_browser_check_sees_a_picture_that_did_not_resolve_and_a_moved_report_still_shows_the_rest(
        pages, tmp_path):
    why = browser.missing()
    if why:
        pytest.skip(f"no browser to open the page in: {why}")
    moved = tmp_path / "moved"
    shutil.copytree(pages["escape"].parent, moved)
    (moved / "runs" / "seed-seed0001" / "run.png").unlink()
    seen = browser.view(moved / "index.html")
    assert seen.broken_images == ["runs/seed-seed0001/run.png"]
    assert seen.console_errors and "ERR_FILE_NOT_FOUND" in seen.console_errors[0]
    assert np.sum([i["naturalWidth"] > 0 for i in seen.images]) == len(seen.images) - 1
