"""One run of an SSP archive, start to end: read it, resolve and check its parameters, run the
master, stream the results to CSV and write `summary.json`. Generic: what a run *means* (its
measures) is a function the caller passes in."""
import dataclasses
import functools
import hashlib
import os
import platform
import sys
import time as clock
from collections.abc import Mapping
from contextlib import nullcontext
from pathlib import Path
from typing import NamedTuple

from . import checks, master, parameters, results, scratch, ssp, timeline
from .cells import portable_value
from .errors import InternalError, OrchestratorError, OutputError
from .modeldescription import model_description
from .process import isolation, supervisor, worker_handle
from .process.watchdog import CallWatchdog
from .run_options import RunOptions
from .solver_options import apply_solvers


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


def recording_for(system, output_interval=None, output_variables=None) -> results.Recording:
    """What to record: each given value, else the SSD's own default (an output annotation
    on ssd:DefaultExperiment, see docs/ssp-reading.md), else every column at every step."""
    experiment = system.experiment
    variables = output_variables if output_variables is not None else \
        experiment.output_variables
    if isinstance(variables, str):
        variables = variables.split()
    return results.Recording(
        variables=tuple(variables or ()),
        interval=output_interval if output_interval is not None else experiment.output_interval)


def run_archive(archive, options: RunOptions = RunOptions(), *, output_dir=None,
                measures=None, measured_columns=None, progress=None, log=print,
                stop_request=None, stale_files=(), finish=None,
                command_options=(), warm=None) -> results.Results:
    """Run `archive` as `options` (core/run_options.py) ask; write results.csv
    (results.incomplete.csv if the run did not reach its stop time) and summary.json into
    `output_dir`, or keep the results in memory only when `output_dir` is None; return the
    Results. `stale_files`: the names of the caller's own files (plots) to remove from the
    folder with the previous results.

    `measures(columns) -> dict` adds the caller's measures to the summary;
    `measured_columns(name) -> bool` says which columns it reads (every column of a
    variable it may look for), which are then kept as the rows are written instead of read
    back from the file (None: it gets every column, read back); with
    `options.measured_only`, only those columns are recorded (and `options.output_variables`'
    patterns). The Results' columns of a
    run into a folder are read from its file on first use (results.CsvColumns). Raises
    OrchestratorError for bad input; a run that fails raises SimulationError (or
    InitializationRefused, RunInterrupted) with `error.results` holding what it computed.

    With `options.step_timeout` [s], an FMI call that does not return within it (and in a
    supervised run, with or without it, one still under way 2 s after a signal) ends the run:
    the rows so far are kept under their incomplete name, summary.json says which component
    hung and when, the scratch folders are removed, and the error's exit code is 3 (130 after
    a signal).

    `command_options`: the caller's own options of the run (words of its command line, e.g.
    what its measures take), added to the command the summary records to rerun it.

    `finish(results)`, if given, is called with the run's Results (those so far of a run that
    failed) while its folder is still locked: the caller's own files of the run (plots) are
    written under the run's lock, never beside another run's results.

    `options.isolate` says which components run in processes of their own
    (core/process/isolation.py): "auto" (those that cannot share the master's process), "all",
    "none" or a list of names.

    With `options.supervise` (the default) the master runs in a child process that this one
    watches (core/process/supervisor.py): an FMU that crashes or hangs ends only the child, and
    the run ends with its results so far, its summary and an error saying where and when, in
    this process, which lives on (a notebook's kernel too). Without it, the master runs here
    (what profilers and debuggers need); a hung FMU then ends this process
    (core.process.watchdog, _emergency_stop), and a crashing one takes it down.

    `warm` (a process.warm.WarmRuns), if given, is what this process keeps from one run to
    the next (a campaign's worker): the archive is read from its copy unpacked there, and the
    run's child is the one kept after the previous run, and kept for the next one."""
    archive = Path(archive)
    scratch.remove_stale()   # what killed runs left behind
    # the child starts now: its start-up overlaps the reading and checking below
    child = None if not options.supervise else worker_handle.start_early() if warm is None \
        else warm.child(archive, options.parameter_set)
    try:
        with scratch.scratch_folder("ssp") if warm is None else nullcontext() as workdir:
            system = _system_of(archive, options, warm, workdir)
            timeline.mark("archive read")
            values = parameters.resolve_parameters(system, options.parameter_set,
                                                   list(options.overrides))
            findings = checks.check_system(system, values, _isolate_mode(options.isolate))
            timeline.mark("archive checked")
            for warning in findings.warnings:
                log(f"warning: {warning}")
            for note in findings.notes:
                log(f"note: {note}")
            isolated = isolation.isolation_plan(system, _isolate_mode(options.isolate))
            settings = experiment_settings(
                system, start_time=options.start_time, stop_time=options.stop_time,
                step_size=options.step_size, algorithm=options.algorithm)
            recording = _recording(system, options, measured_columns)
            recording.stride(settings.step_size)   # a bad interval is refused before any FMU
            run = _RunSpec(archive, system, values, settings, options, recording,
                           tuple(stale_files), tuple(sorted(isolated)), measured_columns,
                           tuple(command_options), warm)
            if output_dir is None:
                return _run(run, None, measures, progress, stop_request, child, log)
            folder = Path(output_dir).absolute()   # an FMU may change the working folder
            with results.FolderLock(folder):
                return _finished(_run, finish, run, folder, measures, progress, stop_request,
                                 child, log)
    finally:
        if child is not None and not child.kept:
            child.discard()   # no run took it (bad input): it ends


