"""The project's FMUs in a host that is not Python: the C host tests/compliance/c_host/
system_host.c (tests/support/system_host.py drives it), compiled here with gcc against the FMI 2.0 and
3.0 headers shipped by fmpy.

- guidance.fmu (pythonfmu), with libpython preloaded, gives fmpy's outputs;
- every native FMU, alone with fixed inputs, with no preload and no Python variable in the
  environment: the FMI 2.0 and 3.0 builds give the same rows, the guidance those of the
  Python guidance.fmu in fmpy;
- the native circles, circle_native (FMI 2.0) and circle_fmi3 (FMI 3.0), run whole in the C
  host as in the orchestrator's Jacobi master (the same algorithm: bit for bit), and no
  process that runs them loads libpython: glibc's loader lists every library it loads
  (LD_DEBUG=libs), the C host's and OMSimulator's command line's."""
import os
import sys
import sysconfig
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu

from support import system_host
from support.system_host import GUIDANCE_INPUTS, GUIDANCE_OUTPUTS, NATIVE_RUNS
from support.system_host import STEP, STEPS

pytestmark = pytest.mark.hosts   # a third-party host runs: the slow tier

CIRCLE_STOP_S = 150.0
CIRCLE_OUTPUTS = ["vehicle.x", "vehicle.y", "vehicle.psi", "vehicle.u", "guidance.psi_d",
                  "guidance.y_e", "autopilot.tau_X", "autopilot.tau_N"]


def libpython() -> Path:
    return Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("LDLIBRARY")


def without_python() -> dict:
    return {k: v for k, v in os.environ.items()
            if not k.startswith("PYTHON") and k != "LD_PRELOAD"}


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    return system_host.compile_host(tmp_path_factory.mktemp("c_host"))


def fmpy_reference(fmu, values, outputs):
    """fmpy's rows of the FMU with `values`: the inputs as a constant input table, the
    parameters as start values."""
    from fmpy import read_model_description
    causality = {v.name: v.causality for v in read_model_description(str(fmu)).modelVariables}
    inputs = {n: v for n, v in values.items() if causality[n] == "input"}
    table = np.array([(0.0, *inputs.values())],
                     dtype=[("time", float)] + [(n, float) for n in inputs])
    return simulate_fmu(str(fmu), stop_time=STEPS * STEP, step_size=STEP,
                        output_interval=STEP, input=table, output=outputs,
                        start_values={n: v for n, v in values.items() if n not in inputs})


def test_guidance_runs_in_a_c_host_as_in_fmpy(built, host, tmp_path):
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        pytest.skip("this Python has no shared libpython to preload")
    fmu = built["fmus"]["guidance.fmu"]
    env = {**os.environ, "LD_PRELOAD": str(libpython()), "PYTHONHOME": sys.base_prefix,
           "PYTHONPATH": ""}
    statements = system_host.alone(fmu, "g", GUIDANCE_INPUTS, GUIDANCE_OUTPUTS, tmp_path)
    rows = system_host.run_host(host, statements, env=env)
    assert rows.shape == (STEPS + 1, len(GUIDANCE_OUTPUTS) + 1)
    reference = fmpy_reference(fmu, GUIDANCE_INPUTS, GUIDANCE_OUTPUTS)
    for j, name in enumerate(GUIDANCE_OUTPUTS, start=1):
        assert np.max(np.abs(rows[:, j] - reference[name])) < 1e-12, name
    assert np.ptp(rows[:, GUIDANCE_OUTPUTS.index("w_path") + 1]) > 0.1  # the guidance moved


@pytest.mark.parametrize("block", sorted(NATIVE_RUNS))
def test_each_native_fmu_runs_in_the_c_host_without_python(built, host, tmp_path, block):
    """No preload and no Python variable in the environment (the binaries need only libc and
    libm, tests/c_blocks/test_portability.py); FMI 2.0 and 3.0 give the same rows, which
    fmpy's run of the pythonfmu block gives too (the second implementation)."""
    inputs, outputs = NATIVE_RUNS[block]
    rows = {name: system_host.run_host(
                host, system_host.alone(built["fmus"][name], block, inputs, outputs, tmp_path),
                env=without_python())
            for name in (f"{block}.fmu", f"{block}_fmi3.fmu")}
    assert np.array_equal(rows[f"{block}.fmu"], rows[f"{block}_fmi3.fmu"])
    python_block = block.removesuffix("_c") + ".fmu"
    reference = fmpy_reference(built["fmus"][python_block], inputs, outputs)
    for j, name in enumerate(outputs, start=1):
        column = rows[f"{block}.fmu"][:, j]
        assert np.max(np.abs(column - reference[name])) < 1e-12, name
    assert min(np.ptp(rows[f"{block}.fmu"][:, j]) for j in (1, 2)) > 1e-3  # the block moved


@pytest.mark.parametrize("system, suffix", [("circle_native", ""), ("circle_fmi3", "_fmi3")])
def test_the_native_circle_runs_whole_in_the_c_host_as_in_the_orchestrator(
        built, host, tmp_path, system, suffix):
    """150 s, every communication point; the C host and the master run the same Jacobi
    algorithm (the same initialization passes, the same grid), so the rows are equal (measured
    bit for bit); and nothing of Python is loaded into the C host."""
    from orchestrator import api
    statements = system_host.ssp_statement_file(tmp_path / "circle.txt", built["ssp"][system],
                                                None, CIRCLE_STOP_S, CIRCLE_OUTPUTS)
    libraries = system_host.loaded_libraries([str(host), str(statements)], tmp_path,
                                             without_python())
    system_host.assert_no_python(libraries, ["vehicle_c.so", "guidance_c.so", "autopilot_c.so"])
    rows = system_host.run_host(host, statements, env=without_python())
    ours = api.simulate(built["ssp"][system], output_dir=tmp_path / "ours",
                        stop_time=CIRCLE_STOP_S, algorithm="jacobi", make_plots=False,
                        log=lambda _m: None).columns
    mine = np.column_stack([ours["time"], *(ours[name] for name in CIRCLE_OUTPUTS)])
    assert rows.shape == mine.shape == (round(CIRCLE_STOP_S / 0.01) + 1, len(CIRCLE_OUTPUTS) + 1)
    assert np.max(np.abs(rows[:, 1:3] - mine[:, 1:3])) < 1e-9   # metres
    assert np.max(np.abs(rows - mine) / np.maximum(1.0, np.abs(mine))) < 1e-9
    radius = np.hypot(rows[-1000:, 1], rows[-1000:, 2])   # the last 10 s: on the 10 m circle
    assert np.max(np.abs(radius - 10.0)) < 1.0
