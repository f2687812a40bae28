"""What a hostile tester broke in a third round, each tried again as it was broken: threads of
one process sharing an output folder, a closed stdout, options that slipped through, a
summary's command that did not rerun its run, a stopped run child, several structural
problems of one SSD, concurrent rebuilds of a stale archive, results inside an SSP source
folder, sweep tables written in place, campaigns sharing a folder, a lost or wrong Dask
scheduler and a full disk."""
import json
import math
import os
import shlex
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from support.robust import environment, finish, last_time, run_cli, start

from orchestrator.core.errors import OutputError  # noqa: E402


def error_lines(run) -> list[str]:
    return [line for line in run.stderr.splitlines() if line.startswith("error: ")]


def one_error(run, *fragments, code=2) -> str:
    assert run.returncode == code, run.text
    assert "Traceback" not in run.text, run.text
    errors = error_lines(run)
    assert len(errors) == 1, run.stderr
    for fragment in fragments:
        assert fragment in errors[0], (fragment, errors[0])
    return errors[0]


def wait_for_rows(csv_path: Path, alive, timeout_s: float = 120.0) -> None:
    started = time.monotonic()
    while (last_time(csv_path) or 0.0) <= 0.0:
        assert alive() and time.monotonic() - started < timeout_s
        time.sleep(0.02)


# --------------------------------------------------------------------------------------------
# One output folder, two threads of one process
# --------------------------------------------------------------------------------------------

class _Stop:
    signal_name = None


def test_a_second_thread_running_into_a_folder_in_use_is_refused(circle, tmp_path):
    """Two runs of one process into one folder: the second is refused, as a second process
    is, and the first's results are its own."""
    from orchestrator import simulate
    output = tmp_path / "out"
    stop = _Stop()
    first: dict = {}

    def long_run():
        try:
            # long enough never to end by itself: it is stopped once the second is refused
            first["results"] = simulate(circle, "case3", stop_time=3000, output_dir=output,
                                        make_plots=False, log=lambda _m: None,
                                        stop_request=stop)
        except Exception as error:   # noqa: BLE001 - looked at below
            first["error"] = error
    thread = threading.Thread(target=long_run)
    thread.start()
    try:
        wait_for_rows(output / "results.incomplete.csv", thread.is_alive)
        with pytest.raises(OutputError, match="in use by another run"):
            simulate(circle, "case6", stop_time=2, output_dir=output, make_plots=False,
                     log=lambda _m: None)
    finally:
        stop.signal_name = "SIGTERM"   # the first stops between two steps
        thread.join(60)
    summary = json.loads((output / "summary.json").read_text())
    assert summary["parameter_set"] == "case3"
    assert "interrupted" in str(first.get("error")), first


@pytest.mark.slow
def test_runs_of_other_settling_times_get_other_default_folders(circle, tmp_path):
    """The settled measures are part of what a run is: two settling times, two folders."""
    for settling in (["--settling-time", "50"], ["--settling-time", "20"],
                     ["--settling-time", "10"], []):   # the last: the default, 50 s
        run = run_cli(["simulate", circle, "--stop-time", "2", "--no-plots", *settling],
                      tmp_path, driver=False)
        assert run.returncode == 0, run.text
    summaries = [json.loads(path.read_text()) for path in
                 (tmp_path / "results").glob("*/summary.json")]
    assert sorted(s["settling_time_s"] for s in summaries) == [10.0, 20.0, 50.0]


def test_the_thread_holding_a_folder_lock_may_take_it_again_and_others_may_not(tmp_path):
    from orchestrator.core.results import FolderLock
    refused = []
    with FolderLock(tmp_path / "out"):
        with FolderLock(tmp_path / "out"):   # the plots of a run, under its run's lock
            def other():
                try:
                    with FolderLock(tmp_path / "out"):
                        refused.append(False)
                except OutputError as error:
                    refused.append("another thread" in str(error))
            thread = threading.Thread(target=other)
            thread.start()
            thread.join()
    assert refused == [True]
    with FolderLock(tmp_path / "out"):   # released: free again
        pass


