"""The output folder: made, locked for the whole of a run (`FolderLock`), its files written
whole or not at all (`replaced_whole`), the summary among them."""
from __future__ import annotations

import contextlib
import json
import os
import threading
from pathlib import Path

from ..errors import OutputError
from .csv_file import SUMMARY_NAME

LOCK_NAME = ".orchestrator.lock"
STORE_FOLDER = ".campaign"   # a campaign's finished runs (core/campaign.py)


class _HeldLock:
    """A folder lock this process holds: its open lock file, the thread that took it and
    how many times that thread took it (a run's plots are written under the lock its run
    took too)."""

    def __init__(self, stream, owner: int, what: str):
        self.stream = stream
        self.owner = owner
        self.what = what   # run or campaign
        self.depth = 1


_held_locks: dict[Path, _HeldLock] = {}   # folder -> the lock held on it here
_held_locks_guard = threading.Lock()


class FolderLock:
    """An exclusive lock on an output folder for the whole of a run (results, summary, plots):
    a second run into the same folder, from any process or from another thread of this one,
    is refused with an OutputError that names the process holding it. The lock is the
    kernel's (flock), so a run that dies, even by SIGKILL, releases it; the thread that holds
    it may take it again (re-entrant in that thread alone: flock itself cannot tell two
    threads of one process apart)."""

    def __init__(self, folder: Path, what: str = "run"):
        self.folder = Path(folder).absolute()
        self.what = what

    def _refused(self, holder: str) -> OutputError:
        """`holder`: the lock file's line, "pid N KIND" (KIND: run or campaign)."""
        pid, _, kind = holder.rpartition(" ") if holder.count(" ") > 1 else (holder, "", "run")
        return OutputError(f"the output folder is in use by another {kind} ({pid}): "
                           f"choose another with -o", file=self.folder,
                           element="output folder")

    def __enter__(self) -> "FolderLock":
        import fcntl
        with _held_locks_guard:
            held = _held_locks.get(self.folder)
            if held is not None:
                if held.owner != threading.get_ident():
                    raise self._refused(f"pid {os.getpid()}, another thread {held.what}")
                held.depth += 1
                return self
            try:
                self.folder.mkdir(parents=True, exist_ok=True)
                stream = open(self.folder / LOCK_NAME, "a+")
            except OSError as error:
                raise OutputError(f"cannot create the output folder: "
                                  f"{error.strerror or error}", file=self.folder,
                                  element="output folder") from None
            try:
                fcntl.flock(stream, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                stream.seek(0)
                holder = stream.read().strip() or "another process run"
                stream.close()
                raise self._refused(holder) from None
            try:
                stream.seek(0)
                stream.truncate()
                stream.write(f"pid {os.getpid()} {self.what}\n")
                stream.flush()
            except OSError:
                pass   # a full disk: the lock holds all the same, unnamed
            _held_locks[self.folder] = _HeldLock(stream, threading.get_ident(), self.what)
        return self

    def __exit__(self, *_exc) -> None:
        with _held_locks_guard:
            held = _held_locks[self.folder]
            held.depth -= 1
            if held.depth == 0:
                del _held_locks[self.folder]
                held.stream.close()   # closing the file releases the lock


def make_output_folder(folder) -> Path:
    """The output folder, made with its parents if need be; an OutputError naming it if it
    cannot be (a file of that name, no permission, a full disk)."""
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OutputError(f"cannot create the output folder: {error}", file=folder) from None
    return folder


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True   # another user's: alive
    return True


@contextlib.contextmanager
def replaced_whole(path: Path):
    """A private temporary path beside `path` (same folder, same suffix) to write the file
    into; renamed over `path` once the block ends, so that `path` is always a whole file, the
    old one or the new one, whoever is killed or runs out of space meanwhile. An OSError in
    the block (a full disk) removes the temporary file and becomes an OutputError naming
    `path`. What a killed writer left under such a name is removed by the next writer."""
    path = Path(path)
    stem = f".{path.stem}"
    for left in path.parent.glob(f"{stem}.*.partial{path.suffix}"):
        pid = left.name[len(stem) + 1:].split(".", 1)[0]
        if pid.isdigit() and not _pid_alive(int(pid)):
            with contextlib.suppress(OSError):
                left.unlink()
    partial = path.with_name(f"{stem}.{os.getpid()}.{threading.get_ident()}.partial"
                             f"{path.suffix}")
    try:
        yield partial
        os.replace(partial, path)
    except OSError as error:
        with contextlib.suppress(OSError):
            partial.unlink()
        raise OutputError(f"cannot write {path.name}: {error.strerror or error}",
                          file=path.parent, element=path.name) from None
    except BaseException:
        with contextlib.suppress(OSError):
            partial.unlink()
        raise


def write_text_whole(path: Path, text: str) -> Path:
    """`text` into `path`, written whole or not at all (replaced_whole)."""
    with replaced_whole(path) as partial:
        partial.write_text(text, encoding="utf-8")
    return Path(path)


def write_summary(folder: Path, summary: dict) -> Path:
    """summary.json, written whole or not at all (a temporary file renamed over it)."""
    path = Path(folder) / SUMMARY_NAME
    if path.is_dir() and not path.is_symlink():
        raise OutputError("summary.json is a folder: the run could not write it",
                          file=folder, element="summary.json", value=SUMMARY_NAME)
    return write_text_whole(path, json.dumps(summary, indent=2) + "\n")
