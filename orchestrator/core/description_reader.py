"""modelDescription.xml's content as records (ModelDescription, ModelVariable, DeclaredType,
CoSimulation, DefaultExperiment, Dimension: the attribute names of fmpy's reader) and the
reader that builds them from the parsed XML (`read_description`), refusing what leaves a
variable undefined. core/modeldescription.py reads the file from the FMU and caches it."""
from copy import copy

from .errors import SspError

# --------------------------------------------------------------------------------------------
# The records: what the master, the checks and the studies read of a description, with the
# attribute names fmpy's ModelDescription and ModelVariable use, so that either reads the same.
# Plain classes with __slots__, not dataclasses: building a dataclass costs about 1 ms of
# import time each; pickle and copy handle slots (a supervised run pickles them to its child).
# --------------------------------------------------------------------------------------------

class _Record:
    """A record built from keyword arguments; an attribute not given takes its `_defaults`
    entry, else None."""

    __slots__ = ()
    _defaults: dict = {}

    def __init__(self, **values):
        for name in self.__slots__:
            setattr(self, name, values.pop(name, self._defaults.get(name)))
        if values:
            raise TypeError(f"{type(self).__name__} has no attribute {', '.join(values)}")

    def __repr__(self) -> str:
        shown = ", ".join(f"{name}={getattr(self, name)!r}" for name in self.__slots__[:3])
        return f"{type(self).__name__}({shown}, ...)"


class DefaultExperiment(_Record):
    """The FMU's DefaultExperiment: startTime, stopTime, stepSize [s] and tolerance (floats,
    None when not given)."""

    __slots__ = ("startTime", "stopTime", "stepSize", "tolerance")


class DeclaredType(_Record):
    """A type of TypeDefinitions (FMI 2.0 SimpleType, FMI 3.0 Float64Type ...) that a variable
    names as its declaredType: name; type (FMI 2.0: Real, Integer ...; FMI 3.0: Float64,
    Int32 ...); quantity, unit, displayUnit; min, max, nominal as the XML's text, in `unit`;
    items, an Enumeration's {item name: value} ({} for the other types)."""

    __slots__ = ("name", "type", "quantity", "unit", "displayUnit", "min", "max", "nominal",
                 "items")


class CoSimulation(_Record):
    """The FMU's CoSimulation element: modelIdentifier and the capability flags (bool)."""

    __slots__ = ("modelIdentifier", "needsExecutionTool",
                 "canHandleVariableCommunicationStepSize",
                 "canBeInstantiatedOnlyOncePerProcess", "canGetAndSetFMUstate",
                 "canSerializeFMUstate")
    _defaults = dict.fromkeys(__slots__[1:], False)


class Dimension(_Record):
    """One Dimension of an FMI 3.0 array variable: its fixed size `start` (int), or the
    valueReference of the structural parameter that holds it (int); the other is None."""

    __slots__ = ("start", "valueReference")


class ModelVariable(_Record):
    """One variable of ModelVariables: name; valueReference (int); type, its SSP 1.0 type
    (Real, Integer, Boolean, String, Enumeration, Binary, Clock: FMI 3.0's Float32 and
    Float64 are Real, its eight integer types Integer, see `_name_types_as_fmi2`); fmi_type,
    its type element's name (FMI 2.0: Real ... Enumeration; FMI 3.0: Float32, Float64, Int8
    ... UInt64, Boolean, String, Binary, Clock, Enumeration); causality, variability,
    initial (FMI's defaults when absent); description; start, min, max, nominal as the XML's
    text, in `unit`; quantity, displayUnit; declaredType (a DeclaredType or None);
    dimensions (FMI 3.0 arrays: a tuple of Dimension; () for a scalar)."""

    __slots__ = ("name", "valueReference", "type", "fmi_type", "causality", "variability",
                 "initial", "description", "start", "quantity", "unit", "displayUnit", "min",
                 "max", "nominal", "declaredType", "dimensions")
    _defaults = {"dimensions": ()}

    @property
    def is_array(self) -> bool:
        return bool(self.dimensions)


