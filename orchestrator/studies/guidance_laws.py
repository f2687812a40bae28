"""The guidance laws' codes, as the guidance FMU itself declares them.

guidance.fmu selects its law with the Integer parameter `law`, whose description lists the
codes: "Guidance law: 0 LOS (eq. 30), 1 ALOS (...), 2 ILOS (...), ...". The studies take the
codes from there (never a copy of them), so that a guidance FMU with other laws or other codes
is compared and reproduced with its own. modelDescriptions are read through the core's checked
reader (it refuses DOCTYPE/ENTITY declarations and caches per file).
"""
import re
from pathlib import Path

from ..core.errors import OrchestratorError
from ..core.modeldescription import MODEL_DESCRIPTION, model_description

LAW_PARAMETER = "law"
_PARENTHESES = re.compile(r"\([^()]*\)")    # "(eq. 31, Fossen 2015)": numbers that are no codes
_CODE_NAME = re.compile(r"(?:^|[:,;])\s*(\d+)\s+([A-Za-z][\w-]*)")   # ": 0 LOS", ", 1 ALOS"


def law_parameter(description):
    """The FMU's Integer parameter `law` (a modeldescription.ModelVariable), or None: a
    guidance FMU is one that has it."""
    for variable in description.modelVariables:
        if (variable.name == LAW_PARAMETER and variable.causality == "parameter"
                and variable.type == "Integer"):
            return variable
    return None


def parse_law_codes(text: str) -> dict[str, int]:
    """'Guidance law: 0 LOS (eq. 30), 1 ALOS (...)' -> {'los': 0, 'alos': 1} (names in lower
    case, in the order given); empty if the text lists no 'N NAME' pair."""
    return {name.lower(): int(code)
            for code, name in _CODE_NAME.findall(_PARENTHESES.sub("", text))}


def law_codes(fmu_path: Path, label: str | None = None) -> dict[str, int]:
    """The laws of a guidance FMU, name -> code of its `law` parameter, from its own
    modelDescription. Raises OrchestratorError (naming the file, the element and the value)
    if the FMU has no such parameter or its description gives no codes."""
    label = str(fmu_path) if label is None else label
    variable = law_parameter(model_description(fmu_path, label))
    element = f"{MODEL_DESCRIPTION}: ScalarVariable {LAW_PARAMETER!r}"
    if variable is None:
        raise OrchestratorError(f"the FMU has no Integer parameter {LAW_PARAMETER!r}: not a "
                                "guidance FMU", file=label, element=MODEL_DESCRIPTION)
    codes = parse_law_codes(variable.description or "")
    if not codes:
        raise OrchestratorError("the description gives no law codes ('N NAME, ...', e.g. "
                                "'0 LOS, 1 ALOS')", file=label, element=element,
                                value=variable.description)
    return codes
