"""``pico bench controller``: a run's inputs replayed into fresh controllers give the run's commands, timed."""
from __future__ import annotations

import dataclasses
import re

import pytest

from pico_cli.bench_controller import STAGES, record, replay
from pico_cli.configs import load_configs
from pico_cli.main import main


@pytest.fixture(scope="module")
def escape_run():
    configs = load_configs(None)
    ticks, report = record("escape-room", None, 0, configs)
    return configs, ticks, report


@pytest.mark.slow
def test_a_replay_sends_the_runs_commands_tick_for_tick_and_times_every_tick_and_stage(escape_run):
    configs, ticks, report = escape_run
    assert report["outcome"] == "finished" and len(ticks) == report["ticks"]
    r = replay(ticks, "escape-room", configs, None)
    assert r.first_difference is None
    assert len(r.cpu_ms) == len(ticks) and min(r.cpu_ms) >= 0.0
    assert set(r.stage_cpu_ms) <= set(STAGES) and {"perception", "world model", "decision", "control"} <= set(r.stage_cpu_ms)
    total, staged = sum(r.cpu_ms), sum(r.stage_cpu_ms.values())
    assert staged <= total * 1.001 + 1.0 and staged >= 0.9 * total     # the stages are the tick, nearly all of it


@pytest.mark.slow
def test_a_replay_that_does_not_send_what_the_run_sent_is_caught_at_the_first_tick_it_differs(escape_run):
    configs, ticks, _ = escape_run
    k = len(ticks) // 2
    tampered = list(ticks)
    vx, vy, va, say = ticks[k].command
    tampered[k] = dataclasses.replace(ticks[k], command=(vx + 0.1, vy, va, say))
    assert replay(tampered, "escape-room", configs, None).first_difference == k


@pytest.mark.slow
def test_the_command_prints_each_replay_and_refuses_zero_rounds(capsys):
    assert main(["bench", "controller", "--task", "escape-room", "--rounds", "1"]) == 0
    out = capsys.readouterr().out
    assert "ticks recorded in a run that finished" in out
    assert "replay 1: thread CPU p50" in out and "the run's commands, tick for tick" in out
    assert "perception" in out
    ref = re.search(r"machine reference \(.*\): ([0-9.]+) ms", out)
    p99 = re.search(r"p99 ([0-9.]+), max", out)
    multiple = re.search(r"p99 = ([0-9.]+) references", out)
    assert ref and p99 and multiple and float(ref.group(1)) > 0
    assert abs(float(multiple.group(1)) - float(p99.group(1)) / float(ref.group(1))) < 0.02 * float(multiple.group(1)) + 0.01
    assert main(["bench", "controller", "--rounds", "0"]) == 2
    assert "--rounds: expected a positive number, got 0" in capsys.readouterr().err


@pytest.mark.slow
def test_a_saved_recording_replays_as_the_run_and_a_changed_command_in_it_is_caught(escape_run, tmp_path):
    from pico_cli.bench_controller import load_recording, save_recording

    configs, ticks, report = escape_run
    path = tmp_path / "rec.npz"
    save_recording(path, ticks, {"task": "escape-room", "world": "w", "seed": 0, "strategy": "default", "hint": None,
                                 "run": {}})
    loaded, meta = load_recording(path)
    assert meta["task"] == "escape-room" and len(loaded) == len(ticks)
    assert [t.command for t in loaded] == [t.command for t in ticks]
    assert replay(loaded, "escape-room", configs, None).first_difference is None
    k = len(loaded) // 3
    vx, vy, va, say = loaded[k].command
    loaded[k] = dataclasses.replace(loaded[k], command=(vx, vy, va + 1e-9, say))
    assert replay(loaded, "escape-room", configs, None).first_difference == k


def test_a_file_that_is_not_a_recording_is_refused_in_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.npz"
    bad.write_text("not numpy")
    assert main(["bench", "controller", "--recording", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("pico: ") and "not a recording" in err and "\n" not in err


@pytest.mark.slow
def test_a_replay_of_a_one_second_run_sends_its_commands(configs):
    """The quick form of the replay above: a run cut at 1 s, replayed into a fresh controller."""
    configs.sim.rules.time_limit_escape_s = 1.0
    ticks, report = record("escape-room", None, 0, configs)
    assert report["outcome"] == "timeout" and len(ticks) == report["ticks"] >= 19
    assert replay(ticks, "escape-room", configs, None).first_difference is None
    vx, vy, va, say = ticks[-1].command
    tampered = ticks[:-1] + [dataclasses.replace(ticks[-1], command=(vx, vy, va + 0.2, say))]
    assert replay(tampered, "escape-room", configs, None).first_difference == len(ticks) - 1


@pytest.mark.slow
def test_the_reference_workload_does_not_run_the_controllers_code(monkeypatch):
    """The yardstick must not shrink with the code it measures: it runs without perception, which is timed apart."""
    import pico_bt.perception.pipeline as pipeline
    from pico_cli.bench_controller import perception_ms, reference_ms

    def broken(*args, **kwargs):
        raise AssertionError("the reference ran perception")

    monkeypatch.setattr(pipeline, "extract_features", broken)
    assert reference_ms() > 0.0
    with pytest.raises(AssertionError, match="ran perception"):
        perception_ms(2)
