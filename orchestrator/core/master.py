"""The fixed-step co-simulation master: Gauss-Seidel or Jacobi over the system's FMUs.

Time runs on an integer step counter: t_k = t0 + k h, so no error accumulates and the last
step lands exactly on the stop time (if the span is not a whole number of steps, the last
step is shortened to end on it).

Initialization: every FMU is instantiated, given its parameter values, set up and put in
initialization mode; then, as libcosim does, outputs are propagated through the connections
in passes (in the Gauss-Seidel order) until no input changes, at most one pass per component
and one more; then initialization ends.

Jacobi: every FMU steps from t_k to t_k+1 with the inputs it holds (outputs at t_k); then all
outputs are read and all inputs set. Every connection is a one-step delay.

Gauss-Seidel: the FMUs step one after another in dependency order; each first receives the
newest outputs of its sources: values at t_k+1 from FMUs earlier in the order, at t_k from
the others. A connection from a later to an earlier FMU in the order is where the one-step
delay of a loop sits. The order is a topological sort of the connection graph; a cycle is
broken at the component with the fewest incoming connections from the components not yet
placed (ties in SSD order). For a plant -> controller -> actuator loop, say, the order is
plant, controller, actuator, with the delay on actuator -> plant (the plant steps with the
actuator's outputs at t_k).
"""
import math
from contextlib import nullcontext
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import NamedTuple

from . import timeline
from .errors import InitializationRefused, ParameterError, RunInterrupted, SimulationError
from .fmu import Batch, FmuInstance, StopAsked, element_names
from .model_exchange import ModelExchangeInstance, runs_as_model_exchange
from .modeldescription import model_description, variable_unit
from .native_loop import Call, native_loop
from .parameters import coerce_value
from .scratch import scratch_folder
from .system import ParameterValue, System
from .value_table import ValueTable


class StopRequest:
    """Set by a signal handler (Ctrl-C, SIGTERM); the master checks it between steps, so that
    a signal never lands inside an FMU's own code (in a pythonfmu FMU that would be an
    exception there, hence fmi2Fatal)."""

    def __init__(self):
        self.signal_name = None

    def __call__(self, signum, _frame=None):
        import signal
        self.signal_name = signal.Signals(signum).name


