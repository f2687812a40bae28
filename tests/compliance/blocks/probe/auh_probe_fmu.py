"""Adapter of the probe test model."""
from auh_probe_interface import VARIABLES
from auh_probe_model import ProbeModel
from table_slave import TableSlave


class Probe(TableSlave):
    model_class = ProbeModel
    variables = VARIABLES
