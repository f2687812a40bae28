"""Campaigns: many runs of SSP archives on a Dask cluster, stored as they finish, resumable.

A campaign is a plan of runs (`PlannedRun`: an archive, the settings a task needs, the
campaign's own columns). Each run is keyed by a hash of its archive's content and its settings
(`run_key`), so the same run asked again is the same key. Finished runs are kept in a `Store`
(one JSON file per run, written when it arrives); running the campaign again runs only the keys
the store does not hold.

Execution (`run_campaign`) is on a Dask client: a `LocalCluster` of `workers` processes with
one thread each, or an existing cluster at `scheduler`. The archives are sent to the workers as
bytes (scattered once each), never read from a shared disk. Each task runs one simulation
(the caller's `task(context)`, a module-level function the workers can import) in the worker
process and returns its row; every FMU instance lives and dies inside that task.

Signals: SIGINT and SIGTERM (and SIGHUP) are counted by the master while the campaign runs.
The first sets a stop request (a Dask Variable) that every run reads: a run not started
returns at once, cancelled, and a running one stops between two steps (its task's stop
request polls it); what finished is kept and stored, the interrupted runs are not stored (a
resumed campaign runs them again). A second ends the workers at once. The local workers are
started with those signals blocked (a spawned process inherits the mask), so that Ctrl-C in
a terminal, which reaches the whole process group, is handled by the master alone.
"""
import hashlib
import json
import logging
import math
import os
import signal
import threading
import time as clock
import uuid
from contextlib import contextmanager
from multiprocessing import resource_tracker
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, NamedTuple

from .campaign_worker import (COMPLETED, FAILED, INTERRUPTED, TaskResult, archive_content,
                              execute, to_json)
from .errors import ClusterError, ClusterLost, OutputError, ParameterError
from .progress import CampaignProgress
from .results import LOCK_NAME, STORE_FOLDER, FolderLock, replaced_whole

_STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
CONNECT_TIMEOUT_S = 10.0   # to reach a scheduler of --scheduler
_CONNECT_GRACE_S = 5.0     # then what Dask takes to give up, before it is abandoned
_POLL_S = 0.1            # how often the master looks at finished runs and signals
# and how often it asks the scheduler how many run (for the display only: two calls to the
# scheduler, which shares the machine's cores with the runs)
_RUNNING_POLL_S = 1.0


@dataclass(frozen=True)
class PlannedRun:
    """One run of a campaign. `settings` (JSON-able) is what the task receives and, with the
    archive's content, what makes the run's key; `values` are the campaign's own columns of
    its row (e.g. the swept parameter values); `outputs` (JSON-able) is what the task gets
    besides, not part of the key (where to write the run's files; the task finds its key
    there too, `TaskContext.key`); `label` names it in the log. `outputs_present(key)`, if
    given, says whether the files the run writes are there: a stored run whose files are not
    (removed, or never asked for by the campaign that stored it) is run again."""
    label: str
    archive: Path
    settings: dict
    values: dict = field(default_factory=dict)
    outputs: dict = field(default_factory=dict)
    outputs_present: Callable[[str], bool] | None = None


@dataclass(frozen=True)
class Cluster:
    """Where the runs go: a local cluster of `workers` processes, or `scheduler`'s cluster."""
    workers: int = 1
    scheduler: str | None = None

    def check(self) -> None:
        if self.scheduler is None and self.workers < 1:
            raise ParameterError("must be >= 1", element="--workers", value=self.workers)


class CampaignResult(NamedTuple):
    """The rows in the plan's order (each with its `key`, `status`, `error` when not
    completed, `wall_time_s`), whether a signal interrupted the campaign, how many rows
    came from the store rather than from this execution, and, if the cluster was lost
    while the campaign ran, what was lost (None: it was not)."""
    rows: list[dict]
    interrupted: bool
    resumed: int
    lost: str | None = None

    def lost_error(self, table: Path) -> "ClusterLost | None":
        """The error a study ends with when the cluster was lost (after writing `table`)."""
        if self.lost is None:
            return None
        done = sum(row["status"] == COMPLETED for row in self.rows)
        return ClusterLost(f"{self.lost}: {done} of {len(self.rows)} runs complete and kept; "
                           "run the same command again to run the rest", file=table)


