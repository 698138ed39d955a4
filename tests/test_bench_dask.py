"""The bench sweep on Dask: the same runs give the same results as the work function run here directly."""
from __future__ import annotations

import io

import pytest

from pico_bt.errors import UserError
from pico_cli.bench import Job, run_one, summarise
from pico_cli.configs import load_configs
from pico_cli.main import main
from pico_cli.sweep import SweepConfig, progress_bar, run_sweep

# What a run decides (the simulated outcome); tick and wall times are measured, so they differ.
SAME = ("strategy", "seed", "outcome", "sim_time_s", "bumps", "path_length_m", "ticks",
        "pose_error_m", "odometry_error_m", "lower_bound_s")


def test_two_dask_workers_give_the_results_of_running_each_job_here():
    configs = load_configs(None)
    jobs = [Job("default", 0), Job("seed", 0), Job("seed", 1), Job("seed", 2)]
    here = {(j.strategy, j.seed): run_one(j, configs) for j in jobs}
    on_dask = {(r["strategy"], r["seed"]): r for r in run_sweep(run_one, configs, jobs, jobs=2)}
    assert on_dask.keys() == here.keys()
    for key, expected in here.items():
        got = on_dask[key]
        assert {k: got.get(k) for k in SAME} == {k: expected.get(k) for k in SAME}, key
        assert len(got["_tick_ms"]) == got["ticks"]
    assert summarise([on_dask[("default", 0)]])["finished"] == here[("default", 0)]["success"]


def test_a_scheduler_that_does_not_answer_is_a_user_error():
    with pytest.raises(UserError, match="--scheduler"):
        list(run_sweep(run_one, load_configs(None), [Job("seed", 0)], scheduler="tcp://127.0.0.1:9",
                       config=SweepConfig(connect_timeout_s=1.0)))


def test_a_scheduler_without_workers_is_a_user_error():
    from distributed import LocalCluster

    with LocalCluster(n_workers=0, processes=False, dashboard_address=None) as empty:
        with pytest.raises(UserError, match="no worker"):
            list(run_sweep(run_one, load_configs(None), [Job("seed", 0)], scheduler=empty.scheduler_address,
                           config=SweepConfig(worker_wait_s=1.0)))


def test_jobs_and_scheduler_together_are_one_line_and_status_2(capsys):
    code = main(["bench", "escape-room", "--seeds", "0:1", "--jobs", "2", "--scheduler", "tcp://127.0.0.1:9"])
    err = capsys.readouterr().err
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "--scheduler" in err


def test_version_is_printed(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.startswith("pico ")


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_progress_bar_shows_on_a_terminal_and_is_quiet_on_a_pipe():
    for stream, shown in ((_Terminal(), True), (io.StringIO(), False)):
        with progress_bar(2, stream=stream) as bar:
            bar.update(2)
        assert ("2/2" in stream.getvalue()) is shown, stream.getvalue()
