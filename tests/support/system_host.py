"""The project's C test host (tests/compliance/c_host/system_host.c) from Python: compiled
for linux64 by gcc or for win64 by the mingw-w64 cross compiler, given a system (one FMU with
fixed inputs, or an SSP archive's components, connections and parameter values as the
orchestrator resolves them) in its statement file, run natively or under wine, its rows read
back.

A win64 host sees the machine's files through wine's drive Z: (the root folder), so paths in
its statement file are written Z:/... ."""
import os
import shutil
import subprocess
import zipfile
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pytest

SOURCE = Path(__file__).parents[1] / "compliance" / "c_host" / "system_host.c"
CROSS_COMPILER = "x86_64-w64-mingw32-gcc"
WINE = "wine"
FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-O2")


GUIDANCE_INPUTS = {"x": 1.5, "y": -2.0, "psi": 0.3, "u": 0.5, "v": -0.05}
GUIDANCE_OUTPUTS = ["psi_d", "x_e", "y_e", "beta_hat", "w_path", "x_p", "y_p"]
STEPS, STEP = 200, 0.05   # the runs of one FMU alone: 10 s
# Each native block alone: inputs that make every output move, and the outputs to compare.
NATIVE_RUNS = {
    "guidance_c": (GUIDANCE_INPUTS, GUIDANCE_OUTPUTS),
    "vehicle_c": ({"tau_X": 100.0, "tau_N": 20.0, "tau_Z": -5.0, "current_speed": 0.2},
                  ["x", "y", "z", "psi", "u", "v", "r", "U", "beta", "chi"]),
    "autopilot_c": ({"psi_d": 0.5, "U_d": 0.5, "z_d": 1.5, "psi": 0.3, "u": 0.3, "r": 0.02,
                     "z": 1.0, "w": 0.01, "r_d": 0.03},
                    ["tau_X", "tau_Z", "tau_N", "thrust_1", "thrust_2", "tau_N_demand",
                     "heading_integral", "speed_integral", "depth_integral"]),
}


class Target(NamedTuple):
    """Where the host runs: its compiler, flags, executable's name, how paths are written."""

    compiler: str
    flags: tuple
    executable: str
    windows: bool


# glibc's dlopen is in libdl before glibc 2.34; mingw's printf is the C99 one (msvcrt's is not
# sure to print %.17g exactly)
LINUX = Target("gcc", ("-ldl",), "system_host", False)
WIN64 = Target(CROSS_COMPILER, ("-D__USE_MINGW_ANSI_STDIO=1", "-static"), "system_host.exe",
               True)


def fmi_headers() -> Path:
    import fmpy
    return Path(fmpy.__file__).parent / "c-code"


def compile_host(folder: Path, target: Target = LINUX) -> Path:
    """The host built for `target` in `folder`; skips the test without the compiler."""
    if shutil.which(target.compiler) is None:
        pytest.skip(f"{target.compiler} is not installed")
    binary = folder / target.executable
    command = [target.compiler, *FLAGS, f"-I{fmi_headers()}", str(SOURCE), "-o", str(binary)]
    subprocess.run([*command, *target.flags], check=True, capture_output=True, text=True)
    return binary


def host_path(path: Path, target: Target) -> str:
    return f"Z:{Path(path).resolve().as_posix()}" if target.windows else str(Path(path).resolve())


class HostedFmu(NamedTuple):
    """One FMU of the statement file."""

    name: str
    fmu: Path


def _fmu_lines(fmus: list[HostedFmu], folder: Path, target: Target):
    """The `fmu` statements (each FMU unzipped under `folder`) and each one's variables."""
    from orchestrator.core.modeldescription import model_description
    lines, variables = [], {}
    for hosted in fmus:
        md = model_description(hosted.fmu)
        unzipped = folder / hosted.name
        with zipfile.ZipFile(hosted.fmu) as archive:
            archive.extractall(unzipped)
        version = md.fmiVersion[0]
        token = md.guid if version == "2" else md.instantiationToken
        lines.append(f"fmu {hosted.name} {version} {host_path(unzipped, target)} "
                     f"{md.coSimulation.modelIdentifier} {token}")
        variables[hosted.name] = {v.name: v for v in md.modelVariables}
    return lines, variables


def _set_line(component: str, variable, value) -> str:
    kind = {"Real": "real", "Float64": "real", "Integer": "integer", "Int32": "integer",
            "Boolean": "boolean", "String": "string"}[variable.type]
    text = repr(float(value)) if kind == "real" else str(int(value)) if kind != "string" \
        else str(value)
    return f"set {component} {kind} {variable.valueReference} {text}"


