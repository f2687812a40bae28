"""A run's start-up and its memory: the summary is measured on the columns kept while
the rows are written, not on results.csv read back; the Results of a run into a folder read
their own file when a column is first asked for; the run's child process starts before the
archive is read (and before the command's imports), and ends when no run takes it."""
import collections
import os
import pickle
import shutil
import tempfile

import numpy as np
import pytest

import orchestrator
from orchestrator import launch
from orchestrator.core import results, timeline
from orchestrator.core.process import worker_handle
from orchestrator.core.errors import OutputError, ParameterError, SimulationError
from orchestrator.core.run import run_archive
from orchestrator.core.run_options import RunOptions
from orchestrator.studies import measures
from orchestrator.studies.run import DEFAULT_SETTLING_TIME

QUIET = {"log": lambda _message: None}


@pytest.mark.slow
@pytest.mark.parametrize("supervise, keep_limit_bytes", [
    (True, results.KeepingSink.LIMIT_BYTES), (False, results.KeepingSink.LIMIT_BYTES),
    (True, 0)], ids=["supervised", "in-process", "too-long-to-keep"])
def test_the_summary_is_the_summary_of_the_written_file(built, tmp_path, monkeypatch,
                                                        supervise, keep_limit_bytes):
    """Every measure of summary.json equals the same measure taken on results.csv read back
    whole (what the summary was computed from before): the kept columns are all it reads,
    and their numbers are the file's; so are those read back from the file alone when the run
    is too long to keep them. Case 3 oscillates, so that every measure is there."""
    monkeypatch.setattr(results.KeepingSink, "LIMIT_BYTES", keep_limit_bytes)
    run = orchestrator.simulate(built["ssp"]["circle"], "case3", stop_time=60,
                                output_dir=tmp_path, make_plots=False, supervise=supervise,
                                **QUIET)
    from_file = measures.summarize(results.read_csv(run.csv_path), DEFAULT_SETTLING_TIME)
    assert {"mae_y_e_settled_m", "max_abs_y_e_settled_m", "mean_abs_tau_N_Nm",
            "oscillation_deg_s"} <= from_file.keys()
    assert {name: run.summary[name] for name in from_file} == from_file
    assert run.summary["simulated_time_s"] == 60.0 and from_file["samples"] == 6001


def test_a_runs_columns_are_its_own_file_even_once_the_folder_is_reused_or_gone(built,
                                                                               tmp_path):
    """The columns of a run into a folder are read when first asked for, from the file that
    run wrote, even after a later run wrote its results into the same folder and the folder
    was removed; they are the numbers of the same run kept in memory."""
    circle, folder = built["ssp"]["circle"], tmp_path / "out"
    first = orchestrator.simulate(circle, stop_time=2, output_dir=folder, make_plots=False,
                                  **QUIET)
    second = orchestrator.simulate(circle, stop_time=3, output_dir=folder, make_plots=False,
                                   **QUIET)
    shutil.rmtree(folder)
    in_memory = orchestrator.simulate(circle, stop_time=2, make_plots=False, **QUIET)
    assert list(first.columns) == list(in_memory.columns)
    assert all(np.array_equal(first[name], in_memory[name]) for name in in_memory.columns)
    assert first.time[-1] == 2.0 and second.time[-1] == 3.0 and len(second.time) == 301
    copied = pickle.loads(pickle.dumps(first.columns))   # pickled: the numbers themselves
    assert isinstance(copied, dict) and np.array_equal(copied["time"], in_memory.time)


def test_the_kept_columns_are_the_summarized_ones_and_time(built, tmp_path):
    """What a run keeps for its summary: time and every column of a summarized variable."""
    sink = results.KeepingSink(results.CsvWriter(tmp_path), measures.summarized_column)
    sink.start(["vehicle.x", "guidance.y_e", "vehicle.r", "guidance.x_e", "other.y_e"])
    sink.row(0.0, [1.0, 2.0, 3.0, 4.0, 5.0])
    sink.row(0.5, [6.0, 7.0, 8.0, 9.0, 10.0])
    kept = sink.kept.table()
    assert list(kept) == ["time", "guidance.y_e", "vehicle.r", "guidance.x_e", "other.y_e"]
    assert kept["other.y_e"].tolist() == [5.0, 10.0] and kept["time"].tolist() == [0.0, 0.5]
    path = sink.close(complete=True)
    assert results.read_csv(path)["vehicle.x"].tolist() == [1.0, 6.0]   # the file has all
    assert list(results.read_csv(path, measures.summarized_column)) == list(kept)


