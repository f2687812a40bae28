"""Check a loaded System against its FMUs' modelDescription.xml.

`check_system(system, values) -> Findings` raises SspError (interface) or ParameterError
(values) on the first error and returns the warnings (unconnected inputs, units the FMU does
not confirm) and notes.

Connectors: every SSD connector names a variable of the FMU; SSD kind input/output/parameter/
calculatedParameter must equal the FMI causality (`inout` does not exist in FMI 2.0); the SSD type
(Real, Integer, Boolean, String) must equal the FMI type. A connector unit (`ssc:Real unit=`) that
the FMU's variable (`Real unit=`, else its declaredType's unit) does not give, another or none,
is a warning naming both (`unit_warning`).
Connections: output -> input, the same type at both ends, the same unit where both ends give
one (the FMU's, else the SSD connector's), and each input fed by one connection at most.
Values: the variable exists with causality parameter or input (and is not constant), and its
value coerces (`parameters.coerce_value`). Inputs no connection feeds are warnings, not errors.
"""
from .errors import OrchestratorError, ParameterError, SspError
from .fmu import array_shape, element_names
from .fmi_versions import SUPPORTED_VERSIONS
from .model_exchange import runs_as_model_exchange
from .process.isolation import pythonfmu_conflicts
from .modeldescription import model_description, variable_unit
from .parameters import coerce_value, did_you_mean
from .system import ParameterValue, Solver, System

# SSD connector kind -> FMI 2.0 causality ('inout' has none).
KIND_TO_CAUSALITY = {"input": "input", "output": "output", "parameter": "parameter",
                     "calculatedParameter": "calculatedParameter"}
SETTABLE_CAUSALITIES = ("parameter", "input", "structuralParameter")


class Findings:
    """What the checks found: errors (raised at once, or collected for `validate`) and
    warnings."""

    def __init__(self, collect: bool):
        self.collect = collect
        self.errors: list[OrchestratorError] = []
        self.warnings: list[str] = []
        self.notes: list[str] = []   # what the run will do differently, not a problem

    def error(self, error: OrchestratorError) -> None:
        if not self.collect:
            raise error
        self.errors.append(error)


def check_system(system: System, values: list[ParameterValue], isolate="auto") -> Findings:
    """Check connectors, connections and parameter values against the FMUs; raise the first
    error found; return the warnings and notes. `isolate` as
    core.process.isolation.isolation_plan."""
    return _check(system, values, Findings(collect=False), isolate)


def find_problems(system: System, values: list[ParameterValue], isolate="auto") -> Findings:
    """Every error and warning the checks can find, none raised (for `validate`). An FMU that
    cannot be read is an error of its own; its connectors are then not checked."""
    return _check(system, values, Findings(collect=True), isolate)


def _check(system: System, values: list[ParameterValue], findings: Findings,
           isolate) -> Findings:
    descriptions = _readable_descriptions(system, findings)
    variables = _fmu_variables(system, descriptions, findings)
    _check_pythonfmu_sharing(system, descriptions, findings, isolate)
    fed_by = _check_connections(system, variables, findings)
    bound = _check_values(values, variables, fed_by, findings)
    for component, by_name in variables.items():
        for variable in by_name.values():
            key = (component, variable.name)
            # An input given a value by a parameter set is held there on purpose: no warning.
            if variable.causality == "input" and key not in fed_by and key not in bound:
                findings.warnings.append(f"input {component}.{variable.name} is not connected: "
                                         f"held at its start value {variable.start}")
    return findings


def ambiguous_bindings(system: System) -> list[str]:
    """Warnings for the components bound to more than one parameter set in one SSD: hosts
    disagree on which they apply (docs/ssp-reading.md, "Cases")."""
    counts: dict[str, int] = {}
    for parameter_set in system.parameter_sets:
        if parameter_set.component is not None:
            counts[parameter_set.component] = counts.get(parameter_set.component, 0) + 1
    return [f"component {name} has {count} parameter bindings in {system.ssd_name}: hosts "
            f"differ on which apply (libcosim the first, OMSimulator each in turn, Ecos the one "
            f"named); one binding per component and one SSD per case read the same everywhere"
            for name, count in counts.items() if count > 1]


