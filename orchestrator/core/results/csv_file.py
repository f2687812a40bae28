"""The results file: the CSV streamed during a run (`CsvWriter`) and read back (`read_csv`,
`CsvColumns`, `read_units`), units in its header cells."""
from __future__ import annotations

import collections
import csv
import io
import itertools
import os
import time as clock
import weakref
from collections.abc import Mapping
from pathlib import Path

from .. import lazy
from ..cells import EXACT_KINDS, cell, read_cell
from ..errors import OutputError

np = lazy.module("numpy")   # imported at first use (core/lazy.py)

COMPLETE_NAME = "results.csv"
INCOMPLETE_NAME = "results.incomplete.csv"
SUMMARY_NAME = "summary.json"
_READ_CHUNK_ROWS = 512   # rows converted at a time by read_csv: their text, as Python strings,
                         # is some 60 bytes a value, 8 times their float64
_COUNT_CHUNK_BYTES = 1 << 20


LINE_END = "\r\n"   # the csv module's, as the header is written


class CsvWriter:
    """Writes rows in blocks, at the latest every `flush_seconds` of wall time. The
    previous run's results, summary and `stale_files` (what else the caller writes there,
    e.g. plots) are removed first: a folder never holds the files of two runs."""

    BLOCK_ROWS = 512

    def __init__(self, folder: Path, flush_seconds: float = 1.0, stale_files=()):
        self.folder = Path(folder)
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise self._error("cannot create the output folder", error) from None
        for stale in (COMPLETE_NAME, INCOMPLETE_NAME, SUMMARY_NAME, *stale_files):
            path = self.folder / stale
            if path.is_dir() and not path.is_symlink():
                raise OutputError(f"{stale} is a folder: the run could not write it",
                                  file=self.folder, element="output folder", value=stale)
            try:   # a link is removed, never followed: nothing is written outside the folder
                path.unlink(missing_ok=True)
            except OSError as error:
                raise self._error(f"cannot remove the previous {stale}", error) from None
        self.path = self.folder / INCOMPLETE_NAME
        self._file = None
        self._csv = None
        self._flush_seconds = flush_seconds
        self._last_flush = clock.monotonic()
        self._write_failed = False
        self._whole_bytes = 0   # the file's length up to its last whole row
        self._lines: list[str] = []   # rows not yet written
        self._typed: list[tuple[int, type]] = []   # the columns that are not float
        self._kinds: list[type] = []   # every column's kind (core/cells.py)
        self._texts = False            # whether a column holds Strings or Binaries
        self.rows = 0
        self.last_time = None   # [s] of the last row given
        self.columns: list[str] = []

    @property
    def exact_columns(self) -> dict[str, type]:
        """The columns of Strings (str), Binaries (bytes) and 64-bit integers
        (cells.ExactInt), by name: what read_csv reads back as Python's values."""
        return {self.columns[1 + i]: kind for i, kind in self._typed if kind in EXACT_KINDS}

    def _error(self, what: str, error: OSError) -> OutputError:
        reason = error.strerror or str(error)
        return OutputError(f"{what}: {reason}", file=self.folder, element="output folder",
                           value=getattr(error, "filename", None) or str(self.folder))

    def start(self, columns: list[str], units: list[str | None] | None = None,
              kinds: list[type] | None = None) -> None:
        """Write the header: time, then each column headed `name [unit]` (name alone when it
        has no unit). `kinds`: Python's type of each column's values (float if not given),
        as they are written: rows may come as doubles (core/value_table.py)."""
        self.columns = ["time", *columns]
        self._typed = [(i, kind) for i, kind in enumerate(kinds or ()) if kind is not float]
        self._kinds = list(kinds or [float] * len(columns))
        self._texts = any(kind in EXACT_KINDS for _i, kind in self._typed)
        units = [None] * len(columns) if units is None else units
        header = ["time [s]", *(header_cell(name, unit) for name, unit in zip(columns, units))]
        try:
            self._file = open(self.path, "w", newline="")
            self._csv = csv.writer(self._file)
            self._csv.writerow(header)
            self._file.flush()
            self._whole_bytes = os.fstat(self._file.fileno()).st_size
        except OSError as error:
            self._write_failed = True
            self._cut_to_whole()
            raise self._error(f"cannot write {self.path.name}", error) from None

    def row(self, time: float, values) -> None:
        """One row: Python numbers (a list, a memoryview of doubles or a float64 array, typed
        by `kinds`)."""
        # A row is text at once (so a value's repr is final) but written in blocks: one
        # write per BLOCK_ROWS rows or flush interval, not one through the csv module per
        # row. repr of a number never needs the csv module's quoting, so the text is the same.
        if isinstance(values, np.ndarray):
            values = values.tolist()
        elif self._typed:
            values = list(values)
        if self._texts:   # Strings, Binaries, 64-bit integers: each by core/cells.py
            self._lines.append(",".join([repr(time), *[
                cell(kind, value) for kind, value in zip(self._kinds, values)]]))
        else:
            for column, kind in self._typed:
                values[column] = kind(values[column])
            self._lines.append(",".join([repr(time), *map(repr, values)]))
        self.rows += 1
        self.last_time = time
        if len(self._lines) >= self.BLOCK_ROWS or \
                clock.monotonic() - self._last_flush > self._flush_seconds:
            self._write_lines()

    def _write_lines(self) -> None:
        lines, self._lines = self._lines, []
        try:
            self._file.write(LINE_END.join(lines) + LINE_END)
            self._file.flush()
            self._whole_bytes = os.fstat(self._file.fileno()).st_size
            self._last_flush = clock.monotonic()
        except OSError as error:
            self._write_failed = True
            self._cut_to_whole()
            raise self._error(f"cannot write {self.path.name} after "
                              f"{self.rows - len(lines)} rows", error) from None

    def _cut_to_whole(self) -> None:
        """After a failed write (a full disk): the file cut back to its last whole row, so
        that no row in it is cut short (cutting a file needs no space)."""
        try:
            os.truncate(self.path, self._whole_bytes)
        except OSError:
            pass   # gone: nothing to cut

    def close(self, complete: bool) -> Path | None:
        """Close the file; rename it to results.csv if the run is complete and every row was
        written. Never raises for a file whose writing already failed."""
        if self._file is None:
            return None
        unwritten = None   # the rows still in memory could not be written
        if self._lines and not self._write_failed:
            try:
                self._write_lines()
            except OutputError as error:
                unwritten = error
        file, self._file = self._file, None
        try:
            file.close()
        except OSError as error:
            if not self._write_failed:
                self._write_failed = True
                self._cut_to_whole()
                raise self._error(f"cannot write {self.path.name}", error) from None
        if self._write_failed:   # closing flushed what the failed write left buffered
            self._cut_to_whole()
        if unwritten is not None and complete:   # else the run's own failure is the news
            raise unwritten
        if complete and not self._write_failed:
            final = self.folder / COMPLETE_NAME
            try:
                self.path.replace(final)
            except OSError as error:
                raise self._error(f"cannot rename {self.path.name} to {COMPLETE_NAME}",
                                  error) from None
            self.path = final
        return self.path


