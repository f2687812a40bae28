"""The supervisor's handle on its run's worker process (process/worker.py): the worker's
pipes, its call record and its rows' ring, in a folder of its own; started when its run comes
or before (start_early, start_spare), ended whatever happened.

This module imports little (no numpy, no fmpy), so that `orchestrator simulate` can start its
run's child before anything else (orchestrator/launch.py): the child's start-up, a fresh
Python importing the core (about 0.1 s; it needs neither numpy nor fmpy), then overlaps the
command's own.
"""
import atexit
import shutil
import signal
from typing import NamedTuple

from .. import scratch
from ..errors import SimulationError
from .lifecycle import STOP_SIGNALS, end_child, start_child


class Job(NamedTuple):
    """What the worker runs: the master's system, values, settings and recording, the
    components isolated, the modelDescriptions the supervisor read (modeldescription.
    described), the paths of the job's call record and ring, and whether the worker waits
    for another job after this one (a campaign's kept run process, process/warm.py)."""
    system: object
    values: list
    settings: object
    recording: object
    isolated: list
    descriptions: dict
    record_path: str
    ring_path: str
    keep: bool = False


class WorkerHandle:
    """The child process, its pipes, its call record and its rows' ring (in a folder of
    their own). The child opens the two files once it has its job, so that it can start
    before they exist (start_early)."""

    def __init__(self):
        self.folder = scratch.make_folder("record")
        self.record = self.ring = None
        self.ended = False
        self.jobs = 0       # the jobs sent to it (a kept worker serves several, warm.py)
        self.kept = False   # kept by a warm.WarmRuns for its next run
        # Signals wait until the child has its handlers (it unblocks them): one that came
        # while it imports would end it with a traceback, not stop it between steps.
        blocked = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
        try:
            child = start_child("orchestrator.core.process.worker")
        except OSError as error:
            shutil.rmtree(self.folder, ignore_errors=True)
            raise SimulationError(f"cannot start the run's process: {error}") from None
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
        self.process, self.requests, self.replies, self.lifeline = child

    def open_files(self) -> tuple[str, str]:
        """Make the call record and the ring of a job, before it is sent (those of the
        worker's previous job, if it had one, closed and removed first); their paths.
        (Imported here: the ring needs numpy, which the module must not import, see its
        docstring.)"""
        from .row_ring import RowRing
        from .watchdog import CallRecord
        self.close_files()
        self.jobs += 1
        paths = (self.folder / f"call-{self.jobs}", self.folder / f"rows-{self.jobs}")
        self.record = CallRecord(paths[0], create=True)
        self.ring = RowRing(paths[1], create=True)
        return str(paths[0]), str(paths[1])

    def close_files(self) -> None:
        """Close and remove the call record and the ring of the last job."""
        for mapped in (self.record, self.ring):
            if mapped is not None:
                mapped.close()
        self.record = self.ring = None
        for path in self.folder.glob("*-*"):
            path.unlink(missing_ok=True)

    def alive(self) -> bool:
        """Whether the worker still runs (a kept one waits for its next job)."""
        return not self.ended and self.process.poll() is None

    def end(self) -> int:
        """Close everything; the child ends at once if it is still there. Its exit status."""
        self.ended = True
        for connection in (self.requests, self.replies):
            connection.close()
        code = end_child(self.process, self.lifeline)
        scratch.remove_of(self.process.pid)
        self.close_files()
        shutil.rmtree(self.folder, ignore_errors=True)
        return code

    def discard(self) -> None:
        """End a child that no run took (it holds no FMU: it is killed), if it is not ended."""
        if not self.ended:
            self.process.kill()
            self.end()


_spare: list[WorkerHandle] = []   # a child started before the command's imports (start_spare)


def start_early() -> WorkerHandle:
    """A run's child started before its run, so that its start-up (a fresh Python importing
    the core, some 0.1 s) overlaps what this process does first (reading and checking
    the archive): give it to run_supervised, and `discard()` it if no run takes it. The
    command's spare (start_spare), if there is one, is this child."""
    return _spare.pop() if _spare else WorkerHandle()


def start_spare() -> None:
    """For a command that will make one supervised run (`orchestrator simulate`): start its
    child now, before this process imports what the run needs, so that the two start-ups
    overlap; the first start_early takes it, and this process's end discards it if none
    did."""
    child = WorkerHandle()
    _spare.append(child)
    atexit.register(child.discard)
