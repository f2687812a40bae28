"""A run's master in a child process that this process supervises (core/run_host.py), so that
nothing an FMU does can end the run without a word: an FMU that crashes (a segmentation fault,
`os._exit`, killing its process), hangs, or ignores a signal takes down at most the child. This
process then says which component, in which FMI call and at what simulated time, keeps every
row, writes the summary and removes what the child left in the temporary folder.

The child writes each row as binary numbers into a ring in a mapped file (`RowRing`, no
system call per row); this process takes them every DRAIN_S and formats and writes them (the
CSV, or the table in memory) while the child computes on, so that the text of the results costs
the master little, and a row written survives a crash of the child.

The child publishes the FMI call under way in a small file mapped into both processes
(`CallRecord`), written at every call without a system call; this process polls it as
core/watchdog.py polls an in-process run, with the same step timeout and signal grace. A signal
this process receives (Ctrl-C, SIGTERM, SIGHUP) is passed on to the child, whose master stops
between two steps as it would in this process. Progress comes back as messages.
"""
import math
import mmap
import os
import shutil
import signal
import struct
import tempfile
import time
from pathlib import Path
from typing import NamedTuple

from . import scratch
from .children import end_child, how_it_ended, start_child
from .errors import (InitializationRefused, OrchestratorError, OutputError, ParameterError,
                     RunInterrupted, SimulationError, SspError)
from .watchdog import POLL_S, expiry

RECORD_BYTES = 1 << 16
RING_BYTES = 1 << 20   # 1 MiB: some 2 000 rows of 61 numbers, far more than a
                       # run makes between two takes; mapped in both processes, it is in
                       # both resident sets once the ring has gone round
DRAIN_S = 0.02         # how often the supervisor takes the rows written
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
# The error classes a child's failure can be rebuilt as (by name; anything else: a run error).
ERROR_CLASSES = {cls.__name__: cls for cls in (
    InitializationRefused, OrchestratorError, OutputError, ParameterError, RunInterrupted,
    SimulationError, SspError)}


class CallRecord:
    """The FMI call under way, (what, component, simulated time, wall start) or None, in a
    mapped file: set by the child at every call as `watchdog.call` is (core/fmu.py), read by
    the supervisor at any moment, even after the child died. Strings are stored once each, in
    a table after the header, and referred to by number. A sequence number, odd while the
    child writes, lets the reader tell a record being written from a whole one."""

    _SEQUENCE_BYTES = 8   # a native 8-byte integer, read and written whole (see RowRing)
    _BODY = struct.Struct("<BxxxiiIdd")   # active, what, component, table bytes, time, start
    _TABLE = _SEQUENCE_BYTES + _BODY.size

    def __init__(self, path: Path, create: bool = False):
        with open(path, "w+b" if create else "r+b") as file:
            if create:
                file.truncate(RECORD_BYTES)
            self._map = mmap.mmap(file.fileno(), RECORD_BYTES)
        self._sequence_view = memoryview(self._map)[:self._SEQUENCE_BYTES].cast("Q")
        self._ids: dict[str, int] = {}
        self._used = 0
        self._sequence = 0

    def _id(self, text: str) -> int:
        number = self._ids.get(text)
        if number is None:
            data = text.encode("utf-8", "replace").replace(b"\n", b" ") + b"\n"
            start = self._TABLE + self._used
            if start + len(data) > RECORD_BYTES:
                return -1   # the table is full: named "?"
            self._map[start:start + len(data)] = data
            self._used += len(data)
            number = self._ids[text] = len(self._ids)
        return number

    def read(self, whole_only: bool = True):
        """The call under way, or None; with `whole_only`, also None when no whole record
        could be read (the child is writing it)."""
        for _attempt in range(64):
            before = self._sequence_view[0]
            body = self._BODY.unpack_from(self._map, self._SEQUENCE_BYTES)
            if before % 2 == 0 and self._sequence_view[0] == before:
                break
        else:
            if whole_only:
                return None
        active, what, component, used, time_s, started = body
        if not active:
            return None
        table = bytes(self._map[self._TABLE:self._TABLE + min(used, RECORD_BYTES)])
        names = table.decode("utf-8", "replace").split("\n")

        def name(number):
            return names[number] if 0 <= number < len(names) - 1 else "?"
        return name(what), name(component), None if math.isnan(time_s) else time_s, started

    @property
    def call(self):
        return self.read()

    @call.setter
    def call(self, value) -> None:
        if value is None:
            body = (0, -1, -1, self._used, math.nan, 0.0)
        else:
            what, component, time_s, started = value
            body = (1, self._id(what), self._id(component), self._used,
                    math.nan if time_s is None else time_s, started)
        self._sequence += 1
        self._sequence_view[0] = self._sequence   # odd: being written
        self._BODY.pack_into(self._map, self._SEQUENCE_BYTES, *body)
        self._sequence += 1
        self._sequence_view[0] = self._sequence

    def close(self) -> None:
        self._sequence_view.release()
        self._map.close()