def archive_digest(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def run_key(digest: str, settings: dict) -> str:
    """The key of a run: a hash of its archive's content (digest) and its settings."""
    text = json.dumps([digest, settings], sort_keys=True, default=str)
    return hashlib.sha256(text.encode("utf-8", "surrogateescape")).hexdigest()[:24]


class Store:
    """The finished runs of a campaign: `<folder>/<key>.json`, each written whole (to a
    temporary name, then renamed) so that a campaign killed while writing leaves no half row."""

    @classmethod
    def of_campaign(cls, folder) -> "Store":
        """The store of the campaign whose output folder is `folder`."""
        return cls(Path(folder) / STORE_FOLDER)

    def __init__(self, folder: Path):
        self.folder = Path(folder)

    def rows(self) -> dict[str, dict]:
        found = {}
        for path in sorted(self.folder.glob("*.json")) if self.folder.is_dir() else ():
            try:
                found[path.stem] = json.loads(path.read_text())
            except (OSError, ValueError):
                continue   # unreadable: the run is simply run again
        return found

    def put(self, key: str, row: dict) -> None:
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            partial = self.folder / f"{key}.json.partial"
            partial.write_text(json.dumps(row, default=to_json) + "\n")
            os.replace(partial, self.folder / f"{key}.json")
        except OSError as error:
            raise OutputError(f"cannot store a finished run: {error}", file=self.folder) \
                from None


# ----------------------------------------------------------------------------------------------
# In the master
# ----------------------------------------------------------------------------------------------

class _SignalCount:
    """SIGINT, SIGTERM and SIGHUP counted while the campaign runs, instead of raising
    KeyboardInterrupt wherever the master happens to be."""

    def __init__(self):
        self.count = 0
        self.name = None
        self._previous = {s: signal.signal(s, self._count) for s in _STOP_SIGNALS}

    def _count(self, signum, _frame) -> None:
        self.count += 1
        self.name = self.name or signal.Signals(signum).name

    def restore(self) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)


@contextmanager
def _client(cluster: Cluster, signals: "_SignalCount"):
    """A Dask client on the cluster; a local one is started with the stop signals blocked, so
    that its worker processes inherit the mask (see the module docstring)."""
    import dask
    from distributed import Client, LocalCluster
    # started now, not from the cluster's thread: starting it unblocks the signals there
    resource_tracker.ensure_running()
    # a worker process that dies (a crashing FMU) fails its run at once, not after 3 retries
    # and a worker is given no more runs than it has threads, so that a run not started is
    # neither lost with a dying worker nor out of reach of a cancellation
    # and no statistical profiler sampling the run's stack every 10 ms (it slowed the runs;
    # no dashboard shows it), and the event loops' tick (which tells a blocked loop in the
    # logs, silenced here) every second, not every 20 ms: measured idle, the local cluster's
    # processes then take 3 % of a core, not 8 % (the CPU the runs share)
    with dask.config.set({"distributed.scheduler.allowed-failures": 0,
                          "distributed.scheduler.worker-saturation": 1.0,
                          "distributed.worker.profile.enabled": False,
                          "distributed.admin.tick.interval": "1s"}):
        previous = signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)
        try:
            if cluster.scheduler is None:   # its worker processes inherit the mask
                local = LocalCluster(n_workers=cluster.workers, threads_per_worker=1,
                                     processes=True, host="127.0.0.1", dashboard_address=None,
                                     silence_logs=logging.CRITICAL)
                client = Client(local)
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, previous)
        silenced = {}
        if cluster.scheduler is not None:   # signals not blocked: the wait is bounded
            local, client = None, _connect(cluster.scheduler, signals)
            silenced = _silence_dask()
        try:
            if client is None:
                yield None   # a signal came while connecting
                return
            try:
                yield client
            finally:
                client.close()
                if local is not None:
                    local.close()
        finally:
            for name, level in silenced.items():
                logging.getLogger(name).setLevel(level)


