"""The child process of an isolated FMU (core/process/isolation.py): it hosts one FmuInstance and
answers the master's requests, one reply per request, over two pipes.

Run as `python -m orchestrator.core.process.fmu_host REQUESTS REPLIES LIFELINE` (three inherited
file descriptors). The process is in a session of its own, so a Ctrl-C at the terminal reaches only
the master, which stops between steps and then frees this FMU like any other. When the master is
gone (ended, killed), the lifeline pipe reads end-of-file and this process ends at once, even while
its FMU hangs in a call: nothing outlives the run.
"""
import sys
from pathlib import Path

from ..errors import OrchestratorError
from ..fmu import Batch, FmuInstance, StopAsked
from .lifecycle import exit_child, watch_lifeline
from .pipes import MessagePipe, portable

class Host:
    """The requests an isolated FMU answers: each method is one request of the protocol."""

    def __init__(self):
        self.fmu: FmuInstance | None = None
        self._batches: dict[tuple, Batch] = {}

    def batch(self, vtype: str, refs: list[int], count: int | None = None) -> Batch:
        key = (vtype, tuple(refs), count)
        if key not in self._batches:
            self._batches[key] = Batch(vtype, refs, self.fmu.standard, count)
        return self._batches[key]

    def open(self, name, fmu_path, unzip_root, label):
        self.fmu = FmuInstance(name, Path(fmu_path), Path(unzip_root), label=label)

    def instantiate(self):
        self.fmu.instantiate()

    def set_start_value(self, name, value):
        self.fmu.set_start_value(name, value)

    def configure(self, values):
        self.fmu.configure(values)

    def enter_initialization(self, start_time, stop_time):
        self.fmu.enter_initialization(start_time, stop_time)

    def exit_initialization(self, time):
        self.fmu.exit_initialization(time)

    def apply(self, sets, time):
        """Set values: `sets` is a list of (type, value references, values, their count)."""
        for vtype, refs, values, count in sets:
            self.fmu.set(self.batch(vtype, refs, count), values, time)

    def get(self, sets, vtype, refs, time, count=None):
        self.apply(sets, time)
        return self.fmu.get(self.batch(vtype, refs, count), time)

    def step(self, sets, time, step_size, gets):
        """The pending inputs, one doStep, then the outputs asked for: one round trip."""
        self.apply(sets, time)
        self.fmu.do_step(time, step_size)
        return [self.fmu.get(self.batch(vtype, refs, count), time + step_size)
                for vtype, refs, count in gets]

    def free(self):
        if self.fmu is not None:
            self.fmu.free()


def serve(requests: MessagePipe, replies: MessagePipe) -> None:
    """Answer requests until `free` or the master closes the pipe."""
    host = Host()
    while True:
        try:
            operation, arguments = requests.recv()
        except EOFError:
            host.free()
            return
        try:
            reply = ("ok", getattr(host, operation)(*arguments))
        except StopAsked as asked:   # not a failure: the master ends the run there
            reply = ("stop", asked.component, asked.time_s, asked.call)
        except OrchestratorError as error:
            reply = ("error", type(error).__name__, error.message, error.file, error.element,
                     portable(error.value))
        except Exception as error:  # noqa: BLE001 - reported to the master, which decides
            reply = ("error", "InternalError", f"the FMU host failed in {operation}: "
                     f"{type(error).__name__}: {error}", None, None, None)
        try:
            replies.send(reply)
        except OSError:   # the master is gone (ended, killed): no one left to answer
            host.free()
            return
        if operation == "free":
            return


def main(argv: list[str]) -> int:
    requests_fd, replies_fd, lifeline_fd = (int(a) for a in argv[1:4])
    watch_lifeline(lifeline_fd)
    serve(MessagePipe(requests_fd), MessagePipe(replies_fd))
    return 0


if __name__ == "__main__":
    exit_child(main(sys.argv))
