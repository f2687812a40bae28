"""The circle system with the C plant (ssp/circle_c.ssp: ssp/circle with one source= changed)
in three masters: the orchestrator against the Python-plant circle, libcosim's Jacobi master
against the orchestrator's, and ecospy against the Python-plant circle in ecospy and the
geometry of the circle."""
import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from orchestrator import api

TESTS = Path(__file__).resolve().parents[1]
CIRCLE_RADIUS_M = 10.0   # ssp/circle: guidance path circle(R=10), centred on the start
DESIRED_SPEED = 0.5      # m/s, paper section 4.2 (guidance U_d)


def simulate(archive, folder, **options):
    return api.simulate(archive, output_dir=folder, make_plots=False, log=lambda _m: None,
                        **options).columns


def test_the_c_plant_circle_follows_the_python_plant_circle(built, tmp_path):
    stop = 30.0
    python_run = simulate(built["ssp"]["circle"], tmp_path / "python", stop_time=stop)
    c_run = simulate(built["ssp"]["circle_c"], tmp_path / "c", stop_time=stop)
    assert sorted(c_run) == sorted(python_run)
    assert len(c_run["time"]) == round(stop / 0.01) + 1  # the SSD's step, to the stop time
    worst = max(float(np.max(np.abs(c_run[name] - python_run[name]))) for name in c_run)
    assert worst < 1e-6  # measured: 1.1e-16 (vehicle.U, vehicle.U_r), every other column equal
    # the comparison is of a moving system: the vehicle leaves the centre for the circle
    radius = np.hypot(c_run["vehicle.x"], c_run["vehicle.y"])
    assert radius[0] == 0.0 and radius[-1] > 0.8 * CIRCLE_RADIUS_M


def _skip_without(host):
    """Skip unless the host is installed; it is not imported here: it runs in a subprocess."""
    if importlib.util.find_spec(host) is None:
        pytest.skip(f"{host} is not installed")


def _subprocess_rows(script, archive, stop, step, variables, env=None):
    run = subprocess.run([sys.executable, str(script), str(archive), str(stop), str(step),
                          *variables], capture_output=True, text=True, timeout=600, env=env)
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout)


def test_libcosim_runs_the_c_plant_circle_like_the_jacobi_master(built, tmp_path):
    _skip_without("libcosimpy")
    archive = built["ssp"]["circle_c"]
    stop, step = 20.0, 0.01
    variables = ["vehicle.x", "vehicle.y", "vehicle.psi", "vehicle.u", "guidance.psi_d",
                 "guidance.y_e", "autopilot.tau_N"]
    # libcosim in a process of its own (tests/orchestrator/libcosim_run.py explains why)
    theirs = np.array(_subprocess_rows(TESTS / "orchestrator" / "libcosim_run.py", archive,
                                       stop, step, variables))
    ours = simulate(archive, tmp_path, stop_time=stop, step_size=step, algorithm="jacobi")
    mine = np.column_stack([ours[name][1:] for name in variables])
    assert mine.shape == theirs.shape == (round(stop / step), len(variables))
    assert np.max(np.abs(mine - theirs)) < 1e-9
    assert np.ptp(mine[:, 0]) > 1.0  # the vehicle moved


@pytest.mark.slow
def test_ecospy_runs_the_c_plant_circle_to_the_end_along_the_circle(built):
    _skip_without("ecospy")
    stop, step = 60.0, 0.01
    variables = ["vehicle.x", "vehicle.y", "guidance.y_e"]
    env = dict(os.environ)  # ecospy's library finds the venv's libtbb (docs/hosts.md)
    env["LD_LIBRARY_PATH"] = os.pathsep.join(
        filter(None, [str(Path(sys.prefix) / "lib"), env.get("LD_LIBRARY_PATH")]))
    script = Path(__file__).with_name("ecospy_circle_run.py")
    runs = {}
    for name in ("circle_c", "circle"):
        runs[name] = _subprocess_rows(script, built["ssp"][name], stop, step, variables, env)
    c_run = np.array(runs["circle_c"]["rows"])
    assert c_run.shape == (round(stop / step), len(variables))
    assert runs["circle_c"]["time"] == pytest.approx(stop, abs=1e-9)  # ecos sums the steps
    # the C plant changes nothing in ecos either
    assert np.max(np.abs(c_run - np.array(runs["circle"]["rows"]))) < 1e-6  # measured: 0
    # after the approach (about 30 s), the last 20 s run along the circle, anticlockwise, at
    # about the desired speed: 20 s x 0.5 m/s / 10 m = 1 rad
    last = c_run[-round(20.0 / step):]
    radius = np.hypot(last[:, 0], last[:, 1])
    assert np.max(np.abs(radius - CIRCLE_RADIUS_M)) < 1.0
    angle = np.unwrap(np.arctan2(last[:, 1], last[:, 0]))
    expected_turn = DESIRED_SPEED * 20.0 / CIRCLE_RADIUS_M
    assert 0.7 * expected_turn < angle[-1] - angle[0] < 1.3 * expected_turn
