"""What an archive holds, for a person or a program: `describe(archive)`."""
from pathlib import Path

from . import master, ssp
from .scratch import scratch_folder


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
        }
