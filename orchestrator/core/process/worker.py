"""The child process of a supervised run (core/process/supervisor.py): it runs the master and sends
each row to its supervisor, which writes them, while it watches.

`python -m orchestrator.core.process.worker REQUESTS REPLIES LIFELINE RECORD RING`: three inherited
file descriptors, the call record's file and the rows' ring's file. It receives one job (system,
parameter values, settings, recording, isolated components), opens the two files, runs it, sends
its rows and progress, replies ("done", error or None) and ends; it ends at once if its requests
end before a job comes (a child started early that no run took). Ctrl-C, SIGTERM and SIGHUP ask its
master to stop between steps; when the supervisor is gone the lifeline reads end-of-file and this
process ends at once.
"""
import importlib
import shutil
import signal
import sys
import time
from pathlib import Path

from .. import master, results, scratch, timeline
from ..cells import EXACT_KINDS
from ..errors import InternalError, OrchestratorError
from ..modeldescription import take_described
from . import isolation
from .lifecycle import ORPHANED_EXIT, STOP_SIGNALS, exit_child, watch_lifeline
from .pipes import MessagePipe, portable
from .row_ring import RowRing
from .watchdog import CallRecord

PROGRESS_INTERVAL_S = 0.1   # at most this often a progress message
# What pythonfmu 0.7.0's Python (fmi2slave, builder, as its FMUs carry it) imports from the
# standard library, which nothing here has imported yet (measured: the modules new in
# sys.modules after pythonfmu FMUs are instantiated): imported while the job has not come,
# they are not on the run's path (about 15 ms of the three FMUs' instantiation).
PYTHONFMU_STANDARD_MODULES = ("argparse", "logging", "uuid", "xml.dom.minidom",
                              "xml.etree.ElementTree", "traceback", "string", "gettext")


class _Progress:
    """Passes the master's progress on, at most every PROGRESS_INTERVAL_S."""

    def __init__(self, replies: MessagePipe):
        self.replies = replies
        self.sent = 0.0

    def __call__(self, done: int, total: int, time_s: float) -> None:
        now = time.monotonic()
        if done == total or now - self.sent > PROGRESS_INTERVAL_S:
            self.sent = now
            self.replies.send(("progress", done, total, time_s))


class RowPipe:
    """The sink of this process's results.Recorder: each row goes, as float64 numbers, into
    the supervisor's ring (core/process/row_ring.py), which takes, formats and writes the rows
    while this process computes on; a row written there survives a crash of this process."""

    def __init__(self, replies: MessagePipe, ring: RowRing):
        self.replies = replies
        self.ring = ring
        self.rows = 0
        self.last_time = None
        self.path = None
        self.as_messages = False

    def start(self, columns: list[str], units=None, kinds=None) -> None:
        self.ring.set_width(1 + len(columns))
        self.replies.send(("start", columns, units, kinds))
        # Strings, Binaries, 64-bit integers: the rows go whole, in order, as messages
        self.as_messages = any(kind in EXACT_KINDS for kind in kinds or ())

    def row(self, time_s: float, values) -> None:
        if self.as_messages:
            self.replies.send(("row", time_s, list(values)))
        else:
            self.ring.put(time_s, values)
        self.rows += 1
        self.last_time = time_s

    def published(self, count: int, last_time: float) -> None:
        """`count` rows were put into the ring straight (the step loop in C,
        core/native_loop.py), the last at `last_time` [s]."""
        self.rows += count
        self.last_time = last_time

    def close(self, complete: bool) -> None:
        return None


def run_job(job, record: CallRecord, ring: RowRing, replies: MessagePipe, stop_request,
            unzip_root: Path) -> tuple:
    """Run the master, recording as the job says: (the error's fields or None, the
    master.EarlyEnd an FMU asked for or None)."""
    system, values, settings, recording, isolated, descriptions = job
    take_described(descriptions)   # read and checked by the supervisor: not read again
    try:
        writer = results.Recorder(RowPipe(replies, ring), recording, settings.step_size,
                                  settings.step_count())
        outcome = master.run(system, values, settings, writer, progress=_Progress(replies),
                             stop_request=stop_request, watchdog=record,
                             instance_classes=isolation.instance_classes(isolated),
                             unzip_root=unzip_root)
        return None, outcome.early_end
    except OrchestratorError as error:
        failure = error
    except Exception as error:   # noqa: BLE001 - whatever it is, the run did not end
        failure = InternalError(f"the run stopped on an unexpected {type(error).__name__}: "
                                f"{error}", file=system.archive)
    return (type(failure).__name__, failure.message, failure.file, failure.element,
            portable(failure.value)), None


def warm_up_while_waiting(requests: MessagePipe) -> None:
    """Import PYTHONFMU_STANDARD_MODULES one by one while no job has come (a job that is
    there is never kept waiting for more than one of them)."""
    for module in PYTHONFMU_STANDARD_MODULES:
        if requests.poll(0):
            return
        importlib.import_module(module)


def main(argv: list[str]) -> int:
    requests_fd, replies_fd, lifeline_fd = (int(a) for a in argv[1:4])
    timeline.mark("child imported")
    stop_request = master.StopRequest()
    for signum in STOP_SIGNALS:
        signal.signal(signum, stop_request)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)   # blocked by the parent
    watch_lifeline(lifeline_fd)
    requests = MessagePipe(requests_fd)
    replies = MessagePipe(replies_fd)
    try:   # started before its run (worker_handle.start_early): the files come with the job
        warm_up_while_waiting(requests)
        job = requests.recv()
        timeline.mark("job received")
    except EOFError:   # no run took this process
        return ORPHANED_EXIT
    record = CallRecord(Path(argv[4]))
    unzip_root = scratch.make_folder("fmus")
    outcome = run_job(job, record, RowRing(Path(argv[5])), replies, stop_request, unzip_root)
    try:
        replies.send(("done", *outcome))
    except OSError:   # the supervisor is gone (ended, killed): no one left to tell
        return ORPHANED_EXIT
    finally:   # removed once the reply is sent: while the supervisor writes the last rows
        shutil.rmtree(unzip_root, ignore_errors=True)   # (what is left: WorkerHandle.end)
    return 0


if __name__ == "__main__":
    exit_child(main(sys.argv))