class ModelDescription(_Record):
    """An FMU's modelDescription.xml as the master reads it: the root's attributes
    (fmiVersion, modelName, instantiationToken, which FMI 2.0 calls guid, description, author,
    version, copyright, license, generationTool, generationDateAndTime,
    variableNamingConvention), coSimulation and modelExchange (None without that element;
    a ModelExchange is a CoSimulation record of its own attributes), scheduledExecution
    (bool: FMI 3.0's ScheduledExecution interface), defaultExperiment (a DefaultExperiment
    or None), numberOfEventIndicators and numberOfContinuousStates (ints, from the
    ModelStructure: an FMI 3.0 array counts once), derivativeReferences and
    eventIndicatorReferences (FMI 3.0: the value references of the ModelStructure's
    ContinuousStateDerivative and EventIndicator elements) and modelVariables (a list of
    ModelVariable, in the file's order)."""

    __slots__ = ("fmiVersion", "modelName", "instantiationToken", "description", "author",
                 "version", "copyright", "license", "generationTool", "generationDateAndTime",
                 "variableNamingConvention", "coSimulation", "modelExchange",
                 "scheduledExecution", "defaultExperiment", "numberOfEventIndicators",
                 "numberOfContinuousStates", "derivativeReferences",
                 "eventIndicatorReferences", "modelVariables")
    _defaults = {"scheduledExecution": False, "numberOfEventIndicators": 0,
                 "numberOfContinuousStates": 0, "derivativeReferences": (),
                 "eventIndicatorReferences": ()}

    @property
    def guid(self) -> str | None:
        """FMI 2.0's name of the instantiation token."""
        return self.instantiationToken


# --------------------------------------------------------------------------------------------
# The reader: from the lxml root `parse_xml_bytes` returns, without schema validation (that is
# `validate_fmu`'s job), refusing what leaves a variable undefined (no name, no value
# reference, no type, an undeclared type, a dangling reference).
# --------------------------------------------------------------------------------------------

FMI2_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration")
FMI3_TYPES = ("Float32", "Float64", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32",
              "Int64", "UInt64", "Boolean", "String", "Binary", "Clock", "Enumeration")
_FLOAT_TYPES = ("Real", "Float32", "Float64")
_NUMBER_TYPES = _FLOAT_TYPES + ("Integer", "Enumeration") + FMI3_TYPES[2:10]
_TYPE_ATTRIBUTES = ("quantity", "unit", "displayUnit", "min", "max", "nominal")
_PARAMETER_CAUSALITIES = ("parameter", "calculatedParameter", "structuralParameter")
_MAX_VALUE_REFERENCE = 2**32 - 1    # fmi2ValueReference and fmi3ValueReference: 32-bit unsigned

# The initial a variable without one has, by (variability, causality) (FMI 2.0 section 2.2.7,
# FMI 3.0 section 2.4.7.5); a pair absent here must state its initial.
_DEFAULT_INITIAL = {
    **{("constant", causality): "exact" for causality in ("output", "local")},
    **{(variability, causality): initial for variability in ("fixed", "tunable")
       for causality, initial in (("structuralParameter", "exact"), ("parameter", "exact"),
                                  ("calculatedParameter", "calculated"),
                                  ("local", "calculated"))},
    **{(variability, causality): initial for variability in ("discrete", "continuous")
       for causality, initial in (("input", "exact"), ("output", "calculated"),
                                  ("local", "calculated"))},
    ("continuous", "independent"): None,
}


def _where(element) -> str:
    """How an error names an element: its tag, its name if it has one, its line."""
    name = element.get("name")
    named = f" name={name!r}" if name is not None else ""
    return f"{element.tag}{named} (line {element.sourceline})"