# --------------------------------------------------------------------------------------------
# A closed stdout
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("closed", ["stdout", "stdout and stderr"])
def test_a_run_with_its_stdout_closed_succeeds(circle, tmp_path, closed):
    streams = "1" if closed == "stdout" else "1 2"
    script = ("import os, subprocess, sys\n"
              f"for fd in ({streams.replace(' ', ', ')},):\n"
              "    os.close(fd)\n"
              "sys.exit(subprocess.call(sys.argv[1:], close_fds=False))\n")
    command = [sys.executable, "-c", script, sys.executable, "-m", "orchestrator",
               "simulate", str(circle), "-o", "out", "--no-plots", "--stop-time", "2"]
    done = subprocess.run(command, cwd=tmp_path, env=environment(tmp_path),
                          stderr=subprocess.PIPE, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["complete"]
    header = (tmp_path / "out" / "results.csv").read_text().splitlines()[0]
    assert header.startswith("time [s],")   # nothing printed into the results


# --------------------------------------------------------------------------------------------
# Options that slipped through
# --------------------------------------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("command, fragments", [
    (["sweep", "--grid", "guidance.Delta=3,3.0,4"], ["--grid", "given twice", "3.0"]),
    (["sweep", "--grid", "guidance.Delta=3:3:4"], ["--grid", "given twice", "3:3:4"]),
    (["sweep", "--random", "guidance.Delta=uniform(2,4)", "--samples", "2", "--seed", "-1"],
     ["--seed", "-1"]),
    (["sweep", "--grid", "guidance.Delta=3,4", "--settling-time", "nan"],
     ["--settling-time", "nan"]),
    (["simulate", "--step-timeout", "-1"], ["--step-timeout", "-1"]),
    (["simulate", "--step-timeout", "nan"], ["--step-timeout", "nan"]),
    (["simulate", "--settling-time", "-5"], ["--settling-time", "-5"]),
    (["stability", "--grid", "guidance.k_eso=0.1,0.2", "--fit-from", "nan"],
     ["--fit-from", "nan"]),
    (["compare", "--laws", "los", "--settling-time", "inf"], ["--settling-time", "inf"]),
])
def test_options_that_slipped_through_are_refused_before_any_run(circle, tmp_path, command,
                                                                 fragments):
    run = run_cli([command[0], circle, "-o", "out", "--stop-time", "2", *command[1:]],
                  tmp_path)
    one_error(run, *fragments)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("option, value", [
    ("stop_time", True), ("step_size", False), ("settling_time", "a"),
    ("settling_time", -1.0), ("step_timeout", float("nan")), ("step_timeout", -1),
    ("output_interval", True),
])
def test_api_values_that_are_not_numbers_are_refused_before_any_run(circle, tmp_path, option,
                                                                    value):
    from orchestrator import simulate
    from orchestrator.core.errors import ParameterError
    with pytest.raises(ParameterError) as raised:
        simulate(circle, **{"stop_time": 2, option: value}, output_dir=tmp_path / "out",
                 make_plots=False, log=lambda _m: None)
    assert raised.value.value is value or repr(value) in str(raised.value), raised.value
    assert not (tmp_path / "out" / "results.incomplete.csv").exists()
    assert not (tmp_path / "out" / "results.csv").exists()


# --------------------------------------------------------------------------------------------
# The summary's command reruns the run
# --------------------------------------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("options", [
    ["--settling-time", "1.5", "--set", "guidance.Delta=3", "--output-interval", "0.05",
     "--no-plots"],
    ["-p", "case2", "--settling-time", "0", "--isolate", "guidance", "--no-plots",
     "--output-variables", "guidance.*", "vehicle.psi"],
])
def test_the_summarys_command_reruns_the_same_run(circle, tmp_path, options):
    first = run_cli(["simulate", circle, "-o", "out", "--stop-time", "3", *options], tmp_path)
    assert first.returncode == 0, first.text
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    words = shlex.split(summary["command"])
    assert words[:2] == ["orchestrator", "simulate"]
    again = run_cli(words[1:], tmp_path)   # as recorded: into its default folder
    assert again.returncode == 0, again.text
    [folder] = [path.parent for path in (tmp_path / "results").glob("*/summary.json")]
    rerun = json.loads((folder / "summary.json").read_text())
    varying = {"wall_time_s", "results_csv"}
    assert {k: v for k, v in rerun.items() if k not in varying} == \
        {k: v for k, v in summary.items() if k not in varying}
    assert (folder / "results.csv").read_bytes() == \
        (tmp_path / "out" / "results.csv").read_bytes()


