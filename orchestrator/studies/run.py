"""One AUH run as `orchestrator simulate` makes it: the archive built first when it is a
project's own and out of date, the core's run, the run's measures (measures.summarize) in its
summary, and its plots."""
import functools
from pathlib import Path

from ..builder import build
from ..core import results
from ..core.errors import OrchestratorError
from ..core.run import run_archive
from ..core.run_options import RunOptions
from . import measures

DEFAULT_SETTLING_TIME = 50.0  # s: the circle's transient is over well before (paper Fig. 5)


def ensure_built(archive, project=None, log=print) -> Path:
    """The archive to run, built first if it is one of a project's own and out of date
    (builder.build.ensure_built); `project` is a folder or a Project (default: the one the
    archive is in, if any)."""
    if project is not None and not isinstance(project, build.Project):
        project = build.Project.at(project)
    return build.ensure_built(Path(archive), project, log=log)


# What a run of this module writes beside results.csv and summary.json: removed before a
# run into a folder, so that a folder never holds the files of two runs.
RUN_FILES = ("trajectory.png", "errors.png", "sideslip.png", "control.png", "tracking.png",
             "report.html")


def simulate(ssp_path, parameter_set=None, *, options: RunOptions | None = None,
             output_dir=None, make_plots=True, settling_time=DEFAULT_SETTLING_TIME,
             html_report=None, progress=None, log=print, stop_request=None, project=None,
             **run_options) -> results.Results:
    """Run an SSP archive and return its Results (columns in memory, units, summary).

    The run's options are `options` (a core.run_options.RunOptions) with the keywords of
    that record given here applied over them: start_time, stop_time, step_size [s],
    algorithm, overrides (["component.variable=value", ...] or {"component.variable":
    value}), output_interval [s] and output_variables (patterns, e.g. ["vehicle.*",
    "guidance.y_e"]: what is recorded, by default the SSD's output annotation, else everything
    at every step; the measures are taken over the recorded rows), step_timeout [s],
    isolate (which components run in processes of their own: "auto", "all", "none" or a
    list of names) and supervise (the master in a child process this one watches, so that a
    crashing or hung FMU ends the run cleanly; False runs it here).

    Files are written only into an `output_dir`: results.csv, summary.json, the PNG plots
    (`make_plots`) and report.html (`html_report`, default: with the plots); the files of a
    previous run there are removed once the input is checked. Without `output_dir` nothing
    is written.

    Raises OrchestratorError (bad input) or SimulationError (the run failed: the results up to
    the failure are in results.incomplete.csv, summary.json says so, and `error.results`
    holds them).
    """
    options = (options or RunOptions()).replace(**run_options)
    if parameter_set is not None:
        options = options.replace(parameter_set=parameter_set)
    measures.check_settling_time(settling_time)
    archive = ensure_built(Path(ssp_path), project, log=log)
    folder = None if output_dir is None else Path(output_dir)
    return run_archive(
        archive, options, progress=progress, log=log, stop_request=stop_request,
        measures=lambda columns: measures.summarize(columns, settling_time),
        measured_columns=measures.summarized_column, output_dir=folder,
        stale_files=RUN_FILES,
        command_options=command_options(settling_time, make_plots, html_report),
        finish=None if folder is None else functools.partial(
            _write_run_files, make_plots=make_plots, html_report=html_report))


def command_options(settling_time: float, make_plots: bool, html_report) -> list[str]:
    """This module's options of a run as `orchestrator simulate` words: what its measures
    take and which files it writes (the summary lists them)."""
    words = ["--settling-time", repr(float(settling_time))]
    if not make_plots:
        words.append("--no-plots")
    elif html_report is False:
        words.append("--no-report")
    return words


def _write_run_files(outcome: results.Results, make_plots: bool, html_report) -> None:
    """The plots and the HTML report of a run, listed in its summary.json. One that cannot
    be written (a full disk) is an OutputError naming it, and the summary, if it can be
    written, says so under "files_error" (the results themselves are as it says)."""
    summary = outcome.summary
    summary["plots"] = []
    try:
        if make_plots:
            from . import plots  # matplotlib costs half a second: only when plotting
            summary["plots"] = [str(p) for p in plots.write_plots(outcome, outcome.folder)]
        if make_plots if html_report is None else html_report:
            from . import html_report as report
            summary["report"] = str(report.write_run_report(outcome))
    except OrchestratorError as error:
        summary["files_error"] = str(error)
        try:
            results.write_summary(outcome.folder, summary)
        except OrchestratorError:
            error.message += "; summary.json could not be written either"
        raise
    results.write_summary(outcome.folder, summary)