def read_description(root, file: str) -> ModelDescription:
    """The description held by the parsed modelDescription.xml `root`; SspError naming `file`,
    the element and the value at fault when it leaves the FMU undefined."""
    if root.tag != "fmiModelDescription":
        raise SspError("the root element is not fmiModelDescription", file=file,
                       element=f"line {root.sourceline}", value=root.tag)
    version = root.get("fmiVersion")
    if version != "2.0" and not (version or "").startswith("3."):
        raise SspError("unsupported fmiVersion: only FMI 2.0 and 3.0 descriptions are read",
                       file=file, element="fmiModelDescription fmiVersion", value=version)
    fmi3 = version.startswith("3.")
    variables_element = root.find("ModelVariables")
    if variables_element is None:
        raise SspError("no ModelVariables element", file=file, element="fmiModelDescription")
    types = _declared_types(root, fmi3)
    variables = [_variable(element, fmi3, types, file) for element in variables_element
                 if isinstance(element.tag, str)]  # not comments or processing instructions
    if fmi3:
        variables += _aliases(variables_element, variables)
    _check_references(root, variables_element, fmi3, file)
    return ModelDescription(
        fmiVersion=version, modelName=root.get("modelName"),
        instantiationToken=root.get("instantiationToken" if fmi3 else "guid"),
        description=root.get("description"), author=root.get("author"),
        version=root.get("version"), copyright=root.get("copyright"),
        license=root.get("license"), generationTool=root.get("generationTool"),
        generationDateAndTime=root.get("generationDateAndTime"),
        variableNamingConvention=root.get("variableNamingConvention", "flat"),
        coSimulation=_co_simulation(root.find("CoSimulation"), fmi3),
        modelExchange=_co_simulation(root.find("ModelExchange"), fmi3),
        scheduledExecution=root.find("ScheduledExecution") is not None,
        defaultExperiment=_default_experiment(root.find("DefaultExperiment"), file),
        numberOfEventIndicators=_event_indicator_count(root, fmi3, file),
        numberOfContinuousStates=len(root.findall(
            "ModelStructure/ContinuousStateDerivative" if fmi3 else
            "ModelStructure/Derivatives/Unknown")),
        derivativeReferences=_structure_references(root, "ContinuousStateDerivative", fmi3),
        eventIndicatorReferences=_structure_references(root, "EventIndicator", fmi3),
        modelVariables=variables)


def _structure_references(root, tag: str, fmi3: bool) -> tuple[int, ...]:
    """FMI 3.0: the value references of the ModelStructure's `tag` elements (each may name an
    array: its elements count one by one); FMI 2.0: ()."""
    if not fmi3:
        return ()
    found = []
    for element in root.iterfind(f"ModelStructure/{tag}"):
        number = _reference_number(element.get("valueReference") or "")
        if number is not None:
            found.append(number)
    return tuple(found)


def _default_experiment(element, file: str) -> DefaultExperiment | None:
    """The DefaultExperiment's times, each a float or None; a number that is not one is
    refused, naming it."""
    if element is None:
        return None
    times = {}
    for key in DefaultExperiment.__slots__:
        text = element.get(key)
        try:
            times[key] = None if text is None else float(text)
        except ValueError:
            raise SspError("not a number", file=file, element=f"DefaultExperiment {key}",
                           value=text) from None
    return DefaultExperiment(**times)


def _event_indicator_count(root, fmi3: bool, file: str) -> int:
    """FMI 3.0: the ModelStructure's EventIndicator elements; FMI 2.0: the root's
    numberOfEventIndicators."""
    if fmi3:
        return len(root.findall("ModelStructure/EventIndicator"))
    text = root.get("numberOfEventIndicators", "0")
    if not (text.isascii() and text.strip().isdigit()):
        raise SspError("numberOfEventIndicators is not a whole number", file=file,
                       element="fmiModelDescription numberOfEventIndicators", value=text)
    return int(text)


def _flag(element, attribute: str) -> bool:
    return element.get(attribute) in ("true", "1")   # xs:boolean


def _co_simulation(element, fmi3: bool) -> CoSimulation | None:
    if element is None:
        return None
    state = "FMUState" if fmi3 else "FMUstate"   # FMI 3.0 spells it with a capital S
    return CoSimulation(
        modelIdentifier=element.get("modelIdentifier"),
        needsExecutionTool=_flag(element, "needsExecutionTool"),
        canHandleVariableCommunicationStepSize=_flag(
            element, "canHandleVariableCommunicationStepSize"),
        canBeInstantiatedOnlyOncePerProcess=_flag(element, "canBeInstantiatedOnlyOncePerProcess"),
        canGetAndSetFMUstate=_flag(element, f"canGetAndSet{state}"),
        canSerializeFMUstate=_flag(element, f"canSerialize{state}"))