class RowRing:
    """The run's rows, of one fixed binary layout, in a ring in a mapped file: written by the
    child with no system call per row, taken by the supervisor whenever it looks (and once
    more after the child ended, however it ended). One writer, one reader: the writer
    publishes a row by advancing the count of rows written after writing it, and waits while
    the ring is full; the reader frees room by advancing the count of rows read."""

    _COUNTS_BYTES = 16   # rows written, rows read: two native 8-byte integers

    def __init__(self, path: Path, create: bool = False):
        with open(path, "w+b" if create else "r+b") as file:
            if create:
                file.truncate(RING_BYTES)
            self._map = mmap.mmap(file.fileno(), RING_BYTES)
        # Each count is read and written whole (one 8-byte load or store through a native
        # view; struct's little-endian packing writes byte by byte, and the other process
        # could read half a count).
        self._counts = memoryview(self._map)[:self._COUNTS_BYTES].cast("Q")
        self._row = None
        self._capacity = 0
        self._written = 0    # the writer's own count
        self._room_seen = 0  # the writer's last look at the reader's count

    def set_layout(self, layout: str) -> None:
        self._row = struct.Struct(layout)
        self._capacity = (RING_BYTES - self._COUNTS_BYTES) // self._row.size

    def _offset(self, index: int) -> int:
        return self._COUNTS_BYTES + (index % self._capacity) * self._row.size

    def put(self, values) -> None:
        """Write one row (the writer's side)."""
        while self._written - self._room_seen >= self._capacity:
            self._room_seen = self._counts[1]
            if self._written - self._room_seen >= self._capacity:
                time.sleep(0.001)   # the reader is behind: wait for room
        self._row.pack_into(self._map, self._offset(self._written), *values)
        self._written += 1
        self._counts[0] = self._written   # published once the row is whole

    def take(self) -> list[tuple]:
        """Every row written since the last take (the reader's side)."""
        if self._row is None:
            return []
        written, read = self._counts[0], self._counts[1]
        rows = [self._row.unpack_from(self._map, self._offset(i)) for i in range(read, written)]
        self._counts[1] = written   # the reader writes only its own count
        return rows

    def close(self) -> None:
        self._counts.release()
        self._map.close()


class Outcome(NamedTuple):
    """How the child's run ended."""
    failure: OrchestratorError | None   # None: it reached the stop time
    path: Path | None                   # the results file (the sink's), under its due name


class _Child:
    """The child process, its pipes and its call record."""

    def __init__(self, record_path: Path, ring_path: Path):
        self.record = CallRecord(record_path, create=True)
        self.ring = RowRing(ring_path, create=True)
        # Signals wait until the child has its handlers (it unblocks them): one that came
        # while it imports would end it with a traceback, not stop it between steps.
        blocked = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
        try:
            child = start_child("orchestrator.core.run_host", str(record_path), str(ring_path))
        except OSError as error:
            raise SimulationError(f"cannot start the run's process: {error}") from None
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
        self.process, self.requests, self.replies, self.lifeline = child

    def end(self) -> int:
        """Close everything; the child ends at once if it is still there. Its exit status."""
        for connection in (self.requests, self.replies):
            connection.close()
        code = end_child(self.process, self.lifeline)
        scratch.remove_of(self.process.pid)
        self.record.close()
        self.ring.close()
        return code


