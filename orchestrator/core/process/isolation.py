"""FMUs in child processes that the master supervises (the design of OSP's proxy-fmu).

An isolated component runs in a process of its own (core/process/fmu_host.py); the master drives it
through `IsolatedFmu`, which offers what `FmuInstance` offers. So
- an FMU that crashes (a segmentation fault, `os._exit`, killing its own process) ends its own
  process, not the master's: the master reports the component, the call and the simulated
  time, keeps every row computed, and cleans up like after any failing FMU (exit code 3);
- two pythonfmu FMUs that cannot share pythonfmu's one interpreter (a module name with
  different code, two pythonfmu versions) each run their own code.

Which components are isolated (`isolation_plan`): `auto` (the default) isolates exactly those
that cannot share the master's process; `all` every component; `none` none (then such a pair
is refused); or a list of component names. The cost is one round trip through a pipe per
component and step: the inputs set before a step travel with its doStep, and the outputs the
master reads after it come back in the same reply.
"""
import subprocess
from pathlib import Path
from time import monotonic
from typing import NamedTuple

from ..errors import InternalError, OrchestratorError, ParameterError, SimulationError
from ..fmi_versions import standard_of
from ..fmu import Batch, StopAsked, batches_of, binary_values, put_binary_values
from ..modeldescription import model_description, pythonfmu_modules
from .lifecycle import end_child, how_it_ended, start_child

ISOLATION_MODES = ("auto", "all", "none")
_EXIT_WAIT_S = 5.0   # how long a freed child may take to end before it is killed


class Isolated(NamedTuple):
    """A component that cannot share the master's process with another, and why."""
    component: str
    other: str     # the component it cannot share a process with
    reason: str


def isolation_plan(system, mode="auto") -> dict[str, str]:
    """{component: reason} for the components to isolate. `mode` is `auto`, `all`, `none`, or
    a list of component names (an unknown name is a ParameterError); `auto` and a list also
    isolate every component that cannot share the master's process."""
    if mode == "none":
        return {}
    if mode == "all":
        return {name: "every component is isolated (--isolate all)" for name in system.components}
    names = [] if mode == "auto" else [mode] if isinstance(mode, str) else list(mode)
    for name in names:
        if name not in system.components:
            raise ParameterError(f"no such component (the system has "
                                 f"{', '.join(system.components)})", file=system.archive,
                                 element="--isolate", value=name)
    plan = {name: "isolated on request (--isolate)" for name in names}
    descriptions = {name: model_description(c.fmu_path, f"{system.archive}: {c.source}")
                    for name, c in system.components.items()}
    plan.update({c.component: c.reason for c in pythonfmu_conflicts(system, descriptions)})
    return plan


def pythonfmu_conflicts(system, descriptions: dict) -> list[Isolated]:
    """The pythonfmu components that cannot share one process with the components before them
    (in SSD order; `descriptions` maps component -> modelDescription): pythonfmu runs every FMU
    of a process in one interpreter and imports modules by name, so a module name with other
    code would silently run the first one's, and two pythonfmu versions cannot both load."""
    shared_modules: dict[str, tuple[str, str]] = {}   # module -> (component, digest)
    shared_tool: tuple[str, str] | None = None        # (generation tool, component)
    conflicts = []
    for name, md in descriptions.items():
        modules = pythonfmu_modules(system.components[name].fmu_path, md)
        if modules is None:
            continue
        conflict = None
        if shared_tool is not None and md.generationTool != shared_tool[0]:
            conflict = Isolated(name, shared_tool[1], f"pythonfmu FMUs of different versions "
                                f"cannot share a process: {shared_tool[1]!r} "
                                f"({shared_tool[0]}), {name!r} ({md.generationTool})")
        for module, digest in sorted(modules.items()):
            first, first_digest = shared_modules.get(module, (name, digest))
            if conflict is None and first_digest != digest:
                conflict = Isolated(name, first, f"components {first!r} and {name!r} are "
                                    f"pythonfmu FMUs whose module {module!r} differs: in one "
                                    f"process {name!r} would silently run {first!r}'s code")
        if conflict is not None:
            conflicts.append(conflict)
            continue
        shared_tool = shared_tool or (md.generationTool, name)
        for module, digest in modules.items():
            shared_modules.setdefault(module, (name, digest))
    return conflicts


def instance_classes(isolated) -> dict[str, type]:
    """The class of each isolated component's instance, for master.run."""
    return {name: IsolatedFmu for name in isolated}


