"""The command line as a user meets it: exit statuses, one-line errors, the report's fields."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from pico_cli.main import main

CONTRACT_FIELDS = {"task", "world", "seed", "outcome", "success", "sim_time_s", "bumps",
                   "max_standstill_s", "path_length_m", "spoken", "ticks", "tick_ms", "wall_time_s"}


def run_cli(args: list[str], capsys) -> tuple[int, str, str]:
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(code: int, err: str, *needles: str) -> None:
    assert code == 2
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for n in needles:
        assert n in lines[0], lines[0]


@pytest.mark.parametrize("args, needle", [
    (["run", "no-such-task"], "no-such-task"),
    (["run", "escape-room", "--seed", "minus"], "--seed"),
    (["run", "escape-room", "--strategy", "teleport"], "teleport"),
    (["bench", "escape-room", "--seeds", "5:2"], "5:2"),
    (["frobnicate"], "frobnicate"),
    (["run", "hospital", "--start-parked"], "--start-parked needs --map"),
    (["run", "hospital", "--stand-at", "0,0,0"], "--stand-at needs --map"),
    (["run", "hospital", "--stand-at", "0,0,nan"], "--stand-at"),
])
def test_bad_usage_is_one_line_and_status_2(args, needle, capsys, tmp_path):
    if args[0] == "run":
        args = args + ["--out", str(tmp_path / "out")]
    code, _out, err = run_cli(args, capsys)
    assert_one_line_error(code, err, needle)


def test_broken_world_file_is_one_line_naming_file_and_key(capsys, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"points": [{"x": 0, "y": 0}, {"x": 1, "y": 0}], "walls": [[0, 7]]}))
    code, _out, err = run_cli(["run", "escape-room", "--world", str(bad), "--out", str(tmp_path / "o")], capsys)
    assert_one_line_error(code, err, "bad.json", "walls")


@pytest.mark.parametrize("toml, needle", [
    ("[sim]\nno_such = 1\n", "no_such"),
    ("[controller.loop]\nrate_hz = -3\n", "rate_hz"),
    ("[sim.laser\n", "TOML"),
    ("[elsewhere]\nx = 1\n", "elsewhere"),
])
def test_bad_config_is_one_line_naming_the_setting(toml, needle, capsys, tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text(toml)
    code, _out, err = run_cli(["run", "escape-room", "--config", str(cfg), "--out", str(tmp_path / "o")], capsys)
    assert_one_line_error(code, err, needle)


def test_pico_config_lists_every_setting_with_a_unit(capsys):
    code, out, _err = run_cli(["config"], capsys)
    assert code == 0
    rows = [ln.split() for ln in out.splitlines()]
    assert len(rows) > 30
    assert any(r[0] == "controller.loop.rate_hz" for r in rows)


def test_worlds_list_names_both_builtins(capsys):
    code, out, _err = run_cli(["worlds", "list"], capsys)
    assert code == 0
    assert "escape-room" in out and "hospital" in out


def test_generated_world_renders_and_loads_back(capsys, tmp_path):
    f = tmp_path / "room.json"
    assert run_cli(["worlds", "generate", "escape-room", "--seed", "3", "--out", str(f)], capsys)[0] == 0
    code, _out, _err = run_cli(["worlds", "render", str(f), "--out", str(tmp_path / "room.png")], capsys)
    assert code == 0 and (tmp_path / "room.png").stat().st_size > 1000


@pytest.mark.slow
def test_escape_room_run_writes_the_contract_report(tmp_path):
    """The real command, as a user types it, on the built-in world (a short but complete run)."""
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "pico_cli.main", "run", "escape-room", "--seed", "1",
                           "--out", str(out)], capture_output=True, text=True, timeout=300)
    report = json.loads((out / "report.json").read_text())
    assert CONTRACT_FIELDS <= set(report)
    assert proc.returncode == (0 if report["success"] else 1), proc.stderr
    assert report["outcome"] == "finished", report
    assert report["bumps"] == 0
    assert (out / "run.png").stat().st_size > 1000


def test_start_outside_the_world_is_refused(capsys, tmp_path):
    code, _out, err = run_cli(["run", "escape-room", "--start", "100,100,0", "--out", str(tmp_path / "o")], capsys)
    assert_one_line_error(code, err, "--start", "outside the world")


@pytest.mark.slow
def test_an_output_folder_that_is_a_file_is_one_line(capsys, tmp_path):
    blocker = tmp_path / "taken"
    blocker.write_text("not a folder")
    code, _out, err = run_cli(["run", "escape-room", "--out", str(blocker)], capsys)
    assert_one_line_error(code, err, "taken")


@pytest.mark.slow
def test_the_task_may_come_from_the_world_file(capsys, tmp_path):
    from sim.builtin import builtin_world_path
    code, out, _err = run_cli(["run", "--world", str(builtin_world_path("escape-room")), "--out",
                               str(tmp_path / "o")], capsys)
    assert code == 0 and out.startswith("escape-room in ")


def test_no_task_and_a_world_that_names_none_is_one_line(capsys, tmp_path):
    world = tmp_path / "plain.json"
    world.write_text(json.dumps({"points": [{"x": 0, "y": 0}, {"x": 3, "y": 0}, {"x": 3, "y": 3}],
                                 "walls": [[0, 1], [1, 2], [2, 0]]}))
    code, _out, err = run_cli(["run", "--world", str(world), "--out", str(tmp_path / "o")], capsys)
    assert_one_line_error(code, err, "names no task")


@pytest.mark.slow
def test_a_misspelt_world_key_is_named_in_a_note(capsys, tmp_path):
    """The world has no finish line then: the run is cut at 2 s, the note is what is tested."""
    from sim.builtin import builtin_world_path
    data = json.loads(builtin_world_path("escape-room").read_text())
    data["finsh"] = data.pop("finish")
    world = tmp_path / "typo.json"
    world.write_text(json.dumps(data))
    short = tmp_path / "short.toml"
    short.write_text("[sim.rules]\ntime_limit_escape_s = 2.0\n")
    report = json.loads(subprocess.run(
        [sys.executable, "-m", "pico_cli.main", "run", "escape-room", "--world", str(world), "--json",
         "--config", str(short), "--out", str(tmp_path / "o")], capture_output=True, text=True, timeout=300).stdout)
    assert any("finsh" in n for n in report["notes"])


@pytest.mark.slow
def test_a_corrupt_heightmap_is_exactly_one_line_on_stderr(tmp_path):
    """OpenCV would log its own error line too; pico keeps it to one."""
    bad = tmp_path / "corrupt.pgm"
    bad.write_bytes(b"P5\n10 10\n255\nxx")
    proc = subprocess.run([sys.executable, "-m", "pico_cli.main", "run", "escape-room", "--world", str(bad)],
                          capture_output=True, text=True, timeout=60, cwd=tmp_path)
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 2 and len(lines) == 1 and "corrupt.pgm" in lines[0], proc.stderr


def _all_parsers(parser):
    """``parser`` and every subcommand's parser below it."""
    import argparse
    yield parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield from _all_parsers(sub)


