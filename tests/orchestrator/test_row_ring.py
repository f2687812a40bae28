"""What a supervised run's worker shares with its supervisor (core/process/supervisor.py): the
ring of rows (a writer process and a reader taking as it goes lose no row, keep their order, and
wrap round the ring many times, the writer waiting while it is full), the call record (the call
under way, named, with the time it was first seen), how the rows are written (the CSV gives
integers and booleans as the FMUs gave them, though the rows travel as float64), how often the
supervisor takes them, and the pipes that carry the job and the replies."""
import os
import struct
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from orchestrator.core import results
from orchestrator.core.process.lifecycle import MessagePipe
from orchestrator.core.process.row_ring import RING_BYTES, RowRing
from orchestrator.core.process.watchdog import CallRecord

WIDTH = 3   # the time and two values: a float and an integer (a boolean is 0 or 1)
WRITER = """
import sys
from pathlib import Path
import numpy as np
from orchestrator.core.process.row_ring import RowRing
ring = RowRing(Path(sys.argv[1]))
ring.set_width(int(sys.argv[2]))
for k in range(int(sys.argv[3])):
    ring.put(k * 0.5, np.array([k / 3, k]))
"""


def test_rows_taken_while_written_are_all_there_in_order(tmp_path):
    count = 3 * RING_BYTES // (8 * WIDTH)   # about three times round the ring
    ring = RowRing(tmp_path / "rows", create=True)
    ring.set_width(WIDTH)
    writer = subprocess.Popen([sys.executable, "-c", WRITER, str(tmp_path / "rows"),
                               str(WIDTH), str(count)])
    taken = []
    while writer.poll() is None:
        taken += ring.take()
    taken += ring.take()   # what was written after the last look
    assert writer.returncode == 0
    assert len(taken) == count
    assert taken == [[k * 0.5, k / 3, float(k)] for k in range(count)]


def test_the_call_record_names_the_call_under_way_and_keeps_its_start(tmp_path):
    child = CallRecord(tmp_path / "call", create=True)
    supervisor = CallRecord(tmp_path / "call")
    step, get = child.call_id("fmi2DoStep", "plant"), child.call_id("fmi2GetReal", "pla\tnt")
    assert supervisor.read() is None   # no call yet
    child.begin(step, 1.5)
    first = supervisor.read()
    assert first[:3] == ("fmi2DoStep", "plant", 1.5)
    time.sleep(0.01)
    assert supervisor.read() == first   # the same call: the same start
    child.end()
    assert supervisor.read() is None
    child.begin(get, None)
    again = supervisor.read()
    assert again[:3] == ("fmi2GetReal", "pla nt", None) and again[3] > first[3]
    child.call = ("fmi2SetReal", "autopilot", 2.0, 0.0)   # as an isolated FMU's proxy sets it
    assert supervisor.read()[:3] == ("fmi2SetReal", "autopilot", 2.0)
    child.call = None
    assert supervisor.read() is None and supervisor.read(whole_only=False) is None


def test_rows_as_float64_are_written_with_their_kinds(tmp_path):
    writer = results.CsvWriter(tmp_path)
    writer.start(["a", "n", "b"], ["m", None, None], [float, int, bool])
    writer.row(0.0, np.array([0.1, 3.0, 1.0]))   # the master's table of values
    writer.row(0.5, [2.5, -4.0, 0.0])           # a row taken from the ring
    writer.close(complete=True)
    lines = (tmp_path / results.COMPLETE_NAME).read_bytes().split(b"\r\n")
    assert lines[1:] == [b"0.0,0.1,3,True", b"0.5,2.5,-4,False", b""]


