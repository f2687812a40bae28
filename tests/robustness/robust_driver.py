"""The orchestrator's command line under observation (a test driver, not a test).

    python robust_driver.py LOG.json INJECT simulate SSP [options]

runs `python -m orchestrator simulate SSP [options]` (what the package's __main__ runs:
cli.main, then cli.exit_after, in this process) and writes to LOG.json, when the command ends:
- "writes": every path the process (its Python code: the orchestrator, fmpy, zipfile, tempfile,
  the FMUs' Python code) opened for writing, created, renamed, removed or changed, as absolute
  paths, recorded by an audit hook (PEP 578) installed before anything else is imported;
- "calls": every fmi2Instantiate, fmi2Terminate and fmi2FreeInstance made through fmpy's
  FMU2Slave, as [instance name, call] pairs in call order.
INJECT is "-" or "COMPONENT:STATUS:TIME": from the first step that starts at or after TIME [s]
that component's fmi2DoStep is not called and the status STATUS (2 Discard, 3 Error, 4 Fatal)
is returned in its place, the way fmpy reports a failing FMI call (pythonfmu FMUs turn every
Python exception into Fatal and cannot return Error, so Error is exercised this way).
"""
import json
import os
import sys

writes: list[str] = []
calls: list[list[str]] = []

_WRITE_FLAGS = os.O_WRONLY | os.O_RDWR | os.O_CREAT | os.O_TRUNC | os.O_APPEND
_PATH_EVENTS = {"os.mkdir", "os.remove", "os.rmdir", "os.truncate", "os.chmod", "os.chown",
                "os.utime", "shutil.rmtree", "shutil.copyfile", "shutil.copytree",
                "shutil.move", "os.symlink", "os.link", "os.rename"}
# Where the dir_fd argument sits in the event's arguments (a path relative to a directory fd
# is what shutil.rmtree uses inside the tree whose root its own event names).
_DIR_FD_ARGUMENT = {"os.mkdir": 2, "os.remove": 1, "os.rmdir": 1, "os.rename": 2}


def _absolute(path) -> str | None:
    if isinstance(path, int):
        return None  # a file descriptor: the open that made it was recorded
    if isinstance(path, bytes):
        path = os.fsdecode(path)
    return os.path.abspath(os.fspath(path))


def _audit(event: str, args) -> None:
    if event == "open":
        path, mode, flags = args
        writing = (mode is not None and any(c in mode for c in "wax+")) or \
            (mode is None and isinstance(flags, int) and flags & _WRITE_FLAGS)
        if writing and (absolute := _absolute(path)):
            writes.append(absolute)
    elif event in _PATH_EVENTS:
        dir_fd_at = _DIR_FD_ARGUMENT.get(event)
        if dir_fd_at is not None and len(args) > dir_fd_at and args[dir_fd_at] is not None:
            return  # relative to a directory fd: inside a tree removed by shutil.rmtree
        paths = args[:2] if event in ("os.rename", "os.symlink", "os.link",
                                      "shutil.copyfile", "shutil.copytree",
                                      "shutil.move") else args[:1]
        for path in paths:
            if not isinstance(path, (str, bytes, os.PathLike)):
                continue
            if event == "os.mkdir" and os.path.isdir(path):
                continue  # makedirs(exist_ok=True) of a folder that exists changes nothing
            writes.append(_absolute(path))


sys.addaudithook(_audit)

from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402

from orchestrator.core import fmu  # noqa: E402


def _recorded(method_name: str):
    original = getattr(FMU2Slave, method_name)

    def recording(self, *args, **kwargs):
        calls.append([self.instanceName, method_name])
        return original(self, *args, **kwargs)

    return recording


def _injecting(component: str, status: int, from_time: float):
    original = fmu.FmuInstance.do_step

    def do_step(self, time: float, step: float) -> None:
        if self.name == component and time >= from_time - 1e-12:
            def failing():
                raise FMICallException(function="fmi2DoStep", status=status)
            self.call("fmi2DoStep", failing, time)
            return
        original(self, time, step)

    return do_step


def main() -> int:
    log_path, inject, *argv = sys.argv[1:]
    log_path = os.path.abspath(log_path)
    for name in ("instantiate", "terminate", "freeInstance"):
        setattr(FMU2Slave, name, _recorded(name))
    if inject != "-":
        component, status, from_time = inject.split(":")
        fmu.FmuInstance.do_step = _injecting(component, int(status), float(from_time))
    sys.argv = ["orchestrator", *argv]
    from orchestrator.cli import exit_after, main as orchestrator_main
    try:
        code = orchestrator_main(argv)   # what orchestrator/__main__.py runs
    finally:
        recorded = {"writes": list(writes), "calls": list(calls)}
        with open(log_path, "w") as log:
            json.dump(recorded, log)
    exit_after(code)   # and how it ends


if __name__ == "__main__":
    main()
