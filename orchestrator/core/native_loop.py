"""The master's step loop in C (core/step_loop.c): the same FMI calls as the Python loop of
core/master.py, in the same order and with the same values, without the Python around them.

A Python master pays, around each FMI call, its own code and ctypes' conversions (about 14 us
a step for a three-FMU system, as much as a plain model's step); the C loop pays about 1 us.
It runs when every component is an FmuInstance in this process whose FMI functions are plain
C functions (not an FMU isolated in a process of its own), the watchdog is none or one with a
call record (watchdog.CallRecord, of a supervised run's child or of watchdog.CallWatchdog in
process: the C loop tells it of each call as the Python loop does), the writer records
every `row_stride` steps (results.Recorder) or every step, and gcc can compile the loop.
Else, or with ORCHESTRATOR_STEP_LOOP=python, the Python loop runs.

The compiled loop is kept in the user's cache folder ($XDG_CACHE_HOME or ~/.cache,
orchestrator/), named by a hash of its source and flags, so it is compiled once per machine
(about 0.3 s); where that folder cannot be written, into the temporary folder
(orchestrator-<uid>/). A folder that another user can write to is not used.

Python hands the loop a chunk of steps at a time, sized to take about CHUNK_S of wall time,
and in between takes the rows the loop recorded, reports progress and checks for a stop
request (a signal is acted on between chunks, as the Python loop acts on it between
steps). A call that returns above Warning or an output that is not finite stops the loop at
once; Python then raises the very error the Python loop raises (FmuInstance._refused,
_Wiring._not_finite), after writing every row recorded before it. The rows go into a ring:
in a supervised run the supervisor's own (a mapped file, as the Python loop's rows do, so
that a row survives a crash of the run's process), else one of this process's, taken after
each chunk.
"""
from __future__ import annotations

import ctypes
import hashlib
import os
import platform
import subprocess
import tempfile
import time
from pathlib import Path
from typing import NamedTuple

from . import lazy
from .fmu import StopAsked

np = lazy.module("numpy")   # imported at first use (core/lazy.py)

