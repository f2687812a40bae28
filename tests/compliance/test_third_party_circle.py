"""The whole circle system, unchanged, in libcosimpy and in ecospy: their trajectories agree
with the orchestrator's Jacobi master (both are fixed-step Jacobi masters) to 1e-9. So do the
native circle (C guidance and C plant) in both, and its FMI 3.0 builds in ecospy (libcosim
loads no FMI 3.0 FMU, tests/compliance/test_cross_importer.py).

Each third-party host runs in a process of its own (tests/orchestrator/*_run.py)."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from orchestrator import api

RUNNERS = Path(__file__).parents[1] / "orchestrator"
VARIABLES = ["vehicle.x", "vehicle.y", "vehicle.psi", "vehicle.u", "vehicle.beta",
             "guidance.psi_d", "guidance.y_e", "guidance.beta_hat", "autopilot.tau_N"]
STOP, STEP = 30.0, 0.01


def orchestrator_rows(archive, set_name, tmp_path):
    run = api.simulate(archive, set_name, stop_time=STOP, step_size=STEP, algorithm="jacobi",
                       output_dir=tmp_path, make_plots=False, log=lambda _m: None)
    return np.column_stack([run[name][1:] for name in VARIABLES])


def host_rows(script, *args):
    run = subprocess.run([sys.executable, str(RUNNERS / script), *map(str, args), *VARIABLES],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    # the JSON is the last line: ecospy's FMI 3.0 loader prints its own lines before it
    return np.array(json.loads(run.stdout.strip().splitlines()[-1]))


@pytest.mark.parametrize("system", ["circle", "circle_c", "circle_native"])
def test_libcosim_runs_the_circle_unchanged_and_agrees(built, tmp_path, system):
    archive = built["ssp"][system]
    ours = orchestrator_rows(archive, None, tmp_path)  # each component's first set
    theirs = host_rows("libcosim_run.py", archive, STOP, STEP)
    assert ours.shape == theirs.shape
    assert np.max(np.abs(ours - theirs)) < 1e-9
    assert np.ptp(ours[:, 0]) > 5.0  # the vehicle went round a good part of the circle


@pytest.mark.parametrize("system, set_name", [("circle", "case6"), ("circle", "case1"),
                                              ("circle_c", "case3"), ("circle_native", "case3"),
                                              ("circle_fmi3", "case5")])
def test_ecospy_runs_the_circle_unchanged_and_agrees(built, tmp_path, system, set_name):
    archive = built["ssp"][system]
    ours = orchestrator_rows(archive, set_name, tmp_path)
    theirs = host_rows("ecospy_run.py", archive, set_name, STOP, STEP)
    assert ours.shape == theirs.shape
    assert np.max(np.abs(ours - theirs)) < 1e-9
