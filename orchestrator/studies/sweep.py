"""`orchestrator sweep`: a user's campaign of AUH runs (grids, ranges, Monte Carlo) on the
campaign engine (core/campaign.py), with one table of one row per run and its plots.

Each run is `simulate` with the sweep's options and the point's values as the last `--set`
overrides; its row holds the swept values, every measure of the run's summary
(measures.summarize, and the settled std of the yaw rate as `compare` reports it), its status
(completed, failed with its one-line error, interrupted) and its wall time. Output folder:
`sweep.csv` (and `sweep.parquet` when pyarrow is installed), the plots (sweep_plots.py),
`.campaign/` (the finished runs, for resumption) and, with `keep_results`, `runs/<key>/` with
each run's results.csv and summary.json.
"""
import csv
from pathlib import Path
from typing import NamedTuple

from ..core import campaign, campaign_spec, checks, parameters, results, ssp
from ..core.campaign_worker import TaskContext
from ..core.errors import (InitializationRefused, OrchestratorError,
                           ParameterError, RunInterrupted, SimulationError)
from ..core.run import experiment_settings
from ..core.run_options import RunOptions
from ..core.scratch import scratch_folder
from . import measures
from .run import DEFAULT_SETTLING_TIME, ensure_built, simulate

MAX_RUNS_WITHOUT_YES = 1000   # a bigger campaign must be confirmed with --yes
MEASURES = ("mae_x_e_m", "mae_y_e_m", "mae_x_e_settled_m", "mae_y_e_settled_m",
            "max_abs_y_e_settled_m", "mean_abs_tau_N_Nm", "tau_N_saturated_fraction",
            "r_std_settled_deg_s", "simulated_time_s")
TABLE_NAME = "sweep"
RUNS_FOLDER = "runs"   # with keep_results: runs/<key>/, the key the table's last column


class SweepRequest(NamedTuple):
    """A sweep as the command line gives it (see `sweep`)."""
    ssp: str
    grids: tuple = ()
    randoms: tuple = ()
    samples: int | None = None
    seed: int = 0
    parameter_set: str | None = None
    overrides: tuple = ()
    stop_time: float | None = None
    step_size: float | None = None
    algorithm: str = "gauss-seidel"
    settling_time: float = DEFAULT_SETTLING_TIME
    keep_results: bool = False
    yes: bool = False


def run_one(context: TaskContext) -> dict:
    """One run of the sweep, in a worker process: its row (status, error, measures)."""
    root = context.outputs.get("results_root")
    if root is None:
        with scratch_folder("sweep") as scratch:
            return _measured_run(context, Path(scratch))
    with context.output_folder(str(Path(root) / context.key)) as target:
        return _measured_run(context, target)


def _measured_run(context: TaskContext, folder: Path) -> dict:
    settings = context.settings
    row = {"status": campaign.COMPLETED}
    try:
        done = simulate(context.archive, options=RunOptions.from_settings(settings),
                        output_dir=folder, make_plots=False,
                        settling_time=settings["settling_time"], log=lambda _m: None,
                        stop_request=context.stop_request)
    except (SimulationError, InitializationRefused) as error:   # RunInterrupted included
        row["status"] = campaign.INTERRUPTED if isinstance(error, RunInterrupted) else \
            campaign.FAILED
        row["error"] = str(error)
        done = error.results
    summary = {} if done is None else done.summary
    columns = {} if done is None else done.columns
    summary["r_std_settled_deg_s"] = measures.yaw_rate_std_deg_s(
        columns, measures.after_settling(settings["settling_time"]))
    row.update({name: summary.get(name) for name in MEASURES})
    return row


def check_points(archive: Path, request: SweepRequest, points: list[dict]) -> None:
    """Every swept value against the FMUs (unknown variable, type, range) and the experiment,
    once, before any run: a ParameterError naming the value."""
    swept = sorted({f"{name}={text}" for point in points for name, text in point.items()})
    with scratch_folder("ssp") as workdir:
        system = ssp.load_ssp(archive, Path(workdir))
        values = parameters.resolve_parameters(system, request.parameter_set,
                                               [*request.overrides, *swept])
        checks.check_system(system, values)
        experiment_settings(system, stop_time=request.stop_time, step_size=request.step_size,
                            algorithm=request.algorithm)


def plan(archive: Path, request: SweepRequest, points: list[dict],
         folder: Path) -> list[campaign.PlannedRun]:
    """One campaign run per point: the sweep's overrides, then the point's values; with
    keep_results, its files in runs/<its key>/ (a stored run without them is run again)."""
    runs = []
    kept = folder / RUNS_FOLDER
    outputs = {"results_root": str(kept)} if request.keep_results else {}
    present = (lambda key: (kept / key / results.SUMMARY_NAME).is_file()) \
        if request.keep_results else None
    for point in points:
        overrides = [*request.overrides, *(f"{name}={text}" for name, text in point.items())]
        settings = {"parameter_set": request.parameter_set, "overrides": overrides,
                    "stop_time": request.stop_time, "step_size": request.step_size,
                    "algorithm": request.algorithm, "settling_time": request.settling_time}
        label = " ".join(f"{name}={text}" for name, text in point.items())
        runs.append(campaign.PlannedRun(label, archive, settings,
                                        {name: campaign_spec.table_value(text)
                                         for name, text in point.items()}, outputs, present))
    return runs


