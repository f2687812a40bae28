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

from .. import scratch
from ..errors import SimulationError
from .lifecycle import STOP_SIGNALS, end_child, start_child


class WorkerHandle:
    """The child process, its pipes, its call record and its rows' ring (in a folder of
    their own). The child opens the two files once it has its job, so that it can start
    before they exist (start_early)."""

    def __init__(self):
        self.folder = scratch.make_folder("record")
        self.record = self.ring = None
        self.ended = False
        # Signals wait until the child has its handlers (it unblocks them): one that came
        # while it imports would end it with a traceback, not stop it between steps.
        blocked = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
        try:
            child = start_child("orchestrator.core.process.worker", str(self.folder / "call"),
                                str(self.folder / "rows"))
        except OSError as error:
            shutil.rmtree(self.folder, ignore_errors=True)
            raise SimulationError(f"cannot start the run's process: {error}") from None
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
        self.process, self.requests, self.replies, self.lifeline = child

    def open_files(self) -> None:
        """Make the call record and the ring, before the job is sent. (Imported here: the
        ring needs numpy, which the module must not import, see its docstring.)"""
        from .row_ring import RowRing
        from .watchdog import CallRecord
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
