"""Check a loaded System against its FMUs' modelDescription.xml, and validate FMUs.

- `check_system(system, values) -> list[str]`: raises SspError (interface) or ParameterError
  (values) on the first error; returns warnings (unconnected inputs).
- `coerce_value(value, variable)`: the Python value to hand to fmi2Set<Type> for one
  ParameterValue and the FMU's variable (fmpy ModelVariable); the one place where a value is
  typed, used by `check_system` and by the master alike.
- `model_description(fmu_path, label)`: fmpy's ModelDescription, cached per FMU file.
- `validate_fmu(path) -> list[str]`: fmpy's compliance checks (what `fmpy validate` runs).

Rules
-----
Connectors: every SSD connector names a variable of the FMU; SSD kind input/output/parameter/
calculatedParameter must equal the FMI causality (`inout` does not exist in FMI 2.0); the SSD type
(Real, Integer, Boolean, String) must equal the FMI type; the units must be equal where the SSD
(`ssc:Real unit=`) and the FMU (`Real unit=`, else its declaredType's unit) both give one.
Connections: output -> input, the same type at both ends, the same unit where both ends give
one, and each input fed by one connection at most.
Values: the variable exists with causality parameter or input (and is not constant). Type
compatibility: a Real variable takes Real or Integer values, Integer (and Enumeration) takes
Integer only (1.5 is refused), Boolean takes Boolean, String takes String; an override (type
None) is converted from its text to the variable's type. Reals must be finite; numbers must lie
inside the FMU's min/max (the variable's, else its declaredType's) when given.
Inputs no connection feeds are reported as warnings, not errors.

The modelDescription is read with fmpy without schema validation (compliance is `validate_fmu`'s
job, so that a third-party FMU with a cosmetic defect still runs), after the same DOCTYPE/ENTITY
refusal as the SSP files.

FMU archives: every member of an FMU file must pass its CRC check (a corrupt FMU is refused
here, naming the member, rather than failing while the master unpacks it), and the FMU must
unpack to no more than the archive limits (`ssp.DEFAULT_LIMITS`: 1 GiB per member, 2 GiB in
all, bytes counted as they are decompressed), so that an FMU that is a zip bomb is refused
before the master unpacks it. An FMU made by
pythonfmu (generationTool "PythonFMU ...") must carry resources/slavemodule.txt and the script
it names: without them pythonfmu's binary crashes the whole host process (segmentation fault)
in fmi2Instantiate.
"""
from __future__ import annotations

import lzma
import math
import os
import zipfile
import zlib
from functools import lru_cache
from pathlib import Path

from .errors import ParameterError, SspError
from .ssp import DEFAULT_LIMITS, SSD_NAME, convert_text, parse_xml_bytes
from .system import ParameterValue, System

MODEL_DESCRIPTION = "modelDescription.xml"
# SSD connector kind -> FMI 2.0 causality ('inout' has none).
KIND_TO_CAUSALITY = {"input": "input", "output": "output", "parameter": "parameter",
                     "calculatedParameter": "calculatedParameter"}
# FMI variable type -> the ParameterValue types it accepts.
ACCEPTED_VALUE_TYPES = {"Real": ("Real", "Integer"), "Integer": ("Integer",),
                        "Enumeration": ("Integer",), "Boolean": ("Boolean",),
                        "String": ("String",)}
SETTABLE_CAUSALITIES = ("parameter", "input")


def _model_description_bytes(fmu_path: Path) -> bytes:
    """modelDescription.xml of an FMU file or extracted FMU folder, bounded in size."""
    limit = DEFAULT_LIMITS.max_xml_bytes
    if fmu_path.is_dir():
        with open(fmu_path / MODEL_DESCRIPTION, "rb") as stream:
            data = stream.read(limit + 1)
    else:
        with zipfile.ZipFile(fmu_path) as fmu, fmu.open(MODEL_DESCRIPTION) as stream:
            data = stream.read(limit + 1)
    if len(data) > limit:
        raise ValueError(f"{MODEL_DESCRIPTION} larger than {limit} bytes")
    return data


# What reading a corrupt FMU member raises (bad CRC, truncated or invalid compressed data).
_MEMBER_READ_ERRORS = (zipfile.BadZipFile, EOFError, OSError, NotImplementedError, ValueError,
                       zlib.error, lzma.LZMAError, RuntimeError)
PYTHONFMU_SCRIPT_INDEX = "resources/slavemodule.txt"


def _check_fmu_archive(fmu_path: Path, label: str, limits=DEFAULT_LIMITS) -> None:
    """Refuse an FMU file with a member that fails its CRC check or that unpacks to more than
    `limits` allow (see the module docstring)."""
    if fmu_path.is_dir():
        return
    where = "FMU archive"
    total = 0
    try:
        with zipfile.ZipFile(fmu_path) as fmu:
            for info in fmu.infolist():
                where = f"member {info.filename!r}"
                size = 0
                with fmu.open(info) as member:
                    while chunk := member.read(1 << 20):
                        size += len(chunk)
                        total += len(chunk)
                        if size > limits.max_entry_bytes or total > limits.max_total_bytes:
                            raise SspError(
                                f"FMU unpacks to more than the limits of "
                                f"{limits.max_entry_bytes} bytes per member and "
                                f"{limits.max_total_bytes} in all", file=label, element=where,
                                value=total)
    except _MEMBER_READ_ERRORS as error:
        raise SspError(f"corrupt FMU archive: {error}", file=label, element=where) from None


