"""The `orchestrator` command's entry point (`command`, the console script, and
`python -m orchestrator`). For a supervised `simulate` it first starts the run's child
process (core/process/worker_handle.start_spare, which imports little), so that the child's
start-up (a fresh Python importing the core) overlaps this process's own imports; then it runs the
command line (cli.main). Any other command goes straight to cli.main."""
import sys

# What makes `simulate` run in this process, or not run at all: then no child is started.
_NO_CHILD_OPTIONS = frozenset({"--in-process", "-h", "--help"})


def makes_supervised_run(argv: list[str]) -> bool:
    """Whether the command line `argv` (without the program's name) is a supervised run."""
    return argv[:1] == ["simulate"] and not _NO_CHILD_OPTIONS.intersection(argv)


def open_standard_streams() -> None:
    """Give a closed standard stream (`orchestrator ... >&-`) /dev/null in its place: else
    the first file the command opens takes its descriptor, and whatever this process or a
    child it starts prints would be written into that file (a results file, a lock)."""
    import os
    for fd, name, mode in ((0, "stdin", "r"), (1, "stdout", "w"), (2, "stderr", "w")):
        try:
            os.fstat(fd)
        except OSError:
            null = os.open(os.devnull, os.O_RDWR)
            if null != fd:
                os.dup2(null, fd)   # inheritable, as a standard stream must be
                os.close(null)
            else:
                os.set_inheritable(fd, True)
        if getattr(sys, name) is None:   # Python found it closed at start-up
            setattr(sys, name, open(fd, mode, closefd=False))


def main() -> int:
    """Run the command line of this process; its exit code."""
    open_standard_streams()
    from .core import timeline
    timeline.mark("command started")
    argv = sys.argv[1:]
    if makes_supervised_run(argv):
        from .core.process import worker_handle
        worker_handle.start_spare()
        timeline.mark("child started")
    from .cli import main as command_line
    timeline.mark("command imported")
    code = command_line(argv)
    timeline.mark("command done")
    return code


def command() -> None:
    """The command: main(), then the process ends at once (cli.exit_after: the exit hooks
    run and the output is flushed, but no thread an in-process FMU left running keeps it
    waiting, and Python's own shutdown, some 20 to 40 ms of going through every object the
    imports made, is skipped)."""
    code = main()
    from .cli import exit_after
    exit_after(code)