def header_cell(name: str, unit: str | None) -> str:
    """A column's header: `name [unit]`, or the name alone."""
    return f"{name} [{unit}]" if unit else name


def split_header_cell(cell: str) -> tuple[str, str | None]:
    """(name, unit) of a header cell written by `header_cell` (a bare name: unit None)."""
    if cell.endswith("]") and " [" in cell:
        name, unit = cell[:-1].rsplit(" [", 1)
        return name, unit
    return cell, None


def _complete_lines(handle) -> int:
    """Number of lines of an open binary file that end with a newline, read in chunks from
    its start."""
    lines = 0
    handle.seek(0)
    while chunk := handle.read(_COUNT_CHUNK_BYTES):
        lines += chunk.count(b"\n")
    return lines


def _parsed_rows(rows: list[list[str]]) -> np.ndarray:
    """Rows of text as floats; a row that does not parse is dropped."""
    try:
        return np.array(rows, dtype=float)
    except ValueError:
        good = []
        for row in rows:
            try:
                good.append([float(cell) for cell in row])
            except ValueError:
                continue
        return np.array(good, dtype=float).reshape(len(good), len(rows[0]))


def read_csv(path: Path, wanted=None, texts=None) -> dict[str, np.ndarray]:
    """Read a results CSV (complete or not) into columns; a header alone gives empty columns.
    With `wanted` (a test on a column's name), only time and the columns it accepts.

    Only lines that end with a newline are read: a last line cut short by an interruption is
    dropped, and so is a row whose field count differs from the header's or that does not
    parse. Memory: one float64 array of the rows (column-major, so each column is
    contiguous), filled a chunk of rows at a time. `texts`: the columns of Strings, Binaries
    and 64-bit integers ({name: kind}, CsvWriter.exact_columns), read as arrays of objects."""
    with open(path, "rb") as handle:
        return _read_csv(handle, wanted, texts)


