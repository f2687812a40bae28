"""Running the plan: one worker process per simulation (workers.run_each), each returning the
run's metrics, and its downsampled series when the figures need them."""
import time as clock
from pathlib import Path
from typing import NamedTuple

from ...core.errors import SimulationError
from ...core.scratch import scratch_folder
from .. import measures, workers
from ..run import simulate
from .metrics import run_metrics
from .plan import RunSpec

FIGURE_SAMPLE_S = 0.1             # time series kept for the figures: one sample every 0.1 s
SERIES = {variable: measures.Column(variable, component) for variable, component in (
    ("x", "vehicle"), ("y", "vehicle"), ("z", "vehicle"), ("x_e", "guidance"),
    ("y_e", "guidance"), ("beta", "vehicle"), ("beta_hat", "guidance"), ("tau_N", "autopilot"),
    ("r", "vehicle"))}


class Job(NamedTuple):
    """What a worker runs: a RunSpec and the path of its archive."""
    spec: RunSpec
    archive: str

    def label(self) -> str:
        return self.spec.label()


def execute(job: Job) -> dict:
    """Run one simulation in a scratch folder; return its metrics (and series if asked).

    Runs in a worker process of its own (workers.run_each): loading and unloading pythonfmu
    FMUs many times in one process is fragile."""
    spec = job.spec
    started = clock.monotonic()
    outcome = {"label": spec.label(), "complete": True}
    with scratch_folder("reproduce") as folder:   # a killed run's is removed by the next run
        try:
            run = simulate(job.archive, spec.parameter_set, step_size=spec.step_size,
                           overrides=list(spec.overrides), output_dir=Path(folder),
                           make_plots=False, log=lambda _message: None,
                           stop_request=workers.stop_request())
        except SimulationError as error:   # a run that fails is a result (the paper's "crash")
            outcome.update(complete=False, error=str(error))
            run = error.results            # what it computed up to the failure (None: no run)
    columns = {} if run is None else run.columns
    outcome.update(run_metrics(columns))
    if spec.series and columns:
        outcome["series"] = measures.downsampled(
            columns, SERIES, measures.stride_for_period(columns, FIGURE_SAMPLE_S))
    outcome["wall_time_s"] = clock.monotonic() - started
    return outcome


def run_all(specs: list[RunSpec], workers_count: int, archives: dict[str, Path],
            log=print) -> dict[tuple, dict]:
    """Run the specs in `workers_count` processes (workers.run_each), longest first, each on
    its archive of `archives` (by name); their outcomes by RunSpec.identity()."""
    ordered = sorted(specs, key=lambda s: (s.ssp != "pool", s.step_size or 1.0))
    jobs = [Job(spec, str(archives[spec.ssp])) for spec in ordered]
    results, interrupted = workers.run_each(
        execute, jobs, workers_count, label=Job.label,
        status=lambda o: f" ({o['wall_time_s']:.1f} s)", log=log)
    if interrupted:
        raise KeyboardInterrupt   # the report needs every run: the CLI says "interrupted"
    lost = [spec.label() for spec, outcome in zip(ordered, results) if outcome is None]
    if lost:   # run_each logged how each worker died
        raise SimulationError(f"the report needs every run, and {len(lost)} worker process(es) "
                              f"died before reporting: {'; '.join(lost)}")
    return {spec.identity(): outcome for spec, outcome in zip(ordered, results)}
