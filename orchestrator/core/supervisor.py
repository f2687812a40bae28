"""A run's master in a child process that this process supervises (core/run_host.py), so that
nothing an FMU does can end the run without a word: an FMU that crashes (a segmentation fault,
`os._exit`, killing its process), hangs, or ignores a signal takes down at most the child. This
process then says which component, in which FMI call and at what simulated time, keeps every
row (the child flushes each row as it is written), writes the summary and removes what the
child left in the temporary folder.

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
import subprocess
import sys
import tempfile
from multiprocessing.connection import Connection
from pathlib import Path
from typing import NamedTuple

from . import results, scratch
from .children import child_environment, end_child, how_it_ended
from .errors import (InitializationRefused, OrchestratorError, OutputError, ParameterError,
                     RunInterrupted, SimulationError, SspError)
from .watchdog import POLL_S, expiry

RECORD_BYTES = 1 << 16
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

    _SEQUENCE = struct.Struct("<Q")
    _BODY = struct.Struct("<BxxxiiIdd")   # active, what, component, table bytes, time, start
    _TABLE = _SEQUENCE.size + _BODY.size

    def __init__(self, path: Path, create: bool = False):
        with open(path, "w+b" if create else "r+b") as file:
            if create:
                file.truncate(RECORD_BYTES)
            self._map = mmap.mmap(file.fileno(), RECORD_BYTES)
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
            before = self._SEQUENCE.unpack_from(self._map)[0]
            body = self._BODY.unpack_from(self._map, self._SEQUENCE.size)
            if before % 2 == 0 and self._SEQUENCE.unpack_from(self._map)[0] == before:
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
        self._SEQUENCE.pack_into(self._map, 0, self._sequence)   # odd: being written
        self._BODY.pack_into(self._map, self._SEQUENCE.size, *body)
        self._sequence += 1
        self._SEQUENCE.pack_into(self._map, 0, self._sequence)

    def close(self) -> None:
        self._map.close()


class Outcome(NamedTuple):
    """How the child's run ended."""
    failure: OrchestratorError | None   # None: it reached the stop time
    path: Path | None                   # the results file, under the name it deserves


class _Child:
    """The child process, its pipes and its call record."""

    def __init__(self, record_path: Path):
        requests_read, requests_write = os.pipe()
        replies_read, replies_write = os.pipe()
        lifeline_read, self.lifeline = os.pipe()
        fds = (requests_read, replies_write, lifeline_read)
        self.record = CallRecord(record_path, create=True)
        # Signals wait until the child has its handlers (it unblocks them): one that came
        # while it imports would end it with a traceback, not stop it between steps.
        blocked = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
        try:
            self.process = subprocess.Popen(
                [sys.executable, "-m", "orchestrator.core.run_host", *map(str, fds),
                 str(record_path)], pass_fds=fds, env=child_environment())
        except OSError as error:
            for fd in (*fds, requests_write, replies_read, self.lifeline):
                os.close(fd)
            raise SimulationError(f"cannot start the run's process: {error}") from None
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
            for fd in fds:
                try:
                    os.close(fd)
                except OSError:
                    pass
        self.requests = Connection(requests_write, readable=False)
        self.replies = Connection(replies_read, writable=False)

    def end(self) -> int:
        """Close everything; the child ends at once if it is still there. Its exit status."""
        for connection in (self.requests, self.replies):
            connection.close()
        code = end_child(self.process, self.lifeline)
        scratch.remove_of(self.process.pid)
        self.record.close()
        return code


def run_supervised(system, values, settings, folder: Path, *, recording, stale_files=(),
                   isolated=(), progress=None, stop_request=None,
                   step_timeout=None) -> Outcome:
    """Run the master in a child process writing into `folder` (locked by the caller);
    see the module docstring."""
    record_dir = Path(tempfile.mkdtemp(prefix=f"{scratch.PREFIX}record_{os.getpid()}_"))
    try:
        child = _Child(record_dir / "call")
        try:
            child.requests.send((system, values, settings, str(folder), recording,
                                 tuple(stale_files), sorted(isolated)))
            reply, verdict = _supervise(child, progress, stop_request, step_timeout)
            last_call = child.record.read(whole_only=False)
        finally:
            code = child.end()
    finally:
        shutil.rmtree(record_dir, ignore_errors=True)
    if reply is not None:
        return _outcome_of(reply)
    partial = folder / results.INCOMPLETE_NAME
    results.trim_partial_row(partial)
    path = partial if partial.exists() else None
    if verdict is not None:
        return Outcome(SimulationError(verdict[0]) if verdict[1] == 3 else
                       RunInterrupted(verdict[0]), path)
    return Outcome(_crash_error(last_call, code), path)


def _crash_error(call, code: int) -> SimulationError:
    if call is None:
        return SimulationError(f"the run's process ended unexpectedly ({how_it_ended(code)}), "
                               f"outside any FMI call")
    what, component, time_s, _ = call
    when = "" if time_s is None else f" at t = {time_s:.9g} s"
    return SimulationError(f"{component}: {what}{when}: the run's process ended "
                           f"({how_it_ended(code)}): the FMU crashed")


def _outcome_of(reply) -> Outcome:
    _, error, path = reply
    failure = None
    if error is not None:
        kind, message, file, element, value = error
        failure = ERROR_CLASSES.get(kind, SimulationError)(message, file=file, element=element,
                                                           value=value)
    return Outcome(failure, None if path is None else Path(path))


def _supervise(child: _Child, progress, stop_request, step_timeout):
    """Wait for the child's reply, passing on progress and signals and watching its FMI
    calls. (reply or None, watchdog verdict or None)."""
    forwarded = None   # the signal passed on to the child
    while True:
        try:
            if child.replies.poll(POLL_S):
                message = child.replies.recv()
                if message[0] == "progress":
                    if progress is not None:
                        progress(*message[1:])
                    continue
                return message, None
        except (EOFError, OSError):
            return None, None   # the child died
        except KeyboardInterrupt:   # no handler of ours (a notebook): pass it on
            forwarded = forwarded or _forward(child, "SIGINT")
            continue
        asked = getattr(stop_request, "signal_name", None)
        if asked and not forwarded:
            forwarded = _forward(child, asked)
        verdict = expiry(child.record.call, step_timeout, forwarded)
        if verdict is not None:
            child.process.kill()
            return None, verdict


def _forward(child: _Child, signal_name: str) -> str:
    try:
        child.process.send_signal(getattr(signal, signal_name))
    except (ProcessLookupError, OSError):
        pass
    return signal_name
