"""The interface of the faulty test FMU (a block laid out as those of fmus/)."""
from typing import NamedTuple, Optional


class Variable(NamedTuple):
    """One row of the table (fmus/README.md, "The interface table")."""

    name: str
    type: str
    causality: str
    variability: str
    start: object
    unit: Optional[str]
    min: Optional[float]
    max: Optional[float]
    description: str


VARIABLES = (
    Variable("speed", "Real", "parameter", "fixed", 0.5, "m/s", None, None, "speed"),
    Variable("fail_time", "Real", "parameter", "fixed", 1.0, "s", None, None,
             "time of the fault"),
    Variable("mode", "Integer", "parameter", "fixed", 0, None, 0, 11,
             "0 NaN, 1 raise (Discard), 2 none, 3 diverge to inf, 4 raise (Fatal), "
             "5 a thread that never ends, 6 a step that sleeps for ever, 7 one that busy-loops, "
             "8 os._exit, 9 a segmentation fault, 10 SIGKILL of its own process, "
             "11 os.chdir to the root"),
    Variable("x", "Real", "output", "continuous", 0.0, "m", None, None, "position"),
    Variable("t", "Real", "local", "continuous", 0.0, "s", None, None, "time (state)"),
)
INITIAL_DEPENDENCIES = {"x": ()}
