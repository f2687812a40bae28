"""A child process's life, as the master's children (process/fmu_host.py for an isolated FMU,
process/worker.py for a supervised run) and their parents share it: the child's environment,
its start with its pipes (process/pipes.py), the lifeline that ends a child whose parent is
gone, and how a child's end is told."""
import os
import select
import signal
import subprocess
import sys
import threading
from pathlib import Path
from typing import NamedTuple

from .pipes import MessagePipe

# The exit status of a child whose parent went away (EX_SOFTWARE of sysexits.h).
ORPHANED_EXIT = 70
# What asks a run's child to stop between two steps: its parent blocks them while it starts
# the child (process/worker_handle.py), which unblocks them once its handlers are set
# (process/worker.py).
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def child_environment() -> dict:
    """This process's environment, with the folder holding the `orchestrator` package first
    on the import path (the child must import the same code, installed or not)."""
    package_root = str(Path(__file__).resolve().parents[3])
    environment = dict(os.environ)
    environment["PYTHONPATH"] = os.pathsep.join(
        [package_root] + [p for p in environment.get("PYTHONPATH", "").split(os.pathsep) if p])
    return environment


class Child(NamedTuple):
    """A started child: its process, the pipes to and from it, and the parent's end of its
    lifeline (closing it ends the child, see end_child)."""
    process: subprocess.Popen
    requests: MessagePipe
    replies: MessagePipe
    lifeline: int


def start_child(module: str, *arguments: str, new_session: bool = False) -> Child:
    """Start `python -m module REQUESTS REPLIES LIFELINE *arguments` with the three pipe ends
    it reads and writes (OSError if it cannot start; every descriptor is closed then)."""
    requests_read, requests_write = os.pipe()
    replies_read, replies_write = os.pipe()
    lifeline_read, lifeline = os.pipe()
    child_fds = (requests_read, replies_write, lifeline_read)
    try:
        process = subprocess.Popen([sys.executable, "-m", module, *map(str, child_fds),
                                    *arguments], pass_fds=child_fds,
                                   start_new_session=new_session, env=child_environment())
    except OSError:
        for fd in (requests_write, replies_read, lifeline):
            os.close(fd)
        raise
    finally:
        for fd in child_fds:
            os.close(fd)
    return Child(process, MessagePipe(requests_write), MessagePipe(replies_read), lifeline)


def watch_lifeline(fd: int) -> None:
    """In a child: end this process at once when the parent's end of the pipe `fd` closes (the
    parent ended, or was killed), even while an FMU hangs in a call."""
    def wait():
        while os.read(fd, 1):
            pass
        os._exit(ORPHANED_EXIT)
    threading.Thread(target=wait, name="lifeline", daemon=True).start()


def exit_child(code: int) -> None:
    """End a child now that its work is done: Python's exit hooks first (they release
    pythonfmu's state, core/pythonfmu_exit.py), then at once, whatever thread an FMU left
    running (one that is not a daemon would keep the interpreter waiting at shutdown)."""
    import atexit
    import sys
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            if stream is not None:   # None: closed when the process started
                stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(code)


def _ended_within(process: subprocess.Popen, wait_s: float) -> int | None:
    """The child's exit status once it ends, within `wait_s` [s], else None. Woken by its
    end through a pidfd (Linux 5.3) rather than by Popen.wait's polling, whose growing naps
    (up to 50 ms) add some 5 ms to every run's end."""
    try:
        pidfd = os.pidfd_open(process.pid)
    except (AttributeError, OSError):   # no pidfd here, or the child is already reaped
        try:
            return process.wait(timeout=wait_s)
        except subprocess.TimeoutExpired:
            return None
    try:
        select.select([pidfd], [], [], wait_s)
    finally:
        os.close(pidfd)
    return process.poll()


def end_child(process, lifeline_fd: int, wait_s: float = 5.0) -> int:
    """In the parent, after the child's last reply: let it end by itself (its exit hooks
    must not be cut short), then close the lifeline, which ends it if it is still there.
    Its exit status."""
    code = _ended_within(process, wait_s)
    os.close(lifeline_fd)
    if code is None:
        try:
            code = process.wait(timeout=wait_s)
        except subprocess.TimeoutExpired:
            process.kill()
            code = process.wait()
    return code


def how_it_ended(code: int) -> str:
    """A child's exit status in words: `killed by SIGSEGV`, `exit code 1`."""
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"
