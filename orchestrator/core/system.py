"""The system read from an SSP archive: components, connections, parameter sets, experiment."""
from dataclasses import dataclass, field
from pathlib import Path


@dataclass(frozen=True)
class Connector:
    """A connector declared on a component in the SSD (`ssd:Connector`)."""

    name: str
    kind: str  # input, output, parameter, calculatedParameter, inout
    type: str  # Real, Integer, Boolean, String
    unit: str | None = None


# The solvers of a Model Exchange component (core/model_exchange.py).
SOLVER_METHODS = ("cvode", "euler", "rk4")


@dataclass(frozen=True)
class Solver:
    """How a Model Exchange component is integrated between communication points: `method`
    cvode (SUNDIALS' CVODE, BDF, variable step, with root finding for state events), euler
    or rk4 (explicit, fixed step `step_s` [s], default the communication step);
    `relative_tolerance` and `absolute_tolerance` (CVODE's; the absolute one defaults to
    the relative one times each state's nominal value, as fmpy sets it)."""

    method: str = "cvode"
    step_s: float | None = None
    relative_tolerance: float = 1e-5
    absolute_tolerance: float | None = None


@dataclass
class Component:
    """One FMU instance of the system (`ssd:Component`). `interface`: None (co-simulation
    when the FMU has it, else Model Exchange), "CoSimulation" or "ModelExchange"; `solver`
    the Model Exchange solver (None: the default Solver)."""

    name: str
    source: str  # as written in the SSD, e.g. "resources/plant.fmu"
    fmu_path: Path  # the extracted FMU file
    connectors: dict[str, Connector] = field(default_factory=dict)
    interface: str | None = None
    solver: Solver | None = None


@dataclass(frozen=True)
class Connection:
    """A component-to-component connection (`ssd:Connection`), output to input."""

    start_component: str
    start_connector: str
    end_component: str
    end_connector: str

    def __str__(self) -> str:
        return (f"{self.start_component}.{self.start_connector} -> "
                f"{self.end_component}.{self.end_connector}")


@dataclass(frozen=True)
class ParameterValue:
    """One value of a parameter set, with where it came from (for error messages)."""

    component: str
    variable: str
    type: str | None  # Real, Integer, Boolean, String; None for a --set override (text)
    value: object  # float, int, bool or str
    origin: str  # "<file>: ssv:Parameter name=..." or "--set"


@dataclass
class ParameterSet:
    """A named parameter set (`ssv:ParameterSet`) bound to one component or to the system."""

    name: str
    component: str | None  # None: bound at the system level, names carry a component prefix
    source: str  # the .ssv file (or "inline" in the SSD)
    values: list[ParameterValue] = field(default_factory=list)


@dataclass(frozen=True)
class Experiment:
    """Start time, stop time and communication step [s], and what to record by default
    (the SSD's output annotation: patterns of component.variable, interval [s])."""

    start_time: float = 0.0
    stop_time: float | None = None
    step_size: float | None = None
    output_interval: float | None = None
    output_variables: tuple[str, ...] = ()


@dataclass
class System:
    """Everything the master needs, read from one SSP archive."""

    archive: Path
    name: str
    components: dict[str, Component]
    connections: list[Connection]
    parameter_sets: list[ParameterSet]  # in document order, component level first
    experiment: Experiment
    ssd_name: str = "SystemStructure.ssd"   # the SSD read: the default, or a case's
    variants: list[str] = field(default_factory=list)   # the cases of the archive's other SSDs

    def label_of(self, component: Component, separator: str = "/") -> str:
        """How errors name a component's FMU: the archive and the FMU's source in it, or the
        FMU's own path for a bare FMU's system (core/bare_fmu.py)."""
        if Path(component.fmu_path) == Path(self.archive):
            return str(self.archive)
        return f"{self.archive}{separator}{component.source}"

    def set_names(self) -> list[str]:
        """The names of the selectable parameter sets: the SSD's, in document order, then the
        archive's other SSDs' (its cases, docs/ssp-reading.md), without repeats."""
        names: list[str] = []
        for name in [ps.name for ps in self.parameter_sets] + self.variants:
            if name not in names:
                names.append(name)
        return names