# --------------------------------------------------------------------------------------------
# Tables written aside and renamed
# --------------------------------------------------------------------------------------------

class _RowThatFails(dict):
    """A row whose values cannot be read: the writer stops there, as if killed (or the disk
    full) in the middle of the table."""

    def __init__(self, failure: BaseException):
        super().__init__()
        self.failure = failure

    def get(self, *_args):
        raise self.failure


@pytest.mark.parametrize("failure", [KeyboardInterrupt(), OSError(28, "No space left on device")])
def test_a_sweep_table_cut_short_leaves_the_old_table_whole(tmp_path, failure):
    from orchestrator.studies import sweep
    rows = [{"guidance.Delta": float(i), "status": "completed", "key": f"k{i}"}
            for i in range(2000)]
    old = sweep.write_table(rows, tmp_path, ["guidance.Delta"])[0].read_bytes()
    with pytest.raises((KeyboardInterrupt, OutputError)) as raised:
        sweep.write_table([*rows[:1000], _RowThatFails(failure), *rows], tmp_path,
                          ["guidance.Delta"])
    if isinstance(failure, OSError):
        assert "sweep.csv" in str(raised.value) and "No space" in str(raised.value)
    assert (tmp_path / "sweep.csv").read_bytes() == old
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep.csv"] + \
        (["sweep.parquet"] if (tmp_path / "sweep.parquet").exists() else [])


# --------------------------------------------------------------------------------------------
# validate lists every structural problem of an SSD
# --------------------------------------------------------------------------------------------

def test_validate_lists_every_structural_problem_of_an_ssd(circle, tmp_path):
    from support.robust import replace_once, variant

    def edit(text):
        for connector in ("x", "y"):
            text = replace_once(
                text, f'startConnector="{connector}" endElement="guidance" '
                      f'endConnector="{connector}"',
                f'startConnector="{connector}" endElement="guidance" '
                f'endConnector="nosuch_{connector}"')
        text = replace_once(text, 'startConnector="psi" endElement="guidance"',
                            'startConnector="psi" endElement="ghost"')
        return text.replace('<ssd:Connector name="u" kind="output"><ssc:Real unit="m/s"/>',
                            '<ssd:Connector name="u" kind="output">', 1)
    from support.robust import archive_members
    cases = {name: edit(data.decode()) for name, data in archive_members(circle).items()
             if name.endswith(".ssd") and "/" not in name}
    assert len(cases) > 2   # every case's SSD has the same problems: listed once
    broken = variant(circle, tmp_path / "broken.ssp", files=cases)
    run = run_cli(["validate", broken], tmp_path)
    assert run.returncode == 1, run.text
    assert "Traceback" not in run.text
    for value in ("guidance.nosuch_x", "guidance.nosuch_y", "'ghost'", "connector has no type"):
        assert sum(value in line for line in run.stdout.splitlines()) == 1, (value, run.stdout)
    assert "4 problem(s)" in run.stdout, run.stdout
    # a run stops at the first, before anything runs
    simulated = run_cli(["simulate", broken, "-o", "out", "--stop-time", "1"], tmp_path)
    one_error(simulated, "broken.ssp/SystemStructure.ssd")
    assert not (tmp_path / "out").exists()


# --------------------------------------------------------------------------------------------
# A stopped run child is not a hung FMU
# --------------------------------------------------------------------------------------------

def run_child_of(pid: int) -> int:
    from support.robust import descendants
    for child in descendants(pid):
        try:
            if b"orchestrator.core.process.worker" in Path(f"/proc/{child}/cmdline").read_bytes():
                return child
        except OSError:
            continue
    raise AssertionError(f"no run child under {pid}")


