"""The Python API: `simulate`, `inspect`, `validate`, as the command line offers them; the
parts they come from are `orchestrator.core` (run, inspect, validate) and
`orchestrator.studies.run` (a run with the AUH's measures and plots)."""
from pathlib import Path

from .core import checks, modeldescription, parameters, ssp
from .core.errors import OrchestratorError, ParameterError
from .core.run import experiment_settings
from .core.run_options import RunOptions, default_output_dir
from .core.scratch import scratch_folder
from .studies.run import DEFAULT_SETTLING_TIME, ensure_built, simulate

__all__ = ["DEFAULT_SETTLING_TIME", "RunOptions", "default_output_dir", "ensure_built",
           "experiment_settings", "inspect", "simulate", "validate"]


def inspect(path, log=print) -> dict:
    """An FMU's identity and variables; or an archive's components, connections, parameter
    sets, the parameters each FMU takes and the default experiment (a project's own archive
    is built first if it is out of date, as `simulate` would)."""
    from .core import inspection   # here: a run does not need it (some 15 ms)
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
    if path.suffix.lower() == ".fmu":   # fmpy's checks, then what this master can run
        problems = [f"{path}: {p}" for p in modeldescription.validate_fmu(path)]
        try:
            findings = checks.find_problems(ssp.load_ssp(path, path.parent), [])
        except OrchestratorError as error:
            return problems + [str(error)]
        return problems + [str(error) for error in findings.errors] + \
            [f"{path}: note: {note}" for note in findings.notes]
    problems: list[str] = []
    warnings: list[str] = []
    notes: list[str] = []
    path = ensure_built(path, log=log)   # what `simulate` would run, not a stale archive
    with scratch_folder("ssp") as workdir:
        structural: list = []   # every structural problem of every SSD, each listed once
        system = ssp.load_ssp(path, Path(workdir) / "default", problems=structural)
        for component in system.components.values():
            problems += [f"{component.name} ({component.source}): {p}"
                         for p in modeldescription.validate_fmu(component.fmu_path)]
        warnings += checks.ambiguous_bindings(system)
        cases = [(system, name) for name in system.set_names() if name not in system.variants]
        cases += [(ssp.load_ssp(path, Path(workdir) / name, case=name, problems=structural),
                   name) for name in system.variants]
        problems += _once_per_archive(structural)
        if not structural:   # the checks of a system with parts left out would mislead
            for case_system, name in cases or [(system, None)]:
                _check_case(case_system, name, problems, warnings, notes)
    return [f"{path}: {p}" for p in problems] + [f"{path}: warning: {w}" for w in warnings] + \
        [f"{path}: note: {n}" for n in notes]


def _once_per_archive(errors) -> list[str]:
    """The structural problems of every SSD of an archive, each once: the same problem in
    several case SSDs (made from one source) is listed once, as the SSD of the default case's."""
    listed: dict[str, str] = {}
    for error in errors:
        file = error.file or ""
        same = str(error).replace(file, file.rsplit("/", 1)[0] + "/", 1) \
            if file.endswith(".ssd") else str(error)
        listed.setdefault(same, str(error))
    return list(listed.values())


def _check_case(system, name, problems: list[str], warnings: list[str],
                notes: list[str]) -> None:
    """Add the problems and warnings of one case (a set name, None: no sets) that are not
    listed yet: the system's own are the same in every case and listed once."""
    try:
        values = parameters.resolve_parameters(system, name, [])
    except OrchestratorError as error:
        problems.append(str(error))
        return
    findings = checks.find_problems(system, values)
    listed = {p.replace(f"/{ssp.SSD_NAME}", "/") for p in problems}
    for error in findings.errors:
        text = str(error) if name is None or not isinstance(error, ParameterError) \
            else f"parameter set {name}: {error}"
        if text.replace(f"/{system.ssd_name}", "/") not in listed:   # the same in every SSD
            problems.append(text)
            listed.add(text.replace(f"/{system.ssd_name}", "/"))
    warnings += [w for w in findings.warnings if w not in warnings]
    notes += [n for n in findings.notes if n not in notes]
