"""One FMU instance, unpacked from its archive and driven through our ctypes binding of its
FMI functions (core/fmi_library.py loads the binary; the differences between FMI 2.0 and FMI
3.0 are in core/fmi_versions.py).

Values are got and set in one batched call per FMU, type and step, through ctypes arrays
prepared once. Every message the FMU logs is kept (with its status), so that a failure can be
reported with the FMU's own words.
"""
import ctypes
import os
import stat
import zipfile
from pathlib import Path
from typing import NamedTuple

from . import fmi_versions, pythonfmu_exit
from .errors import SimulationError, SspError
from .modeldescription import model_description

pythonfmu_exit.install()   # whoever loads FMUs through this module is guarded at exit

STATUS_NAMES = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")  # FMI 2.0 and 3.0


class StopAsked(Exception):
    """An FMU asked the host to end the run (FMI 2.0: fmi2DoStep returned Discard with
    fmi2Terminated; FMI 3.0: fmi3DoStep's terminateSimulation): not a failure, the run ends
    normally at `time_s`. The master catches it (master.EarlyEnd says so)."""

    def __init__(self, component: str, time_s: float, call: str):
        super().__init__(f"{component}: {call} asked to end the run at t = {time_s:.9g} s")
        self.component, self.time_s, self.call = component, time_s, call


class UnsafeMember(ValueError):
    """An archive member that would be written outside the folder it is unpacked into."""


def _unsafe_because(member: zipfile.ZipInfo) -> str | None:
    """Why unpacking `member` could write outside the unpacked folder, or None. Backslashes
    and drive letters are refused too: the FMI standard's paths use forward slashes."""
    name = member.filename
    if "\\" in name:
        return "a backslash in its path (FMU paths use forward slashes)"
    if name.startswith("/") or ":" in name:
        return "an absolute path"
    if ".." in name.split("/"):
        return "a '..' in its path"
    if stat.S_ISLNK(member.external_attr >> 16):
        return "a symbolic link"
    return None


UNPACKED_MARK = ".orchestrator-unpacked"   # an unpacked FMU's folder: which file, whole


def _identity(fmu_path: Path) -> str:
    """The FMU file as it is now: its path, size and time of change (UNPACKED_MARK's text)."""
    status = os.stat(fmu_path)
    return f"{Path(fmu_path).resolve()}\n{status.st_size}\n{status.st_mtime_ns}\n"


def unpack(fmu_path: Path, folder: Path) -> Path:
    """Unpack the FMU archive into `folder` and return it. Every member is checked before
    anything is written, so that a refused archive writes nothing (UnsafeMember). A folder
    holding this very file unpacked whole (its mark, written last, names the file, its size
    and its time of change) is taken as it is: a process that runs the same FMU again (a
    campaign's kept run process, core/process/warm.py) loads the same library from the same
    path, and never writes over a library it has loaded."""
    mark = Path(folder) / UNPACKED_MARK
    identity = _identity(fmu_path)
    try:
        if mark.read_text() == identity:
            return folder
    except OSError:
        pass   # not unpacked there yet
    with zipfile.ZipFile(fmu_path) as archive:
        members = archive.infolist()
        for member in members:
            problem = _unsafe_because(member)
            if problem is not None:
                raise UnsafeMember(f"member {member.filename!r}: {problem}")
        archive.extractall(folder, members)
    mark.write_text(identity)
    return folder


class Batch:
    """The value references of one type, and a ctypes buffer for their values (the C types
    of the FMU's FMI version)."""

    def __init__(self, vtype: str, refs: list[int], standard=fmi_versions.Fmi2,
                 count: int | None = None):
        """`count`: the number of values, when arrays (FMI 3.0) make it more than the
        number of references."""
        self.type = vtype
        self.count = len(refs) if count is None else count
        self.ref_list = list(refs)   # plain ints, for a request to an isolated FMU
        self.refs = (standard.reference_type * len(refs))(*refs)
        self.value_type = standard.value_types[vtype]
        self.sizes = (ctypes.c_size_t * self.count)() if vtype == "Binary" else None
        self.kept = []   # the bytes that the buffer's pointers of a Binary batch point into
        # the buffer; the master may give it another one of the same type and length (a
        # view of its table of values) before the first call
        self.values = (self.value_type * self.count)()


