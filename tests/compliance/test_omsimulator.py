"""OMSimulator 3.0.0 (OpenModelica's SSP and FMI host, built from its sources at
../shared/tools/omsimulator, see its README) runs the native guidance with no preload and no
Python in the process, and the native circle (C guidance, C plant, pythonfmu autopilot) with
libpython preloaded for the autopilot only; it does not load FMI 3.0 FMUs."""
import csv
import os
import subprocess
import sysconfig
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu

import orchestrator
from orchestrator.core.results import read_csv

ROOT = Path(__file__).resolve().parents[2]
OMSIMULATOR = ROOT.parent / "shared" / "tools" / "omsimulator" / "bin" / "OMSimulator"
# OMSimulator needs its master named in an annotation of the root system (its README)
MASTER_ANNOTATION = (
    '<ssd:Annotations><ssc:Annotation type="org.openmodelica"><oms:Annotations xmlns:oms='
    '"https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd">'
    '<oms:SimulationInformation><oms:FixedStepMaster description="oms-ma" stepSize="0.01" '
    'absoluteTolerance="1e-4" relativeTolerance="1e-4"/></oms:SimulationInformation>'
    '</oms:Annotations></ssc:Annotation></ssd:Annotations>')
RESULT_DIGITS = 1e-11  # its result file has 12 significant digits
CIRCLE_STOP_S = 30.0
# OMSimulator's fixed-step master orders the calls its own way: over 150 s its y_e of the
# circle differs from the orchestrator's Gauss-Seidel run by up to 0.032 m, the MAE by 0.2 %
CIRCLE_AGREEMENT_M = 0.05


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


def test_the_native_circle_runs_with_python_only_for_the_autopilot(built, omsimulator,
                                                                   tmp_path):
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        pytest.skip("this Python has no shared libpython to preload for the autopilot")
    archive = tmp_path / "circle_native_oms.ssp"
    with zipfile.ZipFile(built["ssp"]["circle_native"]) as source, \
            zipfile.ZipFile(archive, "w") as target:
        for name in source.namelist():
            data = source.read(name)
            if name == "SystemStructure.ssd":
                text = data.decode()
                end = text.index("</ssd:System>")
                data = (text[:end] + MASTER_ANNOTATION + text[end:]).encode()
            target.writestr(name, data)
    libpython = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("LDLIBRARY")
    env = {**os.environ, "LD_PRELOAD": str(libpython)}
    completed, result = run(omsimulator, archive, tmp_path, CIRCLE_STOP_S, 0.01, env)
    assert completed.returncode == 0 and result.exists(), completed.stdout + completed.stderr
    oms = columns(result)
    orchestrator.simulate(str(built["ssp"]["circle_native"]), output_dir=str(tmp_path / "o"),
                          stop_time=CIRCLE_STOP_S, make_plots=False, log=lambda _m: None)
    ours = read_csv(tmp_path / "o" / "results.csv")   # columns by their bare names
    theirs = np.interp(ours["time"], oms["time"], oms["y_e"])
    assert np.ptp(ours["guidance.y_e"]) > 1.0  # the vehicle did converge from the centre
    assert np.max(np.abs(theirs - ours["guidance.y_e"])) < CIRCLE_AGREEMENT_M


def test_fmi3_fmus_are_not_loaded_by_omsimulator_3_0(built, omsimulator, tmp_path):
    completed, _result = run(omsimulator, built["fmus"]["guidance_c_fmi3.fmu"], tmp_path,
                             1.0, 0.05, without_python())
    assert "upported FMI version" in completed.stdout + completed.stderr