def is_finite_number(value) -> bool:
    """Whether `value` is a finite int or float (a bool is not a number here: True as a stop
    time would run 1 s)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and \
        math.isfinite(value)


# A run of more steps is a mistake (a step size typed in the wrong unit), not a simulation.
MAX_STEPS = 2 ** 40
# Every time of the grid must be resolved to a millionth of the step in float64.
TIME_RESOLUTION = 1e-6


@dataclass(frozen=True)
class Settings:
    start_time: float
    stop_time: float
    step_size: float
    algorithm: str = "gauss-seidel"

    def check(self, source: str = "settings") -> None:
        for name in ("start_time", "stop_time", "step_size"):
            value = getattr(self, name)
            if not is_finite_number(value):
                raise ParameterError("must be a finite number", file=source, element=name,
                                     value=value)
        if self.stop_time <= self.start_time:
            raise ParameterError(f"the stop time must be after the start time "
                                 f"({self.start_time!r} s)", file=source, element="stop_time",
                                 value=self.stop_time)
        if self.step_size <= 0:
            raise ParameterError("the step size must be > 0", file=source,
                                 element="step_size", value=self.step_size)
        steps = (self.stop_time - self.start_time) / self.step_size
        if not steps <= MAX_STEPS:   # also catches an overflow to inf
            raise ParameterError(f"more than {MAX_STEPS:.3g} steps between the start and stop "
                                 f"times", file=source, element="step_size",
                                 value=self.step_size)
        resolution = math.ulp(max(abs(self.start_time), abs(self.stop_time)))
        if resolution > TIME_RESOLUTION * self.step_size:
            raise ParameterError(f"times near {max(abs(self.start_time), abs(self.stop_time)):g}"
                                 f" s are {resolution:g} s apart in floating point: the step "
                                 f"size cannot be represented there", file=source,
                                 element="step_size", value=self.step_size)
        if self.algorithm not in ALGORITHMS:
            raise ParameterError(f"unknown master algorithm (expected one of "
                                 f"{', '.join(ALGORITHMS)})", file=source, element="algorithm",
                                 value=self.algorithm)

    @cached_property
    def _step_count(self) -> int:
        span = (self.stop_time - self.start_time) / self.step_size
        whole = round(span)
        return whole if abs(span - whole) < 1e-9 * max(1.0, span) else math.ceil(span)

    def step_count(self) -> int:
        """The number of steps: the span over h, the last one shortened if h does not divide
        it (to within 1e-9 of a step)."""
        return self._step_count

    def time(self, k: int) -> float:
        """t_k = t0 + k h; the last point is the stop time itself."""
        if k >= self.step_count():
            return float(self.stop_time)  # a float whatever was given: 200 -> 200.0 in the CSV
        return float(self.start_time + k * self.step_size)


def gauss_seidel_order(system: System) -> list[str]:
    """The components in dependency order (see the module docstring)."""
    names = list(system.components)
    sources = {n: [c.start_component for c in system.connections if c.end_component == n]
               for n in names}
    order: list[str] = []
    while len(order) < len(names):
        remaining = [n for n in names if n not in order]
        ready = [n for n in remaining if all(s in order or s == n for s in sources[n])]
        if ready:
            order.append(ready[0])
            continue
        order.append(min(remaining, key=lambda n: sum(s in remaining for s in sources[n])))
    return order


# The SSP types whose values the table of values holds (core/value_table.py).
TABLE_TYPES = ("Real", "Integer", "Boolean", "Enumeration", "String", "Binary")


class InputBatch(NamedTuple):
    """The connected inputs of one component that share a type: set in one call."""
    batch: Batch               # value references and the buffer of their values
    sources: list[tuple[str, str]]   # (component, output) feeding each input, in order
    names: list[str]           # the inputs' variable names, in order


class _Wiring:
    """For one component: what it reads (inputs from sources) and what it offers (outputs),
    as batches bound to the run's ValueTable (`bind`)."""

    def __init__(self, instance: FmuInstance, system: System, name: str):
        self.instance = instance
        md_outputs = [v.name for v in instance.description.modelVariables
                      if v.causality == "output" and v.type in TABLE_TYPES]
        self.output_batches = instance.batches(md_outputs)
        # the name of each value in the modelDescription's order (an array's elements:
        # name[i]), and the variable of each
        self.variable_of = {element: name for name in md_outputs for element in
                            element_names(instance.variables[name], instance.by_reference,
                                          instance.sizes)}
        self.output_names = list(self.variable_of)
        links = {c.end_connector: (c.start_component, c.start_connector)
                 for c in system.connections if c.end_component == name}
        self.input_batches = [InputBatch(batch, [links[n] for n in names], names)
                              for batch, names in instance.batches(list(links))]
        self.table: ValueTable | None = None
        self._gets: list = []   # (Outputs, get(time)) of each output batch
        self._sets: list = []   # (Inputs, set(time)) of each input batch
        self.step = instance.do_step

    def bind(self, table: ValueTable, name: str) -> None:
        """Bind to the run's table, and make the calls of every step (after instantiation)."""
        self.table = table
        self._gets = [(o, self.instance.getter(o.batch)) for o in table.outputs(name)]
        self._sets = [(i, self.instance.setter(i.batch)) for i in table.inputs(name)]
        self.step = self.instance.stepper()

    def read_outputs(self, time):
        table = self.table
        for outputs, get in self._gets:
            get(time)
            bad = table.stored(outputs)
            if bad is not None:
                self._not_finite(outputs, bad, time)

    def _not_finite(self, outputs, bad: str, time: float):
        value = outputs.reals[outputs.names.index(bad)]
        raise SimulationError(f"at t = {time:.9g} s: output {bad} is not finite ({value})",
                              file=self.instance.label, element=f"{self.instance.name}.{bad}")

    def write_inputs(self, time, track_changes=False) -> bool:
        """Set the inputs from the sources' current outputs. With `track_changes` (the
        initialization passes), True if any value changed; stepping needs no comparison."""
        changed = False
        table = self.table
        for inputs, set_inputs in self._sets:
            before = table.held(inputs) if track_changes else None
            table.gather(inputs)
            if track_changes and before != table.held(inputs):
                changed = True
            set_inputs(time)
        return changed


