"""What an archive or an FMU holds, for a person or a program: `describe(archive)`,
`describe_fmu(fmu)`."""
from pathlib import Path

from . import master, ssp
from .modeldescription import model_description, variable_unit
from .scratch import scratch_folder


def _variables(md, causalities=("parameter", "input", "output")) -> list[dict]:
    """The variables of a modelDescription a user sets or reads, with type, start, unit,
    range and description."""
    rows = []
    for v in md.modelVariables:
        if v.causality not in causalities:
            continue
        rows.append({"name": v.name, "causality": v.causality, "variability": v.variability,
                     "type": v.type, "start": v.start, "unit": variable_unit(v)
                     if v.type == "Real" else None, "min": getattr(v, "min", None),
                     "max": getattr(v, "max", None), "description": v.description})
    return rows


def describe_fmu(fmu) -> dict:
    """An FMU's identity and interface (as `fmpy info` shows it)."""
    md = model_description(Path(fmu))
    cs = md.coSimulation
    return {"model_name": md.modelName, "fmi_version": md.fmiVersion,
            # FMI 3.0 calls the GUID the instantiation token
            "generation_tool": md.generationTool, "guid": md.guid or md.instantiationToken,
            "co_simulation": cs.modelIdentifier if cs is not None else None,
            "description": md.description, "variables": _variables(md)}


def describe(archive) -> dict:
    """Components, connectors, connections, parameter sets with their values, the default
    experiment and the Gauss-Seidel order of an SSP archive."""
    with scratch_folder("ssp") as workdir:
        system = ssp.load_ssp(Path(archive), Path(workdir))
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
            # what `--set component.variable=value` can set: each FMU's parameters
            "parameters": {n: _variables(model_description(c.fmu_path), ("parameter",))
                           for n, c in system.components.items()},
        }