def statement_file(path: Path, fmus: list[HostedFmu], starts: dict, connections, outputs,
                   steps: int, step_size: float, target: Target = LINUX) -> Path:
    """Write the host's statement file: `starts` {component: {variable: value}},
    `connections` [(from, output, to, input)], `outputs` ["component.variable"]."""
    lines, variables = _fmu_lines(fmus, path.parent / f"{path.stem}_fmus", target)
    for component, values in starts.items():
        lines += [_set_line(component, variables[component][n], v) for n, v in values.items()]
    for source, output, destination, input_name in connections:
        lines.append(f"connect {source} {variables[source][output].valueReference} "
                     f"{destination} {variables[destination][input_name].valueReference}")
    for name in outputs:
        component, variable = name.split(".", 1)
        lines.append(f"output {component} {variables[component][variable].valueReference}")
    lines.append(f"run {steps} {step_size!r}")
    path.write_text("\n".join(lines) + "\n")
    return path


def alone(fmu: Path, name: str, values: dict, outputs: list[str], folder: Path,
          target: Target = LINUX) -> Path:
    """The statement file of one FMU stepped STEPS times of STEP with fixed `values`."""
    return statement_file(folder / f"{Path(fmu).stem}_{target.executable}.txt",
                          [HostedFmu(name, fmu)], {name: values}, [],
                          [f"{name}.{n}" for n in outputs], STEPS, STEP, target)


def ssp_statement_file(path: Path, archive: Path, case: str | None, stop_time: float,
                       outputs, target: Target = LINUX) -> Path:
    """The statement file of an SSP archive's system: the components in the orchestrator's
    Gauss-Seidel order (its initialization order), the parameter values it applies for
    `case`, every connection, the SSD's step."""
    from orchestrator.core import master, parameters, ssp
    from orchestrator.core.modeldescription import model_description
    system = ssp.load_ssp(archive, path.parent / f"{path.stem}_ssp", case=case)
    order = master.gauss_seidel_order(system)
    starts = {name: {} for name in order}
    for value in parameters.resolve_parameters(system, case, []):
        fmu_path = system.components[value.component].fmu_path
        variable = {v.name: v for v in model_description(fmu_path).modelVariables}[value.variable]
        starts[value.component][value.variable] = parameters.coerce_value(value, variable)
    connections = [(c.start_component, c.start_connector, c.end_component, c.end_connector)
                   for c in system.connections]
    step = system.experiment.step_size
    fmus = [HostedFmu(name, system.components[name].fmu_path) for name in order]
    return statement_file(path, fmus, starts, connections, outputs, round(stop_time / step),
                          step, target)


def run_host(binary: Path, statements: Path, target: Target = LINUX, env=None,
             timeout=600) -> np.ndarray:
    """The host's rows (time, outputs...) from its statement file."""
    command = [str(binary), host_path(statements, target)]
    environment = dict(os.environ if env is None else env)
    if target.windows:
        if shutil.which(WINE) is None:
            pytest.skip("wine is not installed")
        command = [WINE, *command]
        environment.setdefault("WINEDEBUG", "-all")
    run = subprocess.run(command, capture_output=True, text=True, env=environment,
                         timeout=timeout)
    assert run.returncode == 0, run.stderr[-3000:]
    return np.array([[float(x) for x in line.split(",")] for line in run.stdout.split()])


def loaded_libraries(command: list[str], folder: Path, env: dict, cwd=None) -> set[str]:
    """Every shared library glibc's loader loaded into the processes of `command` (started
    with dlopen or at start-up), from its LD_DEBUG=libs trace, one file per process."""
    trace = folder / "ld_trace"
    trace.mkdir()
    done = subprocess.run(command, capture_output=True, text=True, timeout=900, cwd=cwd,
                          env={**env, "LD_DEBUG": "libs", "LD_DEBUG_OUTPUT": str(trace / "p")})
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    libraries = set()
    for path in trace.iterdir():
        for line in path.read_text().splitlines():
            if "calling init:" in line:
                libraries.add(line.split("calling init:")[1].strip())
    return libraries


def assert_no_python(libraries: set[str], fmu_binaries: list[str]) -> None:
    names = {Path(library).name for library in libraries}
    # the trace is not empty: it shows the FMUs' own binaries loaded
    assert set(fmu_binaries) <= names, names
    assert not [name for name in names if "python" in name.lower()], names
