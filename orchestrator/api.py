"""The Python API: `simulate`, `inspect`, `validate`, as the command line offers them; the
parts they come from are `orchestrator.core` (run, inspect, validate) and
`orchestrator.studies.run` (a run with the AUH's measures and plots)."""
import tempfile
from pathlib import Path

from .core import checks, master, modeldescription, parameters, ssp
from .core.errors import OrchestratorError
from .core.run import default_output_dir, experiment_settings
from .studies.run import DEFAULT_SETTLING_TIME, ensure_built, simulate

__all__ = ["DEFAULT_SETTLING_TIME", "default_output_dir", "ensure_built", "experiment_settings",
           "inspect", "simulate", "validate"]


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
