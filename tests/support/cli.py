"""The command line as a user runs it: `python -m orchestrator ARGS...` in a process of its own."""
import subprocess
import sys


def run_cli(*args):
    """The finished process of `orchestrator ARGS...` (its exit code, stdout and stderr)."""
    return subprocess.run([sys.executable, "-m", "orchestrator", *map(str, args)],
                          capture_output=True, text=True, timeout=300)