def _silence_dask() -> dict[str, int]:
    """No log of Dask's while the campaign runs: a lost scheduler is told in one line
    (CampaignResult.lost), not by the tracebacks of its client's attempts to reconnect. The
    levels it had, by logger, to set back."""
    previous = {}
    for name in ["distributed", *logging.root.manager.loggerDict]:
        if name.split(".")[0] == "distributed" and name not in previous:
            previous[name] = logging.getLogger(name).level
            logging.getLogger(name).setLevel(logging.CRITICAL + 1)
    return previous


def _connect(address: str, signals: "_SignalCount"):
    """A client of the scheduler at `address`; None if a signal came first. Dask's own
    timeout does not bound the handshake (a server that accepts the connection and never
    answers, an HTTP server, holds it for ever), so the client is made in a thread of its
    own, started with the stop signals blocked so that they come here, and waited for at
    most CONNECT_TIMEOUT_S and a little more."""
    from distributed import Client
    made: dict = {}

    def connect():
        try:
            made["client"] = Client(address, timeout=CONNECT_TIMEOUT_S)
        except Exception as error:   # noqa: BLE001 - told below
            made["error"] = error
    thread = threading.Thread(target=connect, name="dask-connect", daemon=True)
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)
    try:
        thread.start()
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)
    deadline = clock.monotonic() + CONNECT_TIMEOUT_S + _CONNECT_GRACE_S
    while thread.is_alive() and not signals.count:
        if clock.monotonic() > deadline:
            raise ClusterError(f"no Dask scheduler answered within {CONNECT_TIMEOUT_S:g} s "
                               "(nothing listens there, or a server that is not a Dask "
                               "scheduler)", element="--scheduler", value=address)
        thread.join(_POLL_S)
    if signals.count:
        return None   # abandoned: the thread is a daemon, ended with the process
    if "error" in made:
        error = made["error"]
        raise ClusterError(f"cannot reach the Dask scheduler: {type(error).__name__}: "
                           f"{error}", element="--scheduler", value=address)
    return made["client"]


def remove_stale_runs(folder: Path, current) -> None:
    """Remove the folders of runs' files under `folder` (those holding a run's lock) that are
    not named in `current`: what an earlier campaign into the same folder kept there would
    otherwise look like this one's."""
    folder = Path(folder)
    if folder.is_dir():
        _remove_stale([path for path in folder.iterdir() if path.is_dir()
                       and (path / LOCK_NAME).exists() and path.name not in set(current)])


def remove_stale_files(folder: Path, pattern: str, current) -> None:
    """Remove the files of `folder` matching `pattern` that are not among `current` (paths):
    an earlier campaign's figures that this one did not draw."""
    kept = {Path(path).name for path in current}
    _remove_stale([path for path in Path(folder).glob(pattern)
                   if path.is_file() and path.name not in kept])


def _remove_stale(paths: list[Path]) -> None:
    import shutil
    for path in paths:
        try:
            shutil.rmtree(path) if path.is_dir() else path.unlink()
        except OSError as error:
            raise OutputError(f"cannot remove an earlier campaign's {path.name}: "
                              f"{error.strerror or error}", file=path.parent,
                              element=path.name) from None


class _Pending(NamedTuple):
    key: str
    run: PlannedRun


def _keyed(plan: list[PlannedRun], task: Callable) -> list[str]:
    """Each run's key (each archive read and hashed once). The task's name and this
    package's version are part of it: another study, or another release whose measures may
    differ, never takes a stored row for its own."""
    from .. import __version__
    maker = {"task": f"{task.__module__}.{task.__qualname__}", "version": __version__}
    digests: dict[Path, str] = {}
    keys = []
    for run in plan:
        if run.archive not in digests:
            digests[run.archive] = archive_digest(run.archive)
        keys.append(run_key(digests[run.archive], {**run.settings, "_made_by": maker}))
    return keys


