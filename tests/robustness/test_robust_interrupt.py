"""Interrupting a run (Ctrl-C, SIGTERM, SIGHUP): the results so far are flushed and marked
incomplete, the FMUs are freed, the temporary folders removed, and the command exits with 130.

`orchestrator simulate ssp/circle.ssp -o out` runs in a subprocess under observation
(observed/sitecustomize.py records the FMI life-cycle calls and every path written, in the
command's process and in the supervised child that runs the master); once
results.incomplete.csv holds rows, the signal is sent.
"""
import json
import shutil
import signal
import time

import pytest

from support.robust import (csv_lines, finish, last_line_is_complete, last_time,
                            leftover_temporary_folders, start)

CIRCLE_STOP_S = 150.0  # the circle's DefaultExperiment stopTime
WAIT_LIMIT_S = 120.0


@pytest.fixture(scope="module", params=["SIGINT", "SIGTERM", "SIGHUP"])
def interrupted(request, circle, tmp_path_factory):
    """(signal name, the run, its folder) of a circle run interrupted mid-way."""
    folder = tmp_path_factory.mktemp(f"interrupted_{request.param}")
    (folder / "ssp").mkdir()
    shutil.copy2(circle, folder / "ssp" / "circle.ssp")
    started = time.monotonic()
    process = start(["simulate", "ssp/circle.ssp", "-o", "out"], folder)
    partial = folder / "out" / "results.incomplete.csv"
    while (last_time(partial) or 0.0) <= 0.0:  # rows flushed to disk: the run is under way
        assert process.poll() is None, "the run ended before it could be interrupted"
        assert time.monotonic() - started < WAIT_LIMIT_S
        time.sleep(0.05)
    process.send_signal(getattr(signal, request.param))
    run = finish(process, folder, started, timeout=WAIT_LIMIT_S)
    return request.param, run, folder


@pytest.mark.slow
def test_the_results_so_far_are_kept_and_marked_incomplete(interrupted):
    _signal, run, folder = interrupted
    output = folder / "out"
    assert run.returncode > 0, run.text  # it ended by itself, not killed by the signal
    assert "Traceback" not in run.text
    assert not (output / "results.csv").exists()
    partial = output / "results.incomplete.csv"
    assert last_line_is_complete(partial)
    rows = len(csv_lines(partial)) - 1
    simulated = last_time(partial)
    assert rows > 1 and 0.0 < simulated < CIRCLE_STOP_S
    summary = json.loads((output / "summary.json").read_text())
    assert summary["complete"] is False
    assert summary["samples"] == rows and summary["simulated_time_s"] == simulated
    assert "INCOMPLETE" in run.stdout
    assert leftover_temporary_folders(folder) == []
    assert run.writes_outside(output, folder / "tmp") == []


def test_the_command_exits_130_with_every_fmu_freed(interrupted):
    signal_name, run, _folder = interrupted
    assert run.returncode == 130, run.text
    assert "interrupted" in run.stderr and signal_name in run.stderr
    assert "Fatal" not in run.stderr
    instantiated = [name for name, call in run.calls if call == "instantiate"]
    assert sorted(instantiated) == ["autopilot", "guidance", "vehicle"]
    assert run.unfreed() == []
    terminated = {name for name, call in run.calls if call == "terminate"}
    assert terminated == set(instantiated)
