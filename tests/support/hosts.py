"""Test support: run one FMU alone in three independent FMI 2.0 co-simulation hosts.

    run_fmpy(fmu, params, inputs, stop, step, outputs)      fmpy.simulate_fmu
    run_libcosim(fmu, params, inputs, stop, step, outputs)  libcosimpy (Open Simulation Platform)
    run_ecospy(fmu, params, inputs, stop, step, outputs)    ecospy (Vico/Ecos)

All three take the same arguments (parameters, an input table on the grid t_k = k h, the stop
time and step, the outputs to record) and return {name: N + 1 values at t_0 .. t_N, "time"}.
The common semantics and each host's quirks are in docs/hosts.md.
"""
import ctypes
import math
import xml.etree.ElementTree as ElementTree
import zipfile
from pathlib import Path

import numpy as np

# A time column entry counts as t_k = k h if it is within this fraction of h of it.
GRID_TOLERANCE = 1e-9


class HostError(RuntimeError):
    """A host refused or failed a call; the message says which and why."""


# -- the FMU's interface and the input table --------------------------------------------------

def model_variables(fmu):
    """{name: {"vr", "type", "causality", "variability", "start", "unit", "min", "max"}} from the
    FMU's modelDescription.xml (start as text; start, unit, min, max None where not declared)."""
    with zipfile.ZipFile(fmu) as archive:
        root = ElementTree.fromstring(archive.read("modelDescription.xml"))
    variables = {}
    for element, typed, type_name in _typed_variables(root):
        variables[element.get("name")] = {
            "vr": int(element.get("valueReference")),
            "type": type_name,
            "causality": element.get("causality", "local"),
            "variability": element.get("variability", "continuous"),
            "start": typed.get("start"),
            "unit": typed.get("unit"),
            "min": float(typed.get("min")) if typed.get("min") is not None else None,
            "max": float(typed.get("max")) if typed.get("max") is not None else None,
        }
    return variables


# FMI 3.0 element -> the FMI 2.0 type name used here
_FMI3_TYPES = {"Float64": "Real", "Int32": "Integer", "Boolean": "Boolean", "String": "String"}


def _typed_variables(root):
    """(variable element, element with the start and range, FMI 2.0 type name) of every
    variable: FMI 2.0 ScalarVariables, or FMI 3.0 Float64, Int32, Boolean, String elements
    (a String's start is its Start child's value)."""
    if root.get("fmiVersion", "").startswith("3."):
        for element in root.find("ModelVariables"):
            if element.tag in _FMI3_TYPES and element.get("causality") != "independent":
                start = element.find("Start")
                if start is not None:
                    element.set("start", start.get("value"))
                yield element, element, _FMI3_TYPES[element.tag]
        return
    for element in root.iter("ScalarVariable"):
        typed = next(child for child in element
                     if child.tag in ("Real", "Integer", "Boolean", "String", "Enumeration"))
        yield element, typed, typed.tag


def names_of(fmu, causality):
    """Names of the FMU's variables of one causality, in modelDescription order."""
    return [name for name, v in model_variables(fmu).items() if v["causality"] == causality]


def step_count(stop, step):
    """N = stop/h, refusing a stop time that is not a whole number of steps."""
    if not (step > 0 and math.isfinite(step)):
        raise ValueError(f"step = {step!r}: must be finite and > 0")
    count = round(stop / step)
    if count < 1 or abs(count * step - stop) > GRID_TOLERANCE * step:
        raise ValueError(f"stop = {stop!r}: must be a positive whole number of steps of {step!r}")
    return count


def grid(stop, step):
    """The communication points t_k = k h, k = 0..N."""
    return np.arange(step_count(stop, step) + 1) * step


def input_columns(fmu, inputs, stop, step):
    """The input table as {input name: float array of N + 1 values}, checked against the grid."""
    columns = inputs.dtype.names if isinstance(inputs, np.ndarray) else tuple(inputs)
    if "time" not in columns:
        raise ValueError("input table: no 'time' column")
    times = np.asarray(inputs["time"], dtype=float)
    expected = grid(stop, step)
    if times.shape != expected.shape or np.max(np.abs(times - expected)) > GRID_TOLERANCE * step:
        raise ValueError(f"input table: the time column is not the grid k*{step} for k = 0.."
                         f"{len(expected) - 1}")
    known = names_of(fmu, "input")
    table = {}
    for name in columns:
        if name == "time":
            continue
        if name not in known:
            raise ValueError(f"input table: {name!r} is not an input of {Path(fmu).name} "
                             f"(inputs: {', '.join(known)})")
        table[name] = np.asarray(inputs[name], dtype=float)
    return table


def structured(table):
    """A dict of equal-length columns (with 'time' first) as a numpy structured array."""
    names = ["time"] + [name for name in table if name != "time"]
    array = np.zeros(len(table["time"]), dtype=[(name, np.float64) for name in names])
    for name in names:
        array[name] = table[name]
    return array


