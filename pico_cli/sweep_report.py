"""Sweep reports: ``pico bench ... --report DIR`` writes ``DIR/index.html``, its plots and the runs it shows.

A page (:class:`Page`) is what a sweep's builder (``pico_cli.bench``,
``pico_cli.bench_hospital``) says about it: what was run, the summary
tables, plots of the distributions (matplotlib figures, drawn here from the
records: :func:`histogram_figure`, :func:`box_figure`,
:func:`outcome_figure`), and the runs worth a look (every failure, the
slowest), each with its picture and its report.json.

:func:`write_report` makes it self-contained: the plots are PNG files in
``DIR/plots``, every shown run's files are copied into ``DIR/runs``, the
sweep's summary is ``DIR/summary.json``, and the page links them all
relatively, so ``DIR`` can be zipped, moved or served as it is. The HTML
comes from a Jinja2 template (``templates/sweep_report.html``) with
autoescaping, so a world's or a note's text cannot break the page.
"""
from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from pico_bt.common.params import param
from pico_cli.sweep import copy_run_folder

#: the files of a run folder a report copies, when they exist: the report first, then its pictures
RUN_FILES = ("report.json", "run.png", "map.png")

#: one colour per outcome, the same on every plot (colour-blind-safe Okabe-Ito hues)
OUTCOME_COLOURS = {"finished": "#009E73", "bumped": "#D55E00", "stalled": "#E69F00", "timeout": "#56B4E9",
                   "error": "#000000"}
OTHER_COLOUR = "#999999"


@dataclass(frozen=True)
class ReportConfig:
    """How a sweep report is drawn."""

    slowest_runs: int = param(4, "runs", "slowest successful runs shown with their pictures, per strategy",
                              lo=0, hi=1000)
    plot_width_in: float = param(9.0, "in", "width of a plot", lo=2.0, hi=40.0)
    plot_height_in: float = param(3.0, "in", "height of a histogram", lo=1.0, hi=40.0)
    plot_row_in: float = param(0.4, "in", "height of one row (a class) of a per-class plot", lo=0.1, hi=5.0)
    plot_dpi: int = param(100, "dpi", "resolution of the plots", lo=30, hi=600)
    histogram_bins: int = param(20, "bins", "bins of a histogram", lo=2, hi=500)


@dataclass
class Table:
    """A summary table: a caption, the column heads, rows of cells (None shows as '-')."""

    caption: str
    heads: list[str]
    rows: list[list[Any]]


@dataclass
class ShownRun:
    """A run the page shows with its picture and a link to its report.json."""

    group: str                    # its strategy, fault class or program
    label: str                    # which run, e.g. "seed 3"
    outcome: str
    time_s: float | None          # simulated time to the outcome [s]
    why: str                      # why it is shown: "failed", "slowest", ...
    folder: Path | None           # its folder on this machine (report.json, run.png); None: it wrote none
    name: str = ""                # its folder's name under the report's runs/ (default: group and label)


@dataclass
class Page:
    """Everything one report page says about a sweep."""

    title: str
    about: list[str]                                # what was run, one sentence a line
    tables: list[Table]
    figures: list[tuple[str, str, Figure]]          # (file stem, title, figure)
    runs: list[ShownRun]
    notes: list[str] = field(default_factory=list)  # e.g. each fault class in words
    summary: dict = field(default_factory=dict)     # written beside the page as summary.json


def _figure(cfg: ReportConfig, height_in: float) -> Figure:
    return Figure(figsize=(cfg.plot_width_in, height_in), dpi=cfg.plot_dpi, layout="constrained")


def histogram_figure(groups: Mapping[str, Sequence[float]], xlabel: str, cfg: ReportConfig) -> Figure | None:
    """Overlaid step histograms of each group's values on shared bins; None when no group has a value.

    The legend gives each group's count and median.
    """
    data = {k: np.asarray(v, float) for k, v in groups.items() if len(v)}
    if not data:
        return None
    every = np.concatenate(list(data.values()))
    lo, hi = float(every.min()), float(every.max())
    if hi <= lo:                      # every value the same (all maps perfect): one bin around it, not [v, v + 1]
        pad = max(abs(lo) * 0.05, 1e-3)
        lo, hi = lo - pad, hi + pad
    bins = np.linspace(lo, hi, cfg.histogram_bins + 1)
    fig = _figure(cfg, cfg.plot_height_in)
    ax = fig.add_subplot()
    for name, v in data.items():
        ax.hist(v, bins=bins, histtype="step", linewidth=1.8, label=f"{name} (n = {len(v)}, median {np.median(v):.3g})")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("runs")
    ax.yaxis.get_major_locator().set_params(integer=True)
    fig.legend(loc="outside lower center", ncols=min(len(data), 2), fontsize="small", frameon=False)
    ax.grid(alpha=0.3)
    return fig


