"""Benchmark: a campaign's throughput, its runs' cost against one `simulate`, its memory.

    python tests/benchmarks/bench_campaign.py [--runs 48] [--stop-time 150] [--rounds 2]
        [--memory-runs 2000] [--memory-stop-time 5] [--skip scheduler,memory]

Not a test: it prints figures and their ratios, each ratio against a baseline measured in the
same run, with the machine's load average (1 min) beside them; the figures depend on the
machine and on what else runs on it (other jobs on the same cores slow one measurement and
not the next: hence rounds that alternate, and the better figure of the rounds).

A campaign has costs of its own besides its runs' (the cluster's start and stop, the wait for
the first run, and on 2 workers an uneven end: one worker idle while the other makes the last
run, up to a run's time; section 2 measures them): 48 runs, the default, spread them over 24
runs a worker, as a campaign of hundreds of runs does further; `--runs 16` gives 8.

1. **Throughput** (`--rounds` rounds, each: one `orchestrator simulate --no-plots` process,
   a busy loop of Python in one process and in two side by side (what two cores give two
   busy processes here, beside the machine's other jobs: the ceiling of 2 workers against
   1), a `--runs`-run sweep of the circle on 1 local worker, the same on 2): the sweep is the
   circle's `guidance.Delta` over 2 .. 9 at the default set, `--stop-time` s simulated, no
   results kept, a fresh output folder each time (nothing resumed). For each campaign: its
   wall time (the call to the table written, the cluster's start and stop included), the
   cluster's start and stop measured apart with nothing to run, the cost of a run (wall time
   without the start and stop, times the workers, over the runs), the runs' own time (each
   task's wall time in its worker) and the engine's overhead per run (the worker time not
   spent in a run over the runs' own time: scheduling, shipping the archive, storing rows,
   the table, the last round's idle worker). For the `simulate` process: its whole wall time
   (start-up included) and its stepping (the run's child from "initialized" to "stepped",
   core/timeline.py). Beside the times, the CPU time of each (this process and every process
   it started, the cluster's start and stop included), per run: what other jobs on the
   machine change least.
   Targets: 2 workers >= 1.8 times the throughput of 1 (of the whole campaign, and without
   the cluster's start and stop, which a campaign of hundreds of runs spreads thin; each
   round's ratio too, its two campaigns run one after the other); a run of the 1-worker
   campaign at most one `simulate` process (goal: at most its stepping); overhead under 5 %.
2. **A Dask scheduler** on 127.0.0.1 (`dask scheduler`, and `dask worker` processes of one
   thread each, started here anew for each campaign, so that no idle worker shares the
   cores): the same sweep on 1 worker and on 2, taking turns, the same figures and targets;
   with a stock scheduler and workers, then with the settings docs/campaigns.md advises for a
   cluster that runs campaigns (TUNED_DASK). From Dask's task stream, for each campaign: how
   long after the call the first run began, the gaps between a worker's runs, and how long
   before the call returned each worker's last run ended (what the overhead of 2 workers
   is made of).
3. **Memory** over a `--memory-runs`-run campaign of `--memory-stop-time` s runs on 2 local
   workers: the resident memory of the campaign's processes (the Dask workers, and the runs'
   processes they keep, each kind summed) every tenth of the campaign; the workers' growth
   from the first tenth to the last, and the runs' processes' highest in the first half and
   in the second (a run process is replaced after its share of runs: its memory saws).
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import NamedTuple

from orchestrator.core import campaign, campaign_spec
from orchestrator.studies import sweep

ROOT = Path(__file__).resolve().parents[2]
PROCESS_KINDS = ("worker", "run")


class CampaignFigures(NamedTuple):
    where: str              # "local" or "scheduler"
    workers: int
    runs: int
    wall_s: float           # the sweep call, the cluster's start and stop included
    start_stop_s: float     # a cluster of that size started and stopped, nothing run
    own_s: float            # the sum of the tasks' own wall times
    load: tuple             # load average (1 min) before and after
    cpu_s: float = 0.0      # CPU time of this process and its descendants, whole campaign

    @property
    def per_run_s(self) -> float:
        """Worker time per run, the cluster's start and stop excluded."""
        return (self.wall_s - self.start_stop_s) * self.workers / self.runs

    @property
    def runs_per_min(self) -> float:
        return 60 * self.runs / self.wall_s

    @property
    def overhead(self) -> float:
        """The worker time not spent in a run, over the runs' own time (start+stop out)."""
        return (self.per_run_s * self.runs - self.own_s) / self.own_s


