"""Observation of every Python process of a test run (a test helper, not a test).

support.robust.start puts this folder first on PYTHONPATH and names a record file in
ROBUST_DRIVER_LOG, so Python imports this module at the start of the driver and of every
Python process the orchestrator starts from it (the supervised run's child, isolated FMUs'
hosts). Each records
- every path it opens for writing, creates, renames, removes or changes (an audit hook, PEP
  578, installed before anything else is imported), as absolute paths;
- every instantiation, termination and freeing of an FMU instance made through the master's
  binding (core/fmi_versions.py), as [instance name, call] pairs in call order (the calls
  named instantiate, terminate and freeInstance);
and, with ROBUST_DRIVER_INJECT = "COMPONENT:STATUS:TIME", fails that component's fmi2DoStep
with STATUS (2 Discard, 3 Error, 4 Fatal) from the first step that starts at or after TIME [s]
(in the master's Python loop, as the status of its call; in its C loop, as the function's
status) (pythonfmu FMUs turn every Python exception into Fatal
and cannot return Error, so Error is exercised this way). Each process writes its record to
`<record file>.<pid>` when it exits (whole: written aside, then renamed); support.robust.finish
merges them.
"""
import atexit
import json
import os
import sys

writes: list[str] = []
calls: list[list[str]] = []
_closed = False   # set once the record is being written: its own file is not the run's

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
    if _closed:
        return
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


def _recorded(method_name: str, binding, recorded_as: str):
    original = getattr(binding, method_name)

    def recording(self, *args, **kwargs):
        calls.append([self.instance_name, recorded_as])
        return original(self, *args, **kwargs)

    return recording


def _injecting(FmuInstance, component: str, status: int, from_time: float):
    """FmuInstance.stepper, whose steps of `component` from `from_time` on return `status`."""
    original = FmuInstance.stepper

    def stepper(self):
        step = original(self)
        if self.name != component:
            return step

        def injected(time: float, step_size: float) -> None:
            if time >= from_time - 1e-12:
                self.call("fmi2DoStep", lambda: status, time)
                return
            step(time, step_size)
        return injected

    return stepper


_KEPT = []   # the C functions made below live as long as the process


def _injecting_native(FmuInstance, component: str, status: int, from_time: float):
    """FmuInstance.native_function, whose fmi2DoStep of `component` (the function the step
    loop in C calls, core/native_loop.py) returns `status` from `from_time` on: a C function
    made with ctypes around the FMU's own."""
    import ctypes
    original = FmuInstance.native_function
    signature = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double,
                                 ctypes.c_double, ctypes.c_int)

    def native_function(self, name):
        address = original(self, name)
        if self.name != component or name != "fmi2DoStep" or address is None:
            return address
        step = signature(address)

        def injected(instance, time, step_size, no_prior_state):
            if time >= from_time - 1e-12:
                return status
            return step(instance, time, step_size, no_prior_state)
        made = signature(injected)
        _KEPT.append(made)
        return ctypes.cast(made, ctypes.c_void_p).value

    return native_function


def _write_record(path: str) -> None:
    """The record, whole or not at all: written under a name support.robust does not read
    (".partial-..."), then renamed, so that a process killed while it writes (an isolated
    FMU's host ended with its hung FMU) leaves no half-written record to be read."""
    global _closed
    _closed = True
    folder, name = os.path.split(f"{path}.{os.getpid()}")
    partial = os.path.join(folder, f".partial-{name}")
    with open(partial, "w") as log:
        json.dump({"writes": writes, "calls": calls}, log)
    os.replace(partial, os.path.join(folder, name))


def observe(log_path: str, inject: str) -> None:
    """Install the hooks in this process (see the module docstring)."""
    sys.addaudithook(_audit)
    from orchestrator.core import fmi_versions, fmu
    binding = fmi_versions.Binding   # what Fmi2 and Fmi3 share
    for method_name, recorded_as in (("instantiate", "instantiate"), ("terminate", "terminate"),
                                     ("free_instance", "freeInstance")):
        setattr(binding, method_name, _recorded(method_name, binding, recorded_as))
    if inject and inject != "-":
        component, status, from_time = inject.split(":")
        fmu.FmuInstance.stepper = _injecting(fmu.FmuInstance, component, int(status),
                                             float(from_time))
        fmu.FmuInstance.native_function = _injecting_native(fmu.FmuInstance, component,
                                                            int(status), float(from_time))
    atexit.register(_write_record, log_path)   # cli.exit_after and process/worker.py run these


if os.environ.get("ROBUST_DRIVER_LOG"):
    observe(os.environ["ROBUST_DRIVER_LOG"], os.environ.get("ROBUST_DRIVER_INJECT", "-"))