def test_messages_cross_a_pipe_whole_and_in_order_and_its_end_is_told(tmp_path):
    """The pipes between a parent and its child (children.MessagePipe): messages larger than
    the pipe's buffer arrive whole and in order while the other side writes; a message cut
    short by the writer's end is end-of-file, not a wrong message; writing to a pipe whose
    reader is gone is an OSError."""
    read_fd, write_fd = os.pipe()
    reader, writer = MessagePipe(read_fd), MessagePipe(write_fd)
    assert not reader.poll(0.01)   # nothing written yet
    messages = [("start", list(range(10))), b"x" * (5 << 20), {"done": None}, 3.5]
    sender = threading.Thread(target=lambda: [writer.send(m) for m in messages])
    sender.start()
    received = [reader.recv() for _ in messages]
    sender.join()
    assert received == messages
    os.write(write_fd, struct.pack("!Q", 100) + b"ten bytes.")   # a message cut short...
    writer.close()                                                # ...by the writer's end
    assert reader.poll(0)
    with pytest.raises(EOFError):
        reader.recv()
    reader.close()
    reader.close()   # once only
    read_fd, write_fd = os.pipe()
    os.close(read_fd)
    with pytest.raises(OSError):
        MessagePipe(write_fd).send("nobody reads")


class _ListSink:
    """A sink that takes rows one by one, as the CSV writer does."""

    def __init__(self):
        self.rows = []

    def row(self, time_s, values):
        self.rows.append([time_s, *values])


def test_the_supervisor_wakes_as_seldom_as_the_rows_rate_allows(tmp_path):
    """Between two takes the supervisor waits for a batch of rows at the rate they came last
    (64 rows for a file, a quarter of the ring for a table in memory), never less than
    DRAIN_S nor more than POLL_S: a run that makes rows slowly costs the other core little,
    a fast one never finds the ring full for long."""
    from orchestrator.core.process import supervisor
    from orchestrator.core.process.watchdog import POLL_S
    ring = RowRing(tmp_path / "rows", create=True)
    ring.set_width(WIDTH)
    sink = _ListSink()
    started = time.monotonic()
    rows = supervisor._Rows(ring, sink, None)
    assert rows.wait_s() == supervisor.DRAIN_S   # no rate known yet: as often as may be
    for k in range(200):
        ring.put(k * 0.5, [k / 3, k])
    time.sleep(0.05)
    rows.drain()
    elapsed_at_most = time.monotonic() - started
    assert sink.rows == [[k * 0.5, k / 3, float(k)] for k in range(200)]
    # 200 rows in 0.05 s or a little more: 4 000 rows a second at most, a batch of 64 rows
    # in 16 ms or a little more
    wait = rows.wait_s()
    assert supervisor.FILE_BATCH_ROWS * 0.05 / 200 <= wait
    assert wait <= supervisor.FILE_BATCH_ROWS * elapsed_at_most / 200 + 1e-9
    time.sleep(0.02)
    rows.drain()   # no rows since: the supervisor wakes seldom
    assert rows.wait_s() == POLL_S
    for k in range(200, 200 + ring.capacity // 2):   # half the ring at once
        ring.put(k * 0.5, [k / 3, k])
    time.sleep(0.006)
    rows.drain()
    assert rows.wait_s() == supervisor.DRAIN_S
    assert len(sink.rows) == 200 + ring.capacity // 2
    ring.close()


def test_a_table_in_memory_lets_a_quarter_of_the_ring_pile_up(tmp_path):
    from orchestrator.core.process import supervisor
    from orchestrator.core.process.watchdog import POLL_S
    ring = RowRing(tmp_path / "rows", create=True)
    ring.set_width(WIDTH)
    table = results.MemoryTable()
    table.start(["x", "n"])
    rows = supervisor._Rows(ring, table, None)
    for k in range(2000):
        ring.put(k * 0.5, [k / 3, k])
    time.sleep(0.05)
    rows.drain()
    # some 40 000 rows a second at most: a quarter of the ring (10 922 rows of 3 numbers)
    # takes more than POLL_S to come
    assert rows.wait_s() == POLL_S
    assert list(table.table()["n"]) == list(range(2000))
    ring.close()