class SimulateFigures(NamedTuple):
    wall_s: float       # the whole process, start-up included
    stepping_s: float   # the run's child, "initialized" to "stepped"
    load: tuple
    ceiling: float = 0.0  # 2 x a busy process alone / two side by side
    cpu_s: float = 0.0    # the CPU time of the one process (and its run's child)


def cpu_s() -> float:
    """CPU time of this process and of its descendants that have ended."""
    times = os.times()
    return times.user + times.system + times.children_user + times.children_system


def load_average() -> float:
    return os.getloadavg()[0]


def sweep_request(archive: Path, runs: int, stop_time: float) -> sweep.SweepRequest:
    return sweep.SweepRequest(str(archive), grids=(f"guidance.Delta=2:9:{runs}",),
                              stop_time=stop_time, yes=True)


def one_campaign(archive: Path, runs: int, stop_time: float, cluster: campaign.Cluster,
                 start_stop_s: float) -> CampaignFigures:
    request = sweep_request(archive, runs, stop_time)
    before = load_average()
    with tempfile.TemporaryDirectory() as folder:
        started, cpu = time.perf_counter(), cpu_s()
        result = sweep.sweep(request, folder, cluster=cluster, log=lambda _m: None,
                             plots=False)
        wall, cpu = time.perf_counter() - started, cpu_s() - cpu
    statuses = {row["status"] for row in result.rows}
    if statuses != {"completed"}:
        raise SystemExit(f"the campaign did not complete: {statuses}")
    own = sum(row["wall_time_s"] for row in result.rows)
    workers = cluster.workers if cluster.scheduler is None else scheduler_workers(cluster)
    return CampaignFigures("local" if cluster.scheduler is None else "scheduler", workers,
                           runs, wall, start_stop_s, own, (before, load_average()), cpu)


def scheduler_workers(cluster: campaign.Cluster) -> int:
    from distributed import Client
    with Client(cluster.scheduler, timeout=10) as client:
        return len(client.scheduler_info()["workers"])


def start_stop_s(cluster: campaign.Cluster) -> float:
    """A client of the cluster made and closed (a local cluster started and stopped)."""
    signals = campaign._SignalCount()
    try:
        started = time.perf_counter()
        with campaign._client(cluster, signals):
            pass
        return time.perf_counter() - started
    finally:
        signals.restore()


BUSY_LOOP = "x = 0\nfor i in range(12_000_000):\n    x += i"   # about 1 s of one CPU


def busy_processes(count: int) -> float:
    """The wall time of `count` processes running BUSY_LOOP side by side."""
    started = time.perf_counter()
    processes = [subprocess.Popen([sys.executable, "-c", BUSY_LOOP]) for _ in range(count)]
    for process in processes:
        process.wait()
    return time.perf_counter() - started


def one_simulate(archive: Path, stop_time: float) -> SimulateFigures:
    """One `orchestrator simulate --no-plots` process of the same run; then the machine's
    ceiling for two processes (busy_processes)."""
    before = load_average()
    with tempfile.TemporaryDirectory() as folder:
        timeline = Path(folder) / "timeline.txt"
        started, cpu = time.perf_counter(), cpu_s()
        subprocess.run([sys.executable, "-m", "orchestrator", "simulate", str(archive),
                        "--no-plots", "--stop-time", repr(stop_time), "-o", f"{folder}/out"],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                       env={**os.environ, "ORCHESTRATOR_TIMELINE": str(timeline)})
        wall, cpu = time.perf_counter() - started, cpu_s() - cpu
        moments = {}
        for line in timeline.read_text().splitlines():
            stamp, _pid, moment = line.split(" ", 2)
            moments.setdefault(moment, float(stamp))
    ceiling = 2 * busy_processes(1) / busy_processes(2)
    return SimulateFigures(wall, moments["stepped"] - moments["initialized"],
                           (before, load_average()), ceiling, cpu)


