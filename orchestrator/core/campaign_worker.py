"""A campaign's side in its Dask worker processes: the task's context (the archive, the run's
settings, its stop request, where its files go), this worker's copies of the archives, and
the body of every task (`execute`), which returns the run's row and never raises."""
import json
import math
import time as clock
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

from . import pythonfmu_exit
from .errors import OrchestratorError
from .scratch import scratch_folder

COMPLETED, FAILED, INTERRUPTED = "completed", "failed", "interrupted"
_STOP_POLL_S = 0.25      # how often a running task asks whether the campaign was stopped


def json_ready(value):
    """`value` as JSON stores it (numpy numbers and arrays as Python numbers and lists), so
    that a row just computed and a row read back from the store are the same."""
    return json.loads(json.dumps(value, default=to_json))


def to_json(value):
    if hasattr(value, "tolist"):   # numpy arrays and scalars
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"{type(value).__name__} is not JSON serializable")


class ClusterStopRequest:
    """A stop request (as master.StopRequest: `signal_name`) set by the campaign's master: it
    reads the campaign's Dask Variable at most every 0.25 s, so a run stops within a fraction
    of a second of a Ctrl-C, between two steps."""

    def __init__(self, variable_name: str):
        self._name = variable_name
        self._variable = None
        self._checked = -math.inf
        self._value = None

    @property
    def signal_name(self):
        now = clock.monotonic()
        if self._value is None and now - self._checked >= _STOP_POLL_S:
            self._checked = now
            try:
                if self._variable is None:
                    from distributed import Variable
                    self._variable = Variable(self._name)
                self._value = self._variable.get(timeout=10) or None
            except Exception:   # noqa: BLE001 - the scheduler is gone: nobody wants the result
                self._value = "the loss of the Dask scheduler"
        return self._value


@dataclass
class TaskContext:
    """What a task gets: the archive (a file of this worker's), the run's settings and
    outputs (PlannedRun), its stop request, and whether this worker shares the master's disk
    (a local cluster)."""
    archive: str
    settings: dict
    outputs: dict
    stop_request: ClusterStopRequest
    shared_disk: bool
    files: dict = field(default_factory=dict)   # path at the master -> bytes, sent back

    @property
    def key(self) -> str:
        """The run's key (run_key): what names its files, whatever campaign it is in."""
        return self.outputs["key"]

    @contextmanager
    def output_folder(self, folder: str):
        """Where the task writes a run's files meant for `folder`: `folder` itself when the
        worker shares the master's disk; else a scratch folder whose files are sent back and
        written at `folder` by the master."""
        if self.shared_disk:
            yield Path(folder)
            return
        with scratch_folder("campaign-run") as scratch:
            try:
                yield Path(scratch)
            finally:
                for path in sorted(Path(scratch).rglob("*")):
                    if path.is_file():
                        self.files[str(Path(folder) / path.relative_to(scratch))] = \
                            path.read_bytes()


_archives: dict[str, str] = {}   # this worker's copies of the archives, by digest
_archive_folder = None


def _worker_archive(content: bytes, digest: str, name: str) -> str:
    """This worker's copy of an archive, written once per process."""
    global _archive_folder
    if digest not in _archives:
        if _archive_folder is None:
            _archive_folder = scratch_folder("campaign")   # removed at exit or by the next run
        path = Path(_archive_folder.name) / digest[:16] / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(content)
        _archives[digest] = str(path)
    return _archives[digest]


def archive_content(content: bytes) -> bytes:
    return content


class TaskResult(NamedTuple):
    row: dict
    files: dict


def execute(task, content: bytes, digest: str, archive: str, settings: dict, outputs: dict,
             stop_variable: str, shared_disk: bool) -> TaskResult:
    """The body of every task, in the worker process: the run's row, never an exception.
    `archive` is the archive's path at the master: errors name it, not this worker's copy."""
    pythonfmu_exit.install()   # this process loads FMUs: guard its exit (pythonfmu_exit.py)
    stop = ClusterStopRequest(stop_variable)
    if stop.signal_name:
        return TaskResult({"status": INTERRUPTED, "error": "cancelled before it started"}, {})
    started = clock.monotonic()
    context = TaskContext(_worker_archive(content, digest, Path(archive).name), settings,
                          outputs, stop, shared_disk)
    try:
        row = dict(task(context))
    except OrchestratorError as error:   # e.g. bad input only this run's values show
        row = {"status": FAILED, "error": str(error)}
    except Exception as error:   # noqa: BLE001 - the task's defect: this run's error
        row = {"status": FAILED, "error": f"internal error: {type(error).__name__}: {error}"}
    if isinstance(row.get("error"), str):
        row["error"] = row["error"].replace(context.archive, archive)
    row.setdefault("status", COMPLETED)
    row.setdefault("wall_time_s", clock.monotonic() - started)
    return TaskResult(json_ready(row), context.files)