def batches_of(variables: dict, names: list[str], standard=fmi_versions.Fmi2, sizes=None
               ) -> list[tuple[Batch, list[str]]]:
    """Group variable names by FMI type into batches (Real, Integer, Boolean, Enumeration;
    FMI 3.0: Float32 ... UInt64, Boolean, Enumeration); `variables` maps names to
    ModelVariables (core/modeldescription), `standard` is the FMU's FMI version
    (core/fmi_versions), `sizes` the structural parameters set ({valueReference: value})."""
    grouped: dict[str, list[str]] = {}
    for name in names:
        grouped.setdefault(variables[name].fmi_type, []).append(name)
    by_reference = {v.valueReference: v for v in variables.values()}
    batches = []
    for vtype, group in grouped.items():
        elements = [element for name in group
                    for element in element_names(variables[name], by_reference, sizes)]
        batches.append((Batch(vtype, [variables[n].valueReference for n in group], standard,
                              len(elements)), elements))
    return batches


def array_shape(variable, by_reference: dict, sizes=None) -> tuple[int, ...]:
    """The sizes of an FMI 3.0 array variable's dimensions: each its fixed start, or the
    value of the structural parameter it names (`sizes`, {valueReference: value}, those the
    run sets; else its start) (() for a scalar)."""
    shape = []
    for dimension in variable.dimensions:
        if dimension.start is not None:
            shape.append(dimension.start)
            continue
        if sizes and dimension.valueReference in sizes:
            shape.append(int(sizes[dimension.valueReference]))
            continue
        parameter = by_reference.get(dimension.valueReference)
        try:
            shape.append(int(parameter.start))
        except (AttributeError, TypeError, ValueError):
            raise SspError("an array's dimension names no structural parameter with a whole "
                           "start value", element=variable.name,
                           value=dimension.valueReference) from None
    return tuple(shape)


def element_names(variable, by_reference: dict, sizes=None) -> list[str]:
    """The names of a variable's values: its own for a scalar, `name[i]` (`name[i,j]` ...,
    1-based, the last index fastest: FMI 3.0's serialization order) for an array."""
    shape = array_shape(variable, by_reference, sizes)
    if not shape:
        return [variable.name]
    indices = [()]
    for size in shape:
        indices = [index + (i,) for index in indices for i in range(1, size + 1)]
    return [f"{variable.name}[{','.join(map(str, index))}]" for index in indices]