def best(figures: list, key) -> object:
    return min(figures, key=key)


def campaign_table(title: str, figures: list[CampaignFigures]) -> None:
    print(f"\n{title}")
    print(f"{'workers':>8} {'wall [s]':>9} {'runs/min':>9} {'per run [s]':>12} "
          f"{'own run [s]':>12} {'start+stop [s]':>15} {'overhead':>9} {'CPU/run [s]':>12} "
          f"{'load':>11}")
    for f in figures:
        cpu = f"{f.cpu_s / f.runs:>12.3f}" if f.where == "local" else f"{'-':>12}"
        print(f"{f.workers:>8} {f.wall_s:>9.2f} {f.runs_per_min:>9.2f} {f.per_run_s:>12.3f} "
              f"{f.own_s / f.runs:>12.3f} {f.start_stop_s:>15.2f} {100 * f.overhead:>8.1f}% "
              f"{cpu} {f.load[0]:>5.1f},{f.load[1]:>5.1f}")


def round_ratios(ones: list[CampaignFigures], twos: list[CampaignFigures]) -> None:
    """2 workers / 1 in each round: the two campaigns ran one after the other, so that the
    machine's other jobs weigh on them alike (the better of each, below, may come from two
    rounds)."""
    whole = ", ".join(f"{b.runs_per_min / a.runs_per_min:.2f}" for a, b in zip(ones, twos))
    steady = ", ".join(f"{a.per_run_s * b.workers / b.per_run_s:.2f}"
                       for a, b in zip(ones, twos))
    print(f"  2 workers / 1, round by round: {whole} (without the start and stop: {steady})")


def targets(one: CampaignFigures, two: CampaignFigures, alone: SimulateFigures | None,
            ceiling: float | None = None) -> None:
    """The targets, each a ratio of figures of this run."""
    ratio = two.runs_per_min / one.runs_per_min
    steady = one.per_run_s * two.workers / two.per_run_s
    beside = "" if ceiling is None else \
        f"; two busy processes / one, the machine's ceiling here: {ceiling:.2f}"
    print(f"  2 workers / 1 worker, throughput: {ratio:.2f} (target >= 1.8: "
          f"{'met' if ratio >= 1.8 else 'not met'}){beside}")
    print(f"  the same without the cluster's start and stop (what a campaign of hundreds of "
          f"runs gets): {steady:.2f} (target >= 1.8: {'met' if steady >= 1.8 else 'not met'})")
    if alone is not None:
        process = one.per_run_s / alone.wall_s
        stepping = one.per_run_s / alone.stepping_s
        print(f"  CPU per run, 1 worker / one simulate process: {one.cpu_s / one.runs:.3f} s / "
              f"{alone.cpu_s:.3f} s = {one.cpu_s / one.runs / alone.cpu_s:.2f}; 2 workers: "
              f"{two.cpu_s / two.runs / alone.cpu_s:.2f} (the clusters' start and stop "
              f"included)")
        print(f"  a run of the 1-worker campaign / one simulate process: {process:.2f} "
              f"(target <= 1: {'met' if process <= 1 else 'not met'}); / its stepping "
              f"({alone.stepping_s:.3f} s): {stepping:.2f} (goal <= 1: "
              f"{'met' if stepping <= 1 else 'not met'})")
    worst = max(one.overhead, two.overhead)
    print(f"  the engine's overhead per run: {100 * one.overhead:.1f} % (1 worker), "
          f"{100 * two.overhead:.1f} % (2) (target < 5 %: "
          f"{'met' if worst < 0.05 else 'not met'})")


