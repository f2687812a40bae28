"""The interface of the counter test FMU (a block laid out as those of fmus/): Integer, Boolean
and Real inputs and outputs, for the master's non-Real paths."""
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
    Variable("increment", "Integer", "parameter", "fixed", 1, None, None, None,
             "added to count_in at each step"),
    Variable("count_in", "Integer", "input", "discrete", 0, None, None, None, "a count"),
    Variable("odd_in", "Boolean", "input", "discrete", False, None, None, None, "a flag"),
    Variable("level_in", "Real", "input", "continuous", 0.0, "s", None, None, "a level"),
    Variable("count", "Integer", "output", "discrete", 0, None, None, None,
             "count_in + increment after a step, 0 at the start"),
    Variable("odd", "Boolean", "output", "discrete", False, None, None, None,
             "whether count is odd"),
    Variable("odd_seen", "Boolean", "output", "discrete", False, None, None, None,
             "odd_in as the last step saw it"),
    Variable("level", "Real", "output", "continuous", 0.0, "s", None, None,
             "level_in + the step size after a step, 0 at the start"),
)
INITIAL_DEPENDENCIES = {"count": (), "odd": (), "odd_seen": (), "level": ()}