def write_input_csv(path, table):
    """Write an input table as CSV (header 'time,<inputs>'; %.17g, so it reads back exactly)."""
    array = structured(table) if not isinstance(table, np.ndarray) else table
    np.savetxt(path, np.column_stack([array[n] for n in array.dtype.names]), delimiter=",",
               header=",".join(array.dtype.names), comments="", fmt="%.17g")
    return Path(path)


def read_input_csv(path):
    """Read an input table written by write_input_csv as a numpy structured array."""
    array = np.genfromtxt(path, delimiter=",", names=True, dtype=np.float64)
    return np.atleast_1d(array)


def _result(times, rows, outputs):
    values = np.asarray(rows, dtype=float).reshape(len(times), len(outputs))
    result = {"time": times}
    for column, name in enumerate(outputs):
        result[name] = values[:, column]
    return result


def _check_names(fmu, params, outputs):
    variables = model_variables(fmu)
    for name in params:
        if name not in variables or variables[name]["causality"] != "parameter":
            raise ValueError(f"{name!r} is not a parameter of {Path(fmu).name}")
    for name in outputs:
        if name not in variables:
            raise ValueError(f"{name!r} is not a variable of {Path(fmu).name}")
        if variables[name]["type"] != "Real":
            raise ValueError(f"{name!r}: only Real variables are recorded")
    return variables


# -- fmpy ---------------------------------------------------------------------------------------

def run_fmpy(fmu, params, inputs, stop, step, outputs):
    """Run the FMU in fmpy.simulate_fmu; see the module docstring."""
    import fmpy

    _check_names(fmu, params, outputs)
    table = input_columns(fmu, inputs, stop, step)
    count = step_count(stop, step)
    signals = structured({"time": grid(stop, step), **table}) if table else None
    result = fmpy.simulate_fmu(
        str(fmu), start_values=dict(params), input=signals, output=list(outputs),
        step_size=step, output_interval=step, stop_time=count * step, fmi_type="CoSimulation")
    if len(result) != count + 1:
        raise HostError(f"fmpy returned {len(result)} rows for {count} steps")
    steps = np.rint(result["time"] / step).astype(int)
    if not np.array_equal(steps, np.arange(count + 1)):
        raise HostError("fmpy's result is not on the communication grid")
    rows = np.column_stack([result[name] for name in outputs])
    return _result(grid(stop, step), rows, outputs)


# -- libcosimpy ---------------------------------------------------------------------------------

def _libcosim_step_zero(observer, slave_index, references):
    """Values of step 0 (initialization) from a libcosim time-series observer."""
    from libcosimpy._internal import libcosimc, wrap_function

    get_samples = wrap_function(
        lib=libcosimc(), funcname="cosim_observer_slave_get_real_samples",
        argtypes=[ctypes.c_void_p, ctypes.c_int, ctypes.c_uint32, ctypes.c_int64, ctypes.c_size_t,
                  ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_int64),
                  ctypes.POINTER(ctypes.c_int64)],
        restype=ctypes.c_int64)
    pointer = ctypes.cast(observer.ptr(), ctypes.c_void_p)
    row = []
    for reference in references:
        value, step, time = ctypes.c_double(), ctypes.c_int64(-1), ctypes.c_int64(-1)
        count = get_samples(pointer, slave_index, reference, 0, 1,
                            ctypes.byref(value), ctypes.byref(step), ctypes.byref(time))
        if count != 1 or step.value != 0 or time.value != 0:
            raise HostError(f"libcosim: no initialization sample of reference {reference} "
                            f"(count {count}, step {step.value}, time {time.value} ns)")
        row.append(value.value)
    return row