def throughput(archive: Path, args) -> None:
    """Section 1: alternating rounds of simulate, 1 local worker, 2 local workers."""
    ones, twos, alone = [], [], []
    for _round in range(args.rounds):
        alone.append(one_simulate(archive, args.stop_time))
        for workers, figures in ((1, ones), (2, twos)):
            cluster = campaign.Cluster(workers=workers)
            figures.append(one_campaign(archive, args.runs, args.stop_time, cluster,
                                        start_stop_s(cluster)))
    print(f"\n1. {args.runs} runs of the circle, {args.stop_time:g} s simulated each, "
          f"{args.rounds} alternating rounds")
    for s in alone:
        print(f"  simulate --no-plots: whole process {s.wall_s:.3f} s ({s.cpu_s:.3f} s CPU), "
              f"stepping {s.stepping_s:.3f} s; two busy processes / one: {s.ceiling:.2f} "
              f"(load {s.load[0]:.1f},{s.load[1]:.1f})")
    campaign_table("every round, local workers", [f for pair in zip(ones, twos) for f in pair])
    one, two = best(ones, lambda f: f.wall_s), best(twos, lambda f: f.wall_s)
    simulated = SimulateFigures(*(min(getattr(s, name) for s in alone)
                                  for name in ("wall_s", "stepping_s")), alone[0].load,
                                max(s.ceiling for s in alone), min(s.cpu_s for s in alone))
    print(f"the better round of each: simulate {simulated.wall_s:.3f} s whole "
          f"({simulated.cpu_s:.3f} s CPU), stepping {simulated.stepping_s:.3f} s; two busy "
          f"processes / one: {simulated.ceiling:.2f}")
    campaign_table("the better round of each", [one, two])
    round_ratios(ones, twos)
    targets(one, two, simulated, simulated.ceiling)


