"""The pythonfmu glue shared by the project's FMUs: an interface table mapped onto a model object.

The build writes this file's text in place of the adapter script's line
`from table_slave import TableSlave` (orchestrator/builder/fmubuild.py, inline_slave_base):
pythonfmu runs all FMUs of a process in one interpreter and imports modules by name, so each
FMU must carry its own copy, and inside the uniquely named script it is unique to the FMU. For
the same reason each block's interface defines its own Variable record, which this base reads
by field name.

A block's adapter only names its model class and its interface table (see fmus/README.md):

    class Guidance(TableSlave):
        model_class = GuidanceModel
        variables = VARIABLES

What this base does, and why:
- parameters and inputs live in two dicts that the model reads; the model keeps a reference to
  the parameter dict, so a tunable parameter set between steps takes effect at the next step;
- during initialization mode the outputs are computed on demand from the current parameters
  and inputs (a master that propagates initial values, as libcosim does, sees consistent
  outputs); afterwards they change only in do_step;
- the parameters are checked when initialization ends: a bad one is logged with status Error,
  naming the parameter and its value, and the FMU refuses to initialise (pythonfmu reports
  any Python exception as fmi2Fatal);
- pythonfmu can only answer fmi2OK, fmi2Discard (do_step returning False) or fmi2Fatal (an
  exception), never fmi2Error. So a call that FMI answers with fmi2Error is answered here as
  follows: a fixed parameter set after initialization, or a tunable one set to a bad value,
  is logged with status Error and ignored (the old value stays); fmi2DoStep before
  initialization is logged and answered with fmi2Discard;
- internal states are registered as local variables, so FMU state get/set and serialization
  restore the model exactly;
- a non-finite input or output, a value that is no number, or a model failure in do_step is
  logged (time, variable, value) and the step returns fmi2Discard, so that the master stops
  cleanly. The check of every step is one sum over the inputs and outputs: a sum is NaN or
  infinite if any term is, and fails (TypeError) on a term that is no number; only then, or
  when finite values overflow the sum, are the values looked at one by one;
- get_real/integer/boolean and set_real/... answer through a plan made once per list of value
  references, not pythonfmu's generic loop of a type check and two closures per value: the
  master asks for the same lists every step, so the plan last used for Real reads, and the one
  for Real writes, is kept with its list, and a call with an equal list is one list comparison
  and one precompiled operation (an `operator.itemgetter` over the dict that holds the values,
  or one dict update of the inputs); other lists find their plan by their tuple. Reads
  are planned once initialised (before, outputs are previews); writes of inputs always. Anything
  else (a read in initialization mode, a parameter or a local being set, a reference of another
  type or unknown) takes pythonfmu's own path, with its checks and errors;
- what a planned call hands pythonfmu, and why no value is converted on the hot paths: the
  values of Real inputs are stored as set_real receives them (pythonfmu builds each with
  Py_BuildValue("d"), a float); Real outputs are answered as the model holds them, and
  pythonfmu reads each with PyFloat_AsDouble, which converts an int or a bool exactly as
  float() does; a value that is no number (None, a string) cannot reach it: the check when
  initialization ends and after every step (above) fails on it, and a restored state's values
  are converted. Integer and Boolean values, locals (not checked each step) and reads that mix
  sources are converted (int, bool, float), as pythonfmu's path converts;
"""
from math import isfinite
from operator import itemgetter

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Status

_VARIABLE_CLASS = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}
_CONVERT = {"Real": float, "Integer": int, "Boolean": bool, "String": str}
# pythonfmu's own paths, which answer whatever no plan answers.
_GENERIC_GET = {"Real": Fmi2Slave.get_real, "Integer": Fmi2Slave.get_integer,
                "Boolean": Fmi2Slave.get_boolean}
_GENERIC_SET = {"Real": Fmi2Slave.set_real, "Integer": Fmi2Slave.set_integer,
                "Boolean": Fmi2Slave.set_boolean}


class _LastPlan:
    """The plan last used for one direction of Real calls, the master's every step: the value
    references it answers, in order, and the plan (read() for reads, the input names for
    writes)."""

    __slots__ = ("refs", "plan")

    def __init__(self):
        self.refs = None   # equal to no list of references
        self.plan = None


def _tuple_getter(names):
    """A function of a dict giving the tuple of its values at `names`, in order."""
    if len(names) == 1:   # itemgetter of one key gives the value, not a tuple
        name, = names
        return lambda values: (values[name],)
    return itemgetter(*names)


