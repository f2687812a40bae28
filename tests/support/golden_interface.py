"""The public interface of a built FMU, as a JSON-able table, and its checked-in golden copy.

A change to an FMU's contract (a name, causality, variability, unit, value reference or start
value) makes tests/compliance/test_golden_interface.py fail until the golden file is updated
on purpose:

    python tests/support/golden_interface.py build/fmus/*.fmu
"""
import json
import sys
from pathlib import Path

from fmpy import read_model_description

GOLDEN = Path(__file__).parents[1] / "compliance" / "golden"


def interface(fmu: Path) -> dict:
    md = read_model_description(str(fmu))
    return {
        "modelIdentifier": md.coSimulation.modelIdentifier,
        "canGetAndSetFMUstate": md.coSimulation.canGetAndSetFMUstate,
        "canSerializeFMUstate": md.coSimulation.canSerializeFMUstate,
        "variables": [
            {"name": v.name, "valueReference": v.valueReference, "type": v.type,
             "causality": v.causality, "variability": v.variability,
             "unit": v.unit, "start": v.start}
            for v in md.modelVariables],
    }


def golden_path(fmu: Path) -> Path:
    return GOLDEN / f"{Path(fmu).stem}.json"


if __name__ == "__main__":
    for name in sys.argv[1:]:
        path = golden_path(Path(name))
        path.write_text(json.dumps(interface(Path(name)), indent=1) + "\n")
        print(f"wrote {path}")