def _system_of(archive: Path, options: RunOptions, warm, workdir):
    """The run's System with its solvers (options.solvers): read from the archive into
    `workdir`, or, with `warm`, from the copy it keeps (its components copied first: the
    solvers change them, and the next run starts from the archive's)."""
    if warm is None:
        system = ssp.load_ssp(archive, Path(workdir), case=options.parameter_set)
    else:
        kept = warm.system(archive, options.parameter_set)
        system = dataclasses.replace(kept, components={
            name: dataclasses.replace(component)
            for name, component in kept.components.items()})
    apply_solvers(system, options.solvers)
    return system


def _recording(system, options: RunOptions, measured_columns) -> results.Recording:
    """What the run records (recording_for), or with `options.measured_only` the columns the
    measures read and the patterns of `options.output_variables` alone, at the interval."""
    recording = recording_for(system, options.output_interval, options.output_variables)
    if not options.measured_only or measured_columns is None:
        return recording
    return results.Recording(options.output_variables or (), recording.interval,
                             measured_names(system, measured_columns))


def measured_names(system, measured_columns) -> frozenset[str]:
    """The `component.variable` names of the system's variables that `measured_columns`
    says the measures read (a Recording's `columns`)."""
    return frozenset(name for component_name, component in system.components.items()
                     for variable in model_description(component.fmu_path).modelVariables
                     if measured_columns(name := f"{component_name}.{variable.name}"))


def _isolate_mode(isolate):
    """The isolation's mode or its list of names, as isolation_plan and the checks take it."""
    return isolate if isinstance(isolate, str) else list(isolate)


def _finished(run_it, finish, *arguments) -> results.Results:
    """`run_it(*arguments)`'s Results, given to `finish` first (a failed run's too)."""
    try:
        outcome = run_it(*arguments)
    except OrchestratorError as error:
        if finish is not None and error.results is not None:
            try:
                finish(error.results)
            except OrchestratorError:
                pass   # the run's own failure is the news (the summary tells the other)
        raise
    if finish is not None:
        finish(outcome)
    return outcome


@functools.cache   # a campaign's worker asks at every run: some 10 ms each time
def _distribution_version(name: str) -> str | None:
    from importlib import metadata   # here: some 25 ms, paid after the job is handed over
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        while chunk := handle.read(1 << 20):
            digest.update(chunk)
    return digest.hexdigest()


def _typed_start(variable):
    """A variable's start value typed (ModelVariable.start is the XML's text); None if it has
    none."""
    if variable.start is None:
        return None
    text_type = "Integer" if variable.type == "Enumeration" else variable.type
    try:
        return portable_value(parameters.convert_text(text_type, str(variable.start)))
    except ValueError:
        return str(variable.start)


def provenance(archive: Path, system, parameter_set, values, sha256=None) -> dict:
    """What a summary needs to reproduce the run: the archive's digest, each FMU's identity,
    the sets applied and every value set, and the versions of the tools. `sha256(path)`
    gives a file's digest (default: computed; a WarmRuns keeps them)."""
    from .. import __version__
    sha256 = sha256 or _sha256
    fmus, in_effect = {}, {}
    for name, component in system.components.items():
        md = model_description(component.fmu_path)
        fmus[name] = {"source": component.source, "model_name": md.modelName,
                      "guid": md.guid, "version": md.version,
                      "generation_tool": md.generationTool,
                      "sha256": sha256(component.fmu_path)}
        in_effect[name] = {v.name: _typed_start(v) for v in md.modelVariables
                           if v.causality == "parameter"}
    for value in values:   # in application order: the last value set wins
        variable = model_description(system.components[value.component].fmu_path)
        typed = parameters.coerce_value(value, next(
            v for v in variable.modelVariables if v.name == value.variable))
        in_effect[value.component][value.variable] = portable_value(typed)
    return {
        "archive_sha256": sha256(archive),
        "parameter_sets_applied": [
            {"name": s.name, "component": s.component, "source": s.source}
            for s in parameters.applied_sets(system, parameter_set)],
        "parameter_values": [{"name": f"{v.component}.{v.variable}",
                              "value": portable_value(v.value), "origin": v.origin}
                             for v in values],
        # each FMU's parameters as the run set them: its start value, else the value applied
        "parameters_in_effect": in_effect,
        "fmus": fmus,
        "versions": {"orchestrator": __version__, "fmpy": _distribution_version("fmpy"),
                     "pythonfmu": _distribution_version("pythonfmu"),
                     "python": platform.python_version()},
    }


