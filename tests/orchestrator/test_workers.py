"""workers.run_each: one spawned process per run; a worker that dies is named with its exit
code while the others finish; bad input stops everything; Ctrl-C asks running workers to stop."""
import os
import signal
import sys
import threading
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from worker_tasks import task  # noqa: E402

from orchestrator.core.errors import OrchestratorError  # noqa: E402
from orchestrator.studies.workers import run_each  # noqa: E402


def run(items, workers=2):
    log = []
    results, interrupted = run_each(task, items, workers, label=str,
                                    status=lambda r: f": {r}", log=log.append)
    return results, interrupted, log


def test_results_come_back_in_order_and_a_dying_worker_is_named():
    results, interrupted, log = run(["a", "segfault", "b", "exit", "c"])
    assert results == ["A", None, "B", None, "C"] and not interrupted
    assert any("segfault: FAILED (its worker process died of SIGSEGV)" in line for line in log)
    assert any("exit: FAILED (its worker process ended with exit code 7" in line
               for line in log)


def test_bad_input_stops_everything_with_the_runs_label():
    with pytest.raises(OrchestratorError, match="bad input: x: refused"):
        run(["a", "bad input", "long", "long"])


def test_ctrl_c_cancels_what_has_not_started_and_stops_what_runs():
    timer = threading.Timer(3.0, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        results, interrupted, log = run(["long", "long", "a", "b"])
    finally:
        timer.cancel()
    assert interrupted
    assert results[:2] == ["stopped by SIGINT", "stopped by SIGINT"]
    assert results[2:] == [None, None]   # never started