def _read_csv(handle, wanted=None, texts=None) -> dict[str, np.ndarray]:
    """read_csv of an open binary file, from its start (the file stays open)."""
    complete = _complete_lines(handle)
    if complete == 0:
        return {}
    handle.seek(0)
    text = io.TextIOWrapper(handle, newline="")   # the locale's encoding, as CsvWriter's
    try:
        reader = csv.reader(text)
        header = next(reader)
        names = [split_header_cell(cell)[0] for cell in header]
        texts = texts or {}
        picked = [i for i, name in enumerate(names)
                  if (i == 0 or wanted is None or wanted(name)) and name not in texts]
        textual = [i for i, name in enumerate(names)
                   if name in texts and (wanted is None or wanted(name))]
        data = np.empty((complete - 1, len(picked)), order="F")
        read = {i: [] for i in textual}
        filled = 0
        chunk: list[list[str]] = []

        def store():
            nonlocal filled
            values = _parsed_rows(chunk)
            data[filled:filled + len(values)] = values
            filled += len(values)
            chunk.clear()

        for row in itertools.islice(reader, complete - 1):
            if len(row) != len(header):
                continue
            chunk.append(row if wanted is None and not textual else [row[i] for i in picked])
            for i in textual:
                read[i].append(read_cell(texts[names[i]], row[i]))
            if len(chunk) == _READ_CHUNK_ROWS:
                store()
        if chunk:
            store()
    finally:
        text.detach()   # the caller's file stays open
    data = data[:filled]
    columns = {names[column]: data[:, i] for i, column in enumerate(picked)}
    for i in textual:
        column = np.empty(len(read[i]), dtype=object)
        column[:] = read[i]
        columns[names[i]] = column
    return {name: columns[name] for name in names if name in columns}


def _header_names(handle) -> list[str]:
    """The column names of an open results file's header; none if its first line is not
    whole (as read_csv, which then reads nothing)."""
    handle.seek(0)
    first = handle.readline()
    if not first.endswith(b"\n"):
        return []
    text = io.TextIOWrapper(io.BytesIO(first), newline="")   # decoded as _read_csv does
    return [split_header_cell(cell)[0] for cell in next(csv.reader(text))]


def _identity(status: os.stat_result) -> tuple:
    """What tells a file apart from another written later under its name."""
    return status.st_dev, status.st_ino, status.st_size, status.st_mtime_ns


class CsvColumns(Mapping):
    """The columns of a run's results file, read from it on first use: a long run's numbers
    are not held in memory by a caller that only wanted its summary. The names are known at
    once (from the header); the first value asked for reads every column (read_csv).

    The file is opened here and held open until it is read, so that what is read is this
    run's own file even after its folder was removed or a later run wrote new results there
    (each run writes a new file; the old one lives on while it is open). A process holds at
    most OPEN_LIMIT such files open (a campaign's caller may keep thousands of results
    unread, and the usual limit of open files is 1024): beyond it, the oldest unread one
    lets its file go and keeps the file's identity instead; read later, its file is opened
    again by its name, and if that is no longer the same file (removed, or replaced by a
    later run's) an OutputError says so. Pickled, it is the columns themselves."""

    OPEN_LIMIT = 64
    _open: "collections.OrderedDict[int, weakref.ref]" = collections.OrderedDict()

    def __init__(self, path: Path, texts=None):
        self.path = Path(path)
        self._texts = texts or {}   # the String and Binary columns (read_csv's texts)
        self._handle = open(self.path, "rb")
        self._closer = weakref.finalize(self, self._handle.close)
        self._identity = _identity(os.fstat(self._handle.fileno()))
        self._names = _header_names(self._handle)
        self._columns: dict[str, np.ndarray] | None = None
        self._hold_open()

    def _hold_open(self) -> None:
        """Count this file among those held open; let the oldest go beyond OPEN_LIMIT."""
        held = CsvColumns._open
        held[id(self)] = weakref.ref(self, lambda _ref, key=id(self): held.pop(key, None))
        while len(held) > self.OPEN_LIMIT:
            oldest = held.popitem(last=False)[1]()
            if oldest is not None:
                oldest._closer()

    def _loaded(self) -> dict[str, np.ndarray]:
        if self._columns is None:
            if self._closer.alive:
                self._columns = _read_csv(self._handle, texts=self._texts)
            else:   # let go (OPEN_LIMIT): by its name, if it is still the run's file
                self._columns = self._read_again()
            self._closer()   # read: the file is no longer needed
            CsvColumns._open.pop(id(self), None)
        return self._columns

    def _read_again(self) -> dict[str, np.ndarray]:
        try:
            with open(self.path, "rb") as handle:
                if _identity(os.fstat(handle.fileno())) == self._identity:
                    return _read_csv(handle, texts=self._texts)
        except OSError:
            pass
        raise OutputError("this run's results file is gone or was replaced (by a later run "
                          "into the same folder?) since the run wrote it, and its columns "
                          f"were not read before: more than {self.OPEN_LIMIT} runs' results "
                          "were kept unread (read a run's columns, or give each run its own "
                          "folder)", file=self.path)

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self._names:
            raise KeyError(name)
        return self._loaded()[name]

    def __iter__(self):
        return iter(self._names)

    def __len__(self) -> int:
        return len(self._names)

    def __contains__(self, name) -> bool:
        return name in self._names

    def __reduce__(self):
        return dict, (dict(self._loaded()),)


def read_units(path: Path) -> dict[str, str | None]:
    """Column name -> unit (None: none declared), from a results CSV's header."""
    with open(path, newline="") as handle:
        header = next(csv.reader(handle), [])
    return dict(split_header_cell(cell) for cell in header)