# What docs/campaigns.md advises for a cluster that runs campaigns, as the local cluster is
# set (core/campaign.py): no statistical profiler, a tick every second, no more runs given to
# a worker than it has threads, no run given again to a worker after one died in it.
TUNED_DASK = {"DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED": "False",
              "DASK_DISTRIBUTED__ADMIN__TICK__INTERVAL": "1s",
              "DASK_DISTRIBUTED__SCHEDULER__WORKER_SATURATION": "1.0",
              "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "0"}


class DaskCluster:
    """A `dask scheduler` on 127.0.0.1 and its `dask worker` processes (one worker of one
    thread each), started here with `env` over this process's environment."""

    def __init__(self, folder: Path, env: dict):
        self.env = {**os.environ, **env}
        self.bin = Path(sys.executable).parent
        scheduler_file = folder / "scheduler.json"
        scheduler_file.unlink(missing_ok=True)
        self.scheduler = self._start(["scheduler", "--host", "127.0.0.1", "--port", "0",
                                      "--no-dashboard", "--scheduler-file",
                                      str(scheduler_file)])
        self.workers: list[subprocess.Popen] = []
        deadline = time.monotonic() + 60
        while not scheduler_file.is_file():
            if time.monotonic() > deadline:
                raise SystemExit("the Dask scheduler did not start")
            time.sleep(0.1)
        import json
        self.address = json.loads(scheduler_file.read_text())["address"]

    def _start(self, arguments: list[str]) -> subprocess.Popen:
        return subprocess.Popen([str(self.bin / "dask"), *arguments], env=self.env,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def resize(self, count: int) -> None:
        """Start or stop `dask worker` processes until `count` are there (a worker not
        needed is stopped, not left idle: idle, a stock worker and its nanny take some 7 %
        of a core)."""
        while len(self.workers) < count:
            self.workers.append(self._start(["worker", self.address, "--nthreads", "1",
                                             "--no-dashboard", "--host", "127.0.0.1"]))
        while len(self.workers) > count:
            stop(self.workers.pop())
        deadline = time.monotonic() + 60
        while scheduler_workers(campaign.Cluster(scheduler=self.address)) != count:
            if time.monotonic() > deadline:
                raise SystemExit(f"the Dask cluster did not reach {count} workers")
            time.sleep(0.2)

    def close(self) -> None:
        for process in [*reversed(self.workers), self.scheduler]:
            stop(process)


def stop(process: subprocess.Popen) -> None:
    process.terminate()
    process.wait(timeout=30)


class RunSpans(NamedTuple):
    """Where a scheduler campaign's worker time went besides its runs, from Dask's task
    stream: how long after the call the first run began [s], the gaps between a worker's
    runs [s a run], and how long before the call returned each worker's last run ended [s]."""
    first_s: float
    gap_per_run_s: float
    ends_s: tuple


def task_spans(address: str, called: float, returned: float) -> RunSpans:
    """RunSpans of the campaign called at `called` and returned at `returned` (time.time())."""
    from distributed import Client
    with Client(address, timeout=10) as client:
        stream = client.get_task_stream(start=called)
    by_worker: dict[str, list] = {}
    for record in stream:
        if str(record["key"]).startswith("run-"):
            compute = next(s for s in record["startstops"] if s["action"] == "compute")
            by_worker.setdefault(record["worker"], []).append((compute["start"],
                                                               compute["stop"]))
    spans = [sorted(runs) for runs in by_worker.values()]
    gaps = sum(b[0] - a[1] for runs in spans for a, b in zip(runs, runs[1:]))
    return RunSpans(min(runs[0][0] for runs in spans) - called,
                    gaps / sum(len(runs) for runs in spans),
                    tuple(sorted(returned - runs[-1][1] for runs in spans)))


def watch_task_stream(address: str) -> None:
    """Have the scheduler keep its task stream from now on (it starts it when first asked)."""
    from distributed import Client
    with Client(address, timeout=10) as client:
        client.get_task_stream(start=time.time())


def on_scheduler(archive: Path, args) -> None:
    """Section 2: the same sweep on a scheduler with 1 worker and with 2, taking turns; with
    a stock cluster, then with the one docs/campaigns.md advises."""
    for title, env in (("a stock `dask scheduler` and `dask worker`s", {}),
                       ("a cluster as docs/campaigns.md advises (" +
                        ", ".join(f"{k}={v}" for k, v in TUNED_DASK.items()) + ")",
                        TUNED_DASK)):
        figures, spans = {1: [], 2: []}, {1: [], 2: []}
        with tempfile.TemporaryDirectory() as folder:
            cluster = DaskCluster(Path(folder), env)
            try:
                watch_task_stream(cluster.address)
                for _round in range(args.rounds):
                    for workers in (1, 2):
                        # fresh workers, as a local cluster's: none keeps a run process
                        # from a round before
                        cluster.resize(0)
                        cluster.resize(workers)
                        where = campaign.Cluster(scheduler=cluster.address)
                        stop_s = start_stop_s(where)
                        called = time.time()
                        figures[workers].append(one_campaign(
                            archive, args.runs, args.stop_time, where, stop_s))
                        spans[workers].append(task_spans(cluster.address, called,
                                                         time.time()))
            finally:
                cluster.close()
        print(f"\n2. the same on a Dask scheduler on 127.0.0.1 with 1 and 2 workers: {title}")
        campaign_table("every round",
                       [f for pair in zip(figures[1], figures[2]) for f in pair])
        one, two = (best(figures[n], lambda f: f.wall_s) for n in (1, 2))
        campaign_table("the better round of each", [one, two])
        round_ratios(figures[1], figures[2])
        for workers in (1, 2):
            print(f"  {workers} worker(s), Dask's task stream, round by round: the first run "
                  f"after " + ", ".join(f"{r.first_s:.2f}" for r in spans[workers]) +
                  " s; between runs " + ", ".join(f"{1000 * r.gap_per_run_s:.1f}"
                                                 for r in spans[workers]) +
                  " ms a run; the workers' last runs ended " +
                  ", ".join("/".join(f"{e:.2f}" for e in r.ends_s) for r in spans[workers]) +
                  " s before the table")
        targets(one, two, None)


class MemorySampler:
    """The campaign's progress display (campaign.Progress's methods), sampling the resident
    memory of the master's descendants, by kind, every `every` runs."""

    def __init__(self, total: int, every: int):
        self.total, self.every = total, every
        self.done = 0
        self.samples: list[tuple[int, dict, float]] = []

    def __call__(self, total: int) -> "MemorySampler":
        return self

    def running(self, _count: int) -> None:
        pass

    def finished(self, _label: str, row: dict, log) -> None:
        if row["status"] != "completed":
            log(f"  a run {row['status']}: {row.get('error')}")
        self.done += 1
        if self.done == 1 or self.done % self.every == 0:
            self.samples.append((self.done, resident_mib(), load_average()))

    def close(self) -> None:
        pass


def resident_mib() -> dict:
    """The resident memory [MiB] of this process's descendants: Dask's worker processes and
    the runs' processes, each kind summed."""
    import psutil
    kinds = dict.fromkeys(PROCESS_KINDS, 0.0)
    for process in psutil.Process().children(recursive=True):
        try:
            line = " ".join(process.cmdline())
            rss = process.memory_info().rss / 2**20
        except psutil.Error:
            continue
        kinds["run" if "orchestrator.core" in line else "worker"] += rss
    return kinds


def memory(archive: Path, args) -> None:
    """Section 3: resident memory over a long campaign of short runs."""
    request = sweep_request(archive, args.memory_runs, args.memory_stop_time)
    points = campaign_spec.points(list(request.grids), [], None)
    sampler = MemorySampler(len(points), max(1, len(points) // 10))
    with tempfile.TemporaryDirectory() as folder:
        plan = sweep.plan(archive, request, points, Path(folder))
        started = time.perf_counter()
        outcome = campaign.run_campaign(plan, sweep.run_one, store=None,
                                        cluster=campaign.Cluster(workers=2),
                                        log=print, progress=sampler)
        wall = time.perf_counter() - started
    done = sum(row["status"] == "completed" for row in outcome.rows)
    print(f"\n3. memory over {len(points)} runs of {args.memory_stop_time:g} s on 2 local "
          f"workers: {done} completed in {wall:.1f} s ({60 * len(points) / wall:.1f} runs/min)")
    print(f"{'runs done':>10} " + " ".join(f"{kind + ' [MiB]':>12}" for kind in PROCESS_KINDS)
          + f" {'total [MiB]':>12} {'load':>6}")
    for count, kinds, load in sampler.samples:
        print(f"{count:>10} " + " ".join(f"{kinds[k]:>12.1f}" for k in PROCESS_KINDS)
              + f" {sum(kinds.values()):>12.1f} {load:>6.1f}")
    first, last = (s[1]["worker"] for s in (sampler.samples[1], sampler.samples[-1]))
    half = len(sampler.samples) // 2
    peaks = [max(s[1]["run"] for s in part)
             for part in (sampler.samples[1:half], sampler.samples[half:])]
    print(f"  the workers, run {sampler.samples[1][0]} to run {sampler.samples[-1][0]}: "
          f"{100 * (last / first - 1):+.1f} %; the runs' processes at their highest, first "
          f"half {peaks[0]:.1f} MiB, second {peaks[1]:.1f} MiB (target: flat)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=48)
    parser.add_argument("--stop-time", type=float, default=150.0)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--memory-runs", type=int, default=2000)
    parser.add_argument("--memory-stop-time", type=float, default=5.0)
    parser.add_argument("--skip", default="", help="sections to skip: throughput, "
                        "scheduler, memory (comma-separated)")
    args = parser.parse_args()
    skipped = set(filter(None, args.skip.split(",")))
    archive = sweep.ensure_built(ROOT / "ssp" / "circle.ssp", ROOT, log=lambda _m: None)
    print(f"load average at the start: {os.getloadavg()}; {os.cpu_count()} CPUs")
    for name, section in (("throughput", throughput), ("scheduler", on_scheduler),
                          ("memory", memory)):
        if name not in skipped:
            section(archive, args)
    print(f"\nload average at the end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