@pytest.mark.slow
@pytest.mark.parametrize("then", ["wait", "SIGTERM"])
def test_a_stopped_run_child_is_reported_as_not_responding(circle, tmp_path, then):
    output = tmp_path / "out"
    started = time.monotonic()
    process = start(["simulate", circle, "-o", output, "--no-plots", "--stop-time", "3000",
                     "--step-timeout", "2"], tmp_path)
    try:
        wait_for_rows(output / "results.incomplete.csv", lambda: process.poll() is None)
        child = run_child_of(process.pid)
        os.kill(child, signal.SIGSTOP)
        stopped = time.monotonic()
        if then == "SIGTERM":
            time.sleep(0.5)
            process.send_signal(signal.SIGTERM)
        run = finish(process, tmp_path, started, timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert time.monotonic() - stopped < 15
    error = one_error(run, "the run's process", "stopped responding", "SIGSTOP",
                      code=3 if then == "wait" else 130)
    assert "FMU hangs" not in error and "did not return" not in error
    summary = json.loads((output / "summary.json").read_text())
    assert not summary["complete"] and "stopped responding" in summary["error"]
    assert (last_time(output / "results.incomplete.csv") or 0.0) > 0.0


# --------------------------------------------------------------------------------------------
# A project's stale archive, rebuilt by several commands at once
# --------------------------------------------------------------------------------------------

@pytest.fixture
def project_copy(built, project, tmp_path) -> Path:
    """A copy of the project with ssp/circle/ and the built FMUs (newer than their sources,
    as copied with their times): its archive is missing, so the first run builds it."""
    import shutil
    root = tmp_path / "project"
    shutil.copytree(project.fmus_dir, root / "fmus", ignore=shutil.ignore_patterns(
        "__pycache__"))
    shutil.copytree(project.root / "ssp" / "circle", root / "ssp" / "circle")
    shutil.copytree(project.build_dir, root / "build" / "fmus")
    return root


@pytest.mark.slow
def test_three_runs_of_a_stale_archive_at_once_all_succeed_and_build_it_once(project_copy,
                                                                            tmp_path):
    archive = project_copy / "ssp" / "circle.ssp"
    ended = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                           capture_output=True, text=True).stdout.strip()
    left = archive.with_name(f".circle.ssp.{ended}.1.partial")   # a build killed once
    left.write_bytes(b"PK half an archive")
    cases = [tmp_path / f"run{i}" for i in range(3)]
    started = time.monotonic()
    processes = []
    for case in cases:
        case.mkdir()
        processes.append(start(["simulate", archive, "-o", case / "out", "--no-plots",
                                "--stop-time", "1"], case, driver=False))
    runs = [finish(process, case, started) for process, case in zip(processes, cases)]
    for run in runs:
        assert run.returncode == 0, run.text
        assert "Traceback" not in run.text
    assert sum("building it first" in run.stderr for run in runs) == 1
    assert sorted(p.name for p in archive.parent.iterdir()) == ["circle", "circle.ssp"]
    for case in cases:
        assert json.loads((case / "out" / "summary.json").read_text())["complete"]


def test_the_builder_knows_the_marks_of_an_output_folder():
    from orchestrator.builder import build
    from orchestrator.core import results
    assert build.OUTPUT_MARKS == (results.LOCK_NAME, results.STORE_FOLDER)


@pytest.mark.slow
def test_a_runs_files_inside_an_ssp_source_folder_never_go_into_its_archive(project_copy):
    import zipfile
    source = project_copy / "ssp" / "circle"
    archive = project_copy / "ssp" / "circle.ssp"
    for output in (source / "out", source / "resources" / "out"):
        run = run_cli(["simulate", archive, "-o", output, "--stop-time", "2"], project_copy)
        assert run.returncode == 0, run.text
        assert (output / "trajectory.png").exists()
    again = run_cli(["simulate", archive, "-o", source / "out", "--stop-time", "2"],
                    project_copy)
    assert again.returncode == 0 and "building" not in again.stderr, again.text
    time.sleep(0.01)
    (source / "SystemStructure.ssd").touch()   # a real change: the archive is rebuilt
    rebuilt = run_cli(["simulate", archive, "-o", source / "out", "--stop-time", "2"],
                      project_copy)
    assert rebuilt.returncode == 0 and "building it first" in rebuilt.stderr, rebuilt.text
    with zipfile.ZipFile(archive) as packed:
        names = packed.namelist()
    assert not [name for name in names if "out/" in name or "lock" in name], names
    assert {name.split("/")[0] for name in names if "/" in name} == {"resources"}
    assert all(name.endswith((".ssv", ".fmu")) for name in names if "/" in name), names