SOURCE = Path(__file__).with_name("step_loop.c")
COMPILER = os.environ.get("CC", "gcc")
FLAGS = ("-std=c99", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra", "-Werror")
CHUNK_S = 0.005        # wall time of a chunk of steps: how soon a signal is acted on
MAX_CHUNK_STEPS = 4096
ROW_BLOCK = 256        # rows a ring of this process's holds (OwnRing)
ENVIRONMENT = "ORCHESTRATOR_STEP_LOOP"   # python: always the Python loop

OP_SET, OP_STEP, OP_GET = 0, 1, 2
STOP_NONE, STOP_REFUSED, STOP_NOT_FINITE, STOP_ASKED = 0, 1, 2, 3
VALUE_TYPES = {ctypes.c_double: 0, ctypes.c_int32: 1, ctypes.c_bool: 2}   # step_loop.c's


class Operation(ctypes.Structure):
    """step_loop.c's Operation: one FMI call of a step."""
    _fields_ = [("kind", ctypes.c_int32), ("fmi3", ctypes.c_int32),
                ("value_type", ctypes.c_int32), ("is_view", ctypes.c_int32),
                ("at_next", ctypes.c_int32), ("padding", ctypes.c_int32),
                ("call_id", ctypes.c_int64), ("component", ctypes.c_int64),
                ("count", ctypes.c_int64), ("function", ctypes.c_void_p),
                ("instance", ctypes.c_void_p), ("refs", ctypes.c_void_p),
                ("buffer", ctypes.c_void_p), ("columns", ctypes.c_void_p),
                ("sources", ctypes.c_void_p)]


class Loop(ctypes.Structure):
    """step_loop.c's Loop: the plan, the table, the ring of rows, and how the loop stopped."""
    _fields_ = [("operations", ctypes.c_void_p), ("operation_count", ctypes.c_int64),
                ("table", ctypes.c_void_p), ("width", ctypes.c_int64),
                ("start_time", ctypes.c_double), ("step_size", ctypes.c_double),
                ("stop_time", ctypes.c_double), ("total_steps", ctypes.c_int64),
                ("stride", ctypes.c_int64), ("ring_counts", ctypes.c_void_p),
                ("ring_rows", ctypes.c_void_p), ("ring_capacity", ctypes.c_int64),
                ("row_width", ctypes.c_int64), ("row_columns", ctypes.c_void_p),
                ("wait_for_room", ctypes.c_int64), ("record_count", ctypes.c_void_p),
                ("record_call", ctypes.c_void_p), ("record_time", ctypes.c_void_p),
                ("spent_s", ctypes.c_void_p),
                ("stop", ctypes.c_int32), ("status", ctypes.c_int32),
                ("stop_operation", ctypes.c_int64), ("stop_value", ctypes.c_int64),
                ("stop_time_s", ctypes.c_double)]


class NotNative(Exception):
    """This run cannot have the C loop (a function that is not a plain C function)."""


class Call(NamedTuple):
    """One FMI call of a step, as the master's algorithm orders them (master.STEP_STRATEGIES):
    `action` set, step or get, of `component`, told at t_next rather than t if `at_next`."""
    action: str
    component: str
    at_next: bool


_library = None   # the compiled loop, once loaded; False: it cannot be


def library():
    """The compiled loop (ctypes.CDLL), or None when it cannot be built here."""
    global _library
    if _library is None:
        _library = _load() or False
    return _library or None


def _load():
    try:
        source = SOURCE.read_bytes()
    except OSError:   # an installation without it
        return None
    # the machine's architecture too: a home folder may be shared by several machines
    made_by = " ".join((platform.machine(), platform.system(), COMPILER, *FLAGS))
    key = hashlib.sha256(source + made_by.encode()).hexdigest()[:16]
    for folder in _cache_folders():
        if not _own_folder(folder):
            continue
        binary = folder / f"step_loop-{key}.so"
        if not binary.is_file() and not _compile(binary):
            continue
        try:
            loaded = ctypes.CDLL(str(binary))
        except OSError:
            continue
        loaded.run_steps.argtypes = (ctypes.POINTER(Loop), ctypes.c_int64, ctypes.c_int64)
        loaded.run_steps.restype = ctypes.c_int64
        return loaded
    return None


def _cache_folders() -> list[Path]:
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return [Path(base) / "orchestrator",
            Path(tempfile.gettempdir()) / f"orchestrator-{os.getuid()}"]


def _own_folder(folder: Path) -> bool:
    """Whether `folder` is (made) this user's and writable by no one else: a library loaded
    from a folder another user can write to would run their code."""
    try:
        folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        status = folder.stat()
    except OSError:
        return False
    return status.st_uid == os.getuid() and not status.st_mode & 0o022


def _compile(binary: Path) -> bool:
    """Compile into `binary` (through a file of this process's own, renamed into place, so
    that two processes compiling at once do not read a half-written library)."""
    try:
        partial = binary.with_name(f".{binary.name}.{os.getpid()}")
        subprocess.run([COMPILER, *FLAGS, "-o", str(partial), str(SOURCE), "-lm"],
                       check=True, capture_output=True, timeout=120)
        os.replace(partial, binary)
        return True
    except (OSError, subprocess.SubprocessError):
        return False


class NativeLoop:
    """The C loop over one run's wirings, made once the table is bound (master.value_table)."""

    def __init__(self, compiled, calls: list[Call], wirings: dict, table, settings,
                 row_stride: int, rows, watchdog):
        self._compiled = compiled
        self._wirings = wirings
        self.components = list(dict.fromkeys(c.component for c in calls))
        self._steps = []   # what each operation is: (wiring, Outputs or Inputs or None)
        operations = []
        keep = []          # the arrays the operations point into
        for call in calls:
            operations += self._operations(call, keep)
        self._keep = keep
        self._operations_array = (Operation * len(operations))(*operations)
        self.spent_s = (ctypes.c_double * len(self.components))()
        self._watchdog = watchdog
        self.done = 0   # steps done
        self.rows = rows
        self.loop = Loop(
            operations=ctypes.addressof(self._operations_array),
            operation_count=len(operations), table=ctypes.addressof(table.storage),
            width=len(table.values), start_time=float(settings.start_time),
            step_size=float(settings.step_size), stop_time=float(settings.stop_time),
            total_steps=settings.step_count(), stride=row_stride, **rows.fields())
        if watchdog is not None:
            count, number, time_s = watchdog.header_addresses()
            self.loop.record_count, self.loop.record_call, self.loop.record_time = \
                count, number, time_s

    def time_fmu_calls(self) -> None:
        """Have the loop add up the wall time inside each component's FMI calls (spent_s)."""
        self.loop.spent_s = ctypes.addressof(self.spent_s)

    def _operations(self, call: Call, keep: list) -> list[Operation]:
        wiring = self._wirings[call.component]
        instance = wiring.instance
        component = self.components.index(call.component)
        common = {"at_next": call.at_next, "component": component,
                  "fmi3": instance.standard.version.startswith("3"),
                  "instance": instance.binding.component}
        if call.action == "step":
            name = f"{instance.fmi}DoStep"
            self._steps.append((wiring, None, name))
            return [Operation(kind=OP_STEP, function=_address(instance, name),
                              call_id=_call_id(instance, name), **common)]
        bound = wiring.table.inputs(call.component) if call.action == "set" \
            else wiring.table.outputs(call.component)
        made = []
        for values in bound:
            batch = values.batch
            name = instance.standard.function(call.action.capitalize(), batch.type)
            columns = _indices(values.columns)
            sources = _indices(values.sources if call.action == "set" else values.columns)
            keep += [columns, sources]
            self._steps.append((wiring, values, name))
            made.append(Operation(
                kind=OP_SET if call.action == "set" else OP_GET,
                value_type=VALUE_TYPES[batch.value_type], is_view=values.viewed,
                call_id=_call_id(instance, name), count=batch.count,
                function=_address(instance, name),
                refs=ctypes.addressof(batch.refs), buffer=ctypes.addressof(batch.values),
                columns=ctypes.addressof(columns), sources=ctypes.addressof(sources),
                **common))
        return made

    def run(self, settings, writer, progress, stop_request) -> None:
        """Step to the end, or to a stop request (`done` says how far); rows to `writer`, as
        master.run's Python loop does."""
        total = settings.step_count()
        chunk, done = 1, 0
        while done < total:
            started = time.perf_counter()
            stepped = self._compiled.run_steps(ctypes.byref(self.loop), done,
                                               min(total, done + chunk))
            done = self.done = done + stepped
            if self._watchdog is not None:
                self._watchdog.resume()
            self.rows.taken()
            if self.loop.stop != STOP_NONE:
                self._raise_stop(settings)
            elapsed = time.perf_counter() - started
            chunk = _next_chunk(chunk, stepped, elapsed)
            if progress is not None:
                progress(done, total, settings.time(done))
            if stop_request is not None and stop_request.signal_name:
                return

    def _raise_stop(self, settings):
        wiring, values, name = self._steps[self.loop.stop_operation]
        time_s = self.loop.stop_time_s
        if self.loop.stop == STOP_ASKED:   # fmi3DoStep's terminateSimulation
            if self.loop.status > 1 and wiring.instance.logged_failure():
                wiring.instance._refused(name, self.loop.status, time_s)
            raise StopAsked(wiring.instance.name, time_s, name)
        if self.loop.stop == STOP_REFUSED and values is None:   # a step: Discard may ask
            t_next = settings.time(self.done + 1)                # to end the run (FMI 2.0)
            wiring.instance.after_step(name, self.loop.status, time_s, t_next)
        if self.loop.stop == STOP_REFUSED:
            wiring.instance._refused(name, self.loop.status, time_s)
        wiring._not_finite(values, values.names[self.loop.stop_value], time_s)


class SharedRing:
    """Rows straight into the ring of a supervised run (row_ring.RowRing, through the
    child's sink worker.RowPipe): a row there survives a crash of the run's process; the C
    loop waits for the supervisor when the ring is full."""

    def __init__(self, pipe, columns):
        self.pipe, self.columns = pipe, columns
        counts, rows, capacity, width = pipe.ring.native_view()
        self._fields = {"ring_counts": counts, "ring_rows": rows, "ring_capacity": capacity,
                        "row_width": width, "row_columns": ctypes.addressof(columns),
                        "wait_for_room": 1}

    def fields(self) -> dict:
        return self._fields

    def taken(self) -> None:
        added, last_time = self.pipe.ring.resume()
        if added:
            self.pipe.published(added, last_time)


class OwnRing:
    """Rows into a ring of this process's, handed to the writer whenever the C loop returns
    (which it does when the ring is full)."""

    def __init__(self, writer, columns):
        self.writer, self.columns = writer, columns
        self.counts = np.zeros(2, dtype=np.uint64)   # rows written, rows read
        self.rows = np.zeros((ROW_BLOCK, 1 + len(columns)))

    def fields(self) -> dict:
        return {"ring_counts": self.counts.ctypes.data, "ring_rows": self.rows.ctypes.data,
                "ring_capacity": ROW_BLOCK, "row_width": self.rows.shape[1],
                "row_columns": ctypes.addressof(self.columns), "wait_for_room": 0}

    def taken(self) -> None:
        written, read = int(self.counts[0]), int(self.counts[1])
        if written == read:
            return
        block = self.rows[np.arange(read, written) % ROW_BLOCK]
        self.counts[1] = written
        if hasattr(self.writer, "rows_selected"):   # a results.Recorder
            self.writer.rows_selected(block)
            return
        for row in block:
            self.writer.row(float(row[0]), row[1:])


def row_target(writer, width: int):
    """Where the C loop puts the rows for `writer`: the supervisor's ring when the writer is a
    results.Recorder whose sink is a RowPipe, else a ring of this process's."""
    selected = getattr(writer, "selected", None)
    columns = _indices(range(width) if selected is None else selected)
    pipe = getattr(writer, "sink", None)
    if hasattr(pipe, "published") and hasattr(getattr(pipe, "ring", None), "native_view"):
        return SharedRing(pipe, columns)
    return OwnRing(writer, columns)


def _indices(columns) -> ctypes.Array:
    """Columns of the table as the C loop reads them: 64-bit integers."""
    return (ctypes.c_int64 * len(columns))(*columns)


def _address(instance, name: str) -> int:
    address = instance.native_function(name)
    if address is None:
        raise NotNative(name)
    return address


def _call_id(instance, name: str) -> int:
    number = instance.call_id(name)   # an int of the CallRecord's; None without a watchdog
    return -1 if number is None else number


def _next_chunk(chunk: int, stepped: int, elapsed_s: float) -> int:
    """Steps in the next chunk: about CHUNK_S of wall time, growing at most fourfold."""
    if stepped <= 0 or elapsed_s <= 0:
        return chunk
    wanted = int(CHUNK_S * stepped / elapsed_s)
    return max(1, min(MAX_CHUNK_STEPS, 4 * chunk, wanted))


def native_loop(calls: list[Call], wirings: dict, table, settings, writer,
                watchdog) -> NativeLoop | None:
    """The C loop for this run, or None when the Python loop must run (the module docstring)."""
    if os.environ.get(ENVIRONMENT, "").lower() == "python":
        return None
    row_stride = getattr(writer, "row_stride", None) if hasattr(writer, "due") else 1
    if not row_stride:
        return None
    if watchdog is not None and not hasattr(watchdog, "header_addresses"):
        return None
    if table.has_side_values:   # Strings, Binaries, 64-bit integers: values Python holds
        return None
    for name, wiring in wirings.items():
        if not hasattr(wiring.instance, "native_function"):   # an FMU in a process of its own
            return None
        if any(values.batch.value_type not in VALUE_TYPES or   # or arrays: more values
               values.batch.count != len(values.batch.ref_list)   # than references
               for values in [*table.inputs(name), *table.outputs(name)]):
            return None
    compiled = library()
    if compiled is None:
        return None
    try:
        return NativeLoop(compiled, calls, wirings, table, settings, row_stride,
                          row_target(writer, len(table.values)), watchdog)
    except NotNative:
        return None
