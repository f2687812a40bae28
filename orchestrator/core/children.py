"""What the master's child processes (core/isolation.py's FMU hosts, core/supervisor.py's run
host) and their parents share: the child's environment, the lifeline that ends a child whose
parent is gone, and how a child's end is told."""
import os
import signal
import threading
from pathlib import Path

# The exit status of a child whose parent went away (EX_SOFTWARE of sysexits.h).
ORPHANED_EXIT = 70


def child_environment() -> dict:
    """This process's environment, with the folder holding the `orchestrator` package first
    on the import path (the child must import the same code, installed or not)."""
    package_root = str(Path(__file__).resolve().parents[2])
    environment = dict(os.environ)
    environment["PYTHONPATH"] = os.pathsep.join(
        [package_root] + [p for p in environment.get("PYTHONPATH", "").split(os.pathsep) if p])
    return environment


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
            stream.flush()
        except (OSError, ValueError):
            pass
    os._exit(code)


def end_child(process, lifeline_fd: int, wait_s: float = 5.0) -> int:
    """In the parent, after the child's last reply: let it end by itself (its exit hooks
    must not be cut short), then close the lifeline, which ends it if it is still there.
    Its exit status."""
    import subprocess
    try:
        code = process.wait(timeout=wait_s)
    except subprocess.TimeoutExpired:
        code = None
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


def portable(value):
    """A value that can travel back in a reply (an error's value may be anything)."""
    return value if isinstance(value, (type(None), bool, int, float, str)) else repr(value)
