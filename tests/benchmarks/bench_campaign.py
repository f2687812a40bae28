"""Benchmark: the campaign engine's throughput and its overhead per run.

    python tests/benchmarks/bench_campaign.py [--runs 16] [--stop-time 150]

Runs the same campaign (a grid of `--runs` values of guidance.k_eso on the circle, each run
`--stop-time` seconds simulated, no results kept) twice, on a local Dask cluster of 1 worker
process and of 2, each in a fresh output folder (nothing resumed). Prints for each:
  - the campaign's wall time, from the call to the table written, the cluster's start and
    stop included, and its throughput in runs per minute;
  - the runs' own time: the sum of each task's wall time in its worker (loading the archive,
    the simulation, the measures);
  - the time a cluster of that size takes to start and stop with nothing to run, measured
    apart;
  - the overhead per run: (campaign wall time x workers - runs' own time) / runs, the worker
    time not spent in a run, as a fraction of a run: in total, and without the cluster's
    start and stop (what is left: scheduling, shipping the archive, collecting and storing
    the rows, the table, and the last round where a worker may wait for the other);
and the throughput ratio of 2 workers to 1, beside the machine's own: the same 150 s run as
two `orchestrator simulate` processes side by side against one alone (what two cores give
when other jobs share them), with the machine's load average (1 min) before
and after each campaign: other processes on the same cores slow the runs of one campaign and
not the other's. Not a test: the figures depend on the machine and
on what else runs on it.
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from orchestrator.core import campaign
from orchestrator.studies import sweep

ROOT = Path(__file__).resolve().parents[2]


def cluster_start_stop_s(workers: int) -> float:
    started = time.perf_counter()
    with campaign._client(campaign.Cluster(workers=workers)):
        pass
    return time.perf_counter() - started


def one_campaign(archive: Path, runs: int, stop_time: float, workers: int) -> dict:
    request = sweep.SweepRequest(str(archive), grids=(f"guidance.k_eso=0.1:2:{runs}",),
                                 stop_time=stop_time)
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as folder:
        started = time.perf_counter()
        result = sweep.sweep(request, folder, cluster=campaign.Cluster(workers=workers),
                             log=lambda _m: None, plots=False)
        wall = time.perf_counter() - started
    statuses = {row["status"] for row in result.rows}
    assert statuses == {"completed"}, statuses
    own = sum(row["wall_time_s"] for row in result.rows)
    start_stop = cluster_start_stop_s(workers)
    mean_run = own / runs
    overhead = (wall * workers - own) / runs
    per_run = ((wall - start_stop) * workers - own) / runs
    return {"workers": workers, "wall_s": wall, "load": (load_before, os.getloadavg()[0]), "runs_per_min": 60 * runs / wall,
            "mean_run_s": mean_run, "start_stop_s": start_stop,
            "overhead_fraction": overhead / mean_run, "per_run_fraction": per_run / mean_run}


def parallel_ceiling(archive: Path, stop_time: float) -> float:
    """2 x (one simulate alone) / (two side by side): the speed-up two processes get here."""
    def simulate_processes(count: int) -> float:
        with tempfile.TemporaryDirectory() as folder:
            started = time.perf_counter()
            processes = [subprocess.Popen(
                [sys.executable, "-m", "orchestrator", "simulate", str(archive), "--no-plots",
                 "--stop-time", str(stop_time), "-o", f"{folder}/{i}"],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) for i in range(count)]
            for process in processes:
                process.wait()
            return time.perf_counter() - started
    return 2 * simulate_processes(1) / simulate_processes(2)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=16)
    parser.add_argument("--stop-time", type=float, default=150.0)
    args = parser.parse_args()
    archive = sweep.ensure_built(ROOT / "ssp" / "circle.ssp", ROOT, log=lambda _m: None)
    figures = [one_campaign(archive, args.runs, args.stop_time, workers) for workers in (1, 2)]
    print(f"{args.runs} runs of the circle, {args.stop_time:g} s simulated each")
    print(f"{'workers':>8} {'wall [s]':>9} {'runs/min':>9} {'mean run [s]':>13} "
          f"{'cluster start+stop [s]':>23} {'overhead':>9} {'without start+stop':>19} "
          f"{'load before, after':>19}")
    for f in figures:
        load = f"{f['load'][0]:.1f}, {f['load'][1]:.1f}"
        print(f"{f['workers']:>8} {f['wall_s']:>9.1f} {f['runs_per_min']:>9.2f} "
              f"{f['mean_run_s']:>13.2f} {f['start_stop_s']:>23.2f} "
              f"{100 * f['overhead_fraction']:>8.1f}% {100 * f['per_run_fraction']:>18.1f}% "
              f"{load:>19}")
    print(f"throughput, 2 workers / 1 worker: "
          f"{figures[1]['runs_per_min'] / figures[0]['runs_per_min']:.2f}; two simulate "
          f"processes side by side / one: {parallel_ceiling(archive, args.stop_time):.2f}")


if __name__ == "__main__":
    main()
