"""Moments of a run, from the command's start to its end, for the benchmark's start-up
breakdown (tests/benchmarks/bench.py): off unless the environment variable
ORCHESTRATOR_TIMELINE names a file, to which each process (the command, the run's child)
then appends a line `<wall-clock time [s]> <pid> <moment>` at each moment it reaches. The
clock is the wall clock, the one the processes share. A file that cannot be written turns
the timeline off, with a warning on stderr from each process: it never stops a run."""
import os
import sys
import time

_PATH = os.environ.get("ORCHESTRATOR_TIMELINE")


def mark(moment: str) -> None:
    """Note that this process reached `moment` (nothing, unless the timeline is on)."""
    global _PATH
    if not _PATH:
        return
    try:
        with open(_PATH, "a") as timeline:   # one short append: the processes' lines
            timeline.write(f"{time.time():.6f} {os.getpid()} {moment}\n")   # do not mix
    except OSError as error:
        print(f"warning: ORCHESTRATOR_TIMELINE={_PATH}: {error}; the timeline is off",
              file=sys.stderr)
        _PATH = None