def box_figure(groups: Mapping[str, Sequence[float]], xlabel: str, cfg: ReportConfig) -> Figure | None:
    """One horizontal box plot per group, top to bottom in the mapping's order, with every value as a dot;
    a group without values says so. None when no group has a value."""
    names = list(groups)
    if not any(len(v) for v in groups.values()):
        return None
    fig = _figure(cfg, max(cfg.plot_height_in, 0.8 + cfg.plot_row_in * len(names)))
    ax = fig.add_subplot()
    rows = np.arange(len(names))[::-1]                 # the first group on top
    filled = [(row, np.asarray(groups[n], float)) for row, n in zip(rows, names) if len(groups[n])]
    ax.boxplot([v for _, v in filled], positions=[row for row, _ in filled], orientation="horizontal",
               widths=0.6, showfliers=False, medianprops={"color": "black"})
    rng = np.random.default_rng(0)                     # the dots' vertical jitter only, the same on every page
    for row, v in filled:
        ax.plot(v, row + rng.uniform(-0.15, 0.15, len(v)), "o", markersize=3, alpha=0.6, color="#0072B2")
    for row, n in zip(rows, names):
        if not len(groups[n]):
            ax.text(0.01, row, "no value", transform=ax.get_yaxis_transform(), va="center", color="#666666")
    ax.set_yticks(rows, [f"{n} ({len(groups[n])})" for n in names])
    ax.set_ylim(-0.7, len(names) - 0.3)
    ax.set_xlabel(xlabel)
    ax.grid(axis="x", alpha=0.3)
    return fig


def outcome_figure(counts: Mapping[str, Mapping[str, int]], outcomes: Sequence[str], cfg: ReportConfig,
                   labels: Mapping[str, str] | None = None) -> Figure:
    """Stacked horizontal bars: per group (top to bottom in the mapping's order) the runs of each outcome.

    ``labels`` renames outcomes in the legend (e.g. finished -> "mission
    done"); each segment is marked with its count.
    """
    labels = labels or {}
    names = list(counts)
    fig = _figure(cfg, max(1.6, 1.0 + cfg.plot_row_in * len(names)))
    ax = fig.add_subplot()
    rows = np.arange(len(names))[::-1]
    left = np.zeros(len(names))
    for outcome in outcomes:
        n = np.array([counts[g].get(outcome, 0) for g in names], float)
        if not n.any():
            continue
        bars = ax.barh(rows, n, left=left, height=0.7, color=OUTCOME_COLOURS.get(outcome, OTHER_COLOUR),
                       label=labels.get(outcome, outcome))
        ax.bar_label(bars, labels=[str(int(x)) if x else "" for x in n], label_type="center", fontsize="small",
                     color="white" if outcome in ("error", "bumped") else "black")
        left += n
    ax.set_yticks(rows, names)
    ax.set_xlabel("runs")
    ax.set_xlim(0, max(left.max(), 1))
    fig.legend(loc="outside lower center", ncols=len(outcomes), fontsize="small", frameon=False)
    return fig


def slowest(records: Sequence[dict], n: int, time_key: str = "sim_time_s") -> list[dict]:
    """The ``n`` records with the largest ``time_key`` (those that have one), slowest first."""
    timed = [r for r in records if r.get(time_key) is not None]
    return sorted(timed, key=lambda r: r[time_key], reverse=True)[:n]


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "-", text).strip("-") or "run"


def _cell(value: Any) -> str:
    return "-" if value is None else str(value)


def write_report(page: Page, dest: Path, cfg: ReportConfig = ReportConfig()) -> Path:
    """Write ``page`` into ``dest`` (index.html, plots/, runs/, summary.json); the path of index.html.

    Every link on the page is relative and points into ``dest``.
    """
    from jinja2 import Environment, PackageLoader, select_autoescape

    dest.mkdir(parents=True, exist_ok=True)
    plots = []
    for stem, title, fig in page.figures:
        name = f"plots/{_slug(stem)}.png"
        (dest / "plots").mkdir(exist_ok=True)
        fig.savefig(dest / name)
        plots.append({"title": title, "src": name})
    runs, taken = [], set()
    for run in page.runs:
        shown = {"group": run.group, "label": run.label, "outcome": run.outcome, "why": run.why,
                 "time": None if run.time_s is None else f"{run.time_s:.1f} s", "picture": None, "report": None,
                 "map": None}
        if run.folder is not None and (run.folder / "report.json").exists():
            slug = _slug(run.name or f"{run.group}-{run.label}")
            while slug in taken:               # two runs of the same name (a second run of a world): keep both
                slug += "-"
            taken.add(slug)
            copy_run_folder(run.folder, dest / "runs" / slug, [n for n in RUN_FILES if (run.folder / n).exists()])
            for key, name in (("report", "report.json"), ("picture", "run.png"), ("map", "map.png")):
                if (dest / "runs" / slug / name).exists():
                    shown[key] = f"runs/{slug}/{name}"
        runs.append(shown)
    (dest / "summary.json").write_text(json.dumps(page.summary, indent=2, allow_nan=False) + "\n")
    env = Environment(loader=PackageLoader("pico_cli", "templates"), autoescape=select_autoescape())
    html = env.get_template("sweep_report.html").render(
        title=page.title, about=page.about, notes=page.notes, plots=plots, runs=runs,
        tables=[{"caption": t.caption, "heads": t.heads, "rows": [[_cell(c) for c in row] for row in t.rows]}
                for t in page.tables])
    index = dest / "index.html"
    index.write_text(html, encoding="utf-8")
    return index