def value_table(order: list[str], wirings: dict[str, _Wiring]) -> ValueTable:
    """The run's table of values, every wiring bound to it."""
    table = ValueTable(_column_variables(order, wirings),
                       {n: wirings[n].output_batches for n in order},
                       {n: [(i.batch, i.names, i.sources) for i in wirings[n].input_batches]
                        for n in order})
    for name in order:
        wirings[name].bind(table, name)
    return table


class JacobiStep:
    """Every FMU steps from t to t_next with the inputs it holds (outputs at t); then all
    outputs are read and all inputs set: every connection is a one-step delay."""

    name = "jacobi"

    @staticmethod
    def calls(order: list[str]) -> list[Call]:
        return [Call("step", n, False) for n in order] + \
            [Call("get", n, True) for n in order] + [Call("set", n, True) for n in order]


class GaussSeidelStep:
    """The FMUs step one after another in `order`, each first given the newest outputs of
    its sources (see the module docstring)."""

    name = "gauss-seidel"

    @staticmethod
    def calls(order: list[str]) -> list[Call]:
        return [Call(action, n, action == "get") for n in order
                for action in ("set", "step", "get")]


# The master's algorithms: one step strategy each, `calls(order)` the FMI calls of a step in
# their order (core/native_loop.Call: set a component's inputs from the table, step it from
# t to t_next, get its outputs into the table), on the integer-counted grid (t_next is the
# grid's own time, not t + h). Both loops (Python's, python_step, and C's, core/native_loop)
# run that sequence; a new algorithm is one more class here.
STEP_STRATEGIES = {strategy.name: strategy for strategy in (GaussSeidelStep, JacobiStep)}
ALGORITHMS = tuple(STEP_STRATEGIES)


def python_step(calls: list[Call], wirings: dict[str, _Wiring]):
    """`step(t, t_next)`: the calls of a step, made from Python."""
    def bound(call: Call):
        wiring = wirings[call.component]
        if call.action == "step":
            return lambda t, t_next: wiring.step(t, t_next - t)
        act = wiring.write_inputs if call.action == "set" else wiring.read_outputs
        return (lambda _t, t_next: act(t_next)) if call.at_next else (lambda t, _t_next: act(t))
    actions = [bound(call) for call in calls]

    def step(t: float, t_next: float) -> None:
        for action in actions:
            action(t, t_next)
    return step


