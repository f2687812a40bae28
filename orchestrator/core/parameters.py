"""Parameter values: their text typed (XML Schema literals), the sets resolved as libcosim does,
overrides parsed, and each value coerced to the FMU variable it sets. The one place where a
value is typed, used by the checks and by the master alike.

Resolution (`resolve_parameters`), as in libcosim:
1. Component level, components in document order. With no set named, a component gets its first
   binding. With a set named, it gets every binding of that name, in document order, or its first
   binding when it has none of that name.
2. System level, after all components (a higher level wins), by the same rule over the system's
   bindings.
3. Overrides `component.variable=value` (from `--set`), in the order given, last of all.
Values are returned in application order; a variable given twice keeps both entries, the later
wins when applied in order. A set name found in no binding is a ParameterError listing the
names available. An override keeps its value as text, with `type=None`: it is typed against the
FMU's modelDescription by `coerce_value`, so that "1" can feed a Real, an Integer or a String.

Typing (`coerce_value`): a Real variable takes Real or Integer values, Integer takes Integer
only (1.5 is refused), Enumeration an Integer or the name of one of its items, Boolean takes
Boolean, String takes String, Binary (FMI 3.0) hexadecimal digits. Reals must be finite and a
Float32 within its range; an integer must lie in its FMI type's range (Int8: -128 .. 127, ...),
and every number inside the FMU's min/max (the variable's, else its declaredType's).
"""
import copy
import difflib
import math
import re

from .errors import ParameterError
from .fmi_versions import INTEGER_RANGES
from .system import ParameterSet, ParameterValue, System

# FMI variable type -> the ParameterValue types it accepts.
ACCEPTED_VALUE_TYPES = {"Real": ("Real", "Integer"), "Integer": ("Integer",),
                        "Enumeration": ("Integer", "Enumeration"), "Boolean": ("Boolean",),
                        "String": ("String",), "Binary": ("Binary",)}

# xs:double, plus "inf", "infinity" and "nan" in any case so that a typed-in override reaches the
# "must be finite" check rather than "does not convert" (the SSV schema admits only INF and NaN).
_XS_DOUBLE = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?|[+-]?(inf|infinity|nan)",
                        re.IGNORECASE)
_XS_INT = re.compile(r"[+-]?\d+")
INT32_MIN, INT32_MAX = -(1 << 31), (1 << 31) - 1  # FMI 2.0 fmi2Integer is a C int


def convert_text(type_name: str, text: str, integer_range=(INT32_MIN, INT32_MAX)):
    """Typed value of an XML Schema lexical form (xs:double, xs:int, xs:boolean, xs:string);
    an Integer must lie in `integer_range` (min, max; xs:int's by default).

    Raises ValueError when `text` is not a valid literal of `type_name`.
    """
    if type_name in ("String", "Enumeration"):   # an Enumeration: an item's name (SSV)
        return text
    if type_name == "Binary":   # xs:hexBinary
        try:
            return bytes.fromhex(text.strip())
        except ValueError:
            raise ValueError(f"not a Binary literal (hexadecimal digits): {text!r}") from None
    stripped = text.strip()
    if type_name == "Real":
        if not _XS_DOUBLE.fullmatch(stripped):
            raise ValueError(f"not a Real literal: {text!r}")
        return float(stripped)
    if type_name == "Integer":
        if not _XS_INT.fullmatch(stripped):
            raise ValueError(f"not an Integer literal: {text!r}")
        value = int(stripped)
        low, high = integer_range
        if not low <= value <= high:
            raise ValueError(f"Integer outside the range {low} .. {high}: {text!r}")
        return value
    if type_name == "Boolean":
        if stripped in ("true", "1"):
            return True
        if stripped in ("false", "0"):
            return False
        raise ValueError(f"not a Boolean literal (true, false, 1, 0): {text!r}")
    raise ValueError(f"unsupported type {type_name!r}")


def component_for(full_name: str, component_names) -> str | None:
    """The longest component name `c` with `full_name` starting `c.`, or None."""
    matches = [name for name in component_names if full_name.startswith(name + ".")
               and len(full_name) > len(name) + 1]
    return max(matches, key=len) if matches else None