def campaign_folder(folder: Path) -> "FolderLock":
    """The lock of a campaign's folder for the whole campaign (its runs, table, figures): a
    second campaign into the folder, from any process, is refused (an OutputError naming
    the process), so that no folder holds the table of one and the runs of another."""
    return FolderLock(folder, what="campaign")


def run_campaign(plan: list[PlannedRun], task: Callable, *, store: Store | None,
                 cluster: Cluster, log=print, progress=None) -> CampaignResult:
    """Run every run of `plan` whose key `store` does not hold, `task(TaskContext) -> row` on
    the cluster; store each finished run as it arrives; return every row in the plan's order.
    `progress(total)` makes the progress display (default: progress.CampaignProgress)."""
    cluster.check()
    keys = _keyed(plan, task)
    known = store.rows() if store is not None else {}
    todo: dict[str, PlannedRun] = {}
    for key, run in zip(keys, plan):
        if key in known and run.outputs_present is not None and not run.outputs_present(key):
            del known[key]   # stored, but its files are not there: run again to make them
        if key not in known:
            todo.setdefault(key, run)
    finished = {key: known[key] for key in keys if key in known}
    resumed = len(finished)
    if resumed:
        log(f"  {resumed} run(s) already done (stored in {store.folder}), {len(todo)} to run")
    signals = _SignalCount()
    lost = None
    try:
        if todo and not signals.count:
            with _client(cluster, signals) as client:
                if client is not None:
                    lost = _execute_all(client, task, todo, cluster, store, finished,
                                        signals, log, (progress or CampaignProgress)(len(todo)))
    finally:
        signals.restore()
    unfinished = {"status": INTERRUPTED, "error": "not started" if lost is None else
                  "not run: the Dask cluster was lost"}
    rows = []
    for key, run in zip(keys, plan):
        row = finished.get(key) or unfinished
        rows.append({**run.values, "key": key, **row})
    return CampaignResult(rows, signals.count > 0 and lost is None, resumed, lost)


def _submit(client, task, todo: dict, cluster: Cluster, stop_variable: str) -> dict:
    """Every run of `todo` as a future (each archive sent once, see below)."""
    scattered = {}
    futures = {}
    for key, run in todo.items():
        if run.archive not in scattered:
            # a task that holds the bytes, not scattered data: if the workers holding its
            # result die, the scheduler computes it again from the bytes it keeps
            content = Path(run.archive).read_bytes()
            scattered[run.archive] = (client.submit(archive_content, content, pure=False),
                                      hashlib.sha256(content).hexdigest())
        content_future, digest = scattered[run.archive]
        future = client.submit(execute, task, content_future, digest,
                               str(run.archive), run.settings, {**run.outputs, "key": key},
                               stop_variable,
                               cluster.scheduler is None, key=f"run-{key}", pure=False)
        futures[future] = _Pending(key, run)
    return futures


def _execute_all(client, task, todo, cluster, store, finished, signals, log,
                 progress) -> str | None:
    """Submit the runs, collect them as they finish, act on signals (see the module
    docstring); what was lost if the cluster was lost meanwhile, else None. The worker
    processes serve every run of the campaign: the FMUs load in the runs' own processes,
    each replaced after its share of runs (process/warm.py), so a worker's memory does not
    grow with the runs it made, and each result is let go of once collected."""
    from distributed import Variable
    stop_variable = f"campaign-stop-{uuid.uuid4().hex}"
    stop = Variable(stop_variable, client=client)
    stop.set("")
    try:
        futures = _submit(client, task, todo, cluster, stop_variable)
        ended = _collect_all(client, futures, stop, store, finished, signals, log, progress)
        if ended is not True:
            return ended
    except _lost_errors():   # the scheduler went away as runs were given or stopped
        return _lost(cluster.scheduler)
    finally:
        progress.close()
    return None


