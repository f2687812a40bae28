"""The `orchestrator` command's entry point. For a supervised `simulate` it first starts the
run's child process (core/supervisor.start_spare), so that the child's start-up (a fresh Python
importing numpy and fmpy) overlaps this process's own import of the command's modules; then
it runs the command line (cli.main). Any other command goes straight to cli.main."""
import sys

# What makes `simulate` run in this process, or not run at all: then no child is started.
_NO_CHILD_OPTIONS = frozenset({"--in-process", "-h", "--help"})


def makes_supervised_run(argv: list[str]) -> bool:
    """Whether the command line `argv` (without the program's name) is a supervised run."""
    return argv[:1] == ["simulate"] and not _NO_CHILD_OPTIONS.intersection(argv)


def main() -> int:
    argv = sys.argv[1:]
    if makes_supervised_run(argv):
        from .core import supervisor
        supervisor.start_spare()
    from .cli import main as command_line
    return command_line(argv)
