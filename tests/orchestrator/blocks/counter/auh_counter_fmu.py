"""Adapter of the counter test FMU."""
from auh_counter_interface import VARIABLES
from auh_counter_model import CounterModel
from table_slave import TableSlave


class Counter(TableSlave):
    model_class = CounterModel
    variables = VARIABLES