def _declared_types(root, fmi3: bool) -> dict[str, DeclaredType]:
    """TypeDefinitions by name. FMI 2.0: SimpleType name= holding one Real, Integer ...
    element with the attributes; FMI 3.0: Float64Type name= ... with them itself."""
    types = {}
    for definition in root.iterfind("TypeDefinitions/*"):
        if fmi3:
            tag = definition.tag
            if not isinstance(tag, str) or not tag.endswith("Type") or \
                    tag[:-4] not in FMI3_TYPES:
                continue
            kind, attributes = tag[:-4], definition
        else:
            if definition.tag != "SimpleType":
                continue
            kind_element = next((child for child in definition if child.tag in FMI2_TYPES), None)
            if kind_element is None:
                continue   # a variable naming it is refused as naming an undefined type
            kind, attributes = kind_element.tag, kind_element
        types[definition.get("name")] = DeclaredType(
            name=definition.get("name"), type=kind, items=_items(attributes),
            **{key: attributes.get(key) for key in _TYPE_ATTRIBUTES})
    return types


def _items(element) -> dict[str, int]:
    """An Enumeration type's Item children: {name: value}; items without a whole value are
    left out (a value set by name then names no item)."""
    items = {}
    for item in element.iterfind("Item"):
        text = (item.get("value") or "").strip()
        if item.get("name") is not None and text.lstrip("+-").isdigit():
            items[item.get("name")] = int(text)
    return items


def _value_reference(element, file: str) -> int:
    text = element.get("valueReference")
    digits = (text or "").strip().removeprefix("+")
    if not (digits.isascii() and digits.isdigit()) or int(digits) > _MAX_VALUE_REFERENCE:
        raise SspError("valueReference is not an unsigned 32-bit integer" if text is not None
                       else "variable without a valueReference", file=file,
                       element=_where(element), value=text)
    return int(digits)


def _type_element(element, fmi3: bool, file: str):
    """The element that holds the variable's type, start and unit: FMI 2.0 the Real, Integer
    ... child of a ScalarVariable, FMI 3.0 the variable itself."""
    if fmi3:
        if element.tag not in FMI3_TYPES:
            raise SspError(f"not an FMI 3.0 variable element ({', '.join(FMI3_TYPES)})",
                           file=file, element=_where(element), value=element.tag)
        return element
    for child in element:
        if child.tag in FMI2_TYPES:
            return child
    children = [child.tag for child in element if isinstance(child.tag, str)]
    raise SspError(f"variable without a type element ({', '.join(FMI2_TYPES)})", file=file,
                   element=_where(element), value=children[0] if children else None)


def _default_variability(fmi3: bool, kind: str, causality: str) -> str:
    """FMI 2.0: continuous; FMI 3.0: fixed for parameters, continuous for floats, else
    discrete."""
    if not fmi3:
        return "continuous"
    if causality in _PARAMETER_CAUSALITIES:
        return "fixed"
    return "continuous" if kind in ("Float32", "Float64") else "discrete"


