"""The control loop and the run around it, when things go wrong."""
from __future__ import annotations

import json

import py_trees
import pytest
from hospital_scenes import tiny_hospital
from runs import Wrapped

from pico_bt.robot.io import Command, WallClock
from pico_bt.robot.loop import LoopStats, run_loop
from pico_cli.configs import load_configs
from pico_cli.run import RunRequest, run_task
from sim.generate import generate_escape_room


class RecordingIO:
    """A robot that records the commands it is sent and runs for ``ticks`` loop periods."""

    def __init__(self, ticks: int) -> None:
        self.clock = WallClock()
        self.left = ticks
        self.sent: list[tuple[float, float, float]] = []

    def read_laser_data(self):
        return None

    def read_odometry_data(self):
        return None

    def send_base_reference(self, vx: float, vy: float, va: float) -> None:
        self.sent.append((vx, vy, va))

    def speak(self, text: str) -> None:
        pass

    def ok(self) -> bool:
        self.left -= 1
        return self.left >= 0


class CrashesOnTick3:
    def __init__(self) -> None:
        self.n = 0

    def tick(self, laser, odom, now) -> Command:
        self.n += 1
        if self.n == 3:
            raise RuntimeError("a controller bug")
        return Command(vx=0.3)

    def beliefs(self):
        raise AssertionError("not needed")


def test_a_controller_that_raises_leaves_the_robot_stopped_and_its_ticks_counted():
    io, stats = RecordingIO(ticks=10), LoopStats()
    with pytest.raises(RuntimeError):
        run_loop(io, CrashesOnTick3(), rate_hz=1000.0, stats=stats)
    assert io.sent[-1] == (0.0, 0.0, 0.0)          # the last word is a stop, not "drive on at 0.3"
    assert len(stats.tick_ms) == 2


class RaisesAfter40Ticks(Wrapped):
    """A controller whose 41st tick raises (a bug); its beliefs stay good."""

    ticks = 0

    def tick(self, *args):
        self.ticks += 1
        if self.ticks > 40:
            raise RuntimeError("a controller bug")
        return self.controller.tick(*args)


@pytest.mark.slow
def test_a_run_whose_controller_raises_is_scored_error_with_its_ticks(capsys):
    report = run_task(RunRequest(task="escape-room", configs=load_configs(None), world=generate_escape_room(2),
                                 wrap_controller=RaisesAfter40Ticks))
    assert report["outcome"] == "error" and report["success"] is False
    assert report["ticks"] == 40
    assert "a controller bug" in capsys.readouterr().err     # the bug keeps its traceback


class BrokenAfterTick:
    """Wraps a controller: tick ``n`` raises, and from then on so do ``beliefs()`` and ``close()``."""

    def __init__(self, controller, n: int) -> None:
        self._controller, self._n, self.broken = controller, n, False

    def tick(self, *args):
        self._n -= 1
        if self._n <= 0:
            self.broken = True
        if self.broken:
            raise RuntimeError("a controller bug")
        return self._controller.tick(*args)

    def beliefs(self):
        if self.broken:
            raise RuntimeError("beliefs of a broken controller")
        return self._controller.beliefs()

    def close(self):
        if self.broken:
            raise RuntimeError("close of a broken controller")


@pytest.mark.slow
def test_a_controller_broken_past_the_loop_still_gets_its_report_pictures_and_log(tmp_path, capsys):
    out = tmp_path / "run"
    report = run_task(RunRequest(task="escape-room", configs=load_configs(None), world=generate_escape_room(2),
                                 out_dir=out, log=True, video=True,
                                 wrap_controller=lambda c: BrokenAfterTick(c, 30)))
    assert report["outcome"] == "error" and report["ticks"] == 29
    assert report["pose_error_m"] is None
    assert any("beliefs()" in n for n in report["notes"]) and any("close()" in n for n in report["notes"])
    assert json.loads((out / "report.json").read_text())["outcome"] == "error"
    for name in ("run.png", "run.mcap", "run.mp4"):
        assert (out / name).stat().st_size > 0, name
    err = capsys.readouterr().err
    assert "beliefs of a broken controller" in err and "close of a broken controller" in err


@pytest.mark.slow
def test_a_hospital_controller_whose_saved_map_is_malformed_gets_a_report_without_its_score(tmp_path, capsys):
    class SavedGarbage(BrokenAfterTick):
        saved_map = {"points": "not a list of points", "walls": []}

    out = tmp_path / "run"
    report = run_task(RunRequest(task="hospital", configs=load_configs(None), world=tiny_hospital(),
                                 out_dir=out, wrap_controller=lambda c: SavedGarbage(c, 30)))
    assert report["outcome"] == "error" and report["map_precision"] is None and not report["second_program"]
    assert any("saved map" in n for n in report["notes"])
    assert json.loads((out / "report.json").read_text())["map_recall"] is None
    assert "Traceback" in capsys.readouterr().err


@pytest.mark.slow
def test_runs_leave_nothing_behind_on_the_blackboard(configs):
    """Two runs of 5 s (not to the finish): a run's tree puts its keys on the blackboard when it is built and
    takes them off when the controller is closed, however long it ran."""
    configs.sim.rules.time_limit_escape_s = 5.0
    before = set(py_trees.blackboard.Blackboard.storage)
    for seed in (0, 1):
        run_task(RunRequest(task="escape-room", configs=configs, world=generate_escape_room(seed), seed=seed))
    assert set(py_trees.blackboard.Blackboard.storage) == before
