"""Temporary folders of a run (the unpacked archive, the unpacked FMUs), named after the process
that made them, so that what a killed run left behind (SIGKILL gives no chance to clean up) is
removed by the next run: `orchestrator_<kind>_<pid>_<random>` in the system's temporary folder.
"""
import os
import shutil
import tempfile
from pathlib import Path

PREFIX = "orchestrator_"


def scratch_folder(kind: str) -> tempfile.TemporaryDirectory:
    """A temporary folder for this process, removed when the `with` block ends."""
    return tempfile.TemporaryDirectory(prefix=_prefix(kind))


def make_folder(kind: str) -> Path:
    """A temporary folder for this process, which the caller removes (else `remove_of`)."""
    return Path(tempfile.mkdtemp(prefix=_prefix(kind)))


def _prefix(kind: str) -> str:
    return f"{PREFIX}{kind}_{os.getpid()}_"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:   # another user's live process
        return True
    return True


def remove_own() -> None:
    """Remove this process's scratch folders (when it must end without unwinding)."""
    remove_of(os.getpid())


def remove_of(pid: int) -> None:
    """Remove the scratch folders of process `pid` (a child of ours that has ended)."""
    for folder in Path(tempfile.gettempdir()).glob(f"{PREFIX}*_{pid}_*"):
        shutil.rmtree(folder, ignore_errors=True)


def remove_stale() -> list[Path]:
    """Remove the scratch folders of processes that no longer run; return what was removed."""
    removed = []
    for folder in Path(tempfile.gettempdir()).glob(f"{PREFIX}*_*_*"):
        parts = folder.name[len(PREFIX):].split("_")
        if len(parts) < 3 or not parts[1].isdigit() or not folder.is_dir():
            continue
        if int(parts[1]) != os.getpid() and not _alive(int(parts[1])):
            shutil.rmtree(folder, ignore_errors=True)
            removed.append(folder)
    return removed
