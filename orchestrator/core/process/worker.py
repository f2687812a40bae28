"""The child process of a supervised run (core/process/supervisor.py): it runs the master and
sends each row to its supervisor, which writes them, while it watches.

`python -m orchestrator.core.process.worker REQUESTS REPLIES LIFELINE`: three inherited file
descriptors. It receives a job (worker_handle.Job: system, parameter values, settings,
recording, isolated components, the paths of the job's call record and rows' ring), opens the
two files, runs it, sends its rows and progress, replies ("done", error or None, whether it
can serve another job) and ends; a job that asks to keep the process (a campaign's,
process/warm.py) has it wait for the next one instead, if its run reached its stop time and
left no thread behind. It ends at once if its requests end before a job comes (a child
started early that no run took), and when they end after its last job. Ctrl-C, SIGTERM and
SIGHUP ask its master to stop between steps; when the supervisor is gone the lifeline reads
end-of-file and this process ends at once.
"""
import importlib
import shutil
import signal
import sys
import threading
import time
from pathlib import Path

from .. import master, results, scratch, timeline
from ..cells import EXACT_KINDS
from ..errors import InternalError, OrchestratorError
from ..modeldescription import described, take_described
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
    take_described(job.descriptions)   # read and checked by the supervisor: not read again
    settings = job.settings
    try:
        writer = results.Recorder(RowPipe(replies, ring), job.recording, settings.step_size,
                                  settings.step_count())
        outcome = master.run(job.system, job.values, settings, writer,
                             progress=_Progress(replies), stop_request=stop_request,
                             watchdog=record,
                             instance_classes=isolation.instance_classes(job.isolated),
                             unzip_root=unzip_root)
        return None, outcome.early_end
    except OrchestratorError as error:
        failure = error
    except Exception as error:   # noqa: BLE001 - whatever it is, the run did not end
        failure = InternalError(f"the run stopped on an unexpected {type(error).__name__}: "
                                f"{error}", file=job.system.archive)
    return (type(failure).__name__, failure.message, failure.file, failure.element,
            portable(failure.value)), None


class _Unpacked:
    """Where this process unpacks its jobs' FMUs: for a job that keeps the process, a folder
    per set of FMU files (by component, path, time of change and size), kept while the
    process lives, so that a job of the same FMUs loads the same libraries from the same
    paths (core/fmu.unpack finds them unpacked there); else a folder of the job's own."""

    def __init__(self):
        self.root = None
        self.folders: dict[tuple, Path] = {}

    def folder_for(self, job) -> Path:
        if not job.keep:
            return scratch.make_folder("fmus")
        if self.root is None:
            self.root = scratch.make_folder("fmus")
        key = tuple(sorted((name, *next(iter(described([component.fmu_path]))))
                           for name, component in job.system.components.items()))
        return self.folders.setdefault(key, self.root / str(len(self.folders)))

    def remove(self) -> None:
        if self.root is not None:
            shutil.rmtree(self.root, ignore_errors=True)


def serve(job, replies: MessagePipe, stop_request, unpacked: _Unpacked) -> int | None:
    """Run one job and reply ("done", the error's fields or None, the master.EarlyEnd or
    None, whether this process serves another); None if it does (only if the job asked to
    keep it, its run reached the stop time, every FMU terminated and freed, and it left no
    thread of its own behind, an FMU's still running), else the process's exit status."""
    threads = threading.active_count()
    unzip_root = unpacked.folder_for(job)
    record, ring = CallRecord(Path(job.record_path)), RowRing(Path(job.ring_path))
    error, early_end = run_job(job, record, ring, replies, stop_request, unzip_root)
    reusable = job.keep and error is None and early_end is None \
        and threading.active_count() == threads
    try:
        replies.send(("done", error, early_end, reusable))
    except OSError:   # the supervisor is gone (ended, killed): no one left to tell
        return ORPHANED_EXIT
    finally:
        record.close()
        ring.close()
        if not job.keep:   # removed once the reply is sent: while the supervisor writes
            shutil.rmtree(unzip_root, ignore_errors=True)   # the last rows
    return None if reusable else 0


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
    warm_up_while_waiting(requests)   # started before its run (worker_handle.start_early)
    unpacked, served = _Unpacked(), 0
    try:
        while True:
            try:
                job = requests.recv()
                timeline.mark("job received")
            except EOFError:   # no run took this process, or no more runs come
                return 0 if served else ORPHANED_EXIT
            served += 1
            status = serve(job, replies, stop_request, unpacked)
            if status is not None:
                return status   # what is left: WorkerHandle.end
    finally:
        unpacked.remove()


if __name__ == "__main__":
    exit_child(main(sys.argv))