def _select(bindings: list[ParameterSet], set_name: str | None) -> list[ParameterSet]:
    """libcosim's rule for one owner: the first binding, or the named ones (first as fallback)."""
    if not bindings:
        return []
    if set_name is None:
        return bindings[:1]
    named = [binding for binding in bindings if binding.name == set_name]
    return named if named else bindings[:1]


def parse_override(text: str, component_names) -> ParameterValue:
    """`component.variable=value` as an untyped ParameterValue (type None, value the text)."""
    if "=" not in text:
        raise ParameterError("override must read component.variable=value (no '=')",
                             file="--set", element=text, value=text)
    name, value = text.split("=", 1)
    name = name.strip()
    if "." not in name:
        raise ParameterError("override must name component.variable (no component prefix)",
                             file="--set", element=name, value=value)
    component = component_for(name, component_names)
    if component is None:
        guess = did_you_mean(name.split(".", 1)[0], component_names)
        raise ParameterError(f"override names an unknown component{guess} (known: "
                             f"{', '.join(sorted(component_names))})", file="--set",
                             element=name, value=value)
    return ParameterValue(component=component, variable=name[len(component) + 1:], type=None,
                          value=value, origin="--set")


def did_you_mean(name: str, known) -> str:
    """' (did you mean 'X'?)' for the known name closest to a misspelled one, else ''."""
    close = difflib.get_close_matches(name, list(known), n=1, cutoff=0.7)
    return f" (did you mean {close[0]!r}?)" if close else ""


def resolve_parameters(system: System, set_name: str | None,
                       overrides: list[str]) -> list[ParameterValue]:
    """The values to apply to the FMUs before initialization, in application order.

    See the module docstring for the rules. Raises ParameterError for an unknown set name (with
    the names available) or a malformed override.
    """
    if set_name is not None and set_name not in system.set_names():
        available = ", ".join(repr(name) for name in system.set_names()) or "none"
        raise ParameterError(f"unknown parameter set{did_you_mean(set_name, system.set_names())}"
                             f" (available: {available})",
                             file=str(system.archive), element="parameter set", value=set_name)
    values: list[ParameterValue] = []
    for parameter_set in applied_sets(system, set_name):
        values += parameter_set.values
    values += [parse_override(text, system.components) for text in overrides]
    return values


def applied_sets(system: System, set_name: str | None) -> list[ParameterSet]:
    """The parameter sets a run with `set_name` (None: each owner's first) applies, in
    application order: each component's, then the system's (see the module docstring)."""
    chosen: list[ParameterSet] = []
    for component in system.components:
        own = [ps for ps in system.parameter_sets if ps.component == component]
        chosen += _select(own, set_name)
    system_level = [ps for ps in system.parameter_sets if ps.component is None]
    return chosen + _select(system_level, set_name)


def _bound(variable, attribute: str):
    own = getattr(variable, attribute, None)
    if own is None and variable.declaredType is not None:
        own = getattr(variable.declaredType, attribute, None)
    return None if own is None else float(own)


FLOAT32_MAX = 3.4028234663852886e38


def _integer_range(variable) -> tuple[int, int] | None:
    """(min, max) of an integer-valued variable's FMI type, None for the others."""
    return INTEGER_RANGES.get(getattr(variable, "fmi_type", None) or variable.type)


def _type_name(variable) -> str:
    """The variable's type as an error names it: FMI 3.0's own (Int8, ...) where it has one."""
    fmi_type = getattr(variable, "fmi_type", None) or variable.type
    return fmi_type if fmi_type == variable.type else f"{variable.type} ({fmi_type})"


