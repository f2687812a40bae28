"""A run's master in a child process that this process supervises (core/process/worker.py), so that
nothing an FMU does can end the run without a word: an FMU that crashes (a segmentation fault,
`os._exit`, killing its process), hangs, or ignores a signal takes down at most the child. This
process then says which component, in which FMI call and at what simulated time, keeps every
row, writes the summary and removes what the child left in the temporary folder.

The child writes each row as binary numbers into a ring in a mapped file (core/process/row_ring.py,
no system call per row); this process takes them as they come and formats and writes them
(the CSV, or the table in memory) while the child computes on, so that the text of the
results costs the master little, and a row written survives a crash of the child. It wakes
as seldom as the rows' rate allows (_Rows.wait_s): the CPU it takes is the second core's,
which a campaign's other run needs.

The child publishes the FMI call under way in a small file mapped into both processes
(`CallRecord`), written at every call without a system call; this process polls it as
core/process/watchdog.py polls an in-process run, with the same step timeout and signal grace. A
signal this process receives (Ctrl-C, SIGTERM, SIGHUP) is passed on to the child, whose master
stops between two steps as it would in this process. Progress comes back as messages.
"""
import signal
import time
from pathlib import Path
from typing import NamedTuple

from .. import lazy, timeline
from ..errors import (InitializationRefused, InternalError, OrchestratorError, OutputError,
                      ParameterError, RunInterrupted, SimulationError, SspError)
from ..modeldescription import described
from .lifecycle import how_it_ended
from .row_ring import RowRing
from .watchdog import POLL_S, SIGNAL_GRACE_S, expiry
from .worker_handle import Job, WorkerHandle

DRAIN_S = 0.005        # the shortest wait between two takes of the rows written
TAKE_ROWS = 512        # and how many at a time
# The rows let pile up between two takes: for a file, few (the fewer left to format when
# the child is done, the sooner the file is whole: 64 rows of 61 columns, 3 to 5 ms);
# for a table in memory, a quarter of the ring (taken in one copy, and far from full).
FILE_BATCH_ROWS = 64
MEMORY_BATCH_FRACTION = 0.25
# The error classes a child's failure can be rebuilt as (by name; anything else: a run error).
ERROR_CLASSES = {cls.__name__: cls for cls in (
    InitializationRefused, InternalError, OrchestratorError, OutputError, ParameterError,
    RunInterrupted, SimulationError, SspError)}


class Outcome(NamedTuple):
    """How the child's run ended."""
    failure: OrchestratorError | None   # None: it reached the stop time
    path: Path | None                   # the results file (the sink's), under its due name
    early_end: object = None            # master.EarlyEnd: an FMU asked to end the run there
    kept: WorkerHandle | None = None    # the child, waiting for another job (keep_child)


def run_supervised(system, values, settings, sink, *, recording, isolated=(), progress=None,
                   stop_request=None, step_timeout=None, child=None,
                   meanwhile=None, keep_child=False) -> Outcome:
    """Run the master in a child process (`child`, from worker_handle.start_early, or a new
    one); the rows it sends are written to `sink` (a results.CsvWriter in a folder the caller
    has locked, or a MemoryTable) here, while the child computes the next ones. See the
    module docstring. `meanwhile()`, if given, is called once the job is handed over, while
    the child loads the FMUs: what the caller needs only after the run, done off its start.
    With `keep_child`, a child whose run reached its stop time and that says it is as fit
    for another as a fresh one (process/worker.serve) is not ended but waits for its next
    job (`Outcome.kept`, the child's handle); any other is ended, as every child is without
    it."""
    failure = reply = None
    child = child or WorkerHandle()
    kept = False
    try:
        record_path, ring_path = child.open_files()
        job = Job(system, values, settings, recording, sorted(isolated),
                  described(c.fmu_path for c in system.components.values()),
                  record_path, ring_path, keep_child)
        try:
            child.requests.send(job)
            timeline.mark("job sent")
            sent = True
        except OSError:   # it died before its job (it started early): told as a crash
            sent = False
        # numpy, which the sinks that write the rows need, is imported now, while the child
        # loads its FMUs: imported once the first rows came, the ring would fill meanwhile
        lazy.load("numpy")
        if meanwhile is not None:
            meanwhile()
        if sent:
            reply, failure = _supervise(child, sink, progress, stop_request, step_timeout)
        last_call = child.record.read(whole_only=False)
        kept = keep_child and failure is None and reply is not None and reply[1] is None \
            and len(reply) > 3 and reply[3]
    finally:
        code = child.close_files() if kept else child.end()
    early_end = None
    if reply is not None:
        failure = _failure_of(reply)
        early_end = reply[2] if len(reply) > 2 else None
    elif failure is None:
        failure = _crash_error(last_call, code)
    return Outcome(failure, sink.close(complete=failure is None), early_end,
                   child if kept else None)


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
    """The child's messages (start, progress, done; a row with texts or 64-bit integers)
    and its rows (in the ring), written to the sink here."""

    def __init__(self, ring: RowRing, sink, progress):
        self.ring = ring
        self.sink = sink
        self.progress = progress
        self._in_bulk = getattr(sink, "rows_block", None)   # a MemoryTable: no Python floats
        self._since, self._rows_since = time.monotonic(), 0   # the rate's measurement
        self._rate = None   # rows a second, lately (None: not known yet, the rows start)

    def wait_s(self) -> float:
        """How long to wait for a message before taking the rows again: the time a batch
        takes to come at the rate rows came lately, within DRAIN_S .. POLL_S (a slow run's
        supervisor wakes seldom, a fast one's often enough that the ring never fills)."""
        if not self._rate:   # not known yet: as often as may be; no rows lately: seldom
            return DRAIN_S if self._rate is None else POLL_S
        batch = MEMORY_BATCH_FRACTION * self.ring.capacity if self._in_bulk is not None \
            else FILE_BATCH_ROWS
        return min(POLL_S, max(DRAIN_S, batch / self._rate))

    def message(self, message):
        """Handle one message; the child's last reply ("done", ...) when it is one."""
        kind = message[0]
        if kind == "start":
            columns, units, kinds = message[1:]
            self.ring.set_width(1 + len(columns))
            self.sink.start(columns, units, kinds)
            self._since, self._rows_since, self._rate = time.monotonic(), 0, None
        elif kind == "row":   # a row of Strings, Binaries or 64-bit integers, whole
            self.drain()
            self.sink.row(message[1], message[2])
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
        self._measure_rate(left)
        while left > 0:
            if self._in_bulk is not None:
                block = self.ring.take_block(min(left, TAKE_ROWS))
                left -= len(block)
                self._in_bulk(block)
                continue
            rows = self.ring.take(min(left, TAKE_ROWS))
            left -= len(rows)
            for row in rows:
                self.sink.row(row[0], row[1:])

    def _measure_rate(self, pending: int) -> None:
        now = time.monotonic()
        self._rows_since += pending
        if now - self._since >= DRAIN_S:   # takes close together tell the rate together
            self._rate = self._rows_since / (now - self._since)
            self._since, self._rows_since = now, 0


