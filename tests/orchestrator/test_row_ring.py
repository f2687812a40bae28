"""The ring through which a supervised run's child hands its rows to the supervisor
(core/supervisor.RowRing): a writer process and a reader taking as it goes lose no row, keep
their order, and wrap round the ring many times (the writer waits while it is full)."""
import subprocess
import sys

from orchestrator.core.supervisor import RING_BYTES, RowRing

LAYOUT = "<dq?"   # a float, an integer and a boolean, as a results row may hold
WRITER = """
import sys
from pathlib import Path
from orchestrator.core.supervisor import RowRing
ring = RowRing(Path(sys.argv[1]))
ring.set_layout(sys.argv[2])
for k in range(int(sys.argv[3])):
    ring.put((k * 0.5, k, k % 3 == 0))
"""


def test_rows_taken_while_written_are_all_there_in_order(tmp_path):
    import struct
    count = 3 * RING_BYTES // struct.calcsize(LAYOUT)   # about three times round the ring
    ring = RowRing(tmp_path / "rows", create=True)
    ring.set_layout(LAYOUT)
    writer = subprocess.Popen([sys.executable, "-c", WRITER, str(tmp_path / "rows"), LAYOUT,
                               str(count)])
    taken = []
    while writer.poll() is None:
        taken += ring.take()
    taken += ring.take()   # what was written after the last look
    assert writer.returncode == 0
    assert len(taken) == count
    assert taken == [(k * 0.5, k, k % 3 == 0) for k in range(count)]