class TableSlave(Fmi2Slave):
    """An FMI 2.0 co-simulation slave defined by `variables` and driven by `model_class`."""

    model_class = None
    variables = ()
    author = "AUH path-following project"
    license = "MIT"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._params = {}
        self._inputs = {}
        self._start = {}
        self._fixed = set()
        self._strings = set()   # String variables: no number to check
        self._model = None
        self._preview = None  # outputs computed during initialization mode
        self._restoring = False
        self._rows = {}         # value reference -> Variable row
        self._read_plans = {}   # (type, value references) -> read() or None (pythonfmu's path)
        self._write_plans = {}  # (type, value references) -> input names or None (pythonfmu's)
        self._real_read, self._real_write = _LastPlan(), _LastPlan()
        self._input_values = self._inputs.values()   # a live view, for the check of a step
        for variable in self.variables:   # each row a block's Variable record
            self._register(variable)

    def _register(self, variable):
        name, causality = variable.name, variable.causality
        convert = _CONVERT[variable.type]
        start = convert(variable.start)
        self._start[name] = start
        if variable.type == "String":
            self._strings.add(name)
        if causality == "parameter":
            self._params[name] = start
            if variable.variability == "fixed":
                self._fixed.add(name)
            getter = self._params.__getitem__
            setter = self._parameter_setter(name, convert)
        elif causality == "input":
            self._inputs[name] = start
            getter = self._inputs.__getitem__
            setter = self._input_setter(name, convert)
        elif causality == "output":
            getter = self._output_getter(name)
            setter = self._model_setter("outputs", name, convert)
        else:  # local: an internal state of the model
            getter = self._state_getter(name)
            setter = self._model_setter("states", name, convert)
        self._rows[len(self.vars)] = variable   # the reference register_variable gives
        self.register_variable(_VARIABLE_CLASS[variable.type](
            name,
            causality=getattr(Fmi2Causality, causality),
            variability=getattr(Fmi2Variability, variable.variability),
            description=variable.description,
            getter=lambda get=getter, key=name: get(key),
            setter=setter,
        ))

    # -- variable access -------------------------------------------------------------------
    # A Real call compares its references with the last plan's and runs it; any other list,
    # and every Integer or Boolean call, goes through _read or _write, which find (or make)
    # the list's plan.
    def get_real(self, vrs):
        last = self._real_read
        return last.plan() if vrs == last.refs else self._read("Real", vrs, last)

    def get_integer(self, vrs):
        return self._read("Integer", vrs)

    def get_boolean(self, vrs):
        return self._read("Boolean", vrs)

    def set_real(self, vrs, values):
        last = self._real_write
        if vrs == last.refs:   # pythonfmu's values are floats (module docstring)
            self._inputs.update(zip(last.plan, values))
            self._preview = None
        else:
            self._write("Real", vrs, values, last)

    def set_integer(self, vrs, values):
        self._write("Integer", vrs, values)

    def set_boolean(self, vrs, values):
        self._write("Boolean", vrs, values)

    def _read(self, vtype, vrs, last=None):
        """Values of `vrs` through their plan (kept in `last`), or pythonfmu's path when there
        is none (before initialization ends, a reference of another type or unknown)."""
        read = None
        if self._model is not None:
            key = (vtype, tuple(vrs))
            if key not in self._read_plans:
                self._read_plans[key] = self._read_plan(vtype, vrs)
            read = self._read_plans[key]
        if read is None:
            return _GENERIC_GET[vtype](self, vrs)
        if last is not None:
            last.refs, last.plan = list(vrs), read
        return read()

    def _write(self, vtype, vrs, values, last=None):
        """Set `vrs` when all are inputs of type `vtype` (their names kept in `last`), else
        through pythonfmu's path (a parameter or a local among them, another type, unknown)."""
        key = (vtype, tuple(vrs))
        if key not in self._write_plans:
            self._write_plans[key] = self._input_names(vtype, vrs)
        names = self._write_plans[key]
        if names is None:
            _GENERIC_SET[vtype](self, vrs, values)
            return
        if vtype != "Real":
            values = map(_CONVERT[vtype], values)
        self._inputs.update(zip(names, values))
        self._preview = None
        if last is not None:
            last.refs, last.plan = list(vrs), names

    def _read_plan(self, vtype, vrs):
        """read() answering `vrs` once the model exists, or None (pythonfmu's path)."""
        rows = [self._rows.get(vr) for vr in vrs]
        if not rows or not all(row is not None and row.type == vtype for row in rows):
            return None
        causalities = {row.causality for row in rows}
        if len(causalities) > 1:
            return self._mixed_read_plan(vtype, rows)
        causality, = causalities
        get, model = _tuple_getter([row.name for row in rows]), self._model
        # Real outputs are checked every step, Real parameters converted when set and Real
        # inputs floats from pythonfmu; locals and other types are converted (module docstring).
        convert = None if vtype == "Real" and causality != "local" else _CONVERT[vtype]
        if causality in ("parameter", "input"):
            values = self._params if causality == "parameter" else self._inputs
            if convert is None:
                return lambda: [*get(values)]
            return lambda: [*map(convert, get(values))]
        if causality == "local":
            return lambda: [*map(convert, get(model.states))]
        if convert is None:
            return lambda: [*get(model.outputs)]
        return lambda: [*map(convert, get(model.outputs))]

    def _mixed_read_plan(self, vtype, rows):
        """read() of references held in several places, each value converted."""
        model, convert = self._model, _CONVERT[vtype]
        holders = {"output": lambda: model.outputs, "local": lambda: model.states,
                   "parameter": lambda: self._params, "input": lambda: self._inputs}
        places = [(holders[row.causality], row.name) for row in rows]
        return lambda: [convert(holder()[name]) for holder, name in places]

    def _input_names(self, vtype, vrs):
        """The names of `vrs` when every one is an input of type `vtype`, else None."""
        rows = [self._rows.get(vr) for vr in vrs]
        if not rows or not all(row is not None and row.type == vtype and
                               row.causality == "input" for row in rows):
            return None
        return tuple(row.name for row in rows)

    def _parameter_setter(self, name, convert):
        def set_parameter(value):
            value = convert(value)
            if self._model is None or self._restoring:
                self._params[name] = value
                self._preview = None
            elif name in self._fixed:
                self.log(f"parameter {name} is fixed: it cannot be set to {value!r} after "
                         "initialization; the value is ignored", Fmi2Status.error)
            else:
                try:
                    self._model.set_parameter(name, value)
                except ValueError as error:
                    self.log(f"{error}; the value is ignored", Fmi2Status.error)
        return set_parameter

    def _input_setter(self, name, convert):
        def set_input(value):
            self._inputs[name] = convert(value)
            self._preview = None
        return set_input

    def _output_getter(self, name):
        def get_output(_key):
            if self._model is not None:
                return self._model.outputs[name]
            if self._preview is None:
                try:
                    preview = self.model_class(dict(self._params))
                    preview.start(dict(self._inputs))
                    self._preview = preview.outputs
                except (ValueError, ArithmeticError):
                    return self._start[name]  # reported when initialization ends
            return self._preview[name]
        return get_output

    def _state_getter(self, name):
        def get_state(_key):
            if self._model is None:
                return self._start[name]
            return self._model.states[name]
        return get_state

    def _model_setter(self, part, name, convert):
        # Used when a state is restored (and by pythonfmu's set_real of an output or local):
        # converted, so that a restored output is a number as a step leaves it (get_real).
        def set_value(value):
            if self._model is not None:
                getattr(self._model, part)[name] = convert(value)
        return set_value

    def _set_fmu_state(self, state):
        # Restoring a state sets fixed parameters too; that is allowed here.
        self._restoring = True
        try:
            super()._set_fmu_state(state)
        finally:
            self._restoring = False

    # -- FMI calls -------------------------------------------------------------------------
    def _fail(self, message):
        self.log(message, Fmi2Status.error)
        raise ValueError(message)

    def exit_initialization_mode(self):
        try:
            model = self.model_class(self._params)
            model.start(self._inputs)
        except (ValueError, ArithmeticError) as error:
            self._fail(f"{self.instance_name}: cannot initialise: {error}")
        self._model = model
        self._preview = None
        self._read_plans.clear()   # read plans hold the model they read
        self._real_read.refs = self._real_read.plan = None
        problem = self._first_bad_value()
        if problem:
            self._fail(f"{self.instance_name}: at initialization: {problem}")

    def do_step(self, current_time, step_size):
        model = self._model
        if model is None:
            self.log(f"{self.instance_name}: fmi2DoStep called before initialization",
                     Fmi2Status.error)
            return False
        try:
            model.step(self._inputs, step_size)
        except (ValueError, ArithmeticError) as error:
            self.log(f"{self.instance_name}: t = {current_time + step_size:.9g} s: step "
                     f"failed: {error}", Fmi2Status.error)
            return False
        try:   # the common case: every input and output finite (module docstring)
            if isfinite(sum(model.outputs.values(), sum(self._input_values))):
                return True
        except (TypeError, OverflowError):   # no number, or an int too large for a float
            pass
        problem = self._first_bad_value()
        if problem:
            self.log(f"{self.instance_name}: t = {current_time + step_size:.9g} s: {problem}",
                     Fmi2Status.error)
            return False
        return True   # finite values whose sum overflowed

    def _first_bad_value(self):
        """The first input or output (in that order) that is not a finite number, described,
        or None."""
        for kind, values in (("input", self._inputs), ("output", self._model.outputs)):
            for name, value in values.items():
                if name in self._strings:
                    continue
                try:
                    finite = isfinite(value)
                except (TypeError, OverflowError):
                    return f"{kind} {name} = {value!r} is not a number a float can hold"
                if not finite:
                    return f"{kind} {name} = {value} is not finite"
        return None
