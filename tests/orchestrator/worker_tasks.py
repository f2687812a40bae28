"""Tasks for test_workers: a worker that returns, one that dies, one that reports bad input."""
import ctypes
import os
import time

from orchestrator.core.errors import ParameterError
from orchestrator.studies import workers


def task(kind: str):
    if kind == "segfault":
        ctypes.string_at(0)           # reads address 0: SIGSEGV
    if kind == "exit":
        os._exit(7)
    if kind == "bad input":
        raise ParameterError("refused", element="x", value=1)
    if kind == "long":                # runs until its stop request is set (Ctrl-C)
        stop = workers.stop_request()
        started = time.monotonic()
        while not stop.signal_name and time.monotonic() - started < 60:
            time.sleep(0.01)
        return f"stopped by {stop.signal_name}"
    return kind.upper()
