"""The rows of a supervised run (process/supervisor.py), on their way from the run's worker
process (process/worker.py, or its step loop in C, core/native_loop.py) to the supervisor, which
writes them: a ring of float64 rows in a file mapped into both processes, read and written through
a memoryview of its doubles (no numpy: the child starts sooner without it)."""
import ctypes
import mmap
import time
from array import array
from pathlib import Path

RING_BYTES = 1 << 20   # 1 MiB: some 2 000 rows of 61 numbers, far more than a
                       # run makes between two takes; mapped in both processes, it is in
                       # both resident sets once the ring has gone round


class RowRing:
    """The run's rows, each `width` float64 numbers (time first; integers and booleans are
    exact as float64), in a ring in a mapped file: written by the child with no system call
    per row, taken by the supervisor whenever it looks (and once more after the child ended,
    however it ended). One writer, one reader: the writer publishes a row by advancing the
    count of rows written after writing it, and waits while the ring is full; the reader
    frees room by advancing the count of rows read."""

    _COUNTS_BYTES = 16   # rows written, rows read: two native 8-byte integers

    def __init__(self, path: Path, create: bool = False):
        with open(path, "w+b" if create else "r+b") as file:
            if create:
                file.truncate(RING_BYTES)
            self._map = mmap.mmap(file.fileno(), RING_BYTES)
        # Each count is read and written whole (one 8-byte load or store through a native
        # view; struct's little-endian packing writes byte by byte, and the other process
        # could read half a count).
        self._counts = memoryview(self._map)[:self._COUNTS_BYTES].cast("Q")
        self._flat = None    # the ring's rows, their doubles one after the other
        self._capacity = 0
        self._width = 0
        self._written = 0    # the writer's own count
        self._room_seen = 0  # the writer's last look at the reader's count
        self._header = None  # the counts as a ctypes array, for the C loop

    def set_width(self, width: int) -> None:
        self._capacity = (RING_BYTES - self._COUNTS_BYTES) // (8 * width)
        self._width = width
        end = self._COUNTS_BYTES + 8 * self._capacity * width
        self._flat = memoryview(self._map)[self._COUNTS_BYTES:end].cast("d")

    def put(self, time_s: float, values) -> None:
        """Write one row: the time, then `values` (a list of numbers, or a memoryview of
        doubles such as the master's table) (the writer's side)."""
        self._wait_for_room()
        first = (self._written % self._capacity) * self._width
        self._flat[first] = time_s
        self._flat[first + 1:first + self._width] = \
            values if isinstance(values, memoryview) else array("d", values)
        self._written += 1
        self._counts[0] = self._written   # published once the row is whole

    def _wait_for_room(self) -> None:
        """Wait while the ring is full (the reader is behind)."""
        while self._written - self._room_seen >= self._capacity:
            self._room_seen = self._counts[1]
            if self._written - self._room_seen >= self._capacity:
                time.sleep(0.001)

    def native_view(self) -> tuple[int, int, int, int]:
        """(address of the two counts, address of the rows, capacity, width), for the step
        loop in C, which writes rows as `put` does (core/step_loop.c); `resume` after it."""
        if self._header is None:
            self._header = (ctypes.c_uint64 * 2).from_buffer(self._map)
        counts = ctypes.addressof(self._header)
        return counts, counts + self._COUNTS_BYTES, self._capacity, self._width

    def resume(self) -> tuple[int, float | None]:
        """Go on from the rows the C loop wrote: how many it wrote, and the last one's time."""
        written = self._counts[0]
        added, self._written = written - self._written, written
        last = self._flat[((written - 1) % self._capacity) * self._width] if added else None
        return added, last

    def _runs(self, max_rows: int | None) -> tuple[list, int]:
        """The rows written since the last take, at most `max_rows`, as at most two runs of
        the ring's doubles (to its end, then from its start), each (memoryview, count), and
        the writer's count they reach. The caller copies the runs, then moves the reader's
        count there (`_taken`): until then the writer does not write over them."""
        written, read = self._counts[0], self._counts[1]
        if max_rows is not None:
            written = min(written, read + max_rows)
        runs, width = [], self._width
        while read < written:
            first = read % self._capacity
            count = min(written - read, self._capacity - first)
            runs.append((self._flat[first * width:(first + count) * width], count))
            read += count
        return runs, written

    def _taken(self, written: int) -> None:
        self._counts[1] = written   # the reader writes only its own count

    def take(self, max_rows: int | None = None) -> list[list[float]]:
        """The rows written since the last take, at most `max_rows` (the reader's side)."""
        if self._flat is None:
            return []
        runs, written = self._runs(max_rows)
        rows = []
        for run, count in runs:
            rows += run.cast("B").cast("d", [count, self._width]).tolist()   # a list per row
        self._taken(written)
        return rows

    def take_block(self, max_rows: int | None = None):
        """The rows `take` would give, as one float64 array of a row per line (numpy,
        imported here: the writer's process does without it)."""
        import numpy
        if self._flat is None:
            return numpy.empty((0, max(self._width, 1)))
        runs, written = self._runs(max_rows)
        width = self._width
        parts = [numpy.frombuffer(run, dtype=numpy.float64).reshape(count, width)
                 for run, count in runs]
        block = numpy.concatenate(parts) if parts else numpy.empty((0, width))   # a copy
        self._taken(written)
        return block

    @property
    def capacity(self) -> int:
        """The rows the ring holds (0 until its width is set)."""
        return self._capacity

    def pending(self) -> int:
        """Rows written and not yet taken."""
        return 0 if self._flat is None else self._counts[0] - self._counts[1]

    def close(self) -> None:
        self._header = None   # the map cannot close while a view of it is in use
        if self._flat is not None:
            self._flat.release()
        self._counts.release()
        self._map.close()
