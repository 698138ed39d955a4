"""Stand-ins for a sweep's runs, so report pages can be made in a test without minutes of simulation.

:func:`sweep_here` runs a sweep's work function in this process, one item
after the other, and lands each result's files as :func:`pico_cli.sweep.run_sweep`
does. :func:`fake_escape_run` and :func:`fake_hospital_run` replace
``pico_cli.run.run_task``: they write what a run writes (report.json, a
small run.png drawn by matplotlib; a hospital's saved map and map.png) and
return its report, with outcomes fixed by the world's seed and the fault
class (the sweep's configurations are told apart by their fault settings).
"""
from __future__ import annotations

import json
from pathlib import Path

from matplotlib.figure import Figure

from pico_cli.sweep import land_result


def sweep_here(fn, shared, items, jobs=0, scheduler=None, config=None, land_in=None):
    """:func:`pico_cli.sweep.run_sweep` without Dask: ``fn(item, shared)`` here, in order."""
    for item in items:
        yield land_result(fn(item, shared), land_in)


def tiny_png(path: Path, text: str) -> None:
    fig = Figure(figsize=(1.6, 1.2), dpi=50)
    fig.text(0.5, 0.5, text, ha="center")
    fig.savefig(path)


def _faulty(req) -> bool:
    """A run of a fault class that blacks the laser out (the fakes fail those)."""
    return req.configs.sim.faults.blackout_s > 0


def _write(req, report: dict) -> dict:
    if req.out_dir is not None:
        req.out_dir.mkdir(parents=True, exist_ok=True)
        if req.pictures:
            tiny_png(req.out_dir / "run.png", f"{report['outcome']} {req.seed}")
            report["picture"] = str(req.out_dir / "run.png")
        (req.out_dir / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    return dict(report)


def fake_escape_run(req, keep_ticks=False) -> dict:
    """An escape run: seed 1 of the strategy 'seed' and every blackout run time out, the others finish
    after 20 + seed s."""
    failed = (req.strategy == "seed" and req.seed == 1) or _faulty(req)
    report = {"task": "escape-room", "world": f"room-{req.seed}", "seed": req.seed, "strategy": req.strategy,
              "outcome": "timeout" if failed else "finished", "success": not failed,
              "sim_time_s": 300.0 if failed else 20.0 + req.seed, "bumps": 0, "ticks": 2,
              "tick_ms": {"p50": 1.0, "p99": 2.0, "max": 2.0}}
    out = _write(req, report)
    if keep_ticks:
        out["_tick_ms"], out["_tick_cpu_ms"] = [1.0, 2.0], [1.0, 1.5]
    return out


def fake_hospital_run(req, keep_ticks=False) -> dict:
    """A hospital run: seed 1's mission bumps before parking; seed 2's second program does not find the
    object; blackout runs stall; the others park at 100 + seed s and finish at 150 + seed s."""
    second = req.map_file is not None
    if second:
        found = req.seed != 2
        report = {"outcome": "finished" if found else "stalled", "sim_time_s": 30.0, "bumps": 0,
                  "explored": False, "parked": True, "object_found": found,
                  "spoken_at": [[30.0, "I found the object!"]] if found else []}
    elif req.seed == 1 or _faulty(req):
        report = {"outcome": "stalled" if _faulty(req) else "bumped", "sim_time_s": 80.0, "bumps": int(req.seed == 1),
                  "explored": False, "parked": False, "object_found": False, "spoken_at": []}
    else:
        report = {"outcome": "finished", "sim_time_s": 150.0 + req.seed, "bumps": 0, "explored": True,
                  "parked": True, "object_found": True, "parked_pose": [0.1, 0.0, 0.0],
                  "spoken_at": [[100.0 + req.seed, "I am parked!"], [150.0 + req.seed, "I found the object!"]]}
    report.update({"task": "hospital", "world": f"hospital-{req.seed}", "seed": req.seed, "strategy": "default",
                   "success": report["outcome"] == "finished", "map_precision": 0.9, "map_recall": 0.8,
                   "rooms_visited": ["hallway"]})
    out = _write(req, report)
    if req.out_dir is not None and not second:
        (req.out_dir / "HospitalRoom.json").write_text("{}")
        tiny_png(req.out_dir / "map.png", "map")
    if keep_ticks:
        out["_tick_ms"], out["_tick_cpu_ms"] = [1.0, 2.0], [1.0, 1.5]
    return out
