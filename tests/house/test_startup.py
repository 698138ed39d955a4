"""Start-up: what importing the controller, the trees and the simulator brings in.

filterpy imports the whole of itself, ``scipy.stats`` included (about a second), when any part of it is
imported; only a localiser needs it, so it is imported when the first EKF is built, not before.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _modules_after(code: str) -> set[str]:
    """The names in sys.modules after a fresh interpreter ran ``code`` (with this tree first on the path)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    out = subprocess.run([sys.executable, "-c", code + "\nimport sys\nprint('\\n'.join(sys.modules))"],
                         capture_output=True, text=True, env=env, cwd=ROOT, check=True).stdout
    return set(out.split())


@pytest.mark.slow
def test_importing_the_controller_trees_and_simulator_leaves_filterpy_and_scipy_stats_out():
    mods = _modules_after("import pico_bt.controller, trees, sim.simulator")
    assert "pico_bt.localisation.ekf" in mods        # the localiser's module is there ...
    assert "filterpy" not in mods                    # ... its filter library is not yet
    assert "scipy.stats" not in mods


@pytest.mark.slow
def test_building_a_localiser_brings_filterpy_in_and_it_still_filters():
    mods = _modules_after(
        "import numpy as np\n"
        "from pico_bt.localisation.config import EstimationConfig\n"
        "from pico_bt.localisation.ekf import Ekf\n"
        "f = Ekf(EstimationConfig())\n"
        "f.predict(np.array([0.1, 0.0, 0.0]))\n"
        "assert abs(f.x[0] - 0.1) < 1e-12, f.x\n"
        "assert type(f.f).__mro__[1].__module__ == 'filterpy.kalman.EKF'\n")
    assert "filterpy" in mods
