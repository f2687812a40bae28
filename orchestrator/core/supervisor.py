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
import atexit
import ctypes
import mmap
import os
import shutil
import signal
import tempfile
import time
from pathlib import Path
from typing import NamedTuple

import numpy as np

from . import scratch
from .children import end_child, how_it_ended, start_child
from .errors import (InitializationRefused, OrchestratorError, OutputError, ParameterError,
                     RunInterrupted, SimulationError, SspError)
from .modeldescription import described
from .watchdog import POLL_S, CallRecord, expiry

RING_BYTES = 1 << 20   # 1 MiB: some 2 000 rows of 61 numbers, far more than a
                       # run makes between two takes; mapped in both processes, it is in
                       # both resident sets once the ring has gone round
DRAIN_S = 0.02         # how often the supervisor takes the rows written
TAKE_ROWS = 512        # and how many at a time
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
# The error classes a child's failure can be rebuilt as (by name; anything else: a run error).
ERROR_CLASSES = {cls.__name__: cls for cls in (
    InitializationRefused, OrchestratorError, OutputError, ParameterError, RunInterrupted,
    SimulationError, SspError)}


class RowRing:
    """The run's rows, each `width` float64 numbers (time first; integers and booleans are
    exact as float64), in a ring in a mapped file: written by the child with no system call
    per row, taken by the supervisor whenever it looks (and once more after the child ended,
    however it ended). One writer, one reader: the writer publishes a row by advancing the
    count of rows written after writing it, and waits while the ring is full; the reader
    frees room by advancing the count of rows read."""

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
        self._rows = None    # the ring's rows, an array over the map
        self._capacity = 0
        self._written = 0    # the writer's own count
        self._room_seen = 0  # the writer's last look at the reader's count
        self._header = None  # the counts as a ctypes array, for the C loop

    def set_width(self, width: int) -> None:
        self._capacity = (RING_BYTES - self._COUNTS_BYTES) // (8 * width)
        self._rows = np.ndarray((self._capacity, width), dtype=np.float64, buffer=self._map,
                                offset=self._COUNTS_BYTES)

    def put(self, time_s: float, values) -> None:
        """Write one row: the time, then `values` (the writer's side)."""
        self._wait_for_room()
        row = self._rows[self._written % self._capacity]
        row[0] = time_s
        row[1:] = values
        self._written += 1
        self._counts[0] = self._written   # published once the row is whole

    def _wait_for_room(self) -> None:
        """Wait while the ring is full (the reader is behind)."""
        while self._written - self._room_seen >= self._capacity:
            self._room_seen = self._counts[1]
            if self._written - self._room_seen >= self._capacity:
                time.sleep(0.001)

    def native_view(self) -> tuple[int, int, int, int]:
        """(address of the two counts, address of the rows, capacity, width), for the step
        loop in C, which writes rows as `put` does (core/step_loop.c); `resume` after it."""
        if self._header is None:
            self._header = (ctypes.c_uint64 * 2).from_buffer(self._map)
        counts = ctypes.addressof(self._header)
        return counts, counts + self._COUNTS_BYTES, self._capacity, self._rows.shape[1]

    def resume(self) -> tuple[int, float | None]:
        """Go on from the rows the C loop wrote: how many it wrote, and the last one's time."""
        written = self._counts[0]
        added, self._written = written - self._written, written
        last = float(self._rows[(written - 1) % self._capacity][0]) if added else None
        return added, last

    def take(self, max_rows: int | None = None) -> list[list[float]]:
        """The rows written since the last take, at most `max_rows` (the reader's side)."""
        if self._rows is None:
            return []
        written, read = self._counts[0], self._counts[1]
        if max_rows is not None:
            written = min(written, read + max_rows)
        rows = self._rows[np.arange(read, written) % self._capacity].tolist()
        self._counts[1] = written   # the reader writes only its own count
        return rows

    def pending(self) -> int:
        """Rows written and not yet taken."""
        return 0 if self._rows is None else self._counts[0] - self._counts[1]

    def close(self) -> None:
        self._rows = None   # the map cannot close while an array uses it
        self._header = None
        self._counts.release()
        self._map.close()


class Outcome(NamedTuple):
    """How the child's run ended."""
    failure: OrchestratorError | None   # None: it reached the stop time
    path: Path | None                   # the results file (the sink's), under its due name


