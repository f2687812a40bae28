"""Running the plan: a campaign (core/campaign.py) of one task per simulation, each returning
the run's metrics, and its downsampled series when the figures need them."""
import time as clock
from pathlib import Path
from typing import NamedTuple
from ...core import campaign
from ...core.campaign_worker import TaskContext
from ...core.errors import RunInterrupted, SimulationError
from ...core.run_options import RunOptions
from ...core.scratch import scratch_folder
from .. import measures
from ..run import simulate
from .metrics import run_metrics
from .plan import RunSpec

FIGURE_SAMPLE_S = 0.1             # time series kept for the figures: one sample every 0.1 s
SERIES = {variable: measures.Column(variable, component) for variable, component in (
    ("x", "vehicle"), ("y", "vehicle"), ("z", "vehicle"), ("x_e", "guidance"),
    ("y_e", "guidance"), ("beta", "vehicle"), ("beta_hat", "guidance"), ("tau_N", "autopilot"),
    ("r", "vehicle"))}


def spec_settings(spec: RunSpec) -> dict:
    """A RunSpec as a campaign run's settings (JSON: the overrides as a list)."""
    return {"parameter_set": spec.parameter_set, "overrides": list(spec.overrides),
            "step_size": spec.step_size, "series": spec.series, "stop_time": spec.stop_time}


def execute(context: TaskContext) -> dict:
    """Run one simulation in a scratch folder (a task of the campaign, in a worker process);
    return its metrics (and series if asked)."""
    spec = context.settings
    started = clock.monotonic()
    outcome = {"complete": True}
    with scratch_folder("reproduce") as folder:   # a killed run's is removed by the next run
        try:
            run = simulate(context.archive, options=RunOptions.from_settings(spec),
                           output_dir=Path(folder),
                           make_plots=False, log=lambda _message: None,
                           stop_request=context.stop_request)
        except RunInterrupted as error:   # Ctrl-C: not a result
            return {"status": campaign.INTERRUPTED, "error": str(error)}
        except SimulationError as error:   # a run that fails is a result (the paper's "crash")
            outcome.update(complete=False, error=str(error))
            run = error.results            # what it computed up to the failure (None: no run)
    columns = {} if run is None else run.columns
    outcome.update(run_metrics(columns))
    if spec["series"] and columns:
        outcome["series"] = measures.downsampled(
            columns, SERIES, measures.stride_for_period(columns, FIGURE_SAMPLE_S))
    outcome["wall_time_s"] = clock.monotonic() - started
    return outcome


class Runs(NamedTuple):
    """The outcomes of the report's runs, by RunSpec.identity(), and how many of them were
    taken from the store of an earlier, interrupted or repeated report (not run again)."""
    outcomes: dict
    resumed: int


def run_all(specs: list[RunSpec], cluster: campaign.Cluster, archives: dict[str, Path],
            log=print, store: campaign.Store | None = None) -> Runs:
    """Run the specs on the cluster (core/campaign.py), longest first, each on its archive of
    `archives` (by name)."""
    ordered = sorted(specs, key=lambda s: (-(s.stop_time or 0.0), s.ssp != "pool",
                                           s.step_size or 1.0))
    plan = [campaign.PlannedRun(spec.label(), Path(archives[spec.ssp]), spec_settings(spec),
                                {"label": spec.label()}) for spec in ordered]
    result = campaign.run_campaign(plan, execute, store=store, cluster=cluster, log=log)
    lost = result.lost_error(None if store is None else store.folder.parent)
    if lost is not None:
        raise lost
    if result.interrupted:
        raise KeyboardInterrupt   # the report needs every run: the CLI says "interrupted"
    lost = [f"{row['label']} ({row.get('error')})" for row in result.rows
            if row["status"] != campaign.COMPLETED]
    if lost:
        raise SimulationError(f"the report needs every run, and {len(lost)} did not report: "
                              f"{'; '.join(lost)}")
    return Runs({spec.identity(): _outcome(row) for spec, row in zip(ordered, result.rows)},
                result.resumed)


def _outcome(row: dict) -> dict:
    """A run's outcome as the report reads it: without the campaign's bookkeeping."""
    return {key: value for key, value in row.items() if key not in ("key", "status")}
