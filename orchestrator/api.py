"""The Python API: `simulate`, `inspect`, `validate`, `build`, as the command line offers them."""
import tempfile
import time as clock
from pathlib import Path

from .builder import build as builder
from .core import checks, master, modeldescription, parameters, results, ssp
from .studies import measures
from .core.errors import InitializationRefused, OrchestratorError, SimulationError

DEFAULT_SETTLING_TIME = 50.0  # s: the circle's transient is over well before (paper Fig. 5)


def ensure_built(archive: Path, project=None, log=print) -> Path:
    """The archive to run, built first if it is one of a project's own and out of date
    (orchestrator.builder.build.ensure_built); `project` is a folder or a Project (default: the one the
    archive is in, if any)."""
    if project is not None and not isinstance(project, builder.Project):
        project = builder.Project.at(project)
    return builder.ensure_built(Path(archive), project, log=log)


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


def simulate(ssp_path, parameter_set=None, *, stop_time=None, step_size=None,
             start_time=None, algorithm="gauss-seidel", overrides=(), output_dir=None,
             make_plots=True, settling_time=DEFAULT_SETTLING_TIME, progress=None,
             log=print, stop_request=None, project=None) -> results.Results:
    """Run an SSP archive; write results.csv, summary.json and plots into `output_dir`.

    Raises OrchestratorError (bad input) or SimulationError (the run failed: the results up to
    the failure are in results.incomplete.csv and summary.json says so).
    """
    archive = ensure_built(Path(ssp_path), project, log=log)
    with tempfile.TemporaryDirectory(prefix="orchestrator_ssp_") as workdir:
        system = ssp.load_ssp(archive, Path(workdir))
        values = parameters.resolve_parameters(system, parameter_set, list(overrides))
        for warning in checks.check_system(system, values):
            log(f"warning: {warning}")
        settings = experiment_settings(system, start_time=start_time, stop_time=stop_time,
                                       step_size=step_size, algorithm=algorithm)
        folder = Path(output_dir) if output_dir else default_output_dir(archive, parameter_set)
        writer = results.CsvWriter(folder)
        summary = {"ssp": str(archive), "parameter_set": parameter_set,
                   "algorithm": algorithm, "start_time_s": settings.start_time,
                   "stop_time_s": settings.stop_time, "step_size_s": settings.step_size,
                   "overrides": list(overrides)}
        started = clock.monotonic()
        failure = None
        try:
            master.run(system, values, settings, writer, progress=progress,
                       stop_request=stop_request)
        except (SimulationError, InitializationRefused) as error:
            failure = error
        finally:
            path = writer.close(complete=failure is None)
        summary["wall_time_s"] = clock.monotonic() - started
        columns = results.read_csv(path) if path is not None else {}
        summary.update(measures.summarize(columns, settling_time))
        t = columns.get("time")
        summary["simulated_time_s"] = 0.0 if t is None or len(t) == 0 else \
            float(t[-1] - t[0])
        summary["complete"] = failure is None
        summary["results_csv"] = str(path) if path else None
        if failure is not None:
            summary["error"] = str(failure)
        results.write_summary(folder, summary)
        summary["plots"] = []
        if make_plots:
            from .studies import plots  # matplotlib costs half a second: only when plotting
            summary["plots"] = [str(p) for p in plots.write_plots(columns, folder)]
        results.write_summary(folder, summary)
        outcome = results.Results(columns=columns, summary=summary, csv_path=path)
        if failure is not None:
            failure.results = outcome   # what the run computed, up to the failure
            raise failure
        return outcome


def default_output_dir(archive: Path, parameter_set) -> Path:
    name = archive.stem + (f"-{parameter_set}" if parameter_set else "")
    return Path("results") / name


def inspect(ssp_path) -> dict:
    """Components, connections, parameter sets and default experiment of an archive."""
    archive = Path(ssp_path)
    with tempfile.TemporaryDirectory(prefix="orchestrator_ssp_") as workdir:
        system = ssp.load_ssp(archive, Path(workdir))
        return {
            "name": system.name,
            "components": {n: c.source for n, c in system.components.items()},
            "connectors": {n: {k.name: f"{k.kind} {k.type}" + (f" [{k.unit}]" if k.unit else "")
                               for k in c.connectors.values()}
                           for n, c in system.components.items()},
            "connections": [str(c) for c in system.connections],
            "parameter_sets": [
                {"name": p.name, "component": p.component or "(system)", "source": p.source,
                 "values": {f"{v.variable}": v.value for v in p.values}}
                for p in system.parameter_sets],
            "default_experiment": vars(system.experiment),
            "gauss_seidel_order": master.gauss_seidel_order(system),
        }


def validate(path) -> list[str]:
    """Static checks of an FMU or an SSP archive; returns the problems (empty: clean)."""
    path = Path(path)
    if not path.exists():
        raise OrchestratorError("no such file", file=path)
    if path.suffix.lower() == ".fmu":
        return [f"{path}: {p}" for p in modeldescription.validate_fmu(path)]
    problems = []
    with tempfile.TemporaryDirectory(prefix="orchestrator_ssp_") as workdir:
        system = ssp.load_ssp(path, Path(workdir))
        for component in system.components.values():
            problems += [f"{path}: {component.name} ({component.source}): {p}"
                         for p in modeldescription.validate_fmu(component.fmu_path)]
        values = parameters.resolve_parameters(system, None, [])
        for name in system.set_names():
            values = parameters.resolve_parameters(system, name, [])
            problems += [f"{path}: parameter set {name}: warning: {w}"
                         for w in checks.check_system(system, values)]
        if not system.set_names():
            problems += [f"{path}: warning: {w}" for w in checks.check_system(system, values)]
    return problems