def run(system: System, values: list[ParameterValue], settings: Settings, writer,
        progress=None, stop_request: StopRequest | None = None, watchdog=None,
        instance_classes=None, unzip_root: Path | None = None) -> "Outcome":
    """Simulate; write a row to `writer` at each communication point it asks for
    (`writer.due(k)`, a results.Recorder; a writer without `due` gets every point): the run's
    table of values (core/value_table.py), a memoryview of float64 valid during the call only,
    after `writer.start(columns, units, kinds)`. Returns an Outcome: the steps done, and the
    early end an FMU asked for;
    `progress(steps_done, total_steps, time_s)` is called after each step (the C loop of
    core/native_loop: after each chunk of steps, some milliseconds apart).
    `instance_classes` maps a component to the class of its instance (default FmuInstance),
    e.g. process.isolation.IsolatedFmu for one in a process of its own.
    The FMUs are unpacked into `unzip_root`, the caller's to remove, or else into a folder
    of this run's.

    Every FMU is terminated and freed and the temporary folder removed, whatever happens;
    a `stop_request` that has been set ends the run after the current step or chunk
    (RunInterrupted). An FMU that asks to end the run (fmu.StopAsked) ends it normally at the
    time it gives, after a last row there: the Outcome's `early_end` says so.
    """
    settings.check()
    order = gauss_seidel_order(system)
    instances: dict[str, FmuInstance] = {}
    steps_done = 0
    early_end = None
    stepping = None   # the loop that steps: _PythonLoop or native_loop.NativeLoop
    with nullcontext(unzip_root) if unzip_root is not None else \
            scratch_folder("fmus") as unzip_root:
        try:
            _instantiate(system, order, instances, instance_classes or {}, watchdog,
                         Path(unzip_root))
            structural = _structural_values(instances, values)
            wirings = {n: _Wiring(instances[n], system, n) for n in order}
            table = value_table(order, wirings)
            writer.start(columns(order, wirings), units(order, wirings), table.kinds())
            due = getattr(writer, "due", None) or (lambda _step: True)
            try:
                _initialize(order, instances, wirings, values, settings, structural)
            except SimulationError as error:
                raise InitializationRefused(
                    f"refused at initialization, before any step: {error.message}",
                    file=error.file, element=error.element) from None
            except StopAsked as asked:   # at its initial event: the run is its first row
                return Outcome(0, _end_early(asked, order, wirings, writer, table))
            writer.row(settings.time(0), table.row())
            timeline.mark("initialized")
            stepping = _stepping(order, wirings, table, settings, writer, watchdog, due)
            try:
                stepping.run(settings, writer, progress, stop_request)
            except StopAsked as asked:
                early_end = _end_early(asked, order, wirings, writer, table)
            timeline.mark("stepped")
            steps_done = stepping.done + (early_end is not None)
            if stop_request is not None and stop_request.signal_name:
                raise RunInterrupted(f"interrupted by {stop_request.signal_name} after "
                                     f"{steps_done} steps (t = {settings.time(steps_done):.9g} s)")
        except KeyboardInterrupt:
            steps_done = stepping.done if stepping is not None else 0
            raise RunInterrupted(f"interrupted after {steps_done} steps "
                                 f"(t = {settings.time(steps_done):.9g} s)") from None
        finally:
            for instance in instances.values():
                instance.free()
            timeline.mark("FMUs freed")
    return Outcome(steps_done, early_end)


class EarlyEnd(NamedTuple):
    """A run that an FMU asked to end before its stop time (fmu.StopAsked): it ended
    normally there."""
    component: str
    time_s: float   # [s] the time of its last row
    call: str       # the FMI call that asked (fmi2DoStep, fmi3DoStep)

    def note(self) -> str:
        return (f"component {self.component!r} asked to end the run at t = {self.time_s:.9g} s"
                f" ({self.call}): it ended there, before its stop time")


class Outcome(NamedTuple):
    """What master.run did: the steps done, and the EarlyEnd an FMU asked for (or None)."""
    steps: int
    early_end: EarlyEnd | None = None


def _end_early(asked: StopAsked, order, wirings, writer, table) -> EarlyEnd:
    """The last row of a run an FMU asked to end: every output as it then is, at the time the
    FMU gives."""
    for name in order:
        wirings[name].read_outputs(asked.time_s)
    writer.row(asked.time_s, table.row())
    return EarlyEnd(asked.component, asked.time_s, asked.call)


def _stepping(order, wirings, table, settings: Settings, writer, watchdog, due):
    """The loop that makes the algorithm's calls of every step: in C when it can run
    (core/native_loop.py), else in Python."""
    calls = STEP_STRATEGIES[settings.algorithm].calls(order)
    return native_loop(calls, wirings, table, settings, writer, watchdog) or \
        _PythonLoop(python_step(calls, wirings), due, table.row)


def _instantiate(system: System, order, instances: dict, instance_classes: dict, watchdog,
                 unzip_root: Path) -> None:
    """Make and instantiate each component's instance into `instances` (in `order`, so that
    the caller frees those made when one fails)."""
    for name in order:
        instances[name] = _instance(system, name, instance_classes, unzip_root)
        instances[name].watchdog = watchdog
        instances[name].instantiate()
    timeline.mark("FMUs instantiated")