class _Child:
    """The child process, its pipes, its call record and its rows' ring (in a folder of
    their own). The child opens the two files once it has its job, so that it can start
    before they exist (start_early)."""

    def __init__(self):
        self.folder = Path(tempfile.mkdtemp(prefix=f"{scratch.PREFIX}record_{os.getpid()}_"))
        self.record = self.ring = None
        self.ended = False
        # Signals wait until the child has its handlers (it unblocks them): one that came
        # while it imports would end it with a traceback, not stop it between steps.
        blocked = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
        try:
            child = start_child("orchestrator.core.run_host", str(self.folder / "call"),
                                str(self.folder / "rows"))
        except OSError as error:
            shutil.rmtree(self.folder, ignore_errors=True)
            raise SimulationError(f"cannot start the run's process: {error}") from None
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
        self.process, self.requests, self.replies, self.lifeline = child

    def open_files(self) -> None:
        """Make the call record and the ring, before the job is sent."""
        self.record = CallRecord(self.folder / "call", create=True)
        self.ring = RowRing(self.folder / "rows", create=True)

    def end(self) -> int:
        """Close everything; the child ends at once if it is still there. Its exit status."""
        self.ended = True
        for connection in (self.requests, self.replies):
            connection.close()
        code = end_child(self.process, self.lifeline)
        scratch.remove_of(self.process.pid)
        for mapped in (self.record, self.ring):
            if mapped is not None:
                mapped.close()
        shutil.rmtree(self.folder, ignore_errors=True)
        return code

    def discard(self) -> None:
        """End a child that no run took (it holds no FMU: it is killed), if it is not ended."""
        if not self.ended:
            self.process.kill()
            self.end()


_spare: list[_Child] = []   # a child started before the command's imports (start_spare)


def start_early() -> _Child:
    """A run's child started before its run, so that its start-up (a fresh Python importing
    numpy and fmpy, some 0.2 s) overlaps what this process does first (reading and checking
    the archive): give it to run_supervised, and `discard()` it if no run takes it. The
    command's spare (start_spare), if there is one, is this child."""
    return _spare.pop() if _spare else _Child()


def start_spare() -> None:
    """For a command that will make one supervised run (`orchestrator simulate`): start its
    child now, before this process imports what the run needs, so that the two start-ups
    overlap; the first start_early takes it, and this process's end discards it if none
    did."""
    child = _Child()
    _spare.append(child)
    atexit.register(child.discard)


def run_supervised(system, values, settings, sink, *, recording, isolated=(), progress=None,
                   stop_request=None, step_timeout=None, child=None) -> Outcome:
    """Run the master in a child process (`child`, from start_early, or a new one); the rows
    it sends are written to `sink` (a results.CsvWriter in a folder the caller has locked, or
    a MemoryTable) here, while the child computes the next ones. See the module docstring."""
    failure = None
    child = child or _Child()
    try:
        child.open_files()
        job = (system, values, settings, recording, sorted(isolated),
               described(c.fmu_path for c in system.components.values()))
        try:
            child.requests.send(job)
        except OSError:   # it died before its job (it started early): told as a crash
            reply = None
        else:
            reply, failure = _supervise(child, sink, progress, stop_request, step_timeout)
        last_call = child.record.read(whole_only=False)
    finally:
        code = child.end()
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
    """The child's messages (start, progress, done) and its rows (in the ring),
    written to the sink here."""

    def __init__(self, ring: RowRing, sink, progress):
        self.ring = ring
        self.sink = sink
        self.progress = progress

    def message(self, message):
        """Handle one message; the child's last reply ("done", ...) when it is one."""
        kind = message[0]
        if kind == "start":
            columns, units, kinds = message[1:]
            self.ring.set_width(1 + len(columns))
            self.sink.start(columns, units, kinds)
        elif kind == "progress":
            self.drain()
            if self.progress is not None:
                self.progress(*message[1:])
        else:
            self.drain()
            return message
        return None

    def drain(self) -> None:
        """Write the rows the ring holds now, TAKE_ROWS at a time (as numbers, a row of 61
        columns is 1.5 kB of Python floats: a fast child that filled the ring would
        otherwise cost this process tens of MB at once)."""
        left = self.ring.pending()
        while left > 0:
            rows = self.ring.take(min(left, TAKE_ROWS))
            left -= len(rows)
            for row in rows:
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
