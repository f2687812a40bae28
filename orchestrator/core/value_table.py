"""The master's table of values: every result column of a system in one array of doubles.

The columns are every output (component by component in the master's order, each in its
modelDescription order), then every connected input. An FMU's Real values of one call (a
Batch) are a contiguous run of columns, and the batch's ctypes buffer *is* that run of the
array: fmi2GetReal writes the outputs straight into the table, fmi2SetReal reads the inputs
from it, and setting the inputs is one gather from the source columns into the input
columns. The other types' values (and a Real batch whose columns are not contiguous) have
buffers of their own and are copied to or from the table; as doubles they are exact
(`kinds` says how to write them). So a step allocates nothing, and a row of results is the
array itself (`values`, a memoryview of its doubles). Strings, Binaries and FMI 3.0's 64-bit
integers, which a double cannot hold exactly, are held beside the table (`side`, by column;
the table holds 0 for a text, the nearest double for an integer) and a row with them is a
list (`row`).

It uses no numpy: the run's child process (core/process/worker.py) steps in C (core/native_loop.py)
and starts sooner without it (numpy's import is some 70 ms).
"""
import ctypes
import math
from typing import NamedTuple

from .cells import ExactInt
from .fmu import Batch, binary_values, put_binary_values

# The C types of float values and their memoryview format (checked for finiteness).
FLOAT_TYPES = {ctypes.c_double: "d", ctypes.c_float: "f"}
# The FMI types whose values the table of doubles cannot hold exactly: Strings, Binaries
# and FMI 3.0's 64-bit integers. Their columns' values are held beside it (ValueTable.side).
SIDE_KINDS = {"String": str, "Binary": bytes, "Int64": ExactInt, "UInt64": ExactInt}
EMPTY = {str: "", bytes: b"", ExactInt: 0}


def _got(batch: Batch) -> list:
    """The values a String, Binary or 64-bit integer batch just got, as Python's."""
    if batch.type == "Binary":
        return binary_values(batch)
    if batch.type == "String":
        return [(value or b"").decode("utf-8", "replace") for value in batch.values]
    return list(batch.values)


def _put(batch: Batch, values: list) -> None:
    """Fill a String, Binary or 64-bit integer batch's buffer with `values`."""
    if batch.type == "Binary":
        put_binary_values(batch, values)
    elif batch.type == "String":
        batch.values[:] = [value.encode("utf-8") for value in values]
    else:
        batch.values[:] = values


class Outputs(NamedTuple):
    """One batch of a component's outputs and where it goes in the table."""
    batch: Batch
    names: list[str]
    columns: tuple[int, ...]  # the table's column of each value
    viewed: bool              # the batch's buffer is the table's run of columns
    reals: memoryview | None  # its values as doubles, to check for NaN (Real only)


class Inputs(NamedTuple):
    """One batch of a component's connected inputs and where its values come from."""
    batch: Batch
    names: list[str]
    sources: tuple[int, ...]  # the table's column of each value's source output
    columns: tuple[int, ...]  # the table's column of each input (a contiguous run)
    viewed: bool              # the batch's buffer is the table's run of columns
    convert: type             # Python's type of the batch's values (float, int, bool)


def _contiguous(columns: list[int]) -> bool:
    return columns == list(range(columns[0], columns[0] + len(columns)))


