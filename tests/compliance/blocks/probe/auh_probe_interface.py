"""The interface of the probe test FMU (a block laid out as those of fmus/): one variable of
each kind the shared glue (fmus/table_slave.py) handles differently, for its tests."""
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
    Variable("gain", "Real", "parameter", "tunable", 2.0, None, None, None, "y = gain*a + offset"),
    Variable("offset", "Real", "parameter", "fixed", 0.5, None, None, None, "y = gain*a + offset"),
    Variable("a", "Real", "input", "continuous", 0.0, None, None, None, "a Real input"),
    Variable("b", "Real", "input", "continuous", 0.0, None, None, None, "passed to z"),
    Variable("n", "Integer", "input", "discrete", 0, None, None, None, "an Integer input"),
    Variable("flag", "Boolean", "input", "discrete", False, None, None, None, "a Boolean input"),
    Variable("y", "Real", "output", "continuous", 0.0, None, None, None, "gain * a + offset"),
    Variable("z", "Real", "output", "continuous", 0.0, None, None, None, "b"),
    Variable("steps", "Real", "output", "discrete", 0.0, None, None, None,
             "steps taken, held by the model as an int"),
    Variable("n_out", "Integer", "output", "discrete", 0, None, None, None,
             "n + steps, held by the model as a float"),
    Variable("flag_out", "Boolean", "output", "discrete", False, None, None, None,
             "flag, held by the model as the int 0 or 1"),
    Variable("wide", "Real", "output", "discrete", 0.0, None, None, None,
             "n * 2**31 + steps, an int a float cannot hold exactly for n > 2**22"),
    Variable("k", "Real", "local", "discrete", 0.0, None, None, None,
             "steps taken (state), held as an int"),
)
INITIAL_DEPENDENCIES = {"y": ("a",), "z": ("b",), "steps": (), "n_out": ("n",),
                        "flag_out": ("flag",), "wide": ("n",)}
