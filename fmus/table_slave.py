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
- a non-finite output or a model failure in do_step is logged (time, variable, value) and the
  step returns fmi2Discard, so that the master stops cleanly;
- once initialised, get_real/integer/boolean and set_real/... of inputs answer through a plan
  made once per list of value references (where each value lives), not pythonfmu's generic
  loop of a type check and two closures per value: the master asks for the same lists every
  step. Anything else (initialization mode, parameters being set, a wrong type) takes
  pythonfmu's own path, with its checks and errors.
"""
import math

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Status

_VARIABLE_CLASS = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}
_CONVERT = {"Real": float, "Integer": int, "Boolean": bool, "String": str}
# Where a variable's value lives once the model exists, by causality (see _read_plan).
_OUTPUTS, _STATES, _PARAMS, _INPUTS = range(4)
_SOURCE = {"output": _OUTPUTS, "local": _STATES, "parameter": _PARAMS, "input": _INPUTS}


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
        self._model = None
        self._preview = None  # outputs computed during initialization mode
        self._restoring = False
        self._rows = {}         # value reference -> Variable row
        self._read_plans = {}   # (type, value references) -> [(source, name)] or None
        self._write_plans = {}  # (type, value references) -> [input name] or None
        for variable in self.variables:   # each row a block's Variable record
            name, causality = variable.name, variable.causality
            convert = _CONVERT[variable.type]
            start = convert(variable.start)
            self._start[name] = start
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
                setter = self._model_setter("outputs", name)
            else:  # local: an internal state of the model
                getter = self._state_getter(name)
                setter = self._model_setter("states", name)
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
    def _read_plan(self, vtype, vrs):
        """[(source, name)] for a read of `vrs` of type `vtype`, or None (pythonfmu's path)."""
        key = (vtype, tuple(vrs))
        if key not in self._read_plans:
            rows = [self._rows.get(vr) for vr in vrs]
            ok = all(row is not None and row.type == vtype for row in rows)
            self._read_plans[key] = [(_SOURCE[r.causality], r.name) for r in rows] if ok \
                else None
        return self._read_plans[key]

    def _fast_get(self, vtype, vrs):
        """The values, or None when pythonfmu's generic path must answer."""
        model = self._model
        plan = None if model is None else self._read_plan(vtype, vrs)
        if plan is None:
            return None
        sources = (model.outputs, model.states, self._params, self._inputs)
        convert = _CONVERT[vtype]
        return [convert(sources[source][name]) for source, name in plan]

    def _fast_set(self, vtype, vrs, values):
        """Set inputs; False when pythonfmu's generic path must (a parameter, a wrong type)."""
        key = (vtype, tuple(vrs))
        if key not in self._write_plans:
            rows = [self._rows.get(vr) for vr in vrs]
            ok = all(r is not None and r.type == vtype and r.causality == "input" for r in rows)
            self._write_plans[key] = [r.name for r in rows] if ok else None
        names = self._write_plans[key]
        if names is None:
            return False
        convert, inputs = _CONVERT[vtype], self._inputs
        for name, value in zip(names, values):
            inputs[name] = convert(value)
        self._preview = None
        return True

    def get_real(self, vrs):
        values = self._fast_get("Real", vrs)
        return super().get_real(vrs) if values is None else values

    def get_integer(self, vrs):
        values = self._fast_get("Integer", vrs)
        return super().get_integer(vrs) if values is None else values

    def get_boolean(self, vrs):
        values = self._fast_get("Boolean", vrs)
        return super().get_boolean(vrs) if values is None else values

    def set_real(self, vrs, values):
        if not self._fast_set("Real", vrs, values):
            super().set_real(vrs, values)

    def set_integer(self, vrs, values):
        if not self._fast_set("Integer", vrs, values):
            super().set_integer(vrs, values)

    def set_boolean(self, vrs, values):
        if not self._fast_set("Boolean", vrs, values):
            super().set_boolean(vrs, values)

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

    def _model_setter(self, part, name):
        def set_value(value):
            if self._model is not None:
                getattr(self._model, part)[name] = value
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
        problem = self._non_finite()
        if problem:
            self._fail(f"{self.instance_name}: at initialization: {problem}")

    def do_step(self, current_time, step_size):
        if self._model is None:
            self.log(f"{self.instance_name}: fmi2DoStep called before initialization",
                     Fmi2Status.error)
            return False
        try:
            self._model.step(self._inputs, step_size)
        except (ValueError, ArithmeticError) as error:
            self.log(f"{self.instance_name}: t = {current_time + step_size:.9g} s: step "
                     f"failed: {error}", Fmi2Status.error)
            return False
        problem = self._non_finite()
        if problem:
            self.log(f"{self.instance_name}: t = {current_time + step_size:.9g} s: {problem}",
                     Fmi2Status.error)
            return False
        return True

    def _non_finite(self):
        """The first non-finite input or output, described, or None. A sum is NaN or
        infinite if any term is, so one sum per dict clears the common case."""
        inputs, outputs = self._inputs, self._model.outputs
        if math.isfinite(sum(inputs.values())) and math.isfinite(sum(outputs.values())):
            return None
        for kind, values in (("input", inputs), ("output", outputs)):
            for name, value in values.items():
                if not math.isfinite(value):
                    return f"{kind} {name} = {value} is not finite"
        return None
