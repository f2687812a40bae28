"""The master's table of values: every result column of a system in one array of doubles.

The columns are every output (component by component in the master's order, each in its
modelDescription order), then every connected input. An FMU's Real values of one call (a
Batch) are a contiguous run of columns, and the batch's ctypes buffer *is* that run of the
array: fmi2GetReal writes the outputs straight into the table, fmi2SetReal reads the inputs
from it, and setting the inputs is one gather from the source columns into the input
columns. The other types' values (and a Real batch whose columns are not contiguous) have
buffers of their own and are copied to or from the table; as doubles they are exact up to
2**53 (every integer type but FMI 3.0's 64-bit ones, whose larger values are rounded; `kinds`
says how to write them). So a step allocates nothing, and a row
of results is the array itself (`values`, a memoryview of its doubles).

It uses no numpy: the run's child process (core/run_host.py) steps in C (core/native_loop.py)
and starts sooner without it (numpy's import is some 70 ms).
"""
import ctypes
import math
from typing import NamedTuple

from .fmu import Batch, binary_values, put_binary_values

# The C types of float values and their memoryview format (checked for finiteness).
FLOAT_TYPES = {ctypes.c_double: "d", ctypes.c_float: "f"}
# The FMI types whose values are texts: the table holds a code, TextPool the text.
TEXT_KINDS = {"String": str, "Binary": bytes}


class TextPool:
    """The distinct String and Binary values a run has met, each given a code (a whole
    number, which the table of values holds as a double): code 0 is the empty text, which
    every column holds until its first value is got."""

    def __init__(self, binary: bool = False):
        self.texts: list = [""]
        self._codes = {text: code for code, text in enumerate(self.texts)}

    def code(self, text) -> int:
        code = self._codes.get(text)
        if code is None:
            code = self._codes[text] = len(self.texts)
            self.texts.append(text)
        return code

    @staticmethod
    def got(batch: Batch) -> list:
        """The texts a String or Binary batch just got."""
        if batch.type == "Binary":
            return binary_values(batch)
        return [(value or b"").decode("utf-8", "replace") for value in batch.values]

    def put(self, batch: Batch, codes: list[float]) -> None:
        """Fill a String or Binary batch's buffer with the texts of `codes`."""
        texts = [self.texts[int(code)] for code in codes]
        if batch.type == "Binary":
            put_binary_values(batch, [b"" if isinstance(t, str) else t for t in texts])
        else:
            batch.values[:] = [(t.encode("utf-8") if isinstance(t, str) else t)
                               for t in texts]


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
            kind = TEXT_KINDS.get(bound.batch.type) or \
                (float if bound.batch.value_type in FLOAT_TYPES else int)
            if kind is not float:
                self._typed += [(column, kind) for column in bound.columns]
        self._texts = sorted(column for column, kind in self._typed if kind in (str, bytes))
        self.pool = TextPool()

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
        convert = TEXT_KINDS.get(batch.type) or \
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
        if outputs.batch.type in TEXT_KINDS:
            values, code = self.values, self.pool.code
            for column, value in zip(outputs.columns, self.pool.got(outputs.batch)):
                values[column] = code(value)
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
        if inputs.batch.type in TEXT_KINDS:
            self.pool.put(inputs.batch, [values[source] for source in inputs.sources])
        elif not inputs.viewed:
            convert = inputs.convert
            inputs.batch.values[:] = [convert(values[source]) for source in inputs.sources]

    def held(self, inputs: Inputs) -> list[float]:
        """The values the inputs' columns hold."""
        return self.values[inputs.columns[0]:inputs.columns[-1] + 1].tolist()

    def row(self):
        """A row of results: the table's values, the text columns' codes replaced by their
        texts (str, bytes) when there are any (then a list, else the table's memoryview)."""
        if not self._texts:
            return self.values
        row, texts = self.values.tolist(), self.pool.texts
        for column in self._texts:
            row[column] = texts[int(row[column])]
        return row

    @property
    def has_texts(self) -> bool:
        """Whether a column holds String or Binary values (rows are then lists: `row`)."""
        return bool(self._texts)

    def kinds(self) -> list[type]:
        """How each column's values are written (results.CsvWriter): float for the float
        types, int for the integer types, Enumerations and Booleans (0 and 1, in FMI 2.0
        and 3.0 alike, as fmpy writes them), str for Strings, bytes for Binaries (the row's
        values are then those, see `row`)."""
        kinds = [float] * len(self.values)
        for column, kind in self._typed:
            kinds[column] = kind
        return kinds
