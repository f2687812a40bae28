"""How a value of each kind is written in results.csv, and read back: numbers by their repr
(the shortest text that reads back to the same double), integers and Booleans as whole
numbers (Booleans 0 and 1, as fmpy writes them), Strings as the csv module writes them
(quoted only when they hold a comma, a quote or a line break, a quote doubled), Binaries as
hexadecimal digits (as SSP's xs:hexBinary and the Reference FMUs' CSVs give them).

A column's kind is Python's type of its values (core/value_table.ValueTable.kinds): float,
int, ExactInt (FMI 3.0's 64-bit integers), str or bytes.
"""

_NEEDS_QUOTES = (",", '"', "\r", "\n")


class ExactInt(int):
    """The kind of an FMI 3.0 Int64 or UInt64 column: whole numbers a double cannot hold
    exactly, kept as Python's ints from the FMU to results.csv."""


# The kinds whose values travel as Python objects, not float64 (rows are then lists).
EXACT_KINDS = (str, bytes, ExactInt)


def text_cell(text: str) -> str:
    """A String as the csv module writes it (QUOTE_MINIMAL)."""
    if any(mark in text for mark in _NEEDS_QUOTES):
        return '"' + text.replace('"', '""') + '"'
    return text


def cell(kind: type, value) -> str:
    """The text of one value of a column of `kind`."""
    if kind is str:
        return text_cell(value if isinstance(value, str) else "")
    if kind is bytes:
        return value.hex() if isinstance(value, (bytes, bytearray)) else ""
    if kind is int or kind is ExactInt:
        return repr(int(value))
    return repr(value)


def read_cell(kind: type, text: str):
    """A String's, Binary's or 64-bit integer's value from its cell (the csv module has undone
    the quoting)."""
    if kind is ExactInt:
        try:
            return int(text)
        except ValueError:
            return None
    if kind is bytes:
        try:
            return bytes.fromhex(text)
        except ValueError:
            return None
    return text


def portable_value(value):
    """A parameter's value as JSON holds it (a Binary as its hexadecimal digits)."""
    if isinstance(value, (bytes, bytearray)):
        return value.hex()
    return value
