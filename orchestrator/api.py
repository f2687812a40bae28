"""The Python API: `simulate`, `inspect`, `validate`, as the command line offers them; the
parts they come from are `orchestrator.core` (run, inspect, validate) and
`orchestrator.studies.run` (a run with the AUH's measures and plots)."""
from pathlib import Path

from .core import checks, inspection, modeldescription, parameters, ssp
from .core.errors import OrchestratorError, ParameterError
from .core.run import default_output_dir, experiment_settings
from .core.scratch import scratch_folder
from .studies.run import DEFAULT_SETTLING_TIME, ensure_built, simulate

__all__ = ["DEFAULT_SETTLING_TIME", "default_output_dir", "ensure_built", "experiment_settings",
           "inspect", "simulate", "validate"]


def inspect(path, log=print) -> dict:
    """An FMU's identity and variables; or an archive's components, connections, parameter
    sets, the parameters each FMU takes and the default experiment (a project's own archive
    is built first if it is out of date, as `simulate` would)."""
    path = Path(path)
    if path.suffix.lower() == ".fmu":
        return inspection.describe_fmu(path)
    return inspection.describe(ensure_built(path, log=log))


def validate(path, log=print) -> list[str]:
    """Static checks of an FMU or an SSP archive: every problem found, as lines (empty:
    clean). Warnings come as lines starting "warning: " after the problems, each once, and
    then notes ("note: ", e.g. a component that will run in a process of its own).

    Raises OrchestratorError only when the input cannot be read at all (no such file, not an
    SSP archive, an SSD that does not parse)."""
    path = Path(path)
    if not path.exists():
        raise OrchestratorError("no such file", file=path)
    if path.suffix.lower() == ".fmu":
        return [f"{path}: {p}" for p in modeldescription.validate_fmu(path)]
    problems: list[str] = []
    warnings: list[str] = []
    notes: list[str] = []
    path = ensure_built(path, log=log)   # what `simulate` would run, not a stale archive
    with scratch_folder("ssp") as workdir:
        system = ssp.load_ssp(path, Path(workdir))
        for component in system.components.values():
            problems += [f"{component.name} ({component.source}): {p}"
                         for p in modeldescription.validate_fmu(component.fmu_path)]
        for name in system.set_names() or [None]:
            try:
                values = parameters.resolve_parameters(system, name, [])
            except OrchestratorError as error:
                problems.append(str(error))
                continue
            findings = checks.find_problems(system, values)
            for error in findings.errors:   # the system's own problems: the same in every set
                text = str(error) if name is None or not isinstance(error, ParameterError) \
                    else f"parameter set {name}: {error}"
                if text not in problems:
                    problems.append(text)
            warnings += [w for w in findings.warnings if w not in warnings]
            notes += [n for n in findings.notes if n not in notes]
    return [f"{path}: {p}" for p in problems] + [f"{path}: warning: {w}" for w in warnings] + \
        [f"{path}: note: {n}" for n in notes]

