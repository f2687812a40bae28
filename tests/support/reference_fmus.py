"""The Modelica Reference FMUs as these tests find them (../shared/reference-fmus beside the
repository, built for linux64; CI has it), and small helpers to run them through the master
and through fmpy."""
import csv
import zipfile
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

ROOT = Path(__file__).resolve().parents[2]   # tests/support/ -> the repository
REFERENCE_FMUS = (ROOT / ".." / "shared" / "reference-fmus").resolve()
MODELS = ("BouncingBall", "Dahlquist", "Feedthrough", "Resource", "Stair", "VanDerPol")
FMI3_ONLY = ("StateSpace",)

needs_reference_fmus = pytest.mark.skipif(
    not (REFERENCE_FMUS / "fmi2").is_dir(),
    reason=f"the Reference FMUs are not built at {REFERENCE_FMUS} (see its README)")


def fmu(version: int, model: str) -> Path:
    return REFERENCE_FMUS / f"fmi{version}" / f"{model}.fmu"


def reference_csv(model: str) -> dict[str, list[str]]:
    """The model's reference output, column by column, as text."""
    with open(REFERENCE_FMUS / "reference" / f"{model}_out.csv", newline="") as handle:
        rows = list(csv.reader(handle))
    return {name: [row[i] for row in rows[1:]] for i, name in enumerate(rows[0])}


class ListSink:
    """A master's writer that keeps every row as Python values."""

    def start(self, columns, units=None, kinds=None):
        self.columns = ["time", *columns]
        self.kinds = [float, *(kinds or [float] * len(columns))]
        self.rows = []

    def row(self, time_s, values):
        self.rows.append([time_s, *list(values)])

    def column(self, name: str) -> list:
        index = self.columns.index(name)
        return [row[index] for row in self.rows]


def without_interface(source: Path, target: Path, element: str) -> Path:
    """A copy of the FMU whose modelDescription lacks `element` (CoSimulation,
    ModelExchange): an FMU with only the other interface."""
    with zipfile.ZipFile(source) as original, zipfile.ZipFile(target, "w") as copy:
        for info in original.infolist():
            data = original.read(info)
            if info.filename == "modelDescription.xml":
                root = etree.fromstring(data)
                root.remove(root.find(element))
                data = etree.tostring(root, xml_declaration=True, encoding="UTF-8")
            copy.writestr(info, data)
    return target


def fmpy_columns(result) -> dict[str, np.ndarray]:
    """fmpy's structured result as columns, an array's elements as name[i] (1-based)."""
    columns = {}
    for name in result.dtype.names:
        values = result[name]
        if values.ndim == 1:
            columns[name] = values
        else:
            for i in range(values.shape[1]):
                columns[f"{name}[{i + 1}]"] = values[:, i]
    return columns
