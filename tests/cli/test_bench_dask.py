"""The bench sweep on Dask: the same runs give the same results as the work function run here directly."""
from __future__ import annotations

import io

import pytest

from pico_bt.common.errors import UserError
from pico_cli.bench import Job, run_one, summarise
from pico_cli.configs import load_configs
from pico_cli.main import main
from pico_cli.sweep import SweepConfig, progress_bar, run_sweep

# What a run decides (the simulated outcome); tick and wall times are measured, so they differ.
SAME = ("strategy", "seed", "outcome", "sim_time_s", "bumps", "path_length_m", "ticks",
        "pose_error_m", "odometry_error_m", "lower_bound_s")


@pytest.mark.slow
def test_two_dask_workers_give_the_results_of_running_each_job_here(configs):
    """Every run cut at 10 s of simulated time (300 s by default): what this proves is that a run on a worker
    is the run here, field for field, and a longer run proves that no better (the same code and configuration
    tick after tick); the changed limit, met on the workers too, shows the configuration travels with the jobs."""
    configs.sim.rules.time_limit_escape_s = 10.0
    jobs = [Job("default", 0), Job("seed", 0), Job("seed", 1), Job("seed", 2)]
    here = {(j.strategy, j.seed): run_one(j, configs) for j in jobs}
    on_dask = {(r["strategy"], r["seed"]): r for r in run_sweep(run_one, configs, jobs, jobs=2)}
    assert on_dask.keys() == here.keys()
    for key, expected in here.items():
        got = on_dask[key]
        assert {k: got.get(k) for k in SAME} == {k: expected.get(k) for k in SAME}, key
        assert len(got["_tick_ms"]) == got["ticks"]
    assert summarise([on_dask[("default", 0)]])["finished"] == here[("default", 0)]["success"]


@pytest.mark.slow
def test_local_workers_drop_only_the_heartbeat_that_races_the_closing_scheduler():
    import logging

    from pico_cli.sweep import LAST_HEARTBEAT, _client, _LastHeartbeat

    def record(msg: str) -> logging.LogRecord:
        return logging.LogRecord("distributed.worker", logging.ERROR, __file__, 1, msg, None, None)
    assert not _LastHeartbeat().filter(record(LAST_HEARTBEAT + "."))
    assert _LastHeartbeat().filter(record("Compute Failed"))
    client = _client(1, None, SweepConfig())
    try:
        installed = client.run(lambda: [type(f).__name__ for f in logging.getLogger("distributed.worker").filters])
    finally:
        client.close()
        client.cluster.close()
    assert list(installed.values()) == [["_LastHeartbeat"]]


@pytest.mark.slow
def test_a_scheduler_that_does_not_answer_is_a_user_error():
    with pytest.raises(UserError, match="--scheduler"):
        list(run_sweep(run_one, load_configs(None), [Job("seed", 0)], scheduler="tcp://127.0.0.1:9",
                       config=SweepConfig(connect_timeout_s=1.0)))


@pytest.mark.slow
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


def test_a_hospital_mission_that_saved_its_map_without_parking_is_counted_and_the_sweep_goes_on(monkeypatch):
    """The map of a mission that gave up parking has no parked pose: there is nothing for a second
    program to start from, so it is not run (it used to end the whole benchmark with a user error)."""
    import pico_cli.run
    from pico_cli import bench_hospital

    calls = []

    def fake_run_task(req, keep_ticks=False):
        calls.append(req)
        req.out_dir.mkdir(parents=True)
        (req.out_dir / "HospitalRoom.json").write_text("{}")      # saved on giving up, no parked pose
        return {"world": "w", "outcome": "stalled", "bumps": 0, "explored": False, "parked": False,
                "object_found": False, "sim_time_s": 131.2, "spoken_at": [], "rooms_visited": ["hallway"]}

    monkeypatch.setattr(pico_cli.run, "run_task", fake_run_task)
    rec = bench_hospital.run_hospital_job(bench_hospital.HospitalJob(0, files="seed0000"), load_configs(None))
    assert len(calls) == 1 and rec["second"] is None
    summary = bench_hospital.summarise([rec])
    assert summary["explored_and_parked"] == 0 and summary["stalled"] == 1 and summary["second_runs"] == 0


def test_a_second_program_whose_parked_pose_is_not_free_is_counted_as_not_found_and_the_sweep_goes_on(monkeypatch):
    """The second program stands where the first run truly parked; should that not be free (the robot
    parked in contact), that one world records it and the sweep goes on."""
    import pico_cli.run
    from pico_bt.common.errors import UserError
    from pico_cli import bench_hospital

    calls = []

    def fake_run_task(req, keep_ticks=False):
        calls.append(req)
        if req.start_parked:
            raise UserError(f"--stand-at ({req.stand_at.x:.2f}, {req.stand_at.y:.2f}) is not free in this world")
        req.out_dir.mkdir(parents=True)
        (req.out_dir / "HospitalRoom.json").write_text("{}")
        return {"world": "w", "outcome": "finished", "bumps": 0, "explored": True, "parked": True,
                "object_found": True, "sim_time_s": 190.0, "parked_pose": [0.1, 1.0, 0.0],
                "spoken_at": [[150.0, "I am parked!"], [190.0, "I found the object!"]], "rooms_visited": ["hallway"]}

    monkeypatch.setattr(pico_cli.run, "run_task", fake_run_task)
    rec = bench_hospital.run_hospital_job(bench_hospital.HospitalJob(3, files="seed0003"), load_configs(None))
    assert len(calls) == 2 and calls[1].start_parked and (calls[1].stand_at.x, calls[1].stand_at.y) == (0.1, 1.0)
    assert rec["second"]["outcome"] == "not started: --stand-at (0.10, 1.00) is not free in this world"
    assert not rec["second"]["found"]
    summary = bench_hospital.summarise([rec])
    assert summary["second_runs"] == 1 and summary["second_found"] == 0 and summary["second_failed"] == [3]
    assert summary["explored_and_parked"] == 1