def reproducing_command(run) -> str:
    """The `orchestrator simulate` command line that makes the same run: the same results
    and the same summary (every option that changes either, the caller's own included)."""
    import shlex
    words = ["orchestrator", "simulate", str(run.archive)]
    if run.options.parameter_set:
        words += ["-p", run.options.parameter_set]
    settings = run.settings
    words += ["--start-time", repr(settings.start_time), "--stop-time",
              repr(settings.stop_time), "--step-size", repr(settings.step_size),
              "--algorithm", settings.algorithm]
    for text in run.options.overrides:
        words += ["--set", text]
    if run.recording.interval is not None:
        words += ["--output-interval", repr(run.recording.interval)]
    if run.isolated:
        words += ["--isolate", ",".join(run.isolated)]
    if not run.options.supervise:
        words += ["--in-process"]
    for text in run.options.solvers:
        words += ["--solver", text]
    words += run.command_options
    if run.recording.named():   # last: its patterns take every word up to the next option
        words += ["--output-variables", *run.recording.named()]
    return shlex.join(words)


def _emergency_stop(writer, folder: Path, summary: dict, started: float, reason: str,
                    exit_code: int) -> None:
    """End the process from the watchdog's thread while the main thread is stuck in an FMU
    (see core/process/watchdog.py): keep the rows, say what happened, leave nothing behind."""
    path = writer.close(complete=False)
    summary.update(wall_time_s=clock.monotonic() - started, complete=False,
                   simulated_time_s=0.0 if writer.last_time is None else
                   float(writer.last_time - summary["start_time_s"]),
                   results_csv=str(path) if path else None, error=reason)
    try:
        if folder is not None:
            results.write_summary(folder, summary)
    except OrchestratorError:
        pass   # the disk is full: the message below still says what happened
    print(f"error: {summary['ssp']}: {reason} (results so far: {path})", file=sys.stderr,
          flush=True)
    scratch.remove_own()
    os._exit(exit_code)


def _write_summary(folder: Path, summary: dict, failure: OrchestratorError | None) -> None:
    """summary.json; if it cannot be written either (a full disk), the run's failure says
    so, and stays the error the run ends with (what failed first)."""
    try:
        results.write_summary(folder, summary)
    except OutputError as unwritten:
        if failure is None:
            raise
        failure.message = f"{failure.message}; {unwritten.message} either"


class _Ended(NamedTuple):
    """What a run left: its failure (None: it reached the stop time), its results file,
    its columns and their units, the columns its measures read, and its times [s]."""
    failure: OrchestratorError | None
    path: Path | None
    columns: Mapping
    units: dict
    measured: Mapping
    time: object   # numpy array, or None for a run that recorded nothing
    early_end: object = None   # master.EarlyEnd: an FMU asked to end the run there


def _sink(run, folder: Path | None):
    """Where the rows go: a MemoryTable without a folder; else the folder's CsvWriter, with
    time and the measured columns kept beside it (results.KeepingSink)."""
    if folder is None:
        return results.MemoryTable()
    return results.KeepingSink(results.CsvWriter(folder, stale_files=run.stale_files),
                               run.kept_columns)


def _ended(run, sink, failure, path: Path | None, early_end=None) -> _Ended:
    """The run's columns: in memory (a MemoryTable), or from its file, read when first used;
    the measured ones as kept while the file was written (after a run too long to keep them,
    those alone read back from the file), or all the file's when the measures did not say
    which they read."""
    if isinstance(sink, results.MemoryTable):
        table = sink.table()
        return _Ended(failure, None, table, dict(zip(sink.columns, sink.units)), table,
                      table.get("time"), early_end)
    texts = sink.exact_columns   # the String and Binary columns, read back as such
    columns, units = ({}, {}) if path is None else \
        (results.CsvColumns(path, texts), results.read_units(path))
    kept = sink.kept_table()
    if kept is None:   # a long run: its measured columns from the file
        kept = {} if path is None else results.read_csv(path, run.kept_columns, texts)
    return _Ended(failure, path, columns, units,
                  kept if run.measured_columns is not None else columns, kept.get("time"),
                  early_end)


