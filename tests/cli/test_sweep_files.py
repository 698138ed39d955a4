"""A sweep's files come back to the machine that ran ``pico bench``, and its output folders are checked first.

On a cluster the workers' disks are not the user's: each run is written in
a worker's scratch folder and its files travel back with its result
(:class:`pico_cli.sweep.RunFiles`) to land under ``--out`` and ``--report``.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import pico_cli.bench
import pico_cli.bench_hospital
from pico_cli.main import main
from pico_cli.sweep import RunFiles, land_result

REPO = Path(__file__).resolve().parents[2]


def test_a_run_s_files_come_back_as_bytes_and_land_with_their_report_s_paths_moved_along(tmp_path):
    written = tmp_path / "worker" / "scratch" / "run"
    (written / "sub").mkdir(parents=True)
    (written / "run.png").write_bytes(b"\x89PNG picture")
    (written / "sub" / "map.png").write_bytes(b"map")
    (written / "report.json").write_text(json.dumps({"outcome": "finished", "picture": str(written / "run.png"),
                                                     "world": "w"}))
    files = RunFiles.gather("none/default-seed0003", written)
    result = land_result({"seed": 3, "picture": str(written / "run.png"), "_files": files}, tmp_path / "client")
    dest = tmp_path / "client" / "none" / "default-seed0003"
    assert (dest / "run.png").read_bytes() == b"\x89PNG picture" and (dest / "sub" / "map.png").read_bytes() == b"map"
    assert json.loads((dest / "report.json").read_text()) == {"outcome": "finished", "world": "w",
                                                              "picture": str(dest / "run.png")}
    assert result == {"seed": 3, "picture": str(dest / "run.png"), "folder": "none/default-seed0003"}


@pytest.mark.parametrize("folder, name", [("../escaped", "run.png"), ("/abs", "run.png"), ("ok", "../../x")])
def test_a_file_that_would_land_outside_its_folder_is_refused(tmp_path, folder, name):
    with pytest.raises(ValueError, match="not a path inside"):
        RunFiles(folder, "/scratch", {name: b"x"}).land(tmp_path)
    assert list(tmp_path.iterdir()) == []


SWEEPS = [["escape-room"], ["escape-room", "--faults"], ["hospital"], ["hospital", "--faults"]]


@pytest.fixture
def no_sweep(monkeypatch):
    """Fails the test if any work is submitted."""
    def submitted(*args, **kwargs):
        raise AssertionError("work was submitted")
    monkeypatch.setattr(pico_cli.bench, "run_sweep", submitted)
    monkeypatch.setattr(pico_cli.bench_hospital, "run_sweep", submitted)


@pytest.mark.parametrize("flag", ["--out", "--report"])
@pytest.mark.parametrize("sweep", SWEEPS, ids=" ".join)
def test_an_output_folder_under_a_regular_file_is_one_line_and_status_2_before_any_work(
        tmp_path, monkeypatch, capfd, no_sweep, sweep, flag):
    monkeypatch.chdir(tmp_path)
    Path("f").write_text("a regular file")
    code = main(["bench", *sweep, "--seeds", "0:1", flag, "f/x"])
    err = capfd.readouterr().err
    assert code == 2
    assert err.splitlines() == [f"pico: {flag}: f is a file, not a folder: cannot make f/x in it"]


def test_a_run_s_folder_taken_by_a_file_under_out_is_refused_before_any_work(tmp_path, capfd, no_sweep):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "seed-seed0000").write_text("in the way")
    code = main(["bench", "escape-room", "--seeds", "0:1", "--strategy", "seed", "--out", str(tmp_path / "out")])
    err = capfd.readouterr().err
    assert code == 2 and len(err.splitlines()) == 1 and "seed-seed0000 exists and is not a folder" in err


def _worker(address: str, cwd: Path, log: Path) -> subprocess.Popen:
    """A ``dask worker`` process working in ``cwd`` (its files in ``cwd/dask``), on this tree's pico-bt."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]))
    return subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1",
                             "--nworkers", "1", "--no-dashboard", "--local-directory", str(cwd / "dask")],
                            cwd=cwd, env=env, stdout=log.open("wb"), stderr=subprocess.STDOUT)


@pytest.mark.slow
def test_a_sweep_on_a_cluster_brings_every_report_and_picture_back_under_out_and_report(tmp_path, monkeypatch):
    """The worker works in another folder; --out and --report are relative: each file the sweep makes is
    found where the user ran pico bench, and none where the worker works."""
    from distributed import LocalCluster

    from html_pages import outside_links

    client_dir, worker_dir = tmp_path / "client", tmp_path / "worker"
    client_dir.mkdir()
    worker_dir.mkdir()
    monkeypatch.chdir(client_dir)
    with LocalCluster(n_workers=0, processes=False, protocol="tcp://", host="127.0.0.1",
                      dashboard_address="127.0.0.1:0") as scheduler:
        worker = _worker(scheduler.scheduler_address, worker_dir, tmp_path / "worker.log")
        try:
            code = main(["bench", "escape-room", "--seeds", "1:3", "--strategy", "seed",
                         "--scheduler", scheduler.scheduler_address, "--out", "out", "--report", "rep"])
        finally:
            worker.terminate()
            worker.wait(timeout=30)
    assert code == 0, (tmp_path / "worker.log").read_text()[-2000:]
    for seed in (1, 2):
        run = client_dir / "out" / f"seed-seed000{seed}"
        assert (run / "run.png").read_bytes().startswith(b"\x89PNG")
        assert json.loads((run / "report.json").read_text())["picture"] == str(Path("out") / run.name / "run.png")
    summary = json.loads((client_dir / "out" / "summary.json").read_text())
    assert summary["workers"] == scheduler.scheduler_address and summary["strategies"]["seed"]["runs"] == 2
    assert outside_links(client_dir / "rep" / "index.html") == []
    assert (client_dir / "rep" / "runs" / "seed-seed0001" / "run.png").exists()
    assert sorted(p.name for p in worker_dir.iterdir()) == ["dask"]         # nothing of the sweep's own
    assert not any(p.name in ("report.json", "run.png") for p in worker_dir.rglob("*"))