def _collect_all(client, futures, stop, store, finished, signals, log, progress):
    """Collect the futures as they finish; on a first signal cancel what has not started and
    set the stop Variable. True when all came back; None if a second signal came (the
    workers are to be ended); what was lost if the cluster was (a future cancelled, which
    only the cluster does: this side stops runs through the Variable)."""
    from distributed import as_completed
    pending = as_completed(futures)
    cancelled = False
    counted = -math.inf   # when the running runs were last counted
    while not pending.is_empty():
        if signals.count and not cancelled:
            log(f"  interrupted ({signals.name}): cancelling the runs not started, "
                "stopping the running ones")
            # Every run, started or not, reads the stop request: a run not started returns
            # at once "cancelled before it started", a running one stops between two steps.
            # Its future is not cancelled here: which futures a worker has begun is the
            # scheduler's view, which can lag behind the workers, and a running run's
            # future cancelled so would lose its row (reported "cancelled before it
            # started" while its rows so far lie in its folder, seen once in a 5-law
            # comparison stopped by Ctrl-C).
            stop.set(signals.name)
            cancelled = True
        if signals.count > 1:
            log("  interrupted again: ending the workers")
            return None
        batch = pending.next_batch(block=False)
        if not batch:
            if clock.monotonic() - counted >= _RUNNING_POLL_S:
                counted = clock.monotonic()
                progress.running(_running_count(client, futures))
            clock.sleep(_POLL_S)
        for future in batch:
            if future.status == "cancelled":
                return _lost(getattr(client.scheduler, "address", None))
            # popped: the last reference to the future, so that the worker and the
            # scheduler let go of its result (a long campaign's memory stays flat)
            _collect(future, futures.pop(future), store, finished, progress, log)
    return True


def _lost(address: str | None) -> str:
    """What a campaign that lost its cluster says."""
    return (f"the Dask cluster was lost: its scheduler{f' at {address}' if address else ''} "
            "stopped answering")


def _lost_errors() -> tuple:
    """What Dask raises when its scheduler is gone (imported when a campaign runs)."""
    from distributed.comm.core import CommClosedError
    return (CommClosedError, TimeoutError)


def _running_count(client, futures) -> int:
    try:
        threads = client.nthreads()
        return sum(min(len(keys), threads.get(worker, 1))
                   for worker, keys in client.processing().items())
    except Exception:   # noqa: BLE001 - only for the display
        return 0


def _collect(future, pending: _Pending, store, finished, progress, log) -> None:
    """One finished future: its files written, its row stored (unless interrupted)."""
    if future.status == "cancelled":
        row = {"status": INTERRUPTED, "error": "cancelled before it started"}
    elif future.status == "error":
        error = future.exception()
        lost = type(error).__name__ == "KilledWorker"
        row = {"status": FAILED, "error": "its worker process died while running it" if lost
               else f"the task failed: {type(error).__name__}: {error}"}
    else:
        try:
            result = future.result()
        except Exception as error:   # noqa: BLE001 - Dask lost the task (its data is gone)
            result = TaskResult({"status": FAILED, "error": f"Dask lost the run: "
                                 f"{type(error).__name__}: {error}"}, {})
        row = result.row
        for path, content in result.files.items():   # each whole, or an OutputError
            target = Path(path)
            try:
                target.parent.mkdir(parents=True, exist_ok=True)
            except OSError as error:
                raise OutputError(f"cannot create the folder of a run's files: "
                                  f"{error.strerror or error}", file=target.parent) from None
            with replaced_whole(target) as partial:
                partial.write_bytes(content)
    if store is not None and row["status"] != INTERRUPTED and future.status == "finished":
        store.put(pending.key, row)
    finished[pending.key] = row
    progress.finished(pending.run.label, row, log)
