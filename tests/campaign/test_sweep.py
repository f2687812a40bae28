"""`orchestrator sweep` on the campaign engine: the same table from one local worker, two, and
a Dask cluster started here on 127.0.0.1; resumption after SIGTERM; a failing run recorded
while the others finish; bad input refused before any run.

Runs are short (a few seconds simulated) to keep the suite fast. Tables are compared without
their wall-time column, the only one that may differ between two executions of the same runs.
"""
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from orchestrator.core import campaign
from orchestrator.studies import sweep

GRID = ("guidance.k_eso=0.5,2", "autopilot.Kp_psi=200:401:2")   # 4 runs, two parameters
STOP_TIME = 3.0
SET = "ielos"   # k_eso is IELOS's gain: the circle's default set, colos, does not read it


def request(ssp, **changes) -> sweep.SweepRequest:
    return sweep.SweepRequest(str(ssp), grids=GRID, stop_time=STOP_TIME,
                              **{"parameter_set": SET, **changes})


def table(folder: Path) -> list[dict]:
    return [{k: v for k, v in row.items() if k != "wall_time_s"}
            for row in sweep.read_table(folder / "sweep.csv")]


def cli(*arguments, **options):
    return subprocess.run([sys.executable, "-m", "orchestrator", "sweep", *arguments],
                          capture_output=True, text=True, timeout=600, **options)


@pytest.fixture(scope="module")
def one_worker(built, tmp_path_factory):
    folder = tmp_path_factory.mktemp("one")
    result = sweep.sweep(request(built["ssp"]["circle"]), folder,
                         cluster=campaign.Cluster(workers=1), log=lambda _m: None)
    return folder, result


@pytest.mark.slow
def test_two_local_workers_give_the_table_of_one(one_worker, built, tmp_path):
    folder, result = one_worker
    assert [row["status"] for row in result.rows] == ["completed"] * 4
    two = sweep.sweep(request(built["ssp"]["circle"]), tmp_path,
                      cluster=campaign.Cluster(workers=2), log=lambda _m: None)
    assert table(tmp_path) == table(folder) and two.resumed == 0
    rows = table(folder)
    assert [(r["guidance.k_eso"], r["autopilot.Kp_psi"]) for r in rows] == [
        ("0.5", "200.0"), ("0.5", "401.0"), ("2.0", "200.0"), ("2.0", "401.0")]
    assert len({r["mean_abs_tau_N_Nm"] for r in rows}) == 4   # the values reached the FMUs


def test_each_row_is_the_run_simulate_makes(one_worker, built, tmp_path):
    from orchestrator import api
    folder, result = one_worker
    direct = api.simulate(built["ssp"]["circle"], SET, stop_time=STOP_TIME, make_plots=False,
                          overrides=["guidance.k_eso=2", "autopilot.Kp_psi=200.0"],
                          output_dir=tmp_path, log=lambda _m: None)
    row = result.rows[2]
    for name in ("mae_x_e_m", "mae_y_e_m", "mean_abs_tau_N_Nm", "simulated_time_s"):
        assert row[name] == direct.summary[name]
    assert (folder / "sweep_heatmap_mean_abs_tau_N_Nm.png").stat().st_size > 5_000
    assert not (folder / "sweep_heatmap_mae_y_e_settled_m.png").exists()   # 3 s < settling
    assert (folder / "sweep_mean_abs_tau_N_Nm.png").stat().st_size > 5_000
    assert not (folder / "runs").exists()   # no results.csv kept unless asked


def test_the_parquet_table_holds_the_rows_of_the_csv(one_worker):
    parquet = pytest.importorskip("pyarrow.parquet")   # Parquet only when pyarrow is there
    folder, result = one_worker
    rows = parquet.read_table(folder / "sweep.parquet").to_pylist()
    assert [row["key"] for row in rows] == [row["key"] for row in result.rows]
    for row, expected in zip(rows, result.rows):
        assert row["mae_y_e_m"] == expected["mae_y_e_m"]
        assert row["guidance.k_eso"] == expected["guidance.k_eso"]
        assert row["status"] == "completed" and row["error"] is None


@pytest.mark.slow
def test_a_failing_run_is_recorded_with_its_error_and_the_others_finish(built, tmp_path):
    """Delta = 0 is inside the FMU's declared range (min 0) but guidance.fmu refuses it at
    initialization: that run fails, the other completes, the exit code says a run failed."""
    run = cli(str(built["ssp"]["circle"]), "--grid", "guidance.Delta=0,2", "--stop-time", "2",
              "--workers", "1", "-o", str(tmp_path))
    assert run.returncode == 3, run.stderr
    rows = sweep.read_table(tmp_path / "sweep.csv")
    assert [row["status"] for row in rows] == ["failed", "completed"]
    assert "Delta" in rows[0]["error"] and rows[0]["mae_y_e_m"] == ""
    assert float(rows[1]["simulated_time_s"]) == 2.0
    assert "1 of 2 runs failed" in run.stderr and "Traceback" not in run.stderr


