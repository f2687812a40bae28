"""Results: the CSV streamed during the run, the summary written beside it, and the lock on
the output folder.

The CSV is written as `results.incomplete.csv` and flushed as the run goes; only a run that
reaches its stop time renames it to `results.csv`. A failed or interrupted run therefore keeps
everything it computed, under a name that says it is incomplete. An output folder that cannot be
created or written is an OutputError naming it; a results file whose writing failed is never
renamed to `results.csv`.

Reading a results file back (`read_csv`) costs the memory of its numbers as float64 and little
more: rows are converted in chunks into one preallocated array, so that a long run (10^6 rows)
is not held as Python strings.
"""
import csv
import itertools
import json
import os
import time as clock
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import OutputError

COMPLETE_NAME = "results.csv"
INCOMPLETE_NAME = "results.incomplete.csv"
SUMMARY_NAME = "summary.json"
_READ_CHUNK_ROWS = 4096  # rows converted at a time by read_csv
_COUNT_CHUNK_BYTES = 1 << 20


class CsvWriter:
    """Writes rows as they come; flushes at most every `flush_seconds` of wall time."""

    def __init__(self, folder: Path, flush_seconds: float = 1.0):
        self.folder = Path(folder)
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise self._error("cannot create the output folder", error) from None
        for stale in (COMPLETE_NAME, INCOMPLETE_NAME, SUMMARY_NAME):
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
        self.rows = 0
        self.last_time = None   # [s] of the last row written
        self.columns: list[str] = []

    def _error(self, what: str, error: OSError) -> OutputError:
        reason = error.strerror or str(error)
        return OutputError(f"{what}: {reason}", file=self.folder, element="output folder",
                           value=getattr(error, "filename", None) or str(self.folder))

    def start(self, columns: list[str]) -> None:
        self.columns = ["time", *columns]
        try:
            self._file = open(self.path, "w", newline="")
            self._csv = csv.writer(self._file)
            self._csv.writerow(self.columns)
        except OSError as error:
            self._write_failed = True
            raise self._error(f"cannot write {self.path.name}", error) from None

    def row(self, time: float, values: list) -> None:
        try:
            self._csv.writerow([repr(time), *map(repr, values)])
            self.rows += 1
            self.last_time = time
            now = clock.monotonic()
            if now - self._last_flush > self._flush_seconds:
                self._file.flush()
                self._last_flush = now
        except OSError as error:
            self._write_failed = True
            raise self._error(f"cannot write {self.path.name} after {self.rows} rows",
                              error) from None

    def close(self, complete: bool) -> Path | None:
        """Close the file; rename it to results.csv if the run is complete and every row was
        written. Never raises for a file whose writing already failed."""
        if self._file is None:
            return None
        file, self._file = self._file, None
        try:
            file.close()
        except OSError as error:
            if not self._write_failed:
                self._write_failed = True
                raise self._error(f"cannot write {self.path.name}", error) from None
        if complete and not self._write_failed:
            final = self.folder / COMPLETE_NAME
            try:
                self.path.replace(final)
            except OSError as error:
                raise self._error(f"cannot rename {self.path.name} to {COMPLETE_NAME}",
                                  error) from None
            self.path = final
        return self.path


def trim_partial_row(path: Path) -> None:
    """Cut a last row that was not written to its end (a process that died mid-write), so that
    every row of the file is whole; a missing file is left alone."""
    try:
        with open(path, "rb+") as file:
            size = file.seek(0, os.SEEK_END)
            if size == 0:
                return
            file.seek(size - 1)
            if file.read(1) in (b"\n", b"\r"):
                return
            tail = min(size, 1 << 20)
            file.seek(size - tail)
            end = file.read(tail).rfind(b"\n")
            file.truncate(size - tail + end + 1 if end >= 0 else 0)
    except FileNotFoundError:
        return
    except OSError as error:
        raise OutputError(f"cannot repair {path.name}: {error.strerror or error}",
                          file=path.parent, element="output folder") from None