def sweep(request: SweepRequest, output_dir, *, cluster: campaign.Cluster, log=print,
          project=None, plots=True) -> "SweepResult":
    """Run the sweep; write its table and plots into output_dir; return them. Bad input is
    refused before any run (ParameterError, exit 2)."""
    cluster.check()
    measures.check_settling_time(request.settling_time)
    points = campaign_spec.points(list(request.grids), list(request.randoms),
                                  request.samples, request.seed)
    if len(points) > MAX_RUNS_WITHOUT_YES and not request.yes:
        raise ParameterError(f"{len(points)} runs is more than {MAX_RUNS_WITHOUT_YES}: "
                             "confirm with --yes", element="--grid/--random",
                             value=len(points))
    archive = ensure_built(Path(request.ssp), project, log=log)
    check_points(archive, request, points)
    folder = results.make_output_folder(output_dir)
    with campaign.campaign_folder(folder):
        return _sweep_in(folder, archive, request, points, cluster, log, plots)


def _sweep_in(folder: Path, archive: Path, request: SweepRequest, points: list[dict],
              cluster: campaign.Cluster, log, plots: bool) -> "SweepResult":
    """The sweep in its locked folder: the campaign, its table and plots, and nothing of an
    earlier campaign's left there."""
    where = cluster.scheduler or f"{cluster.workers} local worker processes"
    log(f"sweep of {len(points)} runs of {request.ssp} on {where}")
    outcome = campaign.run_campaign(plan(archive, request, points, folder), run_one,
                                    store=campaign.Store.of_campaign(folder),
                                    cluster=cluster, log=log)
    swept = list(points[0])
    campaign.remove_stale_runs(folder / RUNS_FOLDER, {row["key"] for row in outcome.rows})
    tables = write_table(outcome.rows, folder, swept)
    figures = []
    if plots:
        from . import sweep_plots   # matplotlib only when plotting
        figures = sweep_plots.write_plots(outcome.rows, folder, swept, request)
    campaign.remove_stale_files(folder, f"{TABLE_NAME}_*.png", figures)
    if not any(path.suffix == ".parquet" for path in tables):
        campaign.remove_stale_files(folder, f"{TABLE_NAME}.parquet", ())
    return SweepResult(outcome.rows, outcome.interrupted, outcome.resumed, tables, figures,
                       outcome.lost_error(folder / f"{TABLE_NAME}.csv"))


class SweepResult(NamedTuple):
    rows: list[dict]
    interrupted: bool
    resumed: int
    tables: list[Path]
    figures: list[Path]
    lost: OrchestratorError | None = None   # the cluster was lost (CampaignResult.lost)


def table_columns(swept: list[str]) -> list[str]:
    """The table's columns: the swept values, the run's status and wall time, its measures,
    and its key in the campaign's store (`.campaign/<key>.json`)."""
    return [*swept, "status", "error", "wall_time_s", *MEASURES, "key"]


def write_table(rows: list[dict], folder: Path, swept: list[str]) -> list[Path]:
    """sweep.csv (always) and sweep.parquet (when pyarrow is installed): one row per run."""
    columns = table_columns(swept)
    path = folder / f"{TABLE_NAME}.csv"
    with results.replaced_whole(path) as partial:   # killed meanwhile: the old table stays
        with partial.open("w", newline="") as file:
            writer = csv.writer(file)
            writer.writerow(columns)
            for row in rows:
                writer.writerow(["" if row.get(c) is None else row.get(c) for c in columns])
    written = [path]
    try:
        import pyarrow
        import pyarrow.parquet
    except ImportError:
        return written
    table = pyarrow.Table.from_pylist([{c: row.get(c) for c in columns} for row in rows])
    with results.replaced_whole(folder / f"{TABLE_NAME}.parquet") as partial:
        pyarrow.parquet.write_table(table, partial)
    return [*written, folder / f"{TABLE_NAME}.parquet"]


def read_table(path: Path) -> list[dict]:
    """sweep.csv back as rows of text (for tests and scripts)."""
    with Path(path).open(newline="") as file:
        return list(csv.DictReader(file))


def failure(result: SweepResult, folder: Path) -> OrchestratorError | None:
    """The error the command ends with, if any: the cluster lost (3), interrupted (130),
    some runs failed (3)."""
    if result.lost is not None:
        return result.lost
    failed = [row for row in result.rows if row["status"] == campaign.FAILED]
    done = sum(row["status"] == campaign.COMPLETED for row in result.rows)
    table = folder / f"{TABLE_NAME}.csv"
    if result.interrupted:
        return RunInterrupted(f"interrupted: {done} of {len(result.rows)} runs complete; the "
                              "table is written with what finished (run the same command "
                              "again to run the rest)", file=table)
    if failed:
        return SimulationError(f"{len(failed)} of {len(result.rows)} runs failed (the table "
                               f"has their errors); the first: {failed[0]['error']}",
                               file=table)
    return None