@pytest.mark.slow
def test_sigterm_keeps_what_finished_and_the_same_command_runs_only_the_rest(built, tmp_path):
    arguments = [str(built["ssp"]["circle"]), "--random", "vehicle.current_speed=uniform(0,0.2)",
                 "--samples", "6", "--seed", "3", "--stop-time", "15", "--workers", "1",
                 "-o", str(tmp_path / "resumed")]
    process = subprocess.Popen([sys.executable, "-m", "orchestrator", "sweep", *arguments],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    store = tmp_path / "resumed" / campaign.STORE_FOLDER
    started = time.monotonic()
    while len(list(store.glob("*.json"))) < 2:
        assert process.poll() is None and time.monotonic() - started < 300
        time.sleep(0.05)
    process.send_signal(signal.SIGTERM)
    _out, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    assert "Traceback" not in stderr
    first = sweep.read_table(tmp_path / "resumed" / "sweep.csv")
    done = [row for row in first if row["status"] == "completed"]
    assert 2 <= len(done) < 6 and len(done) == len(list(store.glob("*.json")))
    assert {row["status"] for row in first} == {"completed", "interrupted"}
    stamps = {path.name: path.stat().st_mtime_ns for path in store.glob("*.json")}

    again = cli(*arguments)
    assert again.returncode == 0, again.stderr
    assert f"{len(done)} run(s) already done" in again.stderr
    assert sum("] vehicle.current_speed=" in line for line in again.stderr.splitlines()) == \
        6 - len(done)   # one line per run it ran
    assert all(path.stat().st_mtime_ns == stamps[path.name] for path in store.glob("*.json")
               if path.name in stamps)

    whole = cli(*arguments[:-1], str(tmp_path / "whole"))
    assert whole.returncode == 0, whole.stderr
    assert table(tmp_path / "resumed") == table(tmp_path / "whole")
    assert (tmp_path / "whole" / "sweep_histogram.png").stat().st_size > 5_000


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@pytest.fixture
def dask_cluster(tmp_path):
    """`dask scheduler` and two `dask worker` processes (one thread each) on 127.0.0.1, in a
    folder of their own: they share nothing with the test but the network."""
    dask = Path(sys.executable).with_name("dask")
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    cwd = tmp_path / "cluster"
    cwd.mkdir()
    processes = [subprocess.Popen([str(dask), "scheduler", "--host", "127.0.0.1", "--port",
                                   str(port), "--no-dashboard"], cwd=cwd,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    time.sleep(1.0)
    processes += [subprocess.Popen([str(dask), "worker", address, "--nthreads", "1",
                                    "--host", "127.0.0.1", "--no-dashboard"], cwd=cwd,
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                  for _ in range(2)]
    from distributed import Client
    with Client(address, timeout=60) as client:
        client.wait_for_workers(2, timeout=120)
    yield address
    for process in reversed(processes):
        process.send_signal(signal.SIGINT)
    for process in processes:
        try:
            process.wait(timeout=30)
        except subprocess.TimeoutExpired:
            process.kill()


@pytest.mark.slow
def test_a_dask_cluster_at_scheduler_gives_the_table_of_one_local_worker(
        one_worker, built, dask_cluster, tmp_path):
    folder, _result = one_worker
    run = cli(str(built["ssp"]["circle"]), "-p", SET, *(f"--grid={g}" for g in GRID),
              "--stop-time", str(STOP_TIME), "--scheduler", dask_cluster, "--keep-results", "-o",
              str(tmp_path / "out"), cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert table(tmp_path / "out") == table(folder)
    # the workers wrote nothing here: each run's files came back over the network
    kept = tmp_path / "out" / "runs" / table(tmp_path / "out")[2]["key"]   # the third run
    summary = json.loads((kept / "summary.json").read_text())
    assert summary["complete"] and (kept / "results.csv").stat().st_size > 10_000
    assert not (tmp_path / "cluster" / "out").exists()


@pytest.mark.slow
@pytest.mark.parametrize("arguments, fragments", [
    (["--grid", "guidance.nosuch=1,2"], ["guidance.nosuch", "no such variable"]),
    (["--grid", "vehicle.current_speed=-1,0.1"], ["vehicle.current_speed", "below the FMU's min"]),
    (["--grid", "guidance.k_eso="], ["--grid", "empty grid value"]),
    (["--grid", "guidance.k_eso=1:2"], ["--grid", "a:b:n"]),
    (["--random", "guidance.k_eso=uniform(3,1)", "--samples", "2"], ["--random", "a < b"]),
    (["--grid", "guidance.k_eso=0.1:2:40", "--grid", "guidance.Delta=1:3:30"],
     ["1200 runs is more than 1000", "--yes"]),
    (["--grid", "guidance.k_eso=1,2", "--workers", "0"], ["--workers", "(value: 0)"]),
    (["--grid", "guidance.k_eso=1,2", "--scheduler", "tcp://127.0.0.1:9"],
     ["--scheduler", "cannot reach the Dask scheduler"]),
])
def test_bad_input_is_one_error_before_any_run(built, tmp_path, arguments, fragments):
    run = cli(str(built["ssp"]["circle"]), "--stop-time", "1", "-o", str(tmp_path / "out"),
              *arguments)
    assert run.returncode == 2, run.stderr
    assert "Traceback" not in run.stderr and len(run.stderr.strip().splitlines()) <= 2
    for fragment in fragments:
        assert fragment in run.stderr, (fragment, run.stderr)
    assert not (tmp_path / "out" / "sweep.csv").exists()