def test_a_run_too_long_to_keep_keeps_nothing_while_it_runs(tmp_path, monkeypatch):
    """Beyond the limit the kept rows are let go, so that memory does not grow with the run."""
    monkeypatch.setattr(results.KeepingSink, "LIMIT_BYTES", 8 * 2 * 100)   # 100 rows of two
    sink = results.KeepingSink(results.CsvWriter(tmp_path), measures.summarized_column)
    sink.start(["vehicle.x", "guidance.y_e"])
    for k in range(100):
        sink.row(k * 0.01, [1.0, 2.0])
    assert sink.kept_table()["time"].size == 100
    sink.row(1.0, [1.0, 2.0])
    assert sink.kept_table() is None and sink.rows == 101


def _children() -> set[int]:
    """This process's child processes (Linux /proc)."""
    found = set()
    for task in os.scandir(f"/proc/{os.getpid()}/task"):
        with open(os.path.join(task.path, "children")) as listing:
            found.update(int(pid) for pid in listing.read().split())
    return found


def test_a_run_refused_before_it_starts_ends_its_early_child(built, tmp_path, monkeypatch):
    """The child starts before the archive is read; a run refused then (an unknown
    parameter) ends it and removes its folder: no process and no file is left."""
    scratch_root = tmp_path / "tmp"
    scratch_root.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch_root))
    before = _children()
    with pytest.raises(ParameterError, match="no_such_parameter"):
        run_archive(built["ssp"]["circle"], RunOptions(
            overrides=("guidance.no_such_parameter=1",), stop_time=0.1), **QUIET)
    assert _children() == before
    assert list(scratch_root.iterdir()) == []


def test_the_commands_spare_child_is_the_one_the_run_takes(built, monkeypatch):
    """`orchestrator simulate` starts its child before its imports (launch, start_spare):
    the run takes that child and starts no other."""
    started = []

    class Counted(worker_handle.WorkerHandle):
        def __init__(self):
            started.append(self)
            super().__init__()
    monkeypatch.setattr(worker_handle, "WorkerHandle", Counted)
    worker_handle.start_spare()
    run = orchestrator.simulate(built["ssp"]["circle"], stop_time=0.1, make_plots=False,
                                **QUIET)
    assert run.summary["complete"] and len(started) == 1 and started[0].ended
    assert worker_handle._spare == []


def test_an_early_child_that_died_before_its_job_is_a_failed_run(built, monkeypatch):
    """A child that was started early and died before the run sent its job (killed, say)
    ends the run as a crash of the run's process (exit code 3), not as an internal error."""
    start_early = worker_handle.start_early

    def killed_early():
        child = start_early()
        child.process.kill()
        child.process.wait()
        return child
    monkeypatch.setattr(worker_handle, "start_early", killed_early)
    with pytest.raises(SimulationError, match="ended unexpectedly .killed by SIGKILL") as error:
        orchestrator.simulate(built["ssp"]["circle"], stop_time=0.1, make_plots=False,
                              **QUIET)
    assert error.value.exit_code == 3


@pytest.mark.parametrize("argv, supervised", [
    (["simulate", "ssp/circle.ssp"], True),
    (["simulate", "ssp/circle.ssp", "-p", "case3", "--stop-time", "30"], True),
    (["simulate", "ssp/circle.ssp", "--in-process"], False),
    (["simulate", "--help"], False),
    (["validate", "ssp/circle.ssp"], False),
    (["sweep", "ssp/circle.ssp", "--grid", "guidance.Delta=1,2"], False),
])
def test_only_a_supervised_simulate_starts_a_child_first(argv, supervised):
    assert launch.makes_supervised_run(argv) is supervised