def _supervise(child: WorkerHandle, sink, progress, stop_request, step_timeout):
    """Write the child's rows, pass on progress and signals, watch its FMI calls, until its
    last reply. (reply or None, a failure of this side or None)."""
    forwarded = None   # the signal passed on to the child
    rows = _Rows(child.ring, sink, progress)
    stopwatch = _Stopwatch(child.process.pid)
    watched = 0.0
    while True:
        try:
            while child.replies.poll(rows.wait_s()):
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
        call = child.record.call
        stopped_s = stopwatch.stopped_for(now)
        verdict = expiry(call, step_timeout, forwarded) if not stopped_s else \
            _stopped_verdict(child.process.pid, stopped_s, call, step_timeout, forwarded)
        if verdict is not None:
            child.process.kill()
            rows.drain()
            return None, (SimulationError if verdict[1] == 3 else RunInterrupted)(verdict[0])


class _Stopwatch:
    """How long the child has been stopped (SIGSTOP, SIGTSTP, a debugger), as /proc shows its
    state: a stopped process runs no FMU, so its silence is not an FMU's hang."""

    def __init__(self, pid: int):
        self.stat = Path(f"/proc/{pid}/stat")
        self.since = None

    def stopped_for(self, now: float) -> float:
        """Seconds it has been seen stopped (0.0: it is not stopped)."""
        try:   # "pid (name) state ...": the name may hold spaces and parentheses
            state = self.stat.read_text().rsplit(")", 1)[1].split()[0]
        except (OSError, IndexError):
            state = "?"   # gone, or no /proc: its end is told otherwise
        if state not in ("T", "t"):
            self.since = None
            return 0.0
        self.since = self.since if self.since is not None else now
        return max(now - self.since, 1e-9)


def _stopped_verdict(pid: int, stopped_s: float, call, step_timeout, forwarded):
    """(reason, exit code) to end a run whose child has been stopped for `stopped_s`: past
    the step timeout (or past the grace after a signal, which it cannot act on), it is the
    run's process that stopped responding, not an FMU; else None."""
    where = ""
    if call is not None:
        what, component, time_s, _started = call
        where = f", while {component} was inside {what}" + \
            ("" if time_s is None else f" at t = {time_s:.9g} s")
    stopped = (f"the run's process (pid {pid}) stopped responding: it has been stopped (by "
               f"SIGSTOP or a debugger) for {stopped_s:.3g} s{where}")
    if forwarded and stopped_s > SIGNAL_GRACE_S:
        return f"interrupted by {forwarded}: {stopped}", 130
    if step_timeout and stopped_s > step_timeout:
        return f"{stopped}, more than the step timeout of {step_timeout:g} s", 3
    return None


def _forward(child: WorkerHandle, signal_name: str) -> str:
    try:
        child.process.send_signal(getattr(signal, signal_name))
    except (ProcessLookupError, OSError):
        pass
    return signal_name
