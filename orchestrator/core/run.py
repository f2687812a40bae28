"""One run of an SSP archive, start to end: read it, resolve and check its parameters, run the
master, stream the results to CSV and write `summary.json`. Generic: what a run *means* (its
measures) is a function the caller passes in."""
import hashlib
import json
import os
import sys
import time as clock
from pathlib import Path

from . import checks, master, parameters, results, scratch, ssp
from .errors import OrchestratorError, SimulationError
from .watchdog import CallWatchdog


def experiment_settings(system, *, start_time=None, stop_time=None, step_size=None,
                        algorithm="gauss-seidel") -> master.Settings:
    """The master's settings: each given value, else the SSD's DefaultExperiment; checked."""
    experiment = system.experiment
    settings = master.Settings(
        start_time=experiment.start_time if start_time is None else start_time,
        stop_time=stop_time if stop_time is not None else experiment.stop_time,
        step_size=step_size if step_size is not None else experiment.step_size,
        algorithm=algorithm)
    if settings.stop_time is None or settings.step_size is None:
        missing = "stop time" if settings.stop_time is None else "step size"
        raise OrchestratorError(f"the SSD gives no {missing}: pass it as an option",
                                file=system.archive, element="ssd:DefaultExperiment")
    settings.check(source="command line / ssd:DefaultExperiment")
    return settings


def default_output_dir(archive: Path, parameter_set, overrides=(), **options) -> Path:
    """results/<archive>[-<set>], and a digest of the overrides and of the options given
    (start_time, stop_time, step_size, algorithm other than Gauss-Seidel) when there are any:
    runs that differ never share a default folder."""
    name = Path(archive).stem + (f"-{parameter_set}" if parameter_set else "")
    if options.get("algorithm") == "gauss-seidel":
        options.pop("algorithm")
    given = {key: value for key, value in sorted(options.items()) if value is not None}
    if overrides or given:
        text = json.dumps([list(overrides), given], sort_keys=True)
        name += "-" + hashlib.sha256(text.encode("utf-8", "surrogateescape")).hexdigest()[:8]
    return Path("results") / name


def run_archive(archive, parameter_set=None, *, output_dir=None, start_time=None,
                stop_time=None, step_size=None, algorithm="gauss-seidel", overrides=(),
                measures=None, progress=None, log=print, stop_request=None,
                step_timeout=None) -> results.Results:
    """Run `archive`; write results.csv (results.incomplete.csv if the run did not reach its
    stop time) and summary.json into `output_dir`; return the Results.

    `measures(columns) -> dict` adds the caller's measures to the summary. Raises
    OrchestratorError for bad input; a run that fails raises SimulationError (or
    InitializationRefused, RunInterrupted) with `error.results` holding what it computed.

    With `step_timeout` [s], an FMI call that does not return within it, or within a grace
    period after a signal, ends the process (core.watchdog): the rows so far are kept under
    their incomplete name, summary.json says which component hung and when, the scratch
    folders are removed, and the exit code is 3 (130 after a signal). For the command line;
    in a notebook it would end the kernel, so the API leaves it off by default."""
    archive = Path(archive)
    scratch.remove_stale()   # what killed runs left behind
    with scratch.scratch_folder("ssp") as workdir:
        system = ssp.load_ssp(archive, Path(workdir), case=parameter_set)
        values = parameters.resolve_parameters(system, parameter_set, list(overrides))
        for warning in checks.check_system(system, values):
            log(f"warning: {warning}")
        settings = experiment_settings(system, start_time=start_time, stop_time=stop_time,
                                       step_size=step_size, algorithm=algorithm)
        folder = Path(output_dir) if output_dir else default_output_dir(
            archive, parameter_set, overrides, start_time=start_time, stop_time=stop_time,
            step_size=step_size, algorithm=algorithm)
        with results.FolderLock(folder):
            return _run(archive, system, values, settings, folder, parameter_set, overrides,
                        measures, progress, stop_request, step_timeout)


def _emergency_stop(writer, folder: Path, summary: dict, started: float, reason: str,
                    exit_code: int) -> None:
    """End the process from the watchdog's thread while the main thread is stuck in an FMU
    (see core/watchdog.py): keep the rows, say what happened, leave nothing behind."""
    path = writer.close(complete=False)
    summary.update(wall_time_s=clock.monotonic() - started, complete=False,
                   simulated_time_s=0.0 if writer.last_time is None else
                   float(writer.last_time - summary["start_time_s"]),
                   results_csv=str(path) if path else None, error=reason)
    try:
        results.write_summary(folder, summary)
    except OrchestratorError:
        pass   # the disk is full: the message below still says what happened
    print(f"error: {summary['ssp']}: {reason} (results so far: {path})", file=sys.stderr,
          flush=True)
    scratch.remove_own()
    os._exit(exit_code)


def _run(archive, system, values, settings, folder, parameter_set, overrides, measures,
         progress, stop_request, step_timeout=None) -> results.Results:
    """The run itself, in its locked output folder (see run_archive)."""
    writer = results.CsvWriter(folder)
    summary = {"ssp": str(archive), "parameter_set": parameter_set,
               "algorithm": settings.algorithm, "start_time_s": settings.start_time,
               "stop_time_s": settings.stop_time, "step_size_s": settings.step_size,
               "overrides": list(overrides)}
    started = clock.monotonic()
    failure, reached_stop = None, False
    watchdog = None if step_timeout is None else CallWatchdog(
        step_timeout or None, stop_request, lambda reason, code: _emergency_stop(
            writer, folder, summary, started, reason, code))
    try:
        master.run(system, values, settings, writer, progress=progress,
                   stop_request=stop_request, watchdog=watchdog)
        reached_stop = True
    except OrchestratorError as error:   # an FMU's failure, a refusal, a full disk...
        failure = error
    except Exception as error:   # noqa: BLE001 - whatever it is, the run did not end
        failure = SimulationError(f"the run stopped on an unexpected "
                                  f"{type(error).__name__}: {error}", file=archive)
    finally:
        if watchdog is not None:
            watchdog.close()
        path = writer.close(complete=reached_stop)
    summary["wall_time_s"] = clock.monotonic() - started
    columns = results.read_csv(path) if path is not None else {}
    if measures is not None:
        summary.update(measures(columns))
    t = columns.get("time")
    summary["simulated_time_s"] = 0.0 if t is None or len(t) == 0 else \
        float(t[-1] - t[0])
    summary["complete"] = failure is None
    summary["results_csv"] = str(path) if path else None
    if failure is not None:
        summary["error"] = str(failure)
    results.write_summary(folder, summary)
    outcome = results.Results(columns=columns, summary=summary, csv_path=path,
                              folder=folder)
    if failure is not None:
        failure.results = outcome   # what the run computed, up to the failure
        raise failure
    return outcome
