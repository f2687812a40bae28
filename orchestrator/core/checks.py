"""Check a loaded System against its FMUs' modelDescription.xml.

`check_system(system, values) -> list[str]` raises SspError (interface) or ParameterError
(values) on the first error and returns warnings (unconnected inputs).

Connectors: every SSD connector names a variable of the FMU; SSD kind input/output/parameter/
calculatedParameter must equal the FMI causality (`inout` does not exist in FMI 2.0); the SSD type
(Real, Integer, Boolean, String) must equal the FMI type; the units must be equal where the SSD
(`ssc:Real unit=`) and the FMU (`Real unit=`, else its declaredType's unit) both give one.
Connections: output -> input, the same type at both ends, the same unit where both ends give
one, and each input fed by one connection at most.
Values: the variable exists with causality parameter or input (and is not constant), and its
value coerces (`parameters.coerce_value`). Inputs no connection feeds are warnings, not errors.
"""
from .errors import ParameterError, SspError
from .modeldescription import model_description, variable_unit
from .parameters import coerce_value
from .system import ParameterValue, System
from .ssp import SSD_NAME

# SSD connector kind -> FMI 2.0 causality ('inout' has none).
KIND_TO_CAUSALITY = {"input": "input", "output": "output", "parameter": "parameter",
                     "calculatedParameter": "calculatedParameter"}
SETTABLE_CAUSALITIES = ("parameter", "input")


def check_system(system: System, values: list[ParameterValue]) -> list[str]:
    """Check connectors, connections and parameter values against the FMUs; return warnings."""
    ssd = f"{system.archive}/{SSD_NAME}"
    variables: dict[str, dict] = {}
    for component in system.components.values():
        label = f"{system.archive}/{component.source}"
        md = model_description(component.fmu_path, label)
        if md.fmiVersion != "2.0":
            raise SspError("only FMI 2.0 FMUs are supported", file=label,
                           element=f"component {component.name}", value=md.fmiVersion)
        if md.coSimulation is None:
            raise SspError("the FMU has no CoSimulation interface", file=label,
                           element=f"component {component.name}", value=md.modelName)
        by_name = {variable.name: variable for variable in md.modelVariables}
        variables[component.name] = by_name
        for connector in component.connectors.values():
            element = f'ssd:Connector name="{connector.name}" in ssd:Component ' \
                      f'name="{component.name}"'
            variable = by_name.get(connector.name)
            if variable is None:
                raise SspError(f"connector not found among the variables of {label}", file=ssd,
                               element=element, value=connector.name)
            causality = KIND_TO_CAUSALITY.get(connector.kind)
            if causality is None:
                raise SspError("connector kind not supported with FMI 2.0", file=ssd,
                               element=element, value=connector.kind)
            if variable.causality != causality:
                raise SspError(f"connector kind does not match the FMU's causality "
                               f"{variable.causality!r}", file=ssd, element=element,
                               value=connector.kind)
            if variable.type != connector.type:
                raise SspError(f"connector type does not match the FMU's type "
                               f"{variable.type!r}", file=ssd, element=element,
                               value=connector.type)
            fmu_unit = variable_unit(variable)
            if connector.unit and fmu_unit and connector.unit != fmu_unit:
                raise SspError(f"connector unit does not match the FMU's unit {fmu_unit!r}",
                               file=ssd, element=element, value=connector.unit)

    fed_by: dict[tuple[str, str], str] = {}
    for connection in system.connections:
        ends = []
        for component, connector, expected in (
                (connection.start_component, connection.start_connector, "output"),
                (connection.end_component, connection.end_connector, "input")):
            variable = variables[component][connector]
            if variable.causality != expected:
                raise SspError(f"connections go output -> input; {component}.{connector} is "
                               f"{variable.causality!r}", file=ssd, element=str(connection),
                               value=f"{component}.{connector}")
            unit = variable_unit(variable) or system.components[component].connectors[
                connector].unit
            ends.append((variable.type, unit))
        (start_type, start_unit), (end_type, end_unit) = ends
        if start_type != end_type:
            raise SspError("connection joins different types", file=ssd,
                           element=str(connection), value=f"{start_type} -> {end_type}")
        if start_unit and end_unit and start_unit != end_unit:
            raise SspError("connection joins different units", file=ssd,
                           element=str(connection), value=f"{start_unit} -> {end_unit}")
        key = (connection.end_component, connection.end_connector)
        if key in fed_by:
            raise SspError(f"input connected more than once (also by {fed_by[key]})", file=ssd,
                           element=str(connection), value=f"{key[0]}.{key[1]}")
        fed_by[key] = str(connection)

    bound: set[tuple[str, str]] = set()
    for value in values:
        by_name = variables.get(value.component)
        element = f"{value.component}.{value.variable}"
        if by_name is None:
            raise ParameterError("no such component in the system", file=value.origin,
                                 element=element, value=value.value)
        variable = by_name.get(value.variable)
        if variable is None:
            raise ParameterError(f"no such variable in the FMU of component "
                                 f"{value.component!r}", file=value.origin, element=element,
                                 value=value.value)
        if variable.causality not in SETTABLE_CAUSALITIES or variable.variability == "constant":
            raise ParameterError(f"not settable before initialization (causality "
                                 f"{variable.causality!r}, variability {variable.variability!r})",
                                 file=value.origin, element=element, value=value.value)
        coerce_value(value, variable)
        bound.add((value.component, value.variable))

    warnings = []
    for component, by_name in variables.items():
        for variable in by_name.values():
            key = (component, variable.name)
            # An input given a value by a parameter set is held there on purpose: no warning.
            if variable.causality == "input" and key not in fed_by and key not in bound:
                warnings.append(f"input {component}.{variable.name} is not connected: held at "
                                f"its start value {variable.start}")
    return warnings
