"""A run's results as the API returns them: `Results`, and finding a variable's column."""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

from .. import lazy

np = lazy.module("numpy")   # imported at first use (core/lazy.py)


@dataclass
class Results:
    """A run's time series (column name -> numpy array), their units and its summary.

    `run["plant.x"]` is one column; `run.data` all of them as a numpy structured array
    (field names as the columns, as fmpy.simulate_fmu returns); `run.dataframe()` a pandas
    DataFrame (pandas must be installed). The columns of a run written into a folder are
    read from its results file on first use (`CsvColumns`)."""

    columns: Mapping[str, np.ndarray]
    summary: dict = field(default_factory=dict)
    csv_path: Path | None = None
    folder: Path | None = None   # where results.csv and summary.json are; None: in memory only
    units: dict[str, str | None] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    @property
    def time(self) -> np.ndarray:
        return self.columns["time"]

    @cached_property
    def data(self) -> np.ndarray:
        """The columns as one numpy structured array, a float64 field per column (made on
        first use: it is a copy)."""
        rows = len(next(iter(self.columns.values()))) if self.columns else 0
        array = np.empty(rows, dtype=[(name, np.float64) for name in self.columns])
        for name, values in self.columns.items():
            array[name] = values
        return array

    def dataframe(self):
        """The columns as a pandas DataFrame indexed by nothing (time is a column); the units
        are in `frame.attrs["units"]`."""
        try:
            import pandas
        except ImportError:
            raise ImportError("Results.dataframe() needs pandas: pip install pandas; "
                              "Results.data is the same table as a numpy array") from None
        frame = pandas.DataFrame(dict(self.columns))
        frame.attrs["units"] = dict(self.units)
        return frame


def find_column(columns: dict, variable: str, preferred: tuple[str, ...] = ()) -> str | None:
    """The column holding an output `variable`: component.variable, preferring some components."""
    for component in preferred:
        if f"{component}.{variable}" in columns:
            return f"{component}.{variable}"
    matches = [c for c in columns if c.split(".", 1)[-1] == variable]
    return matches[0] if matches else None
