"""What a run records and where its rows go: the `Recording` (which columns, how often), the
`Recorder` that hands each due row to its sink, and the sinks kept in memory (`MemoryTable`,
`KeepingSink`)."""
from __future__ import annotations

import fnmatch
import math
from dataclasses import dataclass
from pathlib import Path

from .. import lazy
from ..cells import EXACT_KINDS
from ..errors import ParameterError
from ..parameters import did_you_mean

np = lazy.module("numpy")   # imported at first use (core/lazy.py)


class MemoryTable:
    """A sink that keeps the rows in memory, in blocks of float64 rows (no file): the run of
    a notebook. `close` gives no path; `table()` the columns. With `wanted` (a test on a
    column's name), only the columns it accepts are kept, and time."""

    BLOCK_ROWS = 4096

    def __init__(self, wanted=None):
        self.columns: list[str] = []
        self.units: list[str | None] = []
        self.rows = 0
        self.last_time = None   # [s] of the last row kept
        self.path = None
        self._blocks: list[np.ndarray] = []
        self._wanted = wanted
        self._picked: list[int] | None = None   # the indices of the kept values; None: all
        # the kept columns of Strings, Binaries and 64-bit integers (by index among the kept
        # values): their values are kept as Python's, beside the float64 blocks
        self._exact: dict[int, list] = {}

    def start(self, columns: list[str], units: list[str | None] | None = None,
              kinds=None) -> None:
        units = units or [None] * len(columns)
        picked = [i for i, name in enumerate(columns)
                  if self._wanted is None or self._wanted(name)]
        self._picked = None if len(picked) == len(columns) else picked
        self.columns = ["time", *(columns[i] for i in picked)]
        self.units = ["s", *(units[i] for i in picked)]
        kinds = kinds or [float] * len(columns)
        self._exact = {k: [] for k, i in enumerate(picked) if kinds[i] in EXACT_KINDS}

    def row(self, time: float, values) -> None:
        filled = self.rows % self.BLOCK_ROWS
        if filled == 0:
            self._blocks.append(np.empty((self.BLOCK_ROWS, len(self.columns))))
        block = self._blocks[-1]
        block[filled, 0] = time
        kept = values if self._picked is None else [values[i] for i in self._picked]
        if self._exact:
            kept = list(kept)
            for k, column in self._exact.items():
                column.append(kept[k])
                kept[k] = math.nan
        block[filled, 1:] = kept
        self.rows += 1
        self.last_time = time

    def rows_block(self, data: np.ndarray) -> None:
        """Keep the rows of `data` (float64, a row per line, time first, then every value
        as `row` takes them): the same numbers `row` would keep, without a Python float
        per value (the supervisor's rows, process/supervisor.py)."""
        if self._picked is not None:
            data = data[:, [0, *(1 + i for i in self._picked)]]
        done = 0
        while done < len(data):
            filled = self.rows % self.BLOCK_ROWS
            if filled == 0:
                self._blocks.append(np.empty((self.BLOCK_ROWS, len(self.columns))))
            count = min(len(data) - done, self.BLOCK_ROWS - filled)
            self._blocks[-1][filled:filled + count] = data[done:done + count]
            done += count
            self.rows += count
        if len(data):
            self.last_time = float(data[-1, 0])

    def close(self, complete: bool) -> None:
        return None

    def table(self) -> dict[str, np.ndarray]:
        if not self.columns:
            return {}
        data = np.concatenate(self._blocks) if self._blocks else \
            np.empty((0, len(self.columns)))
        data = np.asfortranarray(data[:self.rows])
        table = {name: data[:, i] for i, name in enumerate(self.columns)}
        for k, kept in self._exact.items():   # Strings, Binaries, 64-bit: arrays of objects
            column = np.empty(len(kept), dtype=object)
            column[:] = kept
            table[self.columns[k + 1]] = column
        return table


class KeepingSink:
    """A sink that passes every row to `sink` (a CsvWriter) and keeps time and the columns
    `wanted` accepts in a MemoryTable: what the caller measures, from the very numbers the
    file is written from (repr of a float64 reads back as the same float64), without reading
    the file back. Only up to LIMIT_BYTES: a longer run keeps nothing (`kept_table()` is
    None) and its measured columns are read back from the file (read_csv's `wanted`), so that
    nothing per row stays in memory while a long run goes on."""

    LIMIT_BYTES = 2 * 1024 * 1024   # 8 columns of 15 000 rows (150 s at 10 ms) are 1 MB

    def __init__(self, sink, wanted):
        self.sink = sink
        self.kept = MemoryTable(wanted)

    def start(self, columns: list[str], units: list[str | None] | None = None,
              kinds: list[type] | None = None) -> None:
        self.kept.start(columns, units, kinds)
        self.sink.start(columns, units, kinds)

    def row(self, time: float, values) -> None:
        self.sink.row(time, values)   # the file first: a row it refuses is not measured
        if self.kept is not None:
            self.kept.row(time, values)
            if 8 * self.kept.rows * len(self.kept.columns) > self.LIMIT_BYTES:
                self.kept = None   # a long run: read back from the file at the end

    def kept_table(self) -> dict[str, np.ndarray] | None:
        """The kept columns, or None if the run was too long to keep them."""
        return None if self.kept is None else self.kept.table()

    def close(self, complete: bool) -> Path | None:
        return self.sink.close(complete)

    @property
    def rows(self) -> int:
        return self.sink.rows

    @property
    def last_time(self):
        return self.sink.last_time

    @property
    def columns(self) -> list[str]:
        return self.sink.columns

    @property
    def exact_columns(self) -> dict[str, type]:
        return self.sink.exact_columns