def _readable_descriptions(system: System, findings: Findings) -> dict:
    """component -> the modelDescription of its FMU, for the FMUs this master can run (FMI 2.0
    and FMI 3.0 co-simulation); an FMU that is not is an error of its own."""
    descriptions = {}
    for component in system.components.values():
        label = system.label_of(component)
        try:
            md = model_description(component.fmu_path, label)
        except OrchestratorError as error:
            findings.error(error)
            continue
        if md.fmiVersion not in SUPPORTED_VERSIONS:
            findings.error(SspError("only FMI 2.0 and FMI 3.0 FMUs are supported", file=label,
                                    element=f"component {component.name}",
                                    value=md.fmiVersion))
            continue
        problem = unrunnable_because(component, md)
        if problem is not None:
            findings.error(SspError(problem, file=label, element=f"component {component.name}",
                                    value=md.modelName))
            continue
        descriptions[component.name] = md
        if runs_as_model_exchange(component, md):
            solver = component.solver or Solver()
            findings.notes.append(
                f"component {component.name!r} runs its FMU's Model Exchange interface, "
                f"integrated by {solver.method}" + (f" at {solver.step_s:g} s"
                                                    if solver.step_s else ""))
    return descriptions


def unrunnable_because(component, md) -> str | None:
    """Why this master cannot run the component's FMU, or None: it runs co-simulation and
    Model Exchange interfaces (core/model_exchange.py), not ScheduledExecution, and no
    clocks (a clocked FMU needs a master that schedules its partitions)."""
    wanted = component.interface
    if wanted == "ModelExchange" and md.modelExchange is None:
        return "the component asks for Model Exchange, and the FMU has no ModelExchange " \
               "interface"
    if wanted == "CoSimulation" and md.coSimulation is None:
        return "the component asks for co-simulation, and the FMU has no CoSimulation " \
               "interface"
    if md.coSimulation is None and md.modelExchange is None:
        if md.scheduledExecution:
            return "the FMU has only a ScheduledExecution interface, which this master " \
                   "cannot run (it runs CoSimulation and ModelExchange)"
        return "the FMU has neither a CoSimulation nor a ModelExchange interface"
    clocks = [v.name for v in md.modelVariables if v.type == "Clock"]
    if clocks:
        return f"the FMU has clocks ({', '.join(clocks[:3])}), which this master cannot " \
               f"schedule"
    return None


def _fmu_variables(system: System, descriptions: dict, findings: Findings) -> dict[str, dict]:
    """component -> {variable name: modeldescription.ModelVariable}, its connectors checked
    against them."""
    variables: dict[str, dict] = {}
    for name, md in descriptions.items():
        component = system.components[name]
        label = system.label_of(component)
        variables[component.name] = {v.name: v for v in md.modelVariables}
        for connector in component.connectors.values():
            problem = _connector_problem(connector, variables[component.name].get(
                connector.name), label)
            if problem is not None:
                message, value = problem
                findings.error(SspError(message, file=f"{system.archive}/{system.ssd_name}",
                                        element=f'ssd:Connector name="{connector.name}" in '
                                                f'ssd:Component name="{component.name}"',
                                        value=value))
            elif (warning := unit_warning(name, connector,
                                          variables[name][connector.name])) is not None:
                findings.warnings.append(warning)
    return variables


def _check_pythonfmu_sharing(system: System, descriptions: dict, findings: Findings,
                             isolate) -> None:
    """pythonfmu FMUs that cannot share pythonfmu's one interpreter (core/process/isolation.py):
    each runs in a process of its own (a note), unless isolation is off (an error naming both)."""
    for conflict in pythonfmu_conflicts(system, descriptions):
        if isolate == "none":
            findings.error(SspError(f"{conflict.reason}; run without --isolate none so that "
                                    f"{conflict.component!r} runs in a process of its own",
                                    file=str(system.archive),
                                    element=f"component {conflict.component}"))
        else:
            findings.notes.append(f"component {conflict.component!r} runs in a process of its "
                                  f"own: {conflict.reason}")


def _connector_problem(connector, variable, label: str) -> tuple[str, object] | None:
    """(message, value) of what is wrong with one SSD connector, or None."""
    if variable is None:
        return f"connector not found among the variables of {label}", connector.name
    causality = KIND_TO_CAUSALITY.get(connector.kind)
    if causality is None:
        return "connector kind not supported with FMI 2.0", connector.kind
    if variable.causality != causality:
        return (f"connector kind does not match the FMU's causality {variable.causality!r}",
                connector.kind)
    if variable.type != connector.type:
        return f"connector type does not match the FMU's type {variable.type!r}", connector.type
    return None


def unit_warning(component: str, connector, variable) -> str | None:
    """The warning for an SSD connector whose unit the FMU's variable does not confirm: a
    different unit, or none where the SSD gives one (no unit conversion is ever done)."""
    fmu_unit = variable_unit(variable)
    if not connector.unit or fmu_unit == connector.unit:
        return None
    where = f"unit of connector {component}.{connector.name}: SSD {connector.unit!r}"
    if not fmu_unit:
        return f"{where}, FMU none: the FMU's unit cannot be checked"
    return f"{where}, FMU {fmu_unit!r}: values pass unconverted"