class FmuInstance:
    """An instantiated FMU with its model description and the messages it logged."""

    def __init__(self, name: str, fmu_path: Path, unzip_root: Path, label: str | None = None):
        self.name = name
        self.fmu_path = Path(fmu_path)
        self.label = label or str(fmu_path)  # how errors name the FMU (archive: source)
        try:
            self.description = model_description(self.fmu_path, self.label)
        except SspError as error:
            raise SimulationError(error.message, file=self.label, element=name) from None
        try:
            self._unzipped = unpack(self.fmu_path, Path(unzip_root) / name)
        except Exception as error:  # a full disk, an unreadable or unsafe member...
            raise SimulationError(f"cannot read or unpack the FMU: {error}", file=self.label,
                                  element=name) from None
        self.standard = fmi_versions.standard_of(self.description)
        self.variables = {v.name: v for v in self.description.modelVariables}
        self.by_reference = {v.valueReference: v for v in self.description.modelVariables}
        self.messages: list[tuple[str, str]] = []  # (status name, text)
        self.messages_before_step = 0   # how many there were when the last step began
        self.sizes: dict[int, int] = {}  # the structural parameters set: {reference: value}
        self.binding = None    # the FMU's functions and instance (core/fmi_versions.py)
        self.worst_status = 0  # the worst status an FMI call returned (FMI 2.0 status codes)
        self.watchdog = None   # a core.process.watchdog.CallWatchdog, when the master has one

    # -- life cycle ------------------------------------------------------------------------
    def instantiate(self) -> None:
        if self.description.coSimulation is None:
            raise SimulationError("the FMU has no co-simulation interface",
                                  file=self.label, element=self.name)
        self._load_and_instantiate(f"{self.fmi}Instantiate")

    def _load_and_instantiate(self, instantiate_name: str) -> None:
        """Load the FMU's binary and make its instance (`self.binding`); a SimulationError
        naming what failed (the binary, or `instantiate_name`), the binary unloaded."""
        try:
            binding = self.standard(self.description, self._unzipped, self.name)
        except Exception as error:  # no binary for this platform, or it does not load
            raise self.failure(f"cannot load the FMU's binary: {error}") from None
        try:
            binding.instantiate(self._log)
        except Exception as error:  # no instance (NULL), or a crash reported by ctypes
            binding.unload()
            raise self.failure(f"{instantiate_name} failed: {error}") from None
        self.binding = binding

    @property
    def fmi(self) -> str:
        """The prefix of the FMU's FMI functions (fmi2, fmi3), for the messages."""
        return f"fmi{self.standard.version[0]}"

    def _log(self, status, message):
        text = message.decode("utf-8", "replace") if message else ""
        text = " ".join(text.split())  # one line per message: pythonfmu's span several
        self.messages.append((STATUS_NAMES[status] if 0 <= status < 6 else str(status), text))

    @property
    def watchdog(self):
        """The CallWatchdog or CallRecord (core/process/watchdog.py) told of every FMI call, or
        None."""
        return self._watchdog

    @watchdog.setter
    def watchdog(self, watchdog) -> None:
        self._watchdog = watchdog
        self._marker = NO_WATCHDOG if watchdog is None else watchdog
        self._calls = {}   # fetch, send and do_step's calls, made for this watchdog

    def call(self, what: str, function, time: float | None = None) -> int:
        """`function()`, an FMI call that returns its status; on Discard, Error or Fatal
        raise SimulationError with the FMU's messages."""
        marker = self._marker
        marker.begin(marker.call_id(what, self.name), time)
        try:
            status = function()
        except OSError as error:  # a crash reported by ctypes (access violation)
            raise self.failure(f"{what} failed: {error}", time) from None
        finally:
            marker.end()
        if status > 1:   # above Warning (FMI 2.0 and 3.0)
            self._refused(what, status, time)
        return status

    def failure(self, text: str, time: float | None = None) -> SimulationError:
        """A SimulationError naming this component, the time and the FMU's own messages."""
        when = "" if time is None else f"at t = {time:.9g} s: "
        logged = "; ".join(f"[{s}] {m}" for s, m in self.messages if s != "OK")
        detail = f" -- FMU log: {logged}" if logged else ""
        return SimulationError(f"{when}{text}{detail}", file=self.label, element=self.name)

    def free(self) -> None:
        """Terminate and free the instance as FMI 2.0 allows after its worst status; never
        raises. After Error only fmi2FreeInstance may be called; after Fatal nothing may be
        (FMI 2.0, 2.1.3), so a fatal instance is left as it is: with pythonfmu, freeing an
        instance after its Fatal corrupts the interpreter's memory."""
        if self.binding is None:
            return
        binding, self.binding = self.binding, None
        if self.worst_status >= 4:  # fmi2Fatal
            return
        steps = (binding.free_instance,) if self.worst_status == 3 else \
            (binding.terminate, binding.free_instance)
        for step in steps:
            try:
                step()
            except Exception:  # noqa: BLE001 - freeing must go on whatever the FMU says
                pass

    # -- values ----------------------------------------------------------------------------
    def batches(self, names: list[str]) -> list[tuple[Batch, list[str]]]:
        return batches_of(self.variables, names, self.standard, self.sizes)

    def _plan(self, action: str, batch: Batch) -> "CallPlan":
        """The call that gets or sets `batch`, its arguments made once (the ctypes function
        called straight, its status checked by the caller)."""
        name = self.standard.function(action, batch.type)
        return CallPlan(name, self._function(name), self.binding.values_arguments(batch),
                        self._marker.call_id(name, self.name))

    def _function(self, name: str):
        """The FMU's ctypes function `name` (fmi2GetReal, ...)."""
        return self.binding.functions[name]

    def native_function(self, name: str) -> int | None:
        """The address of the FMU's C function `name` (fmi2GetReal, ...), for the step loop
        in C (core/native_loop.py); None when the binding does not declare it."""
        function = self.binding.functions.get(name)
        if function is None:
            return None
        return ctypes.cast(function, ctypes.c_void_p).value

    def call_id(self, name: str):
        """What the watchdog calls this FMU's call `name` (its `call_id`)."""
        return self._marker.call_id(name, self.name)

    def _caller(self, plan: "CallPlan"):
        """`call(time)`: the plan's call, the watchdog told, its status checked (the
        master's calls of every step are such closures, made once)."""
        function, arguments, call_id = plan.function, plan.arguments, plan.call_id
        begin, end = self._marker.begin, self._marker.end

        def call(time: float | None) -> None:
            begin(call_id, time)
            try:
                status = function(*arguments)
            except OSError as error:  # a crash reported by ctypes (access violation)
                raise self.failure(f"{plan.name} failed: {error}", time) from None
            finally:
                end()
            if status > 1:   # above Warning (FMI 2.0 and 3.0)
                self._refused(plan.name, status, time)
        return call

    def _refused(self, name: str, status: int, time: float | None):
        self.worst_status = max(self.worst_status, status)
        text = STATUS_NAMES[status] if 0 <= status < 6 else str(status)
        raise self.failure(f"{name} returned {text}", time)

    def getter(self, batch: Batch):
        """`get(time)`: the batch's values into its buffer, `batch.values`."""
        return self._caller(self._plan("Get", batch))

    def setter(self, batch: Batch):
        """`set(time)`: set the values the batch's buffer holds."""
        return self._caller(self._plan("Set", batch))

    def stepper(self):
        """`step(time, step_size)`: fmi2DoStep (or fmi3DoStep), as do_step; StopAsked when
        the FMU asks to end the run."""
        name = f"{self.fmi}DoStep"
        function, arguments = self._function(name), self.binding.step_arguments()
        call_id = self._marker.call_id(name, self.name)
        begin, end = self._marker.begin, self._marker.end

        def step(time: float, step_size: float) -> None:
            arguments[1] = time
            arguments[2] = step_size
            self.messages_before_step = len(self.messages)
            begin(call_id, time)
            try:
                status = function(*arguments)
            except OSError as error:  # a crash reported by ctypes (access violation)
                raise self.failure(f"{name} failed: {error}", time) from None
            finally:
                end()
            self.after_step(name, status, time, time + step_size)
        return step

    def logged_failure(self) -> bool:
        """Whether the FMU logged an Error or Fatal message since its last step began (in the
        C step loop: since the run's steps began)."""
        return any(status_name in ("Error", "Fatal")
                   for status_name, _ in self.messages[self.messages_before_step:])

    def after_step(self, name: str, status: int, time: float, t_next: float) -> None:
        """What a step's status means: StopAsked when the FMU asks to end the run,
        SimulationError above Warning, else nothing. A step that logged an Error or Fatal
        message failed, whatever it says of terminating (pythonfmu answers fmi2Terminated
        true after any failed step)."""
        if not self.logged_failure() and \
                (status == 2 or status <= 1 and self.standard.version.startswith("3")):
            stop_at = self.binding.asks_to_stop(status, t_next)
            if stop_at is not None:
                raise StopAsked(self.name, stop_at, name)
        if status > 1:
            self._refused(name, status, time)

    def fetch(self, batch: Batch, time: float) -> None:
        """Get the batch's values into its buffer (a `getter` kept is faster)."""
        call = self._calls.get(("Get", batch))
        if call is None:
            call = self._calls[("Get", batch)] = self.getter(batch)
        call(time)

    def send(self, batch: Batch, time: float | None) -> None:
        """Set the values the batch's buffer holds."""
        call = self._calls.get(("Set", batch))
        if call is None:
            call = self._calls[("Set", batch)] = self.setter(batch)
        call(time)

    def get(self, batch: Batch, time: float) -> list:
        """The batch's values got, as Python's (a Binary's as bytes)."""
        self.fetch(batch, time)
        return binary_values(batch) if batch.type == "Binary" else batch.values[:]

    def set(self, batch: Batch, values: list, time: float | None) -> None:
        """Set `values` (Python's: a Binary's as bytes)."""
        if batch.type == "Binary":
            put_binary_values(batch, values)
        else:
            batch.values[:] = values
        self.send(batch, time)

    def set_start_value(self, name: str, value) -> None:
        """Set one parameter or input before initialization (any type, strings included; an
        FMI 3.0 array's values as a list, as many as its shape holds)."""
        variable = self.variables[name]
        if variable.is_array:
            self._set_array(variable, value)
            return
        if variable.type == "String":
            self.call(f"{self.fmi}SetString {name}", lambda: self.binding.set_string(
                variable.valueReference, str(value)))
            return
        batch = Batch(variable.fmi_type, [variable.valueReference], self.standard)
        self.set(batch, [value], None)

    def _set_array(self, variable, values: list) -> None:
        count = len(element_names(variable, self.by_reference, self.sizes))
        if len(values) != count:
            raise SimulationError(f"{len(values)} values given to an array of {count}",
                                  file=self.label, element=f"{self.name}.{variable.name}",
                                  value=values)
        batch = Batch(variable.fmi_type, [variable.valueReference], self.standard, count)
        self.set(batch, values, None)

    def configure(self, values: dict) -> None:
        """Set structural parameters ({name: value}) in FMI 3.0's configuration mode, before
        the other values; the arrays they size are then as large as they say (`sizes`)."""
        if not values:
            return
        for what in ("Enter", "Exit"):
            if f"fmi3{what}ConfigurationMode" not in self.binding.functions:
                raise self.failure("the FMU has no configuration mode: its structural "
                                   "parameters cannot be set")
        self.call("fmi3EnterConfigurationMode", self.binding.enter_configuration)
        for name, value in values.items():
            batch = Batch(self.variables[name].fmi_type, [self.variables[name].valueReference],
                          self.standard)
            self.set(batch, [value], None)
        self.call("fmi3ExitConfigurationMode", self.binding.exit_configuration)

    def enter_initialization(self, start_time: float, stop_time: float | None) -> None:
        """FMI 2.0: fmi2SetupExperiment and fmi2EnterInitializationMode; FMI 3.0:
        fmi3EnterInitializationMode, which takes the start and stop times."""
        for what, function in self.binding.initialization_calls(start_time, stop_time):
            self.call(what, function)

    def exit_initialization(self, time: float) -> None:
        self.call(f"{self.fmi}ExitInitializationMode", self.binding.exit_initialization, time)

    def do_step(self, time: float, step: float) -> None:
        call = self._calls.get("DoStep")
        if call is None:
            call = self._calls["DoStep"] = self.stepper()
        call(time, step)


