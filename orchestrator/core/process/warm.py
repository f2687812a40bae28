"""What a process that makes run after run (a campaign's Dask worker, core/campaign_worker.py)
keeps from one run to the next, so that a run there costs little more than its steps: the
archive unpacked and read (its System), the digests of its files (the summary's provenance),
and the run's worker process (process/worker.py) with what it imported and the FMUs it
unpacked, whose libraries stay loaded under the same paths.

Safety is that of a fresh run process for every run: an FMU that crashes or hangs ends only
the run's process (the supervisor tells the run's error as it always does), which is then
replaced. A run process is kept for the next run only after a run that reached its stop time
with every FMU terminated and freed and no thread of its own left behind (the process says so
in its last reply, process/worker.serve), only for a run of the same archive and case (the
same file, size and time of change): pythonfmu FMUs share one interpreter and find their code
by module name, so an FMU of another archive could meet there a module of the same name and
other code; and for at most RUNS_PER_PROCESS runs.
"""
import hashlib
import os
import shutil
from collections import OrderedDict
from pathlib import Path
from typing import NamedTuple

from .. import scratch

KEPT_ARCHIVES = 4     # unpacked archives kept, the most recently used
KEPT_DIGESTS = 256    # file digests kept
# A run process makes at most this many runs: pythonfmu's instantiation leaves some of its
# Python objects in the interpreter (measured: 0.2 MB a run for the circle's three FMUs),
# which only the process's end gives back; a new process costs some 0.25 s of CPU once.
RUNS_PER_PROCESS = 100


class ArchiveIdentity(NamedTuple):
    """An archive file as it is now (its path, size and time of change) and the case read."""
    path: str
    size: int
    modified_ns: int
    case: str | None = None

    @classmethod
    def of(cls, archive, case: str | None = None) -> "ArchiveIdentity":
        path = Path(archive).absolute()
        status = path.stat()
        return cls(str(path), status.st_size, status.st_mtime_ns, case)


class _Unpacked(NamedTuple):
    folder: Path
    system: object   # core.system.System


class WarmRuns:
    """The unpacked archives, the digests and the kept run process of this process."""

    def __init__(self):
        self._unpacked: OrderedDict[ArchiveIdentity, _Unpacked] = OrderedDict()
        self._digests: dict[tuple, str] = {}
        self._child = None        # a kept worker_handle.WorkerHandle, waiting for its next job
        self._child_for = None    # the archive its last run was of

    def system(self, archive, case: str | None = None):
        """The System of `archive` (`case`: core/ssp.load_ssp's), unpacked on first use."""
        from ..ssp import load_ssp
        identity = ArchiveIdentity.of(archive, case)
        if identity in self._unpacked:
            self._unpacked.move_to_end(identity)
            return self._unpacked[identity].system
        folder = scratch.make_folder("ssp")
        try:
            system = load_ssp(Path(archive), folder, case=case)
        except BaseException:
            shutil.rmtree(folder, ignore_errors=True)
            raise
        self._unpacked[identity] = _Unpacked(folder, system)
        while len(self._unpacked) > KEPT_ARCHIVES:
            shutil.rmtree(self._unpacked.popitem(last=False)[1].folder, ignore_errors=True)
        return system

    def sha256(self, path) -> str:
        """The SHA-256 of a file, computed again only when its size or time of change did."""
        status = os.stat(path)
        key = (str(path), status.st_size, status.st_mtime_ns)
        if key not in self._digests:
            if len(self._digests) >= KEPT_DIGESTS:
                self._digests.clear()
            digest = hashlib.sha256()
            with open(path, "rb") as handle:
                while chunk := handle.read(1 << 20):
                    digest.update(chunk)
            self._digests[key] = digest.hexdigest()
        return self._digests[key]

    def child(self, archive, case: str | None = None):
        """The run process for a run of `archive` (`case`: its SSD, core/ssp.load_ssp's):
        the kept one if its last run was of the same archive and case and it still runs,
        else a new one (the kept one ended)."""
        from .worker_handle import WorkerHandle
        kept, self._child = self._child, None
        if kept is not None:
            kept.kept = False
            if self._child_for == ArchiveIdentity.of(archive, case) and kept.alive() \
                    and kept.jobs < RUNS_PER_PROCESS:
                return kept
            kept.end()
        return WorkerHandle()

    def keep(self, child, archive, case: str | None = None) -> None:
        """Keep `child`, whose run of `archive` left it fit for another (supervisor.Outcome.
        kept), for the next run."""
        child.kept = True
        self._child, self._child_for = child, ArchiveIdentity.of(archive, case)

    def close(self) -> None:
        """End the kept process, remove the unpacked archives."""
        if self._child is not None:
            self._child.end()
            self._child = None
        for unpacked in self._unpacked.values():
            shutil.rmtree(unpacked.folder, ignore_errors=True)
        self._unpacked.clear()
