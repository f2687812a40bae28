"""A bare FMU as a system of one component, so that `simulate`, `inspect` and `validate`
take an .fmu as they take an SSP archive (as `fmpy simulate` runs one).

The component is named after the FMU's modelName (its file's name when that is no plain
name); it has no SSD connectors (every output is recorded, every input holds its start
value), no parameter sets (`--set` sets its parameters), and the experiment is the FMU's
DefaultExperiment: startTime (else 0), stopTime (else 1 s after the start), stepSize, else
the span over about 500 steps rounded to 1, 2 or 5 times a power of ten.
"""
import math
import re
from pathlib import Path

from .errors import SspError
from .modeldescription import model_description
from .system import Component, Experiment, System

MODEL_DESCRIPTION = "modelDescription.xml"
STEPS_WITHOUT_STEP_SIZE = 500


def is_bare_fmu(path: Path) -> bool:
    """Whether `path` is an FMU (a .fmu file, or a folder holding modelDescription.xml
    and no SystemStructure.ssd) rather than an SSP archive."""
    path = Path(path)
    if path.is_dir():
        return (path / MODEL_DESCRIPTION).is_file() and \
            not (path / "SystemStructure.ssd").is_file()
    return path.suffix.lower() == ".fmu"


def round_step(span_s: float) -> float:
    """About span / 500, rounded to 1, 2 or 5 times a power of ten [s]."""
    rough = span_s / STEPS_WITHOUT_STEP_SIZE
    power = 10.0 ** math.floor(math.log10(rough))
    return min((factor * power for factor in (1, 2, 5, 10)),
               key=lambda step: abs(math.log(step / rough)))


def default_experiment(md, label: str) -> Experiment:
    """The run's experiment from the FMU's DefaultExperiment (the module docstring)."""
    experiment = md.defaultExperiment
    start = experiment.startTime if experiment and experiment.startTime is not None else 0.0
    stop = experiment.stopTime if experiment and experiment.stopTime is not None \
        else start + 1.0
    if not (math.isfinite(start) and math.isfinite(stop) and stop > start):
        raise SspError("the DefaultExperiment's stopTime must be after its startTime",
                       file=label, element="DefaultExperiment", value=(start, stop))
    step = experiment.stepSize if experiment and experiment.stepSize else \
        round_step(stop - start)
    return Experiment(start_time=float(start), stop_time=float(stop), step_size=float(step))


def component_name(md, fmu_path: Path) -> str:
    """The FMU's modelName when it is a plain name, else its file's name without .fmu."""
    name = md.modelName or ""
    if re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
        return name
    return re.sub(r"[^A-Za-z0-9_]", "_", Path(fmu_path).stem) or "fmu"


def fmu_system(fmu_path: Path) -> System:
    """The system of one component that runs the FMU at `fmu_path` (the module docstring)."""
    fmu_path = Path(fmu_path).absolute()
    label = str(fmu_path)
    md = model_description(fmu_path, label)
    name = component_name(md, fmu_path)
    component = Component(name=name, source=fmu_path.name, fmu_path=fmu_path)
    return System(archive=fmu_path, name=name, components={name: component}, connections=[],
                  parameter_sets=[], experiment=default_experiment(md, label),
                  ssd_name=MODEL_DESCRIPTION)