def _instance(system: System, name: str, instance_classes: dict,
              unzip_root: Path) -> FmuInstance:
    """The component's FMU instance: co-simulation, of its class in `instance_classes`
    (default FmuInstance), or Model Exchange integrated by its solver
    (core/model_exchange.py)."""
    component = system.components[name]
    label = system.label_of(component, ": ")
    md = model_description(component.fmu_path, label)
    if runs_as_model_exchange(component, md):
        if instance_classes.get(name, FmuInstance) is not FmuInstance:
            raise SimulationError("a Model Exchange component cannot run isolated in a "
                                  "process of its own", file=label, element=name)
        return ModelExchangeInstance(name, component.fmu_path, unzip_root, label=label,
                                     solver=component.solver)
    kind = instance_classes.get(name, FmuInstance)
    return kind(name, component.fmu_path, unzip_root, label=label)


class _PythonLoop:
    """The steps made from Python (when the C loop of core/native_loop cannot run): after each
    step, the row if it is due, progress, and a stop request acted on."""

    def __init__(self, step, due, row):
        self.step = step
        self.due = due
        self.row = row   # a row of results: the run's table of values (ValueTable.row)
        self.done = 0

    def run(self, settings: Settings, writer, progress, stop_request) -> None:
        total, step, due = settings.step_count(), self.step, self.due
        t_next = settings.time(0)
        for k in range(total):
            t, t_next = t_next, settings.time(k + 1)
            step(t, t_next)
            self.done = k + 1
            if due(self.done):
                writer.row(t_next, self.row())
            if progress is not None:
                progress(self.done, total, t_next)
            if stop_request is not None and stop_request.signal_name:
                return


def _structural_values(instances, values) -> dict[str, dict]:
    """{component: {name: value}} of the structural parameters among the values (the last
    given of each), each instance's `sizes` made from them (the arrays they size)."""
    structural: dict[str, dict] = {}
    for value in values:
        instance = instances[value.component]
        variable = instance.variables[value.variable]
        if variable.causality == "structuralParameter":
            typed = coerce_value(value, variable)
            structural.setdefault(value.component, {})[value.variable] = typed
            instance.sizes[variable.valueReference] = typed
    return structural


def _initialize(order, instances, wirings, values, settings, structural=None) -> None:
    """Structural parameters (FMI 3.0's configuration mode), the other parameter values,
    the experiment and initialization mode, the propagation passes of the module docstring,
    the end of initialization; the outputs are then those at t0."""
    for name, given in (structural or {}).items():
        instances[name].configure(given)
    for value in values:
        instance = instances[value.component]
        variable = instance.variables[value.variable]
        if variable.causality != "structuralParameter":
            instance.set_start_value(value.variable, coerce_value(value, variable))
    t0 = settings.start_time
    for name in order:
        instances[name].enter_initialization(t0, settings.stop_time)
    for name in order:
        wirings[name].read_outputs(t0)
    for _pass in range(len(order) + 1):
        changed = False
        for name in order:
            changed |= wirings[name].write_inputs(t0, track_changes=True)
            wirings[name].read_outputs(t0)
        if not changed and _pass > 0:
            break
    for name in order:
        instances[name].exit_initialization(t0)
    for name in order:
        wirings[name].read_outputs(t0)


def _column_variables(order, wirings) -> list[tuple[str, str]]:
    """(component, variable) of each result column: every output, then every connected
    input."""
    names = [(c, n) for c in order for n in wirings[c].output_names]
    for c in order:
        for inputs in wirings[c].input_batches:
            names += [(c, n) for n in inputs.names]
    return names


def columns(order, wirings) -> list[str]:
    """Result columns: every output, then every connected input, as component.variable."""
    return [f"{c}.{n}" for c, n in _column_variables(order, wirings)]


def units(order, wirings) -> list[str | None]:
    """The unit of each result column (modelDescription; None for none or a non-Real)."""
    variables = [wirings[c].instance.variables[wirings[c].variable_of.get(n, n)]
                 for c, n in _column_variables(order, wirings)]
    return [variable_unit(v) if v.type == "Real" else None for v in variables]