def _variable(element, fmi3: bool, types: dict, file: str) -> ModelVariable:
    name = element.get("name")
    if name is None:
        raise SspError("variable without a name", file=file, element=_where(element),
                       value=element.get("valueReference"))
    reference = _value_reference(element, file)
    typed = _type_element(element, fmi3, file)
    kind = typed.tag
    causality = element.get("causality", "local")
    variability = element.get("variability") or _default_variability(fmi3, kind, causality)
    initial = element.get("initial")
    if initial is None:
        if (variability, causality) not in _DEFAULT_INITIAL:
            raise SspError("this causality and variability must state an initial", file=file,
                           element=_where(element), value=f"{causality} {variability}")
        initial = _DEFAULT_INITIAL[variability, causality]
    declared = typed.get("declaredType")
    if declared is not None and declared not in types:
        raise SspError("declaredType names no type of TypeDefinitions", file=file,
                       element=_where(element), value=declared)
    if fmi3 and kind in ("Binary", "String"):   # their start is a Start child's value
        start_element = element.find("Start")
        start = None if start_element is None else start_element.get("value")
    else:
        start = typed.get("start")
    floating, number = kind in _FLOAT_TYPES, kind in _NUMBER_TYPES
    return ModelVariable(
        name=name, valueReference=reference, type=kind, fmi_type=kind, causality=causality,
        variability=variability, initial=initial, description=element.get("description"),
        start=start, declaredType=types.get(declared),
        dimensions=_dimensions(element, file) if fmi3 else (),
        **{key: typed.get(key) for key in ("unit", "displayUnit", "nominal") if floating},
        **{key: typed.get(key) for key in ("quantity", "min", "max") if number})


def _dimensions(element, file: str) -> tuple[Dimension, ...]:
    """An FMI 3.0 variable's Dimension children: each a fixed start or a structural
    parameter's valueReference."""
    dimensions = []
    for child in element.iterfind("Dimension"):
        start, reference = child.get("start"), child.get("valueReference")
        if (start is None) == (reference is None):
            raise SspError("a Dimension gives exactly one of start and valueReference",
                           file=file, element=_where(element), value=start or reference)
        text = start if start is not None else reference
        if not (text.isascii() and text.strip().isdigit()):
            raise SspError("a Dimension's start or valueReference is not a whole number",
                           file=file, element=_where(element), value=text)
        dimensions.append(Dimension(start=None if start is None else int(start),
                                    valueReference=None if reference is None
                                    else int(reference)))
    return tuple(dimensions)


def _aliases(variables_element, variables: list[ModelVariable]) -> list[ModelVariable]:
    """FMI 3.0 Alias children: each a variable of its own name, the same value reference,
    its own description and displayUnit when it gives them (after all the others, as fmpy
    lists them)."""
    elements = [element for element in variables_element if isinstance(element.tag, str)]
    aliases = []
    for element, variable in zip(elements, variables):
        for alias in element.iterfind("Alias"):
            named = copy(variable)
            named.name = alias.get("name")
            named.description = alias.get("description") or variable.description
            named.displayUnit = alias.get("displayUnit") or variable.displayUnit
            aliases.append(named)
    return aliases


def _reference_number(text: str) -> int | None:
    digits = text.removeprefix("+")
    return int(digits) if digits.isascii() and digits.isdigit() else None


def _check_references(root, variables_element, fmi3: bool, file: str) -> None:
    """Refuse a ModelStructure entry, a derivative or a clock naming no variable (FMI 2.0:
    by 1-based index into ModelVariables; FMI 3.0: by value reference)."""
    elements = [element for element in variables_element if isinstance(element.tag, str)]
    if fmi3:
        known = {_value_reference(element, file) for element in elements}
        structure, key = list(root.iterfind("ModelStructure/*")), "valueReference"
        optional = [(element, "clocks") for element in elements]
        optional += [(element, "derivative") for element in elements
                     if element.tag in ("Float32", "Float64")]
    else:
        known = set(range(1, len(elements) + 1))
        structure, key = list(root.iterfind("ModelStructure/*/Unknown")), "index"
        optional = [(typed, "derivative") for element in elements
                    for typed in element if typed.tag == "Real"]
    structure = [entry for entry in structure if isinstance(entry.tag, str)]
    for entry in structure:
        if entry.get(key) is None:
            raise SspError(f"ModelStructure entry without its {key}", file=file,
                           element=_where(entry))
    optional += [(entry, "dependencies") for entry in structure]
    for entry, attribute in [(entry, key) for entry in structure] + optional:
        text = entry.get(attribute)
        if text is not None and any(_reference_number(reference) not in known
                                    for reference in text.split()):
            raise SspError(f"{attribute} names no variable", file=file, element=_where(entry),
                           value=text)