def binary_values(batch: Batch) -> list[bytes]:
    """The values of a Binary batch just got: the bytes each pointer and size give (copied:
    the FMU's own memory is valid only until its next call)."""
    return [b"" if not address else ctypes.string_at(address, size)
            for address, size in zip(batch.values, batch.sizes)]


def put_binary_values(batch: Batch, values: list[bytes]) -> None:
    """Point a Binary batch's buffer at `values` (kept alive by the batch)."""
    batch.kept = [ctypes.create_string_buffer(value, len(value) or 1) for value in values]
    for i, (value, buffer) in enumerate(zip(values, batch.kept)):
        batch.values[i] = ctypes.addressof(buffer)
        batch.sizes[i] = len(value)


class CallPlan(NamedTuple):
    """One FMI call the master repeats: its name, its ctypes function, its arguments (the
    batch's arrays, made once) and its name for the watchdog."""
    name: str
    function: object
    arguments: object   # a tuple, or a list whose times the stepper fills in
    call_id: object


class _NoWatchdog:
    """What an FMU's calls tell when no watchdog watches them: nothing."""

    @staticmethod
    def call_id(_what: str, _component: str) -> None:
        return None

    @staticmethod
    def begin(_call_id, _time_s) -> None:
        return None

    @staticmethod
    def end() -> None:
        return None


NO_WATCHDOG = _NoWatchdog()