def run_libcosim(fmu, params, inputs, stop, step, outputs, instance="model"):
    """Run the FMU in libcosimpy's fixed-step master; see the module docstring."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
    from libcosimpy._internal import get_last_error_message

    _check_names(fmu, params, outputs)
    table = input_columns(fmu, inputs, stop, step)
    count = step_count(stop, step)
    step_ns = round(step * 1e9)
    if abs(step_ns * 1e-9 - step) > GRID_TOLERANCE * step:
        raise ValueError(f"step = {step!r}: libcosim needs a whole number of nanoseconds")

    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_step_size(step_size=step_ns)
    slave = CosimLocalSlave(fmu_path=str(Path(fmu).resolve()), instance_name=instance)
    index = execution.add_local_slave(local_slave=slave)
    if index < 0:
        raise HostError(f"libcosim: cannot add {fmu}: {get_last_error_message()}")
    described = {v.name.decode(): v for v in execution.slave_variables(index)}

    setters = {  # libcosim type -> (initial-value setter, conversion)
        CosimVariableType.REAL: (execution.real_initial_value, float),
        CosimVariableType.INTEGER: (execution.integer_initial_value, int),
        CosimVariableType.BOOLEAN: (execution.boolean_initial_value, bool),
        CosimVariableType.STRING: (execution.string_initial_value, str),
    }
    initial = dict(params) | {name: column[0] for name, column in table.items()}
    for name, value in initial.items():
        variable = described[name]
        setter, convert = setters[CosimVariableType(variable.type)]
        if not setter(index, variable.reference, convert(value)):
            raise HostError(f"libcosim: initial value {name} = {value!r} refused: "
                            f"{get_last_error_message()}")

    last_values = CosimObserver.create_last_value()
    first_sample = CosimObserver.create_time_series()
    execution.add_observer(observer=last_values)
    execution.add_observer(observer=first_sample)
    output_refs = [described[name].reference for name in outputs]
    for reference in output_refs:
        first_sample.start_time_series(index, reference, CosimVariableType.REAL)
    override = CosimManipulator.create_override()
    execution.add_manipulator(manipulator=override)
    input_refs = [described[name].reference for name in table]

    rows = []
    for k in range(count):
        if input_refs and not override.slave_real_values(
                index, input_refs, [float(column[k]) for column in table.values()]):
            raise HostError(f"libcosim: override at step {k} refused: {get_last_error_message()}")
        if not execution.step():
            raise HostError(f"libcosim: step {k} (t = {k * step:g} s) failed: "
                            f"{get_last_error_message()}")
        if k == 0:
            rows.append(_libcosim_step_zero(first_sample, index, output_refs))
            for reference in output_refs:  # only step 0 was needed from it
                first_sample.stop_time_series(index, reference, CosimVariableType.REAL)
        rows.append(last_values.last_real_values(index, output_refs))
    reached = execution.status().current_time
    if reached != count * step_ns:
        raise HostError(f"libcosim ended at {reached} ns, not {count * step_ns} ns")
    return _result(grid(stop, step), rows, outputs)


# -- ecospy -------------------------------------------------------------------------------------

def _tests_conftest():
    """tests/conftest.py as a module: the one pytest loaded, else loaded here from its path
    (pytest's importlib mode does not register it under the name 'conftest')."""
    import importlib.util
    import sys

    path = Path(__file__).resolve().parents[1] / "conftest.py"
    for module in list(sys.modules.values()):
        if getattr(module, "__file__", None) and Path(module.__file__).resolve() == path:
            return module
    spec = importlib.util.spec_from_file_location("auh_tests_conftest", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    sys.modules[spec.name] = module
    return module


def _import_ecospy():
    _tests_conftest().preload_tbb()
    import ecospy

    ecospy.EcosLib.set_log_level("warn")
    return ecospy


def run_ecospy(fmu, params, inputs, stop, step, outputs, instance="model"):
    """Run the FMU in ecospy (Vico/Ecos); see the module docstring."""
    ecospy = _import_ecospy()
    variables = _check_names(fmu, params, outputs)
    table = input_columns(fmu, inputs, stop, step)
    count = step_count(stop, step)

    structure = ecospy.EcosSimulationStructure()
    try:
        structure.add_model(instance, str(Path(fmu).resolve()))
        simulation = ecospy.EcosSimulation(structure=structure, step_size=step)
    except Exception as error:
        structure.free()
        raise HostError(f"ecospy: cannot load {fmu}: {error}") from error
    try:
        setters = {"Real": lambda key, v: simulation.set_real(key, float(v)),
                   "Integer": lambda key, v: simulation.set_integer(key, int(v)),
                   "Enumeration": lambda key, v: simulation.set_integer(key, int(v)),
                   "Boolean": lambda key, v: simulation.set_bool(key, bool(v)),
                   "String": lambda key, v: simulation.set_string(key, str(v))}
        initial = dict(params) | {name: column[0] for name, column in table.items()}
        for name, value in initial.items():
            setters[variables[name]["type"]](f"{instance}::{name}", value)
        if not simulation.init(0.0):
            raise HostError(f"ecospy: initialization failed: {ecospy.EcosLib.get_last_error()}")
        keys = [f"{instance}::{name}" for name in outputs]
        rows = [[simulation.get_real(key) for key in keys]]
        for k in range(count):
            for name, column in table.items():
                simulation.set_real(f"{instance}::{name}", float(column[k]))
            simulation.step(1)
            rows.append([simulation.get_real(key) for key in keys])
        # ecos accumulates time: it must have taken N steps, up to rounding of the sum
        if abs(simulation.get_time() - count * step) > 1e-6 * step * count:
            raise HostError(f"ecospy ended at t = {simulation.get_time()!r}, not {count * step}")
        simulation.terminate()
    finally:
        simulation.free()
        structure.free()
    return _result(grid(stop, step), rows, outputs)


HOSTS = {"fmpy": run_fmpy, "libcosim": run_libcosim, "ecospy": run_ecospy}