class IsolatedFmu:
    """An FMU in a child process, driven like an FmuInstance (see the module docstring)."""

    def __init__(self, name: str, fmu_path: Path, unzip_root: Path, label: str | None = None):
        self.name = name
        self.fmu_path = Path(fmu_path)
        self.label = label or str(fmu_path)
        try:
            self.description = model_description(self.fmu_path, self.label)
        except OrchestratorError as error:
            raise SimulationError(error.message, file=self.label, element=name) from None
        self.variables = {v.name: v for v in self.description.modelVariables}
        self.by_reference = {v.valueReference: v for v in self.description.modelVariables}
        self.standard = standard_of(self.description)
        self.fmi = f"fmi{self.standard.version[0]}"   # fmi2, fmi3: how calls are named
        self.messages: list[tuple[str, str]] = []   # the child keeps the FMU's own log
        self.watchdog = None
        self._pending: list[tuple[str, list[int], list]] = []   # sets not yet sent
        self._read_after_step: dict[int, Batch] = {}   # batches the master reads each step
        self._stepped: dict[int, list] = {}            # their values from the last doStep
        self._freed = False
        self.sizes: dict[int, int] = {}   # the structural parameters set (fmu.FmuInstance)
        self._start()
        self._request("open", (name, str(self.fmu_path), str(unzip_root), self.label),
                      what="loading the FMU")

    def _start(self) -> None:
        try:   # a session of its own: a Ctrl-C at the terminal reaches only the master
            child = start_child("orchestrator.core.process.fmu_host", new_session=True)
        except OSError as error:
            raise SimulationError(f"cannot start the process of the isolated FMU: {error}",
                                  file=self.label, element=self.name) from None
        self.process, self._requests, self._replies, self._lifeline = child

    # -- the protocol ----------------------------------------------------------------------
    def _request(self, operation: str, arguments: tuple, what: str, time=None):
        watchdog = self.watchdog
        if watchdog is not None:
            watchdog.call = (what, self.name, time, monotonic())   # see core/process/watchdog.py
        try:
            self._requests.send((operation, arguments))
            reply = self._replies.recv()
        except (EOFError, OSError):
            raise self._ended(what, time) from None
        finally:
            if watchdog is not None:
                watchdog.call = None
        if reply[0] == "ok":
            return reply[1]
        if reply[0] == "stop":   # the FMU asked to end the run (fmu.StopAsked)
            raise StopAsked(*reply[1:])
        _, kind, message, file, element, value = reply
        error_class = {"ParameterError": ParameterError,
                       "InternalError": InternalError}.get(kind, SimulationError)
        raise error_class(message, file=file, element=element, value=value)

    def _ended(self, what: str, time) -> SimulationError:
        """The error for a child that died: how it ended, in which call, at what time."""
        try:
            code = self.process.wait(timeout=_EXIT_WAIT_S)
        except subprocess.TimeoutExpired:
            self.process.kill()
            code = self.process.wait()
        when = "" if time is None else f"at t = {time:.9g} s: "
        return SimulationError(f"{when}{what}: the FMU's process ended "
                               f"({how_it_ended(code)}); the FMU crashed", file=self.label,
                               element=self.name)

    # -- what FmuInstance offers -----------------------------------------------------------
    def instantiate(self) -> None:
        self._request("instantiate", (), what=f"{self.fmi}Instantiate")

    def batches(self, names: list[str]) -> list[tuple[Batch, list[str]]]:
        return batches_of(self.variables, names, self.standard, self.sizes)

    def set_start_value(self, name: str, value) -> None:
        self._stepped.clear()
        self._request("set_start_value", (name, value), what=f"setting {name}")

    def configure(self, values: dict) -> None:
        self._request("configure", (values,), what="fmi3ExitConfigurationMode")

    def enter_initialization(self, start_time: float, stop_time: float | None) -> None:
        self._request("enter_initialization", (start_time, stop_time),
                      what="entering initialization mode")

    def exit_initialization(self, time: float) -> None:
        self._request("exit_initialization", (time,), what=f"{self.fmi}ExitInitializationMode",
                      time=time)

    def set(self, batch: Batch, values: list, time: float) -> None:
        batch.values[:] = values
        self.send(batch, time)

    def send(self, batch: Batch, time: float) -> None:
        """Kept until the next request: the inputs travel with the doStep (or get) after."""
        values = binary_values(batch) if batch.type == "Binary" else batch.values[:]
        self._pending.append((batch.type, batch.ref_list, values, batch.count))
        self._stepped.clear()

    def fetch(self, batch: Batch, time: float) -> None:
        self.get(batch, time)

    # the master's calls of every step, as core/fmu.FmuInstance makes them
    def getter(self, batch: Batch):
        return lambda time: self.get(batch, time)

    def setter(self, batch: Batch):
        return lambda time: self.send(batch, time)

    def stepper(self):
        return self.do_step

    def get(self, batch: Batch, time: float) -> list:
        self._read_after_step[id(batch)] = batch
        values = self._stepped.pop(id(batch), None)
        if values is None:
            sets, self._pending = self._pending, []
            values = self._request("get", (sets, batch.type, batch.ref_list, time,
                                           batch.count),
                                   what=self.standard.function("Get", batch.type), time=time)
        if batch.type == "Binary":
            put_binary_values(batch, values)
            return values
        for i, value in enumerate(values):
            batch.values[i] = value
        return values

    def do_step(self, time: float, step: float) -> None:
        sets, self._pending = self._pending, []
        reads = list(self._read_after_step.values())
        values = self._request("step", (sets, time, step,
                                        [(b.type, b.ref_list, b.count) for b in reads]),
                               what=f"{self.fmi}DoStep", time=time)
        self._stepped = {id(b): v for b, v in zip(reads, values)}

    def free(self) -> None:
        """Free the FMU in its process and end the process; never raises; once."""
        if self._freed:
            return
        self._freed = True
        if self.process.poll() is None:
            try:
                self._request("free", (), what=f"{self.fmi}FreeInstance")
            except OrchestratorError:
                pass
        for connection in (self._requests, self._replies):
            connection.close()
        end_child(self.process, self._lifeline, _EXIT_WAIT_S)
