"""`--solver [COMPONENT=]METHOD[,step=S][,rtol=R][,atol=A]`: how Model Exchange components are
integrated (core/system.Solver), from the command line or the API, over what the SSD's
annotations say. Naming a component runs it as Model Exchange even when its FMU also has a
co-simulation interface; without one, the solver is every component's, whatever its SSD
annotation names (those that run as Model Exchange use it)."""
import math

from .errors import ParameterError
from .system import SOLVER_METHODS, Solver, System

KEYS = {"step": "step_s", "rtol": "relative_tolerance", "atol": "absolute_tolerance"}


def parse_solver(text: str) -> tuple[str | None, Solver]:
    """(component or None, Solver) of one `--solver` text; ParameterError naming it."""
    def refused(message: str, value=text) -> ParameterError:
        return ParameterError(message, file="--solver", element=text, value=value)
    component, spec = text.split("=", 1) if "=" in text.split(",")[0] else (None, text)
    method, *settings = [part.strip() for part in spec.split(",")]
    if method not in SOLVER_METHODS:
        raise refused(f"unknown solver (expected one of {', '.join(SOLVER_METHODS)})", method)
    numbers = {}
    for setting in settings:
        key, _, number = setting.partition("=")
        if key.strip() not in KEYS:
            raise refused(f"unknown solver setting (expected {', '.join(KEYS)})", setting)
        try:
            value = float(number)
        except ValueError:
            raise refused("not a number", setting) from None
        if not (math.isfinite(value) and value > 0):
            raise refused("must be a finite number > 0", setting)
        numbers[KEYS[key.strip()]] = value
    return (component or None), Solver(method=method, **numbers)


def apply_solvers(system: System, texts) -> None:
    """Give the system's components the solvers of `texts` (in order: a later one wins)."""
    for text in texts:
        component, solver = parse_solver(text)
        if component is None:
            for each in system.components.values():
                each.solver = solver
            continue
        if component not in system.components:
            raise ParameterError(f"no such component (known: "
                                 f"{', '.join(system.components)})", file="--solver",
                                 element=text, value=component)
        system.components[component].interface = "ModelExchange"
        system.components[component].solver = solver