@dataclass(frozen=True)
class Recording:
    """What a run records: time, then the columns whose `component.variable` name matches one
    of `variables` (shell-style patterns, `plant.*`; none given: every column), every
    `interval` seconds (a whole number of communication steps; None: every step). The stop
    time is always recorded. `columns` (exact names, e.g. those a run's measures read) are
    recorded besides the patterns' (no pattern: those alone); a name that is no column of the
    run is not recorded, and is no error."""

    variables: tuple[str, ...] = ()
    interval: float | None = None
    columns: frozenset[str] | None = None

    def selected(self, columns: list[str], source: str = "--output-variables") -> list[int]:
        """The indices of the recorded columns, in the run's column order. A pattern that
        matches no column is a ParameterError (with the closest name)."""
        if not self.variables and self.columns is None:
            return list(range(len(columns)))
        exact = self.columns or frozenset()
        for pattern in self.variables:
            if pattern != "time" and pattern not in columns and \
                    not fnmatch.filter(columns, pattern):
                raise ParameterError(f"matches no output or connected input of the system"
                                     f"{did_you_mean(pattern, columns)}", file=source,
                                     element="output variable", value=pattern)
        # a pattern that is a column's very name picks it (an array's element: `y[2]`,
        # which fnmatch would read as a set of characters)
        return [i for i, name in enumerate(columns) if name in exact
                or any(name == pattern or fnmatch.fnmatchcase(name, pattern)
                       for pattern in self.variables)]

    def stride(self, step_size: float, source: str = "--output-interval") -> int:
        """Communication steps between two recorded rows."""
        if self.interval is None:
            return 1
        interval = self.interval
        if not isinstance(interval, (int, float)) or isinstance(interval, bool) \
                or not math.isfinite(interval) or interval <= 0:
            raise ParameterError("the output interval must be a finite number > 0",
                                 file=source, element="output interval", value=interval)
        steps = interval / step_size
        whole = round(steps)
        if whole < 1 or abs(steps - whole) > 1e-9 * max(1.0, steps):
            raise ParameterError(f"the output interval must be a whole number of "
                                 f"communication steps (step size {step_size:g} s)",
                                 file=source, element="output interval", value=interval)
        return whole

    def named(self) -> list[str]:
        """The patterns, then the exact names (as --output-variables would take them)."""
        return [*self.variables, *sorted(self.columns or ())]

    def describe(self) -> dict:
        return {"output_variables": self.named() or ("all" if self.columns is None else []),
                "output_interval_s": self.interval}


class Recorder:
    """Between the master and a sink: which steps are recorded (`due`) and which of a row's
    values (`row`). The master gathers a row only when `due(k)` says so."""

    def __init__(self, sink, recording: Recording, step_size: float, total_steps: int):
        self.sink = sink
        self.recording = recording
        self._stride = recording.stride(step_size)
        self._total = total_steps
        self._indices: tuple[int, ...] | None = None
        self.columns: list[str] = []
        self.units: list[str | None] = []

    def start(self, columns: list[str], units: list[str | None] | None = None,
              kinds: list[type] | None = None) -> None:
        units = [None] * len(columns) if units is None else units
        kinds = [float] * len(columns) if kinds is None else kinds
        indices = self.recording.selected(columns)
        self._indices = None if len(indices) == len(columns) else tuple(indices)
        self.columns = ["time", *(columns[i] for i in indices)]
        self.units = ["s", *(units[i] for i in indices)]
        self.sink.start(self.columns[1:], self.units[1:], [kinds[i] for i in indices])

    def due(self, step: int) -> bool:
        """Whether the row after `step` steps is recorded (step 0: the start)."""
        return step % self._stride == 0 or step == self._total

    @property
    def row_stride(self) -> int:
        """`due` as a number, for the C loop (core/native_loop.py): every `row_stride` steps,
        and after the last."""
        return self._stride

    def row(self, time: float, values) -> None:
        """A row of every column (a list, or the master's table of values)."""
        if self._indices is not None:
            values = [values[i] for i in self._indices]
        self.sink.row(time, values)

    @property
    def selected(self) -> tuple[int, ...] | None:
        """The master's columns a row records, in order (None: every one)."""
        return self._indices

    def rows_selected(self, block: np.ndarray) -> None:
        """Rows at once, each the time then the `selected` columns (the C loop's)."""
        for row in block:
            self.sink.row(float(row[0]), row[1:])

    def close(self, complete: bool):
        return self.sink.close(complete)

    @property
    def last_time(self):
        return self.sink.last_time

    @property
    def rows(self) -> int:
        return self.sink.rows
