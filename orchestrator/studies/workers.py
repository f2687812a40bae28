"""Runs in worker processes, for `compare` and `reproduce`.

Each run gets a spawned process of its own, started here and reaped here: loading and freeing
pythonfmu FMUs again and again in one process is fragile, a fresh process keeps the runs
independent of one another, and a worker that dies (a crashing FMU) is seen at once and named,
with its exit code, while the other runs go on. (concurrent.futures' ProcessPoolExecutor with
max_tasks_per_child=1 was used before: on CPython 3.11 its manager thread can spin forever
after a worker exits, and `reproduce` then never ended.)

Signals: Ctrl-C in a terminal reaches every process of the group, workers included, at any
moment of their life (while Python starts, while it imports, while it waits for work). So
SIGINT and SIGTERM are blocked while the workers are started (a spawned process inherits the
mask), and each worker unblocks them only after installing its stop request (`stop_request()`):
a signal that came early is delivered then, and from then on it asks the run to stop between
two steps. A worker never raises KeyboardInterrupt, so it never prints a traceback.
"""
import multiprocessing
import os
import signal
from dataclasses import dataclass
from multiprocessing import resource_tracker
from multiprocessing.connection import wait

from ..core.errors import OrchestratorError, ParameterError
from ..core.master import StopRequest

_STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}
_stop_request: StopRequest | None = None


def check_worker_count(workers: int) -> None:
    """Refuse a worker count below 1 (the --workers option of compare and reproduce)."""
    if workers < 1:
        raise ParameterError("must be >= 1", element="--workers", value=workers)


def _start_worker() -> None:
    """The worker's first act: a stop request for SIGINT and SIGTERM, then unblock them."""
    global _stop_request
    _stop_request = StopRequest()
    for signum in _STOP_SIGNALS:
        signal.signal(signum, _stop_request)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, _STOP_SIGNALS)


def stop_request() -> StopRequest:
    """This worker's stop request (set by SIGINT or SIGTERM); a new one outside a worker."""
    return _stop_request if _stop_request is not None else StopRequest()


def _worker(function, item, channel) -> None:
    """The body of a worker process: its signals, the run, and its outcome sent back."""
    _start_worker()
    try:
        outcome = ("result", function(item))
    except OrchestratorError as error:   # bad input: the parent stops everything
        outcome = ("bad input", error)
    try:
        channel.send(outcome)
    except OSError:
        pass   # the parent stopped waiting (a second Ctrl-C): nobody to tell
    finally:
        channel.close()


@dataclass
class _Running:
    index: int
    process: multiprocessing.process.BaseProcess
    channel: object   # the parent's end of the worker's pipe


def _died(process) -> str:
    code = process.exitcode
    if code is not None and code < 0:
        return f"its worker process died of {signal.Signals(-code).name}"
    return f"its worker process ended with exit code {code} before it reported"


def _start(context, function, items, index) -> _Running:
    """Start one worker (SIGINT and SIGTERM blocked meanwhile; see the module docstring)."""
    reader, writer = context.Pipe(duplex=False)
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)
    try:
        process = context.Process(target=_worker, args=(function, items[index], writer),
                                  daemon=True)
        process.start()
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)
    writer.close()
    return _Running(index, process, reader)


def _collect(running: _Running):
    """(outcome kind, value) of a worker that is ready, and reap it."""
    try:
        kind, value = running.channel.recv()
    except (EOFError, OSError):   # the pipe closed with nothing in it: the worker died
        kind, value = "died", None
    running.process.join()
    running.channel.close()
    return kind, value if kind != "died" else _died(running.process)


_POLL_S = 0.2   # how soon a signal is acted on while the workers run


class _SignalCount:
    """While the runs go on, SIGINT, SIGTERM and SIGHUP are counted here instead of raising
    KeyboardInterrupt wherever the parent happens to be (starting a worker, reading a result):
    the first cancels what has not started, the second ends the running workers."""

    def __init__(self):
        self.count = 0
        self._previous = {signum: signal.signal(signum, self._count) for signum in _STOP_SIGNALS}

    def _count(self, _signum, _frame) -> None:
        self.count += 1

    def restore(self) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)


def run_each(function, items: list, workers: int, *, label, status, log) -> tuple[list, bool]:
    """function(item) for every item in `workers` processes; returns the results in the
    items' order and whether Ctrl-C (or SIGTERM) interrupted the runs.

    Each result is logged as it arrives: "[done/total] label(item)status(result)". Bad input
    raised by a run (an OrchestratorError) stops everything, its message prefixed with the
    run's label. A run whose worker dies is logged with its exit code and left None. On Ctrl-C
    the runs not started are cancelled and the running ones are asked to stop (SIGINT, which
    they take as a stop request between two steps); what they still send is kept."""
    context = multiprocessing.get_context("spawn")
    resource_tracker.ensure_running()   # starting it later would unblock the signals
    results = [None] * len(items)
    waiting, running, done, cancelled = list(range(len(items))), {}, 0, False
    signals = _SignalCount()
    try:
        while waiting or running:
            if signals.count and not cancelled:
                log("  interrupted: cancelling the runs not started")
                waiting, cancelled = [], True
                for worker in running.values():   # as Ctrl-C in a terminal would
                    if worker.process.is_alive():
                        os.kill(worker.process.pid, signal.SIGINT)
            if signals.count > 1:   # a second one: stop now (the finally below ends them)
                log("  interrupted again: ending the running workers")
                break
            while waiting and len(running) < max(1, workers):
                started = _start(context, function, items, waiting.pop(0))
                running[started.channel] = started
            ready = wait(list(running), timeout=_POLL_S)
            for channel in ready:
                worker = running.pop(channel)
                kind, value = _collect(worker)
                done += 1
                name = label(items[worker.index])
                if kind == "bad input":
                    raise OrchestratorError(f"{name}: {value}") from None
                if kind == "died":
                    log(f"  [{done:3d}/{len(items)}] {name}: FAILED ({value})")
                    continue
                results[worker.index] = value
                log(f"  [{done:3d}/{len(items)}] {name}{status(value)}")
    finally:
        signals.restore()
        for worker in running.values():   # bad input or a second Ctrl-C: end the others
            worker.process.kill()
            worker.process.join()
    return results, signals.count > 0
