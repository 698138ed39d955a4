"""The start pose is validated like every other input, and report.json is always valid JSON."""
from __future__ import annotations

import json
import math

import pytest
from runs import Wrapped

from pico_cli.main import main
from pico_cli.run import json_safe
from sim.builtin import builtin_world_path
from sim.world import Pose, load_world, start_problem


def strict_json(text: str):
    """JSON as the standard has it: NaN and Infinity are not numbers a reader must accept."""
    def refuse(token: str):
        raise ValueError(f"not JSON: {token}")
    return json.loads(text, parse_constant=refuse)


def assert_one_line_status_2(code: int, err: str, *needles: str) -> None:
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, err
    for n in needles:
        assert n in lines[0], lines[0]


@pytest.mark.parametrize("pose", ["1,1,inf", "1,1,nan", "nan,1,0", "1,-inf,0", "1,1,1e999"])
def test_a_start_that_is_not_finite_is_one_line_and_status_2(pose, capsys, tmp_path):
    out = tmp_path / "out"
    code = main(["run", "escape-room", f"--start={pose}", "--out", str(out)])
    assert_one_line_status_2(code, capsys.readouterr().err, "--start", "finite")
    assert not out.exists()                                       # refused before any run


@pytest.mark.parametrize("a", [math.nan, math.inf, -math.inf])
def test_start_problem_checks_the_heading_too(a):
    world = load_world(builtin_world_path("escape-room"))
    assert "heading" in start_problem(world, Pose(1.3, 1.5, a))
    assert "x" in start_problem(world, Pose(math.nan, 1.5, 0.0))
    assert start_problem(world, Pose(1.3, 1.5, 0.7)) is None


def test_a_world_file_with_a_heading_that_is_not_a_number_is_refused(tmp_path, capsys):
    data = json.loads(builtin_world_path("escape-room").read_text())
    data["start"]["a"] = float("nan")                             # Python writes it as the bare word NaN
    bad = tmp_path / "nan-start.json"
    bad.write_text(json.dumps(data))
    code = main(["run", "escape-room", "--world", str(bad), "--out", str(tmp_path / "o")])
    assert_one_line_status_2(code, capsys.readouterr().err, "nan-start.json", "start")


def test_json_safe_replaces_every_non_finite_number_with_null():
    report = {"a": math.nan, "b": [1.0, math.inf, {"c": -math.inf, "d": 2}], "e": "NaN", "f": (3.0, math.nan)}
    safe = json_safe(report)
    assert strict_json(json.dumps(safe)) == {"a": None, "b": [1.0, None, {"c": None, "d": 2}], "e": "NaN",
                                             "f": [3.0, None]}


class BelievesNonsense(Wrapped):
    """A controller whose pose belief is NaN."""

    def beliefs(self):
        b = self.controller.beliefs()
        b.pose = (math.nan, math.nan, math.inf)
        return b


@pytest.mark.slow
def test_report_json_stays_valid_when_the_controller_believes_nonsense(tmp_path, configs):
    """A controller whose pose belief is NaN: the pose errors have no value, so they are null."""
    from pico_cli.run import RunRequest, run_task
    from sim.generate import generate_escape_room
    configs.sim.rules.time_limit_escape_s = 3.0                  # a short run: the report is what is tested
    run_task(RunRequest(task="escape-room", configs=configs, world=generate_escape_room(1), seed=1, out_dir=tmp_path,
                        pictures=False, wrap_controller=BelievesNonsense))
    report = strict_json((tmp_path / "report.json").read_text())
    assert report["pose_error_m"] is None and report["pose_error_rad"] is None
    assert report["outcome"] == "timeout"