def _run_here(run, folder, summary, started, progress, stop_request):
    """The master in this process (an _Ended). A hung FMU ends the process through the
    watchdog (_emergency_stop)."""
    sink = _sink(run, folder)
    settings = run.settings
    writer = results.Recorder(sink, run.recording, settings.step_size, settings.step_count())
    failure, reached_stop = None, False
    step_timeout = run.options.step_timeout
    watchdog = None if step_timeout is None else CallWatchdog(
        step_timeout or None, stop_request, lambda reason, code: _emergency_stop(
            writer, folder, summary, started, reason, code))
    early_end = None
    try:
        outcome = master.run(run.system, run.values, settings, writer, progress=progress,
                             stop_request=stop_request, watchdog=watchdog,
                             instance_classes=isolation.instance_classes(run.isolated))
        early_end, reached_stop = outcome.early_end, True
    except OrchestratorError as error:   # an FMU's failure, a refusal, a full disk...
        failure = error
    except Exception as error:   # noqa: BLE001 - whatever it is, the run did not end
        failure = InternalError(f"the run stopped on an unexpected "
                                f"{type(error).__name__}: {error}", file=run.archive)
    finally:
        if watchdog is not None:
            watchdog.close()
        path = writer.close(complete=reached_stop)
    return _ended(run, sink, failure, path, early_end)


def _run_supervised(run, folder, progress, stop_request, child, meanwhile):
    """The master in a watched child (core/process/supervisor.py; `child`, started early, or a new
    one), its rows written here (an _Ended); `meanwhile()` is called once the child has its
    job."""
    sink = _sink(run, folder)
    outcome = supervisor.run_supervised(
        run.system, run.values, run.settings, sink, recording=run.recording,
        isolated=run.isolated, progress=progress, stop_request=stop_request,
        step_timeout=run.options.step_timeout, child=child, meanwhile=meanwhile,
        keep_child=run.warm is not None)
    if outcome.kept is not None:   # fit for the next run (process/warm.py)
        run.warm.keep(outcome.kept, run.archive, run.options.parameter_set)
    return _ended(run, sink, outcome.failure, outcome.path, outcome.early_end)


class _RunSpec(NamedTuple):
    """What one run is: the archive, its system, the values to set and the settings."""
    archive: Path
    system: object   # core.system.System
    values: list
    settings: master.Settings
    options: RunOptions
    recording: results.Recording
    stale_files: tuple[str, ...]
    isolated: tuple[str, ...] = ()   # components in processes of their own
    measured_columns: object = None  # which columns the measures read (see run_archive)
    command_options: tuple[str, ...] = ()   # the caller's options, for the summary's command
    warm: object = None              # what this process keeps between runs (process/warm.py)

    def kept_columns(self, name: str) -> bool:
        """Whether a column is kept beside the file (time always is)."""
        return self.measured_columns is not None and self.measured_columns(name)


def _run(run: _RunSpec, folder: Path | None, measures, progress, stop_request,
         child=None, log=print) -> results.Results:
    """The run itself, in its locked output folder, or in memory when `folder` is None (see
    run_archive)."""
    archive, settings = run.archive, run.settings
    options = run.options
    summary = {"ssp": str(archive), "parameter_set": options.parameter_set,
               "algorithm": settings.algorithm, "start_time_s": settings.start_time,
               "stop_time_s": settings.stop_time, "step_size_s": settings.step_size,
               "overrides": list(options.overrides), **run.recording.describe(),
               "isolated": list(run.isolated), "supervised": options.supervise}

    def add_provenance():   # digests and versions, some 30 ms: while the child loads the FMUs
        summary.update(provenance(archive, run.system, options.parameter_set, run.values,
                                  None if run.warm is None else run.warm.sha256),
                       command=reproducing_command(run))
    started = clock.monotonic()
    if options.supervise:
        ended = _run_supervised(run, folder, progress, stop_request, child, add_provenance)
    else:
        add_provenance()
        ended = _run_here(run, folder, summary, started, progress, stop_request)
    failure, path = ended.failure, ended.path
    timeline.mark("results written")
    summary["wall_time_s"] = clock.monotonic() - started
    if measures is not None:
        summary.update(measures(ended.measured))
    t = ended.time
    summary["simulated_time_s"] = 0.0 if t is None or len(t) == 0 else \
        float(t[-1] - t[0])
    summary["complete"] = failure is None
    if ended.early_end is not None:
        early = ended.early_end
        summary["ended_early"] = {"component": early.component, "time_s": early.time_s,
                                  "call": early.call, "reason": early.note()}
        log(f"note: {early.note()}")
    summary["results_csv"] = str(path) if path else None
    if failure is not None:
        summary["error"] = str(failure)
    if folder is not None:
        _write_summary(folder, summary, failure)
    timeline.mark("summary written")
    outcome = results.Results(columns=ended.columns, summary=summary, csv_path=path,
                              folder=folder, units=ended.units)
    if failure is not None:
        failure.results = outcome   # what the run computed, up to the failure
        raise failure
    return outcome