# --------------------------------------------------------------------------------------------
# --scheduler at a server that is not a Dask scheduler
# --------------------------------------------------------------------------------------------

@pytest.fixture
def silent_server():
    """A TCP server that accepts every connection and never answers (as an HTTP server
    does to Dask's handshake): its address."""
    import socket
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    held = []

    def accept():
        while True:
            try:
                held.append(server.accept()[0])
            except OSError:
                return
    threading.Thread(target=accept, daemon=True).start()
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    server.close()
    for connection in held:
        connection.close()


@pytest.mark.slow
@pytest.mark.parametrize("then", ["wait", "SIGTERM", "SIGINT"])
def test_a_scheduler_address_that_is_no_dask_scheduler_is_a_bounded_wait(circle, tmp_path,
                                                                         silent_server,
                                                                         then):
    from orchestrator.core.campaign import CONNECT_TIMEOUT_S
    started = time.monotonic()
    process = start(["sweep", circle, "--grid", "guidance.Delta=3,4", "--stop-time", "2",
                     "-o", "out", "--scheduler", silent_server], tmp_path, driver=False)
    if then != "wait":
        time.sleep(2.0)
        process.send_signal(getattr(signal, then))
        signalled = time.monotonic()
    run = finish(process, tmp_path, started, timeout=CONNECT_TIMEOUT_S + 30)
    if then == "wait":
        one_error(run, "--scheduler", silent_server, "no Dask scheduler answered")
        assert run.seconds < CONNECT_TIMEOUT_S + 10
    else:
        one_error(run, "interrupted", code=130)
        assert time.monotonic() - signalled < 5


# --------------------------------------------------------------------------------------------
# A Dask scheduler killed while its campaign runs
# --------------------------------------------------------------------------------------------

