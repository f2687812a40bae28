"""The child process of a supervised run (core/supervisor.py): it runs the master and writes
the results, flushing every row, while its supervisor watches.

`python -m orchestrator.core.run_host REQUESTS REPLIES LIFELINE RECORD`: three inherited file
descriptors and the call record's file. It receives one job (system, parameter values,
settings, output folder, isolated components), runs it, replies ("done", error or None,
results path) and ends. Ctrl-C, SIGTERM and SIGHUP ask its master to stop between steps;
when the supervisor is gone the lifeline reads end-of-file and this process ends at once.
"""
import signal
import sys
import time
from multiprocessing.connection import Connection
from pathlib import Path

from . import master, results
from .children import exit_child, portable, watch_lifeline
from .errors import OrchestratorError, SimulationError
from .supervisor import CallRecord

PROGRESS_INTERVAL_S = 0.1   # at most this often a progress message
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class _Progress:
    """Passes the master's progress on, at most every PROGRESS_INTERVAL_S."""

    def __init__(self, replies: Connection):
        self.replies = replies
        self.sent = 0.0

    def __call__(self, done: int, total: int, time_s: float) -> None:
        now = time.monotonic()
        if done == total or now - self.sent > PROGRESS_INTERVAL_S:
            self.sent = now
            self.replies.send(("progress", done, total, time_s))


def run_job(job, record: CallRecord, replies: Connection, stop_request) -> tuple:
    """Run the master, recording as `recording` says; (error fields or None, results path
    or None)."""
    system, values, settings, folder, recording, stale_files, isolated = job
    failure, reached_stop, path = None, False, None
    writer = None
    try:
        sink = results.CsvWriter(Path(folder), flush_seconds=0.0,   # every row on disk
                                 stale_files=stale_files)
        writer = results.Recorder(sink, recording, settings.step_size, settings.step_count())
        master.run(system, values, settings, writer, progress=_Progress(replies),
                   stop_request=stop_request, watchdog=record, isolated=set(isolated))
        reached_stop = True
    except OrchestratorError as error:
        failure = error
    except Exception as error:   # noqa: BLE001 - whatever it is, the run did not end
        failure = SimulationError(f"the run stopped on an unexpected {type(error).__name__}: "
                                  f"{error}", file=system.archive)
    finally:
        if writer is not None:
            try:
                path = writer.close(complete=reached_stop and failure is None)
            except OrchestratorError as error:
                failure = failure or error
                path = sink.path
    error = None if failure is None else (type(failure).__name__, failure.message, failure.file,
                                          failure.element, portable(failure.value))
    return error, None if path is None else str(path)


def main(argv: list[str]) -> int:
    requests_fd, replies_fd, lifeline_fd = (int(a) for a in argv[1:4])
    stop_request = master.StopRequest()
    for signum in STOP_SIGNALS:
        signal.signal(signum, stop_request)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)   # blocked by the supervisor
    watch_lifeline(lifeline_fd)
    requests = Connection(requests_fd, writable=False)
    replies = Connection(replies_fd, readable=False)
    record = CallRecord(Path(argv[4]))
    job = requests.recv()
    error, path = run_job(job, record, replies, stop_request)
    replies.send(("done", error, path))
    return 0


if __name__ == "__main__":
    exit_child(main(sys.argv))