LOCK_NAME = ".orchestrator.lock"
_held_locks: dict[Path, list] = {}   # folder -> [open lock file, depth]: reentrant per process


class FolderLock:
    """An exclusive lock on an output folder for the whole of a run (results, summary, plots):
    a second run into the same folder, from any process, is refused with an OutputError that
    names the process holding it. The lock is the kernel's (flock), so a run that dies, even by
    SIGKILL, releases it."""

    def __init__(self, folder: Path):
        self.folder = Path(folder).absolute()

    def __enter__(self) -> "FolderLock":
        import fcntl
        held = _held_locks.get(self.folder)
        if held is not None:
            held[1] += 1
            return self
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            stream = open(self.folder / LOCK_NAME, "a+")
        except OSError as error:
            raise OutputError(f"cannot create the output folder: {error.strerror or error}",
                              file=self.folder, element="output folder") from None
        try:
            fcntl.flock(stream, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            stream.seek(0)
            holder = stream.read().strip() or "another process"
            stream.close()
            raise OutputError(f"the output folder is in use by another run ({holder}): "
                              f"choose another with -o", file=self.folder,
                              element="output folder") from None
        stream.seek(0)
        stream.truncate()
        stream.write(f"pid {os.getpid()}\n")
        stream.flush()
        _held_locks[self.folder] = [stream, 1]
        return self

    def __exit__(self, *_exc) -> None:
        held = _held_locks[self.folder]
        held[1] -= 1
        if held[1] == 0:
            del _held_locks[self.folder]
            held[0].close()   # closing the file releases the lock


@dataclass
class Results:
    """A run's time series (column name -> numpy array) and its summary."""

    columns: dict[str, np.ndarray]
    summary: dict = field(default_factory=dict)
    csv_path: Path | None = None
    folder: Path | None = None   # where results.csv and summary.json are

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    @property
    def time(self) -> np.ndarray:
        return self.columns["time"]


def _complete_lines(path: Path) -> int:
    """Number of lines of a file that end with a newline, read in chunks."""
    lines = 0
    with open(path, "rb") as handle:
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


def read_csv(path: Path) -> dict[str, np.ndarray]:
    """Read a results CSV (complete or not) into columns; a header alone gives empty columns.

    Only lines that end with a newline are read: a last line cut short by an interruption is
    dropped, and so is a row whose field count differs from the header's or that does not
    parse. Memory: one float64 array of the rows (column-major, so each column is
    contiguous), filled a chunk of rows at a time."""
    complete = _complete_lines(path)
    if complete == 0:
        return {}
    with open(path, newline="") as handle:
        reader = csv.reader(handle)
        header = next(reader)
        data = np.empty((complete - 1, len(header)), order="F")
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
            chunk.append(row)
            if len(chunk) == _READ_CHUNK_ROWS:
                store()
        if chunk:
            store()
    data = data[:filled]
    return {name: data[:, i] for i, name in enumerate(header)}


def find_column(columns: dict, variable: str, preferred: tuple[str, ...] = ()) -> str | None:
    """The column holding an output `variable`: component.variable, preferring some components."""
    for component in preferred:
        if f"{component}.{variable}" in columns:
            return f"{component}.{variable}"
    matches = [c for c in columns if c.split(".", 1)[-1] == variable]
    return matches[0] if matches else None


def write_summary(folder: Path, summary: dict) -> Path:
    """summary.json, written whole or not at all (a temporary file renamed over it)."""
    path = Path(folder) / SUMMARY_NAME
    partial = path.with_name(SUMMARY_NAME + ".partial")
    try:
        partial.write_text(json.dumps(summary, indent=2) + "\n")
        partial.replace(path)
    except OSError as error:
        try:
            partial.unlink(missing_ok=True)
        except OSError:
            pass   # a folder of that name, say: the error below says what went wrong
        raise OutputError(f"cannot write summary.json: {error.strerror or error}",
                          file=folder, element="summary.json") from None
    return path
