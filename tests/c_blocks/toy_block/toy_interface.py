"""The interface of a toy block for tests/c_blocks/test_c_block_types.py: one variable of each
kind the C builder supports beyond Real (Boolean parameter and output, Integer parameter,
String parameter)."""
from typing import NamedTuple, Optional


class Variable(NamedTuple):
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
    Variable("enabled", "Boolean", "parameter", "tunable", True, None, None, None,
             "Output follows the input times the gain; false: output 0"),
    Variable("gain", "Real", "parameter", "tunable", 2.0, None, None, None, "Gain"),
    Variable("repeat", "Integer", "parameter", "fixed", 3, None, 1, 10,
             "The step adds gain * u this many times, divided by repeat"),
    Variable("label", "String", "parameter", "fixed", "toy", None, None, None, "A label"),
    Variable("u", "Real", "input", "continuous", 0.0, None, None, None, "Input"),
    Variable("y", "Real", "output", "continuous", 0.0, None, None, None, "Output"),
    Variable("positive", "Boolean", "output", "discrete", False, None, None, None, "y > 0"),
    Variable("label_length", "Integer", "output", "discrete", 0, None, None, None,
             "Characters of the label"),
)
INITIAL_DEPENDENCIES = {"y": ("u",), "positive": ("u",), "label_length": ()}
