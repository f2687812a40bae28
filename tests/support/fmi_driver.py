"""A minimal FMI 2.0 co-simulation driver over fmpy's FMU2Slave, for tests of single FMUs.

It records the FMU's log as (status, message), the memory the FMU takes through the host's
callbacks, and can make raw FMI calls (to see a status code itself, and to call in states
where fmpy's wrappers would raise)."""
import ctypes
import shutil
import subprocess
import sys
from pathlib import Path

from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Real,
                       fmi2ValueReference)

FMI2_OK, FMI2_WARNING, FMI2_DISCARD, FMI2_ERROR = 0, 1, 2, 3

_SETTERS = {"Real": ("setReal", float), "Integer": ("setInteger", int),
            "Enumeration": ("setInteger", int), "Boolean": ("setBoolean", bool),
            "String": ("setString", str)}


class Instance:
    """One instance of an FMU, driven through fmpy, with its log [(status, message)]."""

    def __init__(self, fmu, name="instance", guid=None, logging_on=True):
        self.md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.var = {v.name: v for v in self.md.modelVariables}
        self.names = [v.name for v in self.md.modelVariables]
        self.outputs = [v.name for v in self.md.modelVariables if v.causality == "output"]
        self.states = [v.name for v in self.md.modelVariables if v.causality == "local"]
        self.unzipped = extract(str(fmu))
        self.log = []
        self.allocated = {}  # address -> size, memory the FMU holds from allocateMemory
        self.slave = FMU2Slave(guid=guid or self.md.guid, unzipDirectory=self.unzipped,
                               modelIdentifier=self.md.coSimulation.modelIdentifier,
                               instanceName=name)
        self.callbacks = self._callbacks()
        self.slave.instantiate(loggingOn=logging_on, callbacks=self.callbacks)

    def _callbacks(self):
        def allocate(count, size):
            address = calloc(count, size)
            self.allocated[address] = count * size
            return address

        def release(address):
            if address:
                self.allocated.pop(address, None)
                free(address)

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(
            lambda env, inst, status, category, message:
            self.log.append((status, message.decode())))
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(allocate)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(release)
        self._keep = (callbacks, allocate, release)
        return callbacks

    def raw(self, function, *arguments):
        """The status of a raw FMI call on this instance (fmpy does not raise)."""
        return getattr(self.slave.dll, function)(self.slave.component, *arguments)

    def set(self, values):
        """Set {name: value}, each through the setter of its type."""
        by_setter = {}
        for name, value in values.items():
            setter, convert = _SETTERS[self.var[name].type]
            refs, data = by_setter.setdefault(setter, ([], []))
            refs.append(self.vr[name])
            data.append(convert(value))
        for setter, (refs, data) in by_setter.items():
            getattr(self.slave, setter)(refs, data)

    def get(self, names):
        return self.slave.getReal([self.vr[n] for n in names])

    def read(self):
        """The outputs, in model-description order."""
        return self.get(self.outputs)

    def set_status(self, values):
        """fmi2SetReal's status for {name: value}."""
        refs = (fmi2ValueReference * len(values))(*[self.vr[n] for n in values])
        data = (fmi2Real * len(values))(*[float(v) for v in values.values()])
        return self.raw("fmi2SetReal", refs, len(values), data)

    def start(self, params=None, inputs=None):
        self.set(params or {})
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        self.set(inputs or {})
        self.slave.exitInitializationMode()

    def step(self, t, h):
        return self.raw("fmi2DoStep", ctypes.c_double(t), ctypes.c_double(h), 1)

    def run(self, t, steps, h=0.05, inputs=None):
        """The outputs after each of `steps` steps of h from t; inputs(t) sets inputs first."""
        rows = []
        for k in range(steps):
            self.set(inputs(t + k * h) if inputs else {})
            status = self.step(t + k * h, h)
            assert status == FMI2_OK, (status, self.log)
            rows.append(self.read())
        return rows

    def messages(self, minimum_status=FMI2_WARNING):
        """The logged messages of at least `minimum_status`, one per line."""
        return "\n".join(m for s, m in self.log if s >= minimum_status)

    def free(self, terminate=False):
        """fmi2Terminate (if asked) and fmi2FreeInstance; fmi2FreeInstance alone is allowed in
        every state but after Fatal (FMI 2.0, 2.1.3)."""
        if terminate:
            self.slave.terminate()
        self.slave.freeInstance()
        shutil.rmtree(self.unzipped, ignore_errors=True)


def fmutool_check(fmu, fmi_version="2.0") -> str:
    """fmutool's (fmu-manipulation-toolbox) -check of an FMU: asserts that it ran and found the
    FMU compliant with its FMI version (2.0 or 3.0) with no semantic error; returns its
    output."""
    # fmutool sits beside this interpreter, on PATH or not
    fmutool = shutil.which("fmutool") or str(Path(sys.executable).with_name("fmutool"))
    run = subprocess.run([fmutool, "-input", str(fmu), "-check"], capture_output=True,
                         text=True, timeout=120)
    text = run.stdout + run.stderr
    assert run.returncode == 0, text
    assert f"compliant with FMI-{fmi_version}" in text and "No semantic error" in text, text
    return text


class PythonBlock:
    """A block's plain-Python model behind the calls of a C FMU instance (CBlock), for tests
    that run the two implementations side by side: outputs and states by name, a step with
    tunable parameters changed first."""

    def __init__(self, model_class, params, inputs):
        self.model = model_class(dict(params))
        self.model.start(inputs)

    def values(self, names):
        return [self.model.outputs[n] if n in self.model.outputs else self.model.states[n]
                for n in names]

    def step(self, inputs, h, retune):
        for name, value in retune.items():
            self.model.set_parameter(name, value)
        self.model.step(inputs, h)


class CBlock:
    """A C FMU's instance, initialized with `params` and `inputs`, behind PythonBlock's calls."""

    def __init__(self, fmu, name, params, inputs):
        self.instance = Instance(fmu, name)
        self.instance.start(params, inputs)
        self.time = 0.0

    def values(self, names):
        return self.instance.get(names)

    def step(self, inputs, h, retune):
        self.instance.set(retune | inputs)
        assert self.instance.step(self.time, h) == FMI2_OK, self.instance.log
        self.time += h
