"""Results: the CSV streamed during the run, the summary written beside it, and the lock on
the output folder.

The CSV is written as `results.incomplete.csv` and flushed as the run goes; only a run that
reaches its stop time renames it to `results.csv`. A failed or interrupted run therefore keeps
everything it computed, under a name that says it is incomplete. An output folder that cannot be
created or written is an OutputError naming it; a results file whose writing failed is never
renamed to `results.csv`.

What is recorded is a `Recording`: a selection of columns (patterns over
`component.variable`; time is always kept) and an interval (a whole number of communication
steps). The master asks the `Recorder` whether a step is due before it gathers a row, and the
Recorder hands the selected values to its sink: a `CsvWriter` (a file) or a `MemoryTable` (a
notebook's run, no file). A sink receives whole rows in time order, so a sink that buffers rows
and writes them in blocks fits the same interface.

Units travel in the header: a column of a variable with a unit is headed `name [unit]`
(`plant.angle [rad]`), one without a unit is headed by its name alone. `read_csv` returns the
columns by their bare names and `read_units` the units, so every reader of the project (and
`pandas.read_csv`, which keeps the header as it is) finds them.

Reading a results file back (`read_csv`) costs the memory of its numbers as float64 and little
more: rows are converted in chunks into one preallocated array, so that a long run (10^6 rows)
is not held as Python strings. A run's own reading is lazier still: what it measures is kept
while the rows are written (`KeepingSink`, the measured columns only), and the Results of a
run into a folder read the file only when a column is asked for (`CsvColumns`), so that the
command's memory does not grow with the length of the run.
"""
from .csv_file import (COMPLETE_NAME, INCOMPLETE_NAME, LINE_END, SUMMARY_NAME, CsvColumns,
                       CsvWriter, header_cell, read_csv, read_units, split_header_cell)
from .folder import (LOCK_NAME, STORE_FOLDER, FolderLock, make_output_folder, replaced_whole,
                     write_summary, write_text_whole)
from .outcome import Results, find_column
from .recording import KeepingSink, MemoryTable, Recorder, Recording

__all__ = ["COMPLETE_NAME", "INCOMPLETE_NAME", "LINE_END", "LOCK_NAME", "STORE_FOLDER",
           "SUMMARY_NAME", "CsvColumns", "CsvWriter", "FolderLock", "KeepingSink", "MemoryTable",
           "Recorder", "Recording", "Results", "find_column", "header_cell",
           "make_output_folder", "read_csv", "read_units", "replaced_whole",
           "split_header_cell", "write_summary", "write_text_whole"]
