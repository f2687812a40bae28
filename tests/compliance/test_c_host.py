"""guidance.fmu in a host that is not Python: a C program, compiled here with gcc against the
FMI 2.0 headers (shipped by fmpy), with libpython preloaded, gives the same outputs as fmpy.
The native guidance_c.fmu runs in the same host with no preload and no Python in the process,
and its FMI 3.0 build in the FMI 3.0 twin of the host (fmu3_host.c), with the same outputs."""
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu

import fmpy

HOST_SOURCE = Path(__file__).parent / "c_host" / "fmu_host.c"
HOST3_SOURCE = Path(__file__).parent / "c_host" / "fmu3_host.c"
INPUTS = {"x": 1.5, "y": -2.0, "psi": 0.3, "u": 0.5, "v": -0.05}
OUTPUTS = ["psi_d", "x_e", "y_e", "beta_hat", "w_path", "x_p", "y_p"]
STEPS, STEP = 200, 0.05


def libpython() -> Path:
    return Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("LDLIBRARY")


def compiled_host(tmp_path_factory, source: Path) -> Path:
    if shutil.which("gcc") is None:
        pytest.skip("gcc is not installed")
    binary = tmp_path_factory.mktemp("c_host") / source.stem
    headers = Path(fmpy.__file__).parent / "c-code"
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-O2",
                    f"-I{headers}", str(source), "-o", str(binary), "-ldl"],
                   check=True, capture_output=True, text=True)
    return binary


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        pytest.skip("this Python has no shared libpython to preload")
    return compiled_host(tmp_path_factory, HOST_SOURCE)


@pytest.fixture(scope="module")
def plain_hosts(tmp_path_factory):
    """The FMI 2.0 and FMI 3.0 hosts, for FMUs that need no preload."""
    return {"2.0": compiled_host(tmp_path_factory, HOST_SOURCE),
            "3.0": compiled_host(tmp_path_factory, HOST3_SOURCE)}


def host_rows(host_binary, fmu, tmp_path, env) -> np.ndarray:
    """The host's rows (time, OUTPUTS) for the FMU stepped with INPUTS."""
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(str(fmu), unzipdir=str(tmp_path / Path(fmu).stem))
    token = md.guid or md.instantiationToken
    args = [str(host_binary), unzipped, md.coSimulation.modelIdentifier, token, str(STEPS),
            str(STEP), *[f"{n}={vr[n]}:{v!r}" for n, v in INPUTS.items()], "--",
            *[str(vr[n]) for n in OUTPUTS]]
    run = subprocess.run(args, capture_output=True, text=True, env=env, timeout=120)
    assert run.returncode == 0, run.stderr
    rows = np.array([[float(x) for x in line.split(",")] for line in run.stdout.split()])
    assert rows.shape == (STEPS + 1, len(OUTPUTS) + 1)
    return rows


def fmpy_reference(fmu):
    inputs = np.array([(0.0, *INPUTS.values())],
                      dtype=[("time", float)] + [(n, float) for n in INPUTS])
    return simulate_fmu(str(fmu), stop_time=STEPS * STEP, step_size=STEP,
                        output_interval=STEP, input=inputs, output=OUTPUTS)


def test_guidance_runs_in_a_c_host_as_in_fmpy(built, host, tmp_path):
    fmu = built["fmus"]["guidance.fmu"]
    env = {**os.environ, "LD_PRELOAD": str(libpython()), "PYTHONHOME": sys.base_prefix,
           "PYTHONPATH": ""}
    c_rows = host_rows(host, fmu, tmp_path, env)
    reference = fmpy_reference(fmu)
    for j, name in enumerate(OUTPUTS, start=1):
        assert np.max(np.abs(c_rows[:, j] - reference[name])) < 1e-12, name
    assert np.ptp(c_rows[:, OUTPUTS.index("w_path") + 1]) > 0.1  # the guidance moved


def test_the_native_guidance_runs_in_c_hosts_without_python(built, plain_hosts, tmp_path):
    """No preload and no Python variable in the environment: nothing of Python in the
    process (the FMU's binary needs only libc and libm, tests/c_blocks/test_portability.py).
    FMI 2.0 and FMI 3.0 builds give the same rows, and those of the Python guidance.fmu."""
    env = {k: v for k, v in os.environ.items()
           if not k.startswith("PYTHON") and k != "LD_PRELOAD"}
    rows = {version: host_rows(plain_hosts[version], built["fmus"][name], tmp_path, env)
            for version, name in (("2.0", "guidance_c.fmu"), ("3.0", "guidance_c_fmi3.fmu"))}
    assert np.array_equal(rows["2.0"], rows["3.0"])
    reference = fmpy_reference(built["fmus"]["guidance.fmu"])
    for j, name in enumerate(OUTPUTS, start=1):
        assert np.max(np.abs(rows["2.0"][:, j] - reference[name])) < 1e-12, name
    assert np.ptp(rows["2.0"][:, OUTPUTS.index("w_path") + 1]) > 0.1  # the guidance moved
