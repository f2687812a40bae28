"""Runs in worker processes, for `compare` and `reproduce`.

Each run gets a spawned process of its own (max_tasks_per_child=1): loading and freeing
pythonfmu FMUs again and again in one process is fragile, and a fresh process also keeps the
runs independent of one another.

Signals: Ctrl-C in a terminal reaches every process of the group, workers included, at any
moment of their life (while Python starts, while it imports, while it waits for work). So
SIGINT and SIGTERM are blocked while the workers are started (a spawned process inherits the
mask), and each worker unblocks them only after installing its stop request (`stop_request()`):
a signal that came early is delivered then, and from then on it asks the run to stop between
two steps. A worker never raises KeyboardInterrupt, so it never prints a traceback.
"""
import multiprocessing
import signal
from multiprocessing import resource_tracker
from concurrent.futures import ProcessPoolExecutor, as_completed

from ..core.errors import OrchestratorError
from ..core.master import StopRequest

_STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM}
_stop_request: StopRequest | None = None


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


def run_each(function, items: list, workers: int, *, label, status, log) -> tuple[list, bool]:
    """function(item) for every item in `workers` processes; returns the results in the
    items' order and whether Ctrl-C interrupted the runs.

    Each result is logged as it arrives: "[done/total] label(item)status(result)". Bad input
    raised by a run (an OrchestratorError) stops everything, its message prefixed with the
    run's label. On Ctrl-C the runs not started are cancelled and the running ones end (they
    are interrupted too when the signal reached the process group); a result that still came
    is kept, the others are None."""
    results = [None] * len(items)
    interrupted = False
    context = multiprocessing.get_context("spawn")
    # blocked while the pool's processes and its manager thread (which starts the later
    # workers, and keeps this mask) are created; see the module's docstring. The resource
    # tracker first: starting it unblocks both signals in this thread.
    resource_tracker.ensure_running()
    previous_mask = signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)
    with ProcessPoolExecutor(max_workers=max(1, min(workers, len(items))), mp_context=context,
                             max_tasks_per_child=1, initializer=_start_worker) as pool:
        try:
            futures = {pool.submit(function, item): index for index, item in enumerate(items)}
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, previous_mask)
        try:
            for done, future in enumerate(as_completed(futures), start=1):
                index = futures[future]
                try:
                    results[index] = future.result()
                except OrchestratorError as error:
                    raise OrchestratorError(f"{label(items[index])}: {error}") from None
                log(f"  [{done:3d}/{len(items)}] {label(items[index])}"
                    f"{status(results[index])}")
        except KeyboardInterrupt:
            log("  interrupted: cancelling the runs not started")
            interrupted = True
            for future in futures:
                future.cancel()
    for future, index in futures.items():   # after an interrupt: what ended after all
        if results[index] is None and future.done() and not future.cancelled() \
                and future.exception() is None:
            results[index] = future.result()
    return results, interrupted