def coerce_value(value: ParameterValue, variable):
    """The value to set on `variable` (a modeldescription.ModelVariable): float, int, bool,
    str or bytes.

    Raises ParameterError naming the origin (.ssv file or --set), component.variable and value.
    """
    fmi_type = variable.type
    element = f"{value.component}.{value.variable}"

    def refused(message: str) -> ParameterError:
        return ParameterError(message, file=value.origin, element=element, value=value.value)
    if fmi_type not in ACCEPTED_VALUE_TYPES:
        raise refused(f"variable of unsupported type {fmi_type}")
    if getattr(variable, "is_array", False):
        return _array_value(value, variable)
    items = getattr(variable.declaredType, "items", None) or {}
    if fmi_type == "Enumeration" and isinstance(value.value, str) and \
            value.value.strip() in items:   # an item named (SSV Enumeration, --set)
        return items[value.value.strip()]
    if value.type == "Enumeration":
        raise refused(f"names no item of the enumeration "
                      f"{getattr(variable.declaredType, 'name', '')!r} (items: "
                      f"{', '.join(items) or 'none'})")
    typed = _typed(value, variable, refused, items)
    _check_range(typed, variable, refused)
    return typed


def _array_value(value: ParameterValue, variable) -> list:
    """An FMI 3.0 array's values: an override's text of elements separated by spaces or
    commas (as the modelDescription writes a start, `1 2 3`), each typed and checked as a
    scalar of the array's type would be; the number of elements is checked against the
    array's shape where it is set (fmu.FmuInstance.set_start_value)."""
    if value.type is not None:
        raise ParameterError("an array variable takes its values from --set as one text "
                             "(elements separated by spaces)", file=value.origin,
                             element=f"{value.component}.{value.variable}", value=value.value)
    texts = str(value.value).replace(",", " ").split()
    if not texts:
        raise ParameterError("an array needs at least one value", file=value.origin,
                             element=f"{value.component}.{value.variable}", value=value.value)
    scalar = copy.copy(variable)
    scalar.dimensions = ()
    return [coerce_value(ParameterValue(value.component, f"{value.variable}[{i + 1}]", None,
                                        text, value.origin), scalar)
            for i, text in enumerate(texts)]


def _typed(value: ParameterValue, variable, refused, items: dict):
    """The value of the variable's type: an override's text converted, a parameter set's
    value of an accepted type; a String's text valid UTF-8, a Real finite."""
    fmi_type = variable.type
    integer_range = _integer_range(variable)
    if value.type is None:  # an override: text typed by the variable
        text_type = "Integer" if fmi_type == "Enumeration" else fmi_type
        try:
            typed = convert_text(text_type, str(value.value), integer_range or
                                 (INT32_MIN, INT32_MAX))
        except ValueError:
            within = f" (an integer in {integer_range[0]} .. {integer_range[1]})" \
                if integer_range else ""
            if fmi_type == "Enumeration":
                within = f" (an integer, or one of its items: " \
                         f"{', '.join(repr(name) for name in items) or 'none'})"
            raise refused(f"value does not convert to {_type_name(variable)}{within}") \
                from None
    elif value.type in ACCEPTED_VALUE_TYPES[fmi_type]:
        typed = value.value
    else:
        raise refused(f"{value.type} value cannot set the {fmi_type} variable")
    if fmi_type == "String":
        try:
            typed.encode("utf-8")
        except UnicodeEncodeError:   # bytes that were not UTF-8 on the command line
            raise refused("text is not valid UTF-8") from None
    if fmi_type == "Real":
        typed = float(typed)
        if not math.isfinite(typed):
            raise refused("Real value must be finite")
    return typed


def _check_range(typed, variable, refused) -> None:
    """Refuse a number outside its FMI type's range or the FMU's min and max."""
    fmi_type = variable.type
    integer_range = _integer_range(variable)
    if getattr(variable, "fmi_type", None) == "Float32" and abs(typed) > FLOAT32_MAX:
        raise refused(f"outside the range of Float32 (|x| <= {FLOAT32_MAX:.9g})")
    if integer_range is not None and not integer_range[0] <= typed <= integer_range[1]:
        raise refused(f"outside the range of {_type_name(variable)} "
                      f"({integer_range[0]} .. {integer_range[1]})")
    if fmi_type in ("Real", "Integer", "Enumeration"):
        low, high = _bound(variable, "min"), _bound(variable, "max")
        if low is not None and typed < low:
            raise refused(f"below the FMU's min = {low:g}")
        if high is not None and typed > high:
            raise refused(f"above the FMU's max = {high:g}")
