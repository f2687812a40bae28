"""One AUH run as `orchestrator simulate` makes it: the archive built first when it is a
project's own and out of date, the core's run, the run's measures (measures.summarize) in its
summary, and its plots."""
from pathlib import Path

from ..builder import build
from ..core import results
from ..core.errors import OrchestratorError
from ..core.run import run_archive
from . import measures

DEFAULT_SETTLING_TIME = 50.0  # s: the circle's transient is over well before (paper Fig. 5)


def ensure_built(archive, project=None, log=print) -> Path:
    """The archive to run, built first if it is one of a project's own and out of date
    (builder.build.ensure_built); `project` is a folder or a Project (default: the one the
    archive is in, if any)."""
    if project is not None and not isinstance(project, build.Project):
        project = build.Project.at(project)
    return build.ensure_built(Path(archive), project, log=log)


def simulate(ssp_path, parameter_set=None, *, stop_time=None, step_size=None,
             start_time=None, algorithm="gauss-seidel", overrides=(), output_dir=None,
             make_plots=True, settling_time=DEFAULT_SETTLING_TIME, progress=None,
             log=print, stop_request=None, project=None,
             step_timeout=None, isolate="auto", supervise=True) -> results.Results:
    """Run an SSP archive; write results.csv, summary.json and plots into `output_dir`.

    Raises OrchestratorError (bad input) or SimulationError (the run failed: the results up to
    the failure are in results.incomplete.csv, summary.json says so, and `error.results`
    holds them). `isolate`: which components run in processes of their own
    (core/isolation.py: "auto", "all", "none" or a list of component names). `supervise`:
    the master runs in a child process this one watches (core/supervisor.py), so that a
    crashing or hung FMU ends the run cleanly; False runs it here.
    """
    archive = ensure_built(Path(ssp_path), project, log=log)
    failure = None
    try:
        outcome = run_archive(
            archive, parameter_set, output_dir=output_dir, start_time=start_time,
            stop_time=stop_time, step_size=step_size, algorithm=algorithm,
            overrides=overrides, progress=progress, log=log, stop_request=stop_request,
            measures=lambda columns: measures.summarize(columns, settling_time),
            step_timeout=step_timeout, isolate=isolate, supervise=supervise)
    except OrchestratorError as error:
        if error.results is None:
            raise
        failure, outcome = error, error.results
    outcome.summary["plots"] = []
    if make_plots:
        from . import plots  # matplotlib costs half a second: only when plotting
        outcome.summary["plots"] = [str(p) for p in plots.write_plots(outcome.columns,
                                                                      outcome.folder)]
    results.write_summary(outcome.folder, outcome.summary)
    if failure is not None:
        raise failure
    return outcome
