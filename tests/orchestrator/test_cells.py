"""results.csv's cells of every kind: a String as the csv module itself writes it (the
independent truth), read back by the csv module to the same text; a Binary as hexadecimal
digits and back; whole numbers exact."""
import csv
import io

from hypothesis import given
from hypothesis import strategies as st

from orchestrator.core.cells import ExactInt, cell, read_cell


def csv_line(fields) -> str:
    out = io.StringIO()
    csv.writer(out).writerow(fields)
    return out.getvalue()


@given(st.text())
def test_a_string_cell_is_what_the_csv_module_writes_and_reads_back(text):
    line = f"1.0,{cell(str, text)},x\r\n"
    assert line == csv_line(["1.0", text, "x"])
    assert next(csv.reader(io.StringIO(line, newline="")))[1] == text


@given(st.binary())
def test_a_binary_cell_is_hexadecimal_and_reads_back(data):
    text = cell(bytes, data)
    assert text == data.hex() and read_cell(bytes, text) == data


@given(st.integers(min_value=-2**63, max_value=2**64 - 1))
def test_a_64_bit_integer_cell_is_exact(number):
    text = cell(ExactInt, number)
    assert int(text) == number and read_cell(ExactInt, text) == number