class DaskCluster:
    """`dask scheduler` and one `dask worker` (one thread) on a port of 127.0.0.1, in a
    folder of their own; started again at the same address by `start`."""

    def __init__(self, folder: Path):
        import socket
        with socket.socket() as probe:
            probe.bind(("127.0.0.1", 0))
            self.port = probe.getsockname()[1]
        self.address = f"tcp://127.0.0.1:{self.port}"
        self.folder = folder
        folder.mkdir()
        self.processes: list = []

    def start(self) -> None:
        dask = Path(sys.executable).with_name("dask")
        quiet = {"cwd": self.folder, "stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
        self.processes = [subprocess.Popen([str(dask), "scheduler", "--host", "127.0.0.1",
                                            "--port", str(self.port), "--no-dashboard"],
                                           **quiet)]
        self.processes.append(subprocess.Popen(
            [str(dask), "worker", self.address, "--nthreads", "1", "--host", "127.0.0.1",
             "--no-dashboard"], **quiet))
        from distributed import Client
        with Client(self.address, timeout=60) as client:
            client.wait_for_workers(1, timeout=120)

    def kill_scheduler(self) -> None:
        self.processes[0].kill()
        self.processes[0].wait()

    def stop(self) -> None:
        for process in reversed(self.processes):
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
        for process in self.processes:
            try:
                process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()


@pytest.fixture
def dask_cluster(tmp_path):
    cluster = DaskCluster(tmp_path / "cluster")
    cluster.start()
    yield cluster
    cluster.stop()


@pytest.mark.slow
@pytest.mark.parametrize("command", [
    ["sweep", "--grid", "guidance.Delta=2,3,4,5"],
    ["compare", "--laws", "los,ilos,alos,ielos"],
])
def test_a_campaign_that_loses_its_scheduler_says_so_keeps_its_runs_and_resumes(
        circle, tmp_path, dask_cluster, command):
    arguments = [command[0], circle, *command[1:], "--stop-time", "40", "-o", "out",
                 "--scheduler", dask_cluster.address]
    started = time.monotonic()
    process = start(arguments, tmp_path, driver=False)
    try:
        while "[1/4]" not in (tmp_path / "stderr.txt").read_text():
            assert process.poll() is None and time.monotonic() - started < 180, \
                (tmp_path / "stderr.txt").read_text()
            time.sleep(0.05)
        dask_cluster.kill_scheduler()
        run = finish(process, tmp_path, started, timeout=120)
    finally:
        if process.poll() is None:
            process.kill()
    error = one_error(run, "the Dask cluster was lost", dask_cluster.address, code=3)
    assert "1 of 4 runs complete" in error or "2 of 4 runs complete" in error, error
    stored = list((tmp_path / "out" / ".campaign").glob("*.json"))
    assert len(stored) in (1, 2)
    dask_cluster.stop()
    dask_cluster.start()   # a new scheduler at the same address: the rest is run
    again = run_cli(arguments, tmp_path, driver=False)
    assert again.returncode == 0, again.text
    assert f"{len(stored)} run(s) already done" in again.stderr, again.stderr


# --------------------------------------------------------------------------------------------
# One campaign per folder, its kept results named by their runs' keys, nothing stale
# --------------------------------------------------------------------------------------------

@pytest.mark.slow
def test_a_second_campaign_into_a_folder_in_use_is_refused(circle, tmp_path):
    started = time.monotonic()
    first_case, second_case = tmp_path / "a", tmp_path / "b"
    first_case.mkdir()
    first = start(["sweep", circle, "--grid", "guidance.Delta=2,3,4,5", "--stop-time", "60",
                   "--workers", "1", "-o", tmp_path / "out"], first_case, driver=False)
    try:
        while "[1/4]" not in (first_case / "stderr.txt").read_text():
            assert first.poll() is None and time.monotonic() - started < 180
            time.sleep(0.05)
        for command in (["sweep", circle, "--grid", "guidance.Delta=6,7"],
                        ["compare", circle, "--laws", "los"],
                        ["simulate", circle, "--no-plots"]):   # the holder is named
            second = run_cli([*command, "--stop-time", "2", "-o", tmp_path / "out"],
                             second_case, driver=False)
            one_error(second, "in use by another campaign", "pid ")
    finally:
        first.send_signal(signal.SIGTERM)
        finish(first, first_case, started)
    from orchestrator.studies.sweep import read_table
    # the table is the first campaign's alone: none of the refused sweep's points in it
    swept = {float(row["guidance.Delta"]) for row in read_table(tmp_path / "out" / "sweep.csv")}
    assert swept == {2.0, 3.0, 4.0, 5.0}


def kept_runs(folder: Path) -> dict[str, float]:
    """runs/<key>/: each kept run's Delta, from its own summary's one override."""
    kept = {}
    for path in (folder / "runs").iterdir():
        [override] = json.loads((path / "summary.json").read_text())["overrides"]
        name, value = override.split("=")
        assert name == "guidance.Delta"
        kept[path.name] = float(value)
    return kept


@pytest.mark.slow
def test_kept_results_are_named_by_their_runs_key_and_hold_that_run(circle, tmp_path):
    from orchestrator.studies.sweep import read_table
    out = tmp_path / "out"
    common = ["sweep", circle, "--stop-time", "2", "--no-plots", "--workers", "2", "-o", out]
    resumed = run_cli([*common, "--grid", "guidance.Delta=2,3"], tmp_path, driver=False)
    assert resumed.returncode == 0, resumed.text
    assert not (out / "runs").exists()
    # the same campaign again, now keeping results: the stored runs are run again for them
    kept = run_cli([*common, "--grid", "guidance.Delta=2,3", "--keep-results"], tmp_path,
                   driver=False)
    assert kept.returncode == 0, kept.text
    rows = read_table(out / "sweep.csv")
    assert kept_runs(out) == {row["key"]: float(row["guidance.Delta"]) for row in rows}
    # another campaign into the folder: its own runs, by key; the other's are gone
    other = run_cli([*common, "--grid", "guidance.Delta=4,5,2", "--keep-results"], tmp_path,
                    driver=False)
    assert other.returncode == 0, other.text
    rows = read_table(out / "sweep.csv")
    assert [float(row["guidance.Delta"]) for row in rows] == [4.0, 5.0, 2.0]
    assert kept_runs(out) == {row["key"]: float(row["guidance.Delta"]) for row in rows}


@pytest.mark.slow
def test_a_comparison_of_fewer_laws_leaves_no_folder_of_the_others(circle, tmp_path):
    out = tmp_path / "out"
    for laws in ("los,ilos", "los"):
        run = run_cli(["compare", circle, "--laws", laws, "--stop-time", "2", "-o", out],
                      tmp_path, driver=False)
        assert run.returncode == 0, run.text
    assert not (out / "ilos").exists() and (out / "los" / "summary.json").exists()
    assert "ilos" not in (out / "compare.md").read_text()


# --------------------------------------------------------------------------------------------
# A full disk
# --------------------------------------------------------------------------------------------

@pytest.fixture
def small_disk(tmp_path):
    """`mount(kib)`: a folder on a tmpfs of that size, unmounted at the end (a full disk
    for real; CI runs as root; skipped only where mounting is not permitted)."""
    mounted = []

    def mount(kib: int) -> Path:
        folder = tmp_path / f"disk{len(mounted)}"
        folder.mkdir()
        done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={kib}k", "tmpfs",
                               str(folder)], capture_output=True, text=True)
        if done.returncode != 0:
            pytest.skip(f"cannot mount a tmpfs here: {done.stderr.strip()}")
        mounted.append(folder)
        return folder
    yield mount
    for folder in mounted:
        subprocess.run(["umount", "-l", str(folder)], check=False)