class ValueTable:
    """The values of every column; `outputs(component)` and `inputs(component)` are its
    batches, bound to the table once (see the module docstring)."""

    def __init__(self, columns: list[tuple[str, str]], output_batches: dict, input_batches: dict):
        """`columns`: (component, variable) of each column; `output_batches[c]`: [(Batch,
        names)]; `input_batches[c]`: [(Batch, names, [(source component, output)])]."""
        self.storage = (ctypes.c_double * len(columns))()   # zeros; the C loop's table
        self.values = memoryview(self.storage).cast("B").cast("d")
        index = {column: i for i, column in enumerate(columns)}
        self._outputs = {c: [self._bind_outputs(batch, names, [index[(c, n)] for n in names])
                             for batch, names in batches]
                         for c, batches in output_batches.items()}
        self._inputs = {c: [self._bind_inputs(batch, names, [index[s] for s in sources],
                                              [index[(c, n)] for n in names])
                            for batch, names, sources in batches]
                        for c, batches in input_batches.items()}
        # the integer columns (Integer, Enumeration, Boolean), the text ones (see kinds)
        self._typed: list[tuple[int, type]] = []
        for bound in [b for batches in self._outputs.values() for b in batches] + \
                [b for batches in self._inputs.values() for b in batches]:
            kind = SIDE_KINDS.get(bound.batch.type) or \
                (float if bound.batch.value_type in FLOAT_TYPES else int)
            if kind is not float:
                self._typed += [(column, kind) for column in bound.columns]
        # the exact value of each column of SIDE_KINDS (the table holds a double near it:
        # 0 for a text)
        self.side = {column: EMPTY[SIDE_KINDS[bound.batch.type]]
                     for bound in [b for batches in self._outputs.values() for b in batches] +
                     [b for batches in self._inputs.values() for b in batches]
                     if bound.batch.type in SIDE_KINDS for column in bound.columns}

    def _view(self, batch: Batch, columns: list[int]) -> bool:
        """Make a Real batch's buffer the table's run of columns; False if it cannot be."""
        if batch.value_type is not ctypes.c_double or not _contiguous(columns):
            return False
        batch.values = (batch.value_type * batch.count).from_buffer(
            self.storage, columns[0] * ctypes.sizeof(ctypes.c_double))
        return True

    def _bind_outputs(self, batch, names, columns) -> Outputs:
        viewed = self._view(batch, columns)
        form = FLOAT_TYPES.get(batch.value_type)
        reals = memoryview(batch.values).cast("B").cast(form) if form else None
        return Outputs(batch, names, tuple(columns), viewed, reals)

    def _bind_inputs(self, batch, names, sources, columns) -> Inputs:
        viewed = self._view(batch, columns)   # an input batch's columns are one run
        convert = SIDE_KINDS.get(batch.type) or \
            (float if batch.value_type in FLOAT_TYPES else int)
        return Inputs(batch, names, tuple(sources), tuple(columns), viewed, convert)

    def outputs(self, component: str) -> list[Outputs]:
        return self._outputs[component]

    def inputs(self, component: str) -> list[Inputs]:
        return self._inputs[component]

    def stored(self, outputs: Outputs) -> str | None:
        """After the batch was got: copy it to the table if it is not a view of it; the name
        of its first value that is not finite, or None. A sum is NaN or infinite if any
        term is, so one sum clears the common case."""
        if outputs.batch.type in SIDE_KINDS:
            values, side = self.values, self.side
            for column, value in zip(outputs.columns, _got(outputs.batch)):
                side[column] = value
                values[column] = value if isinstance(value, int) else 0.0
            return None
        if not outputs.viewed:
            values = self.values
            for column, value in zip(outputs.columns, outputs.batch.values):
                values[column] = value
        if outputs.reals is None or math.isfinite(sum(outputs.reals)):
            return None
        for name, value in zip(outputs.names, outputs.reals):
            if not math.isfinite(value):
                return name
        return None   # finite values whose sum overflowed

    def gather(self, inputs: Inputs) -> None:
        """Fill the inputs' columns (and buffer) from their sources' columns."""
        values = self.values
        for source, column in zip(inputs.sources, inputs.columns):
            values[column] = values[source]
        if inputs.batch.type in SIDE_KINDS:
            side = self.side
            for source, column in zip(inputs.sources, inputs.columns):
                side[column] = side[source]
            _put(inputs.batch, [side[column] for column in inputs.columns])
        elif not inputs.viewed:
            convert = inputs.convert
            inputs.batch.values[:] = [convert(values[source]) for source in inputs.sources]

    def held(self, inputs: Inputs) -> list:
        """The values the inputs' columns hold."""
        if inputs.batch.type in SIDE_KINDS:
            return [self.side[column] for column in inputs.columns]
        return self.values[inputs.columns[0]:inputs.columns[-1] + 1].tolist()

    def row(self):
        """A row of results: the table's values, those of the side columns (texts, 64-bit
        integers) exact when there are any (then a list, else the table's memoryview)."""
        if not self.side:
            return self.values
        row = self.values.tolist()
        for column, value in self.side.items():
            row[column] = value
        return row

    @property
    def has_side_values(self) -> bool:
        """Whether a column holds Strings, Binaries or 64-bit integers (rows are then
        lists: `row`)."""
        return bool(self.side)

    def kinds(self) -> list[type]:
        """How each column's values are written (results.CsvWriter): float for the float
        types, int for the integer types, Enumerations and Booleans (0 and 1, in FMI 2.0
        and 3.0 alike, as fmpy writes them), str for Strings, bytes for Binaries, cells.ExactInt
        for 64-bit integers (the row's values are then those, see `row`)."""
        kinds = [float] * len(self.values)
        for column, kind in self._typed:
            kinds[column] = kind
        return kinds
