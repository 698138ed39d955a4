"""The tests, by kind: one folder per kind, the shared helpers in ``tests/helpers/``, fixtures here.

Where a test goes is what it drives (a file goes where most of its tests belong):

* ``unit/``: one part of the controller on inputs made for it (perception, the
  world model, localisation, mapping, navigation, control, the object search,
  configuration); no planning machine, no simulator run.
* ``scenarios/``: the decision (task trees, planning machines, skills, monitoring,
  the safety guard) tick by tick on scans of small constructed worlds ("robot in
  the hallway, the only door blocked: ..."); a kinematic stand-in for the base or
  a short simulator run where the scenario needs the robot to move.
* ``sim/``: the simulator alone: worlds and their files, laser, base, odometry,
  rules, faults, generators, the lower bound.
* ``end_to_end/``: whole closed-loop runs, the controller in the simulator, as
  ``pico run`` does them (``pico_cli.run.run_task``).
* ``cli/``: the ``pico`` command as a user meets it, and what it writes and reads
  (reports, logs, bags, the live view, benchmarks, sweeps).
* ``house/``: the repository's own rules: the layers of the architecture, the
  documentation's links, the committed diagrams.

Helpers shared by several folders live in ``tests/helpers/`` (on pytest's
``pythonpath``, so a test imports them by name: ``from scenes import laser_from``):
``scenes`` (walls, PICO scans, messages), ``hospital_scenes`` (small hospitals and
the monitoring harness), ``handmade`` (features without a laser), ``simulated``
(boxes and held commands for the simulator), ``paths`` (the repository, the test
data). A test module never imports another test module.

Markers (``pyproject.toml``): ``slow`` for a test that takes more than about
0.15 s (its parameters and the module fixture it builds first counted together);
``python -m pytest -m "not slow"`` is the quick subset (docs/tests.md).
"""
from __future__ import annotations

import os

import py_trees
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")      # pictures are drawn off screen, also where a display exists

from pico_cli.configs import Configs, load_configs  # noqa: E402  (after the backend is chosen)


@pytest.fixture(autouse=True)
def _blackboard_as_found():
    """py_trees' blackboard is one per process, and pytest-xdist runs the tests of a worker in any order: what a
    test leaves on it is taken away after it, so that no test sees another's keys. (``end_to_end/test_loop.py``
    checks that runs themselves leave nothing behind.)"""
    before = dict(py_trees.blackboard.Blackboard.storage)
    yield
    storage = py_trees.blackboard.Blackboard.storage
    for key in set(storage) - set(before):
        del storage[key]


@pytest.fixture
def configs() -> Configs:
    """The default configuration (controller and simulator), fresh for each test: change it freely."""
    return load_configs(None)
