"""The `orchestrator` command's entry point (`command`, the console script, and
`python -m orchestrator`). For a supervised `simulate` it first starts the run's child
process (core/run_child.start_spare, which imports little), so that the child's start-up
(a fresh Python importing the core) overlaps this process's own imports; then it runs the
command line (cli.main). Any other command goes straight to cli.main."""
import sys

# What makes `simulate` run in this process, or not run at all: then no child is started.
_NO_CHILD_OPTIONS = frozenset({"--in-process", "-h", "--help"})


def makes_supervised_run(argv: list[str]) -> bool:
    """Whether the command line `argv` (without the program's name) is a supervised run."""
    return argv[:1] == ["simulate"] and not _NO_CHILD_OPTIONS.intersection(argv)


def main() -> int:
    """Run the command line of this process; its exit code."""
    from .core import timeline
    timeline.mark("command started")
    argv = sys.argv[1:]
    if makes_supervised_run(argv):
        from .core import run_child
        run_child.start_spare()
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
