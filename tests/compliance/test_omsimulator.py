"""OMSimulator 3.0.0 (OpenModelica's SSP and FMI host, built from its sources at
../shared/tools/omsimulator, see its README) runs the native guidance with no preload and no
Python in the process, and its command line the whole native circle (C guidance, C plant, C
autopilot) with nothing preloaded, ending where the orchestrator's Jacobi run ends, without
loading Python; it does not load FMI 3.0 FMUs."""
import csv
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu

from orchestrator import api

from support import system_host

pytestmark = pytest.mark.hosts   # a third-party host runs: the slow tier

ROOT = Path(__file__).resolve().parents[2]
OMSIMULATOR = ROOT.parent / "shared" / "tools" / "omsimulator" / "bin" / "OMSimulator"
RESULT_DIGITS = 1e-11  # its result file has 12 significant digits
CIRCLE_STOP_S = 150.0
# positions [m] (within 1e-9 m: the bound), the guidance's and the autopilot's outputs
CIRCLE_VARIABLES = ["vehicle.x", "vehicle.y", "vehicle.z", "vehicle.psi", "guidance.psi_d",
                    "guidance.y_e", "autopilot.tau_X", "autopilot.tau_N"]


@pytest.fixture(scope="module")
def omsimulator():
    if not OMSIMULATOR.exists():
        pytest.skip(f"OMSimulator is not installed at {OMSIMULATOR}")
    return OMSIMULATOR


def without_python() -> dict:
    return {k: v for k, v in os.environ.items()
            if not k.startswith("PYTHON") and k != "LD_PRELOAD"}


def run(omsimulator, model: Path, folder: Path, stop: float, step: float, env: dict):
    result = folder / "result.csv"
    completed = subprocess.run(
        [str(omsimulator), str(model), f"--stopTime={stop}", f"--stepSize={step}",
         f"--resultFile={result}"], capture_output=True, text=True, env=env, cwd=folder,
        timeout=600)
    return completed, result


def columns(result: Path) -> dict[str, np.ndarray]:
    with open(result) as stream:
        rows = list(csv.reader(stream))
    names = [name.strip() for name in rows[0]]
    data = np.array([[float(x) for x in row] for row in rows[1:]])
    return {name.split(".")[-1] if name != "time" else name: data[:, i]
            for i, name in enumerate(names)}


def test_the_native_guidance_runs_without_python(built, omsimulator, tmp_path):
    fmu = built["fmus"]["guidance_c.fmu"]
    completed, result = run(omsimulator, fmu, tmp_path, 5.0, 0.05, without_python())
    assert completed.returncode == 0 and result.exists(), completed.stdout + completed.stderr
    oms = columns(result)
    reference = simulate_fmu(str(fmu), stop_time=5.0, step_size=0.05, output_interval=0.05)
    for name in ("psi_d", "x_e", "y_e", "alpha", "w_path", "u_p"):
        at_grid = np.interp(reference["time"], oms["time"], oms[name])
        scale = np.maximum(1.0, np.abs(reference[name]))
        assert np.max(np.abs(at_grid - reference[name]) / scale) < RESULT_DIGITS, name


def test_the_command_line_runs_the_native_circle_with_nothing_preloaded(built, omsimulator,
                                                                         tmp_path):
    """circle_native.ssp as built (its SSDs carry OMSimulator's master annotation,
    orchestrator/builder/sspcases.py), 150 s: OMSimulator's fixed-step master is a Jacobi
    master, so its trajectories are the orchestrator's Jacobi ones (measured: equal to the
    12 digits of its result file); glibc's loader trace shows the three C binaries loaded and
    nothing of Python."""
    archive = built["ssp"]["circle_native"]
    result = tmp_path / "result.csv"
    command = [str(omsimulator), str(archive), f"--stopTime={CIRCLE_STOP_S}", "--stepSize=0.01",
               f"--resultFile={result}", f"--tempDir={tmp_path / 'oms'}"]
    libraries = system_host.loaded_libraries(command, tmp_path, without_python(), cwd=tmp_path)
    system_host.assert_no_python(libraries, ["vehicle_c.so", "guidance_c.so", "autopilot_c.so"])
    with open(result, newline="") as stream:
        table = list(csv.DictReader(stream))
    last_row_at = {round(float(row["time"]) / 0.01): row for row in table}  # an event row: its last
    ours = api.simulate(archive, output_dir=tmp_path / "ours", stop_time=CIRCLE_STOP_S,
                        algorithm="jacobi", make_plots=False, log=lambda _m: None).columns
    steps = round(CIRCLE_STOP_S / 0.01)
    assert sorted(last_row_at) == list(range(steps + 1))
    for name in CIRCLE_VARIABLES:
        theirs = np.array([float(last_row_at[k][f"circle.circle.{name}"])
                           for k in range(steps + 1)])
        position = name in ("vehicle.x", "vehicle.y", "vehicle.z")
        scale = 1.0 if position else np.maximum(1.0, np.abs(ours[name]))
        assert np.max(np.abs(theirs - ours[name]) / scale) < 1e-9, name
    assert np.ptp(ours["guidance.y_e"]) > 1.0  # the vehicle did converge from the centre


def test_fmi3_fmus_are_not_loaded_by_omsimulator_3_0(built, omsimulator, tmp_path):
    completed, _result = run(omsimulator, built["fmus"]["guidance_c_fmi3.fmu"], tmp_path,
                             1.0, 0.05, without_python())
    assert "upported FMI version" in completed.stdout + completed.stderr
