"""How a value of each kind is written in results.csv, and read back: numbers by their repr
(the shortest text that reads back to the same double), integers and Booleans as whole
numbers (Booleans 0 and 1, as fmpy writes them), Strings as the csv module writes them
(quoted only when they hold a comma, a quote or a line break, a quote doubled), Binaries as
hexadecimal digits (as SSP's xs:hexBinary and the Reference FMUs' CSVs give them).

A column's kind is Python's type of its values (core/value_table.ValueTable.kinds): float,
int, str or bytes.
"""

_NEEDS_QUOTES = (",", '"', "\r", "\n")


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
    if kind is int:
        return repr(int(value))
    return repr(value)


def portable_value(value):
    """A parameter's value as JSON holds it (a Binary as its hexadecimal digits)."""
    if isinstance(value, (bytes, bytearray)):
        return value.hex()
    return value
