"""The master: time grid, Gauss-Seidel order, and agreement with libcosim's Jacobi master."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from orchestrator import api
from orchestrator.core import master
from orchestrator.core.errors import ParameterError
from orchestrator.core.system import Connection, System, Experiment


def test_time_grid_has_no_drift_and_ends_on_the_stop_time():
    settings = master.Settings(start_time=0.0, stop_time=150.0, step_size=0.01)
    assert settings.step_count() == 15000
    # Accumulating 0.01 in floating point drifts; t_k = t0 + k h does not.
    accumulated = 0.0
    for _ in range(15000):
        accumulated += 0.01
    assert accumulated != 150.0
    assert settings.time(15000) == 150.0
    assert settings.time(12345) == 12345 * 0.01


def test_a_span_that_is_not_a_whole_number_of_steps_ends_with_a_shorter_step():
    settings = master.Settings(start_time=0.0, stop_time=1.05, step_size=0.1)
    assert settings.step_count() == 11
    assert settings.time(10) == pytest.approx(1.0)
    assert settings.time(11) == 1.05


@pytest.mark.parametrize("bad, element", [
    (dict(stop_time=0.0), "stop_time"), (dict(step_size=0.0), "step_size"),
    (dict(step_size=-0.1), "step_size"), (dict(step_size=float("nan")), "step_size"),
    (dict(algorithm="newton"), "algorithm")])
def test_bad_settings_are_refused_naming_the_setting(bad, element):
    values = dict(start_time=0.0, stop_time=1.0, step_size=0.1) | bad
    with pytest.raises(ParameterError) as error:
        master.Settings(**values).check()
    assert element in str(error.value)


def _system(names, links):
    return System(archive=None, name="s", components={n: None for n in names},
                  connections=[Connection(a, "y", b, "u") for a, b in links],
                  parameter_sets=[], experiment=Experiment())


def test_gauss_seidel_order_follows_the_connections():
    chain = _system(["c", "a", "b"], [("a", "b"), ("b", "c")])
    assert master.gauss_seidel_order(chain) == ["a", "b", "c"]


def test_gauss_seidel_order_breaks_the_circle_loop_at_the_vehicle():
    # vehicle -> guidance (5), guidance -> autopilot (3), vehicle -> autopilot (5),
    # autopilot -> vehicle (3): the vehicle has the fewest incoming connections.
    links = [("vehicle", "guidance")] * 5 + [("guidance", "autopilot")] * 3 + \
        [("vehicle", "autopilot")] * 5 + [("autopilot", "vehicle")] * 3
    circle = _system(["guidance", "autopilot", "vehicle"], links)
    assert master.gauss_seidel_order(circle) == ["vehicle", "guidance", "autopilot"]


def libcosim_trajectory(archive, stop_time, step_size, variables):
    """The archive run by libcosim (its own SSP loader and fixed-step Jacobi master), in a
    process of its own (see libcosim_run.py)."""
    script = Path(__file__).with_name("libcosim_run.py")
    names = [f"{c}.{v}" for c, v in variables]
    run = subprocess.run([sys.executable, str(script), str(archive), str(stop_time),
                          str(step_size), *names], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    return np.array(json.loads(run.stdout))


@pytest.mark.slow
def test_jacobi_master_matches_libcosim_on_the_circle(built, tmp_path):
    pytest.importorskip("libcosimpy")
    archive = built["ssp"]["circle"]
    stop, step = 20.0, 0.01
    ours = api.simulate(archive, stop_time=stop, step_size=step, algorithm="jacobi",
                        output_dir=tmp_path, make_plots=False, log=lambda _m: None)
    variables = [("vehicle", "x"), ("vehicle", "y"), ("vehicle", "psi"), ("vehicle", "u"),
                 ("guidance", "psi_d"), ("guidance", "y_e"), ("autopilot", "tau_N")]
    theirs = libcosim_trajectory(archive, stop, step, variables)
    mine = np.column_stack([ours[f"{c}.{v}"][1:] for c, v in variables])
    assert mine.shape == theirs.shape
    assert np.max(np.abs(mine - theirs)) < 1e-9
    # and the vehicle really moved: the comparison is not of two constants
    assert np.ptp(mine[:, 0]) > 1.0


def test_gauss_seidel_and_jacobi_agree_to_first_order_in_the_step(built, tmp_path):
    archive = built["ssp"]["circle"]
    runs = {}
    for algorithm in master.ALGORITHMS:
        runs[algorithm] = api.simulate(archive, stop_time=10.0, algorithm=algorithm,
                                       output_dir=tmp_path / algorithm, make_plots=False,
                                       log=lambda _m: None)
    difference = np.max(np.abs(runs["jacobi"]["vehicle.x"] - runs["gauss-seidel"]["vehicle.x"]))
    # One step of delay on some connections at h = 0.01 s, speed about 0.5 m/s: the
    # trajectories differ by a small fraction of the distance run, but are not identical.
    assert 0 < difference < 0.05