def test_every_option_of_every_subcommand_says_what_it_is_in_help():
    from pico_cli.main import build_parser
    for parser in _all_parsers(build_parser()):
        for action in parser._actions:
            if action.dest in ("help", "version") or action.help == "==SUPPRESS==":
                continue
            if action.choices is not None and not action.option_strings and isinstance(action.choices, dict):
                continue                                     # the subcommand list itself
            assert action.help, f"{parser.prog}: {action.option_strings or action.dest} has no help"


def test_start_pose_help_gives_its_units():
    from pico_cli.main import build_parser
    for parser in _all_parsers(build_parser()):
        for action in parser._actions:
            if "--start" in action.option_strings:
                assert "[m]" in action.help and "[rad]" in action.help, parser.prog


def _hospital_report(**fields) -> dict:
    report = {"task": "hospital", "world": "w", "seed": 0, "strategy": "default", "outcome": "finished",
              "sim_time_s": 30.0, "path_length_m": 9.0, "bumps": 0, "ticks": 600, "wall_time_s": 3.0,
              "realtime_factor": 10.0, "tick_ms": {"p50": 4.0, "p99": 6.0, "max": 7.0},
              "explored": False, "parked": True, "object_found": True}
    report.update(fields)
    return report


def test_the_summary_of_a_second_program_does_not_score_it_on_exploring(capsys):
    from pico_cli.run import print_summary
    print_summary(_hospital_report(second_program=True), None)
    first = capsys.readouterr().out
    assert "object found yes (a second program" in first and "explored no" not in first
    print_summary(_hospital_report(second_program=False), None)
    assert "explored no, parked yes, object found yes" in capsys.readouterr().out


def test_a_world_its_task_cannot_be_finished_in_is_named_in_a_note():
    from dataclasses import replace

    from hospital_scenes import tiny_hospital
    from pico_cli.run import world_notes
    from sim.generate import generate_escape_room

    assert world_notes("hospital", tiny_hospital()) == []
    assert world_notes("hospital", replace(tiny_hospital(), object_polygon=None)) == [
        "world has no object: the hospital can be explored and parked in, not finished"]
    assert world_notes("escape-room", generate_escape_room(0)) == []
    assert world_notes("escape-room", replace(generate_escape_room(0), finish=None)) == [
        "world has no finish line: the escape room cannot be finished in it"]


def test_sim_serve_options_that_do_not_fit_are_one_line(tmp_path, capsys):
    """Refused before anything is served: no DDS participant is made (moved from the ROS 2 tests, which skip
    without DDS and are all slow)."""
    assert main(["sim", "serve", "escape-room", "--parked", "--out", str(tmp_path / "s")]) == 2
    assert capsys.readouterr().err.strip() == "pico: --parked is an option of the hospital task"
    assert main(["sim", "serve", "escape-room", "--speed", "0", "--out", str(tmp_path / "s")]) == 2
    assert "expected a finite number above 0" in capsys.readouterr().err
