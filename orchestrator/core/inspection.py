"""What an archive or an FMU holds, for a person or a program: `describe(archive)`,
`describe_fmu(fmu)`."""
from pathlib import Path

from . import master, parameters, ssp
from .modeldescription import model_description, variable_unit
from .scratch import scratch_folder


def _variables(md, causalities=("structuralParameter", "parameter", "input", "output")
               ) -> list[dict]:
    """The variables of a modelDescription a user sets or reads, with type, start, unit,
    range, an array's dimensions (each a size, or the structural parameter that holds it)
    and description."""
    names = {v.valueReference: v.name for v in md.modelVariables}
    rows = []
    for v in md.modelVariables:
        if v.causality not in causalities:
            continue
        rows.append({"name": v.name, "causality": v.causality, "variability": v.variability,
                     "type": v.type, "fmi_type": v.fmi_type, "start": v.start,
                     "unit": variable_unit(v) if v.type == "Real" else None,
                     "min": getattr(v, "min", None), "max": getattr(v, "max", None),
                     "dimensions": [d.start if d.start is not None else
                                    names.get(d.valueReference, d.valueReference)
                                    for d in v.dimensions],
                     "description": v.description})
    return rows


def describe_fmu(fmu) -> dict:
    """An FMU's identity and interface (as `fmpy info` shows it)."""
    md = model_description(Path(fmu))
    cs, me = md.coSimulation, md.modelExchange
    experiment = md.defaultExperiment
    return {"model_name": md.modelName, "fmi_version": md.fmiVersion,
            # FMI 3.0 calls the GUID the instantiation token
            "generation_tool": md.generationTool, "guid": md.guid or md.instantiationToken,
            "co_simulation": cs.modelIdentifier if cs is not None else None,
            "model_exchange": me.modelIdentifier if me is not None else None,
            "scheduled_execution": md.scheduledExecution,
            "continuous_states": md.numberOfContinuousStates,
            "event_indicators": md.numberOfEventIndicators,
            "default_experiment": None if experiment is None else {
                "start_time_s": experiment.startTime, "stop_time_s": experiment.stopTime,
                "step_size_s": experiment.stepSize, "tolerance": experiment.tolerance},
            "description": md.description, "variables": _variables(md)}


def describe(archive) -> dict:
    """Components, connections, the cases (what `-p NAME` selects: the SSD read and the
    parameter set each component gets), the parameter sets with their values, the default
    experiment and the Gauss-Seidel order of an SSP archive."""
    with scratch_folder("ssp") as workdir:
        system = ssp.load_ssp(Path(archive), Path(workdir) / "default")
        systems = [system] + [ssp.load_ssp(Path(archive), Path(workdir) / name, case=name)
                              for name in system.variants]
        return {
            "name": system.name,
            "components": {n: c.source for n, c in system.components.items()},
            "connectors": {n: {k.name: f"{k.kind} {k.type}" + (f" [{k.unit}]" if k.unit else "")
                               for k in c.connectors.values()}
                           for n, c in system.components.items()},
            "connections": [str(c) for c in system.connections],
            "cases": _cases(system, systems[1:]),
            "parameter_sets": _unique_sets(systems),
            "default_experiment": vars(system.experiment),
            "gauss_seidel_order": master.gauss_seidel_order(system),
            # what `--set component.variable=value` can set: each FMU's parameters
            "parameters": {n: _variables(model_description(c.fmu_path), ("parameter",))
                           for n, c in system.components.items()},
        }


def _cases(system, variant_systems) -> list[dict]:
    """Each name `-p` takes, with the SSD it reads and the sets it applies (the first entry is
    the run without `-p`)."""
    def case(name, ssd):
        return {"name": name, "ssd": ssd.ssd_name,
                "sets": [{"component": p.component or "(system)", "source": p.source}
                         for p in parameters.applied_sets(ssd, name)]}
    own = [ps.name for ps in system.parameter_sets]
    rows = [case(None, system)] + [case(name, system) for name in dict.fromkeys(own)]
    return rows + [case(s.ssd_name.removesuffix(".ssd"), s) for s in variant_systems]


def _unique_sets(systems) -> list[dict]:
    """Every parameter set of the archive's SSDs, once each."""
    rows = []
    for system in systems:
        for p in system.parameter_sets:
            row = {"name": p.name, "component": p.component or "(system)", "source": p.source,
                   "values": {f"{v.variable}": v.value for v in p.values}}
            if row not in rows:
                rows.append(row)
    return rows