def _results_file(folder, values):
    """A results.csv in `folder` with one column `x` holding `values` (a row each)."""
    writer = results.CsvWriter(folder)
    writer.start(["x"])
    for k, value in enumerate(values):
        writer.row(0.1 * k, [value])
    return writer.close(complete=True)


def _open_files() -> int:
    return len(os.listdir(f"/proc/{os.getpid()}/fd"))


def test_unread_columns_hold_at_most_open_limit_files_and_never_read_another_runs(
        tmp_path, monkeypatch):
    """Results kept unread hold their files open up to OPEN_LIMIT; beyond it the oldest lets
    its file go: read later, it reads its file again if that is still the run's own, and
    says so (OutputError, naming the file) if a later run replaced it. One still held reads
    its own run's numbers although its file was replaced too."""
    monkeypatch.setattr(results.CsvColumns, "OPEN_LIMIT", 2)
    monkeypatch.setattr(results.CsvColumns, "_open", collections.OrderedDict())
    before = _open_files()
    folders = [tmp_path / name for name in ("a", "b", "c", "d")]
    kept = [results.CsvColumns(_results_file(folder, [float(k), k + 0.5]))
            for k, folder in enumerate(folders)]
    assert _open_files() == before + 2   # the two newest
    assert kept[0]["x"].tolist() == [0.0, 0.5]   # let go, its file unchanged: read again
    _results_file(folders[1], [9.0])              # a later run into b's folder, and c's
    _results_file(folders[2], [9.0])
    with pytest.raises(OutputError, match="gone or was replaced") as error:
        kept[1]["x"]
    assert error.value.file == str(folders[1] / "results.csv")
    assert kept[2]["x"].tolist() == [2.0, 2.5]   # held open: its own run's numbers
    assert kept[3]["x"].tolist() == [3.0, 3.5] and _open_files() == before


def test_the_timeline_writes_each_moment_and_a_file_it_cannot_write_only_turns_it_off(
        tmp_path, monkeypatch, capsys):
    """core/timeline.py: a line per moment (time, pid, moment) when ORCHESTRATOR_TIMELINE
    names a writable file; a warning and no more marks when it cannot be written."""
    path = tmp_path / "timeline.txt"
    monkeypatch.setattr(timeline, "_PATH", str(path))
    timeline.mark("first")
    timeline.mark("second moment")
    lines = [line.split(" ", 2) for line in path.read_text().splitlines()]
    assert [(int(pid), moment) for _at, pid, moment in lines] == \
        [(os.getpid(), "first"), (os.getpid(), "second moment")]
    assert float(lines[0][0]) <= float(lines[1][0])
    monkeypatch.setattr(timeline, "_PATH", str(tmp_path / "no such folder" / "t.txt"))
    timeline.mark("lost")
    timeline.mark("lost again")
    assert capsys.readouterr().err.count("the timeline is off") == 1
    assert timeline._PATH is None


def test_a_run_child_whose_supervisor_stopped_listening_ends_quietly(built, tmp_path, capfd):
    """The run's child tells its supervisor every step of the way; when the supervisor is
    gone (its end of the pipe closed), the child frees its FMUs and ends with
    ORPHANED_EXIT, printing no traceback."""
    from orchestrator.core import parameters, ssp
    from orchestrator.core.process.lifecycle import ORPHANED_EXIT
    from orchestrator.core.modeldescription import described
    from orchestrator.core.run import experiment_settings, recording_for
    system = ssp.load_ssp(built["ssp"]["circle"], tmp_path / "ssp")
    child = worker_handle.WorkerHandle()
    job = worker_handle.Job(system, parameters.resolve_parameters(system, None, []),
                            experiment_settings(system, stop_time=1.0), recording_for(system),
                            [], described(c.fmu_path for c in system.components.values()),
                            *child.open_files())
    child.replies.close()   # the supervisor stops listening
    child.requests.send(job)
    assert child.end() == ORPHANED_EXIT
    assert "Traceback" not in capfd.readouterr().err