def whole_rows(path: Path) -> list[list[str]]:
    import csv
    text = path.read_bytes().decode()
    assert text.endswith("\r\n"), text[-200:]
    rows = list(csv.reader(text.split("\r\n")[:-1]))
    assert len(rows) > 2 and all(len(row) == len(rows[0]) for row in rows)
    for row in rows[1:]:
        assert all(math.isfinite(float(cell)) for cell in row)
    return rows


@pytest.mark.slow
@pytest.mark.parametrize("where", ["supervised", "in-process"])
def test_a_disk_that_fills_during_the_run_keeps_whole_rows_and_says_so(circle, tmp_path,
                                                                       small_disk, where):
    disk = small_disk(1000)   # a block of 512 rows fits, not two
    output = disk / "out"
    run = run_cli(["simulate", circle, "-o", output, "--stop-time", "60", "--no-plots",
                   *(["--in-process"] if where == "in-process" else [])], tmp_path,
                  driver=False)
    error = one_error(run, "results.incomplete.csv", "No space left on device")
    assert "summary.json" not in error or "either" in error
    assert not (output / "results.csv").exists()
    whole_rows(output / "results.incomplete.csv")
    if (output / "summary.json").exists():
        summary = json.loads((output / "summary.json").read_text())
        assert not summary["complete"] and "No space" in summary["error"]


@pytest.mark.slow
def test_a_disk_that_fills_while_plotting_is_bad_output_and_the_summary_says_so(
        circle, tmp_path, small_disk):
    disk = small_disk(400)   # results.csv and summary.json of 3 s fit, the plots do not
    output = disk / "out"
    run = run_cli(["simulate", circle, "-o", output, "--stop-time", "3"], tmp_path,
                  driver=False)
    error = one_error(run, "No space left on device")
    assert ".png" in error or "report.html" in error, error
    whole_rows(output / "results.csv")
    summary = json.loads((output / "summary.json").read_text())
    assert summary["complete"] and "No space" in summary["files_error"]
    assert not [p.name for p in output.iterdir() if "partial" in p.name]


def test_a_remote_runs_files_on_a_full_disk_are_an_output_error_naming_them(small_disk):
    """A remote worker's files come back with its row and are written by the master: on a
    full disk, an OutputError naming the file (not an internal error), nothing half."""
    from orchestrator.core import campaign, campaign_worker
    from orchestrator.core.progress import CampaignProgress
    disk = small_disk(100)
    target = disk / "runs" / "k1" / "results.csv"

    class Finished:
        status = "finished"

        @staticmethod
        def result():
            return campaign_worker.TaskResult({"status": campaign.COMPLETED},
                                              {str(target): b"0.0,1.0\r\n" * 40_000})
    pending = campaign._Pending("k1", campaign.PlannedRun("k1", Path("a.ssp"), {}))
    with pytest.raises(OutputError, match="results.csv.*No space left"):
        campaign._collect(Finished(), pending, None, {}, CampaignProgress(1), print)
    assert not target.exists() and list(target.parent.iterdir()) == []
