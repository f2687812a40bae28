"""docs/connector-contract.md says what the blocks declare: each connector of its tables
exists in that block's interface table with the causality and unit the page gives."""
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "connector-contract.md"
BLOCKS = {"vehicle": "auh_vehicle_interface", "guidance": "auh_guidance_interface",
          "autopilot": "auh_autopilot_interface"}
ROW = re.compile(r"^\| (`[^|]+) \| (input|output) \| ([^|]+) \|", re.M)


def _names(cell: str) -> list[str]:
    """`a`, `b` -> [a, b]; `thrust_3` .. `thrust_6` -> thrust_3 .. thrust_6."""
    names = re.findall(r"`([^`]+)`", cell)
    if ".." in cell:
        (stem, first), (_, last) = (name.rsplit("_", 1) for name in names)
        return [f"{stem}_{i}" for i in range(int(first), int(last) + 1)]
    return names


def contract_rows(block: str) -> list[tuple[str, str, str]]:
    """(name, causality, unit) of each connector in the block's section of the page."""
    section = PAGE.read_text().split(f"\n## {block} (", 1)[1].split("\n## ", 1)[0]
    rows = []
    for cell, causality, unit_cell in ROW.findall(section):
        names = _names(cell)
        units = [u.strip() for u in unit_cell.split(",")]
        units = units if len(units) == len(names) else units * len(names)
        rows += [(name, causality, unit) for name, unit in zip(names, units)]
    return rows


@pytest.mark.parametrize("block", sorted(BLOCKS))
def test_each_connector_of_the_page_is_declared_so(block):
    interface = __import__(BLOCKS[block])
    declared = {v.name: v for v in interface.VARIABLES}
    rows = contract_rows(block)
    assert len(rows) >= 10
    for name, causality, unit in rows:
        assert name in declared, (block, name)
        assert declared[name].causality == causality, (block, name)
        assert (declared[name].unit or "-") == unit, (block, name, declared[name].unit)