def _member_names(fmu_path: Path) -> set[str]:
    if fmu_path.is_dir():
        return {p.relative_to(fmu_path).as_posix() for p in fmu_path.rglob("*") if p.is_file()}
    with zipfile.ZipFile(fmu_path) as fmu:
        return set(fmu.namelist())


def _check_pythonfmu_resources(fmu_path: Path, md, label: str) -> None:
    """A pythonfmu FMU needs its script index and script (see the module docstring)."""
    if not (md.generationTool or "").lower().startswith("pythonfmu"):
        return
    names = _member_names(fmu_path)
    problem = None
    if PYTHONFMU_SCRIPT_INDEX not in names:
        problem = PYTHONFMU_SCRIPT_INDEX
    else:
        if fmu_path.is_dir():
            index = (fmu_path / PYTHONFMU_SCRIPT_INDEX).read_bytes()
        else:
            with zipfile.ZipFile(fmu_path) as fmu:
                index = fmu.read(PYTHONFMU_SCRIPT_INDEX)
        module = index.decode("utf-8", "replace").strip()
        if f"resources/{module}.py" not in names:
            problem = f"resources/{module}.py"
    if problem is not None:
        raise SspError(f"this pythonfmu FMU lacks {problem}: its binary would crash the host "
                       f"process in fmi2Instantiate", file=label, element=MODEL_DESCRIPTION,
                       value=md.generationTool)


@lru_cache(maxsize=64)
def _cached_model_description(path: str, mtime_ns: int, size: int, label: str):
    from fmpy import read_model_description
    fmu_path = Path(path)
    try:
        data = _model_description_bytes(fmu_path)
    except (OSError, KeyError, ValueError, zipfile.BadZipFile) as error:
        raise SspError(f"cannot read {MODEL_DESCRIPTION}: {error}", file=label,
                       element=MODEL_DESCRIPTION) from None
    _check_fmu_archive(fmu_path, label)
    parse_xml_bytes(data, f"{label}/{MODEL_DESCRIPTION}")  # refuses DTDs before fmpy sees it
    try:
        md = read_model_description(path, validate=False)
    except Exception as error:  # fmpy raises bare Exception for inconsistent XML
        raise SspError(f"unreadable {MODEL_DESCRIPTION}: {error}", file=label,
                       element=MODEL_DESCRIPTION) from None
    _check_pythonfmu_resources(fmu_path, md, label)
    return md


def model_description(fmu_path: Path, label: str | None = None):
    """fmpy's ModelDescription of an FMU, cached per file (path, modification time and size)."""
    fmu_path = Path(fmu_path).resolve()
    label = str(fmu_path) if label is None else label
    try:
        status = os.stat(fmu_path)
    except OSError:
        raise SspError("FMU not found", file=label) from None
    return _cached_model_description(str(fmu_path), status.st_mtime_ns, status.st_size, label)


def variable_unit(variable) -> str | None:
    """The unit of an FMI Real: its own unit attribute, else its declaredType's."""
    if variable.unit:
        return variable.unit
    declared = variable.declaredType
    return declared.unit if declared is not None and declared.unit else None


def _bound(variable, attribute: str):
    own = getattr(variable, attribute, None)
    if own is None and variable.declaredType is not None:
        own = getattr(variable.declaredType, attribute, None)
    return None if own is None else float(own)


def coerce_value(value: ParameterValue, variable):
    """The value to set on `variable` (fmpy ModelVariable): float, int, bool or str.

    Raises ParameterError naming the origin (.ssv file or --set), component.variable and value.
    """
    fmi_type = variable.type
    element = f"{value.component}.{value.variable}"
    if fmi_type not in ACCEPTED_VALUE_TYPES:
        raise ParameterError(f"variable of unsupported type {fmi_type}", file=value.origin,
                             element=element, value=value.value)
    if value.type is None:  # an override: text typed by the variable
        text_type = "Integer" if fmi_type == "Enumeration" else fmi_type
        try:
            typed = convert_text(text_type, str(value.value))
        except ValueError:
            raise ParameterError(f"value does not convert to {fmi_type}", file=value.origin,
                                 element=element, value=value.value) from None
    elif value.type in ACCEPTED_VALUE_TYPES[fmi_type]:
        typed = value.value
    else:
        raise ParameterError(f"{value.type} value cannot set the {fmi_type} variable",
                             file=value.origin, element=element, value=value.value)
    if fmi_type == "Real":
        typed = float(typed)
        if not math.isfinite(typed):
            raise ParameterError("Real value must be finite", file=value.origin,
                                 element=element, value=value.value)
    if fmi_type in ("Real", "Integer", "Enumeration"):
        low, high = _bound(variable, "min"), _bound(variable, "max")
        if low is not None and typed < low:
            raise ParameterError(f"below the FMU's min = {low:g}", file=value.origin,
                                 element=element, value=value.value)
        if high is not None and typed > high:
            raise ParameterError(f"above the FMU's max = {high:g}", file=value.origin,
                                 element=element, value=value.value)
    return typed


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


def validate_fmu(path) -> list[str]:
    """The problems fmpy's validation (as run by `fmpy validate`) finds in an FMU; [] when clean."""
    path = Path(path)
    if not path.exists():
        return [f"{path}: file not found"]
    try:
        parse_xml_bytes(_model_description_bytes(path), f"{path}/{MODEL_DESCRIPTION}")
    except SspError as error:
        return [str(error)]
    except (OSError, KeyError, ValueError, zipfile.BadZipFile) as error:
        return [f"{path}: cannot read {MODEL_DESCRIPTION}: {error}"]
    from fmpy.validation import validate_fmu as fmpy_validate_fmu
    return list(fmpy_validate_fmu(str(path)))