def _check_connections(system: System, variables: dict, findings: Findings) -> dict:
    """Check every connection; return {(component, input): the connection feeding it}."""
    ssd = f"{system.archive}/{system.ssd_name}"
    fed_by: dict[tuple[str, str], str] = {}
    for connection in system.connections:
        def error(message, value):
            findings.error(SspError(message, file=ssd, element=str(connection), value=value))
        if connection.start_component == connection.end_component:
            findings.warnings.append(f"{connection} connects {connection.start_component} to "
                                     f"itself: a loop inside one FMU, delayed by a step")
        ends = []
        for component, connector, expected in (
                (connection.start_component, connection.start_connector, "output"),
                (connection.end_component, connection.end_connector, "input")):
            variable = variables.get(component, {}).get(connector)
            if variable is None:
                break   # its FMU or connector is already reported
            if variable.causality != expected:
                error(f"connections go output -> input; {component}.{connector} is "
                      f"{variable.causality!r}", f"{component}.{connector}")
            if variable.is_array:
                error("connections of array variables are not supported (only their "
                      "elements are recorded)", f"{component}.{connector}")
                break
            unit = variable_unit(variable) or \
                system.components[component].connectors[connector].unit
            ends.append((variable.type, unit))
        if len(ends) == 2:
            (start_type, start_unit), (end_type, end_unit) = ends
            if start_type != end_type:
                error("connection joins different types", f"{start_type} -> {end_type}")
            if start_unit and end_unit and start_unit != end_unit:
                error("connection joins different units", f"{start_unit} -> {end_unit}")
        key = (connection.end_component, connection.end_connector)
        if key in fed_by:
            error(f"input connected more than once (also by {fed_by[key]})",
                  f"{key[0]}.{key[1]}")
        fed_by.setdefault(key, str(connection))
    return fed_by


def _check_values(values: list[ParameterValue], variables: dict, fed_by: dict,
                  findings: Findings) -> set:
    """Check every parameter value; return the (component, variable) pairs given one. A value
    for an input that a connection feeds would change nothing: an override of one is refused,
    a parameter file's is warned."""
    bound: set[tuple[str, str]] = set()
    for value in values:
        by_name = variables.get(value.component)
        element = f"{value.component}.{value.variable}"
        try:
            if by_name is None:
                raise ParameterError("no such component in the system", file=value.origin,
                                     element=element, value=value.value)
            variable = by_name.get(value.variable)
            if variable is None:
                raise ParameterError(f"no such variable in the FMU of component "
                                     f"{value.component!r}{did_you_mean(value.variable, by_name)}",
                                     file=value.origin, element=element, value=value.value)
            if variable.causality not in SETTABLE_CAUSALITIES or \
                    variable.variability == "constant":
                raise ParameterError(f"not settable before initialization (causality "
                                     f"{variable.causality!r}, variability "
                                     f"{variable.variability!r})", file=value.origin,
                                     element=element, value=value.value)
            typed = coerce_value(value, variable)
            if variable.is_array:
                _check_array_length(value, variable, by_name, typed, _sizes(values, by_name,
                                                                            value.component))
            feeder = fed_by.get((value.component, value.variable))
            if feeder is not None:
                message = f"this input is set by its connection {feeder}: a value changes nothing"
                if value.origin == "--set":
                    raise ParameterError(message, file=value.origin, element=element,
                                         value=value.value)
                findings.warnings.append(f"{value.origin}: {element}: {message}")
        except OrchestratorError as error:
            findings.error(error)
            continue
        bound.add((value.component, value.variable))
    return bound


def _sizes(values: list[ParameterValue], by_name: dict, component: str) -> dict[int, int]:
    """{valueReference: value} of the structural parameters the values set on a component."""
    sizes = {}
    for value in values:
        variable = by_name.get(value.variable)
        if value.component == component and variable is not None and \
                variable.causality == "structuralParameter":
            try:
                sizes[variable.valueReference] = int(coerce_value(value, variable))
            except (OrchestratorError, TypeError):
                continue   # its own error is reported where it is checked
    return sizes


def _check_array_length(value: ParameterValue, variable, by_name: dict, typed: list,
                        sizes: dict) -> None:
    """An array's values are as many as its shape holds (its dimensions' sizes: fixed, or
    its structural parameters' values)."""
    by_reference = {v.valueReference: v for v in by_name.values()}
    count = len(element_names(variable, by_reference, sizes))
    if len(typed) != count:
        shape = list(array_shape(variable, by_reference, sizes))
        raise ParameterError(f"{len(typed)} values for an array of {count} "
                             f"({variable.fmi_type}{shape})", file=value.origin,
                             element=f"{value.component}.{value.variable}", value=value.value)