def run_supervised(system, values, settings, sink, *, recording, isolated=(), progress=None,
                   stop_request=None, step_timeout=None) -> Outcome:
    """Run the master in a child process; the rows it sends are written to `sink` (a
    results.CsvWriter in a folder the caller has locked, or a MemoryTable) here, while the child
    computes the next ones. See the module docstring."""
    record_dir = Path(tempfile.mkdtemp(prefix=f"{scratch.PREFIX}record_{os.getpid()}_"))
    failure = None
    try:
        child = _Child(record_dir / "call", record_dir / "rows")
        try:
            child.requests.send((system, values, settings, recording, sorted(isolated)))
            reply, failure = _supervise(child, sink, progress, stop_request, step_timeout)
            last_call = child.record.read(whole_only=False)
        finally:
            code = child.end()
    finally:
        shutil.rmtree(record_dir, ignore_errors=True)
    if reply is not None:
        failure = _failure_of(reply)
    elif failure is None:
        failure = _crash_error(last_call, code)
    return Outcome(failure, sink.close(complete=failure is None))


def _crash_error(call, code: int) -> SimulationError:
    if call is None:
        return SimulationError(f"the run's process ended unexpectedly ({how_it_ended(code)}), "
                               f"outside any FMI call")
    what, component, time_s, _ = call
    when = "" if time_s is None else f" at t = {time_s:.9g} s"
    return SimulationError(f"{component}: {what}{when}: the run's process ended "
                           f"({how_it_ended(code)}): the FMU crashed")


def _failure_of(reply) -> OrchestratorError | None:
    """The child's own failure, from its last reply ("done", error fields or None)."""
    error = reply[1]
    if error is None:
        return None
    kind, message, file, element, value = error
    return ERROR_CLASSES.get(kind, SimulationError)(message, file=file, element=element,
                                                    value=value)


class _Rows:
    """The child's messages (start, format, progress, done) and its rows (in the ring),
    written to the sink here."""

    def __init__(self, ring: RowRing, sink, progress):
        self.ring = ring
        self.sink = sink
        self.progress = progress

    def message(self, message):
        """Handle one message; the child's last reply ("done", ...) when it is one."""
        kind = message[0]
        if kind == "start":
            self.sink.start(*message[1:])
        elif kind == "format":
            self.ring.set_layout(message[1])
        elif kind == "progress":
            self.drain()
            if self.progress is not None:
                self.progress(*message[1:])
        else:
            self.drain()
            return message
        return None

    def drain(self) -> None:
        for row in self.ring.take():
            self.sink.row(row[0], row[1:])


def _supervise(child: _Child, sink, progress, stop_request, step_timeout):
    """Write the child's rows, pass on progress and signals, watch its FMI calls, until its
    last reply. (reply or None, a failure of this side or None)."""
    forwarded = None   # the signal passed on to the child
    rows = _Rows(child.ring, sink, progress)
    watched = 0.0
    while True:
        try:
            while child.replies.poll(DRAIN_S):
                reply = rows.message(child.replies.recv())
                if reply is not None:
                    return reply, None
            rows.drain()
        except (EOFError, OSError):
            rows.drain()
            return None, None   # the child died
        except KeyboardInterrupt:   # no handler of ours (a notebook): pass it on
            forwarded = forwarded or _forward(child, "SIGINT")
            continue
        except OrchestratorError as error:   # the sink cannot write (a full disk)
            child.process.kill()
            return None, error
        now = time.monotonic()
        if now - watched < POLL_S:
            continue
        watched = now
        asked = getattr(stop_request, "signal_name", None)
        if asked and not forwarded:
            forwarded = _forward(child, asked)
        verdict = expiry(child.record.call, step_timeout, forwarded)
        if verdict is not None:
            child.process.kill()
            rows.drain()
            return None, (SimulationError if verdict[1] == 3 else RunInterrupted)(verdict[0])


def _forward(child: _Child, signal_name: str) -> str:
    try:
        child.process.send_signal(getattr(signal, signal_name))
    except (ProcessLookupError, OSError):
        pass
    return signal_name
