"""A watchdog for FMU calls that do not return: an FMU that hangs (or busy-loops) inside a call
cannot be interrupted from Python, and would otherwise ignore Ctrl-C and SIGTERM for ever.

Each FMI call is told to a CallRecord (what, component, simulated time; core/fmu.py, through
`begin` and `end`, or the step loop in C) while it runs; a thread reads it every `POLL_S`
(the start of a call is when the thread first saw it, so a duration is known to POLL_S).
When one call has lasted longer than the step timeout, or a stop was asked (a signal) and the
call has not returned `SIGNAL_GRACE_S` later, the watchdog ends the run from its own thread:
the main thread is then inside the FMU, not in the master's code, so the results file can be
closed under its incomplete name, summary.json written with the component, the time and the
reason, and the process ended (`on_expire`). Nothing of the FMU's is touched. The call record
itself (`CallRecord`) is shared with a supervised run's supervisor (core/process/supervisor.py).
"""
import ctypes
import math
import mmap
import threading
import time
from pathlib import Path

POLL_S = 0.1
SIGNAL_GRACE_S = 2.0   # a call under way when a signal came gets this long to return
DEFAULT_STEP_TIMEOUT_S = 300.0   # one FMI call longer than this is taken as hung
RECORD_BYTES = 1 << 16


class CallWatchdog:
    """Watches the FMI call under way; `on_expire(reason, exit_code)` ends the run. The calls
    are told to a CallRecord in this process's memory, as a supervised run's child tells its
    supervisor's (the same interface, so that the step loop in C tells it too)."""

    def __init__(self, timeout_s: float | None, stop_request, on_expire):
        self.timeout_s = timeout_s
        self.stop_request = stop_request
        self.on_expire = on_expire
        self.record = CallRecord(None)
        self._stopped = threading.Event()
        self._thread = threading.Thread(target=self._watch, name="fmu-call-watchdog",
                                        daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._stopped.set()

    # What core/fmu.py tells of each call: `call_id` once per kind of call, then `begin`
    # and `end` around every call (the cheapest way that still names the call).
    def call_id(self, what: str, component: str) -> int:
        return self.record.call_id(what, component)

    def begin(self, call_id: int, time_s: float | None) -> None:
        self.record.begin(call_id, time_s)

    def end(self) -> None:
        self.record.end()

    def header_addresses(self) -> tuple[int, int, int]:
        return self.record.header_addresses()

    def resume(self) -> None:
        self.record.resume()

    @property
    def call(self):
        """The FMI call under way: (what, component, simulated time, start) or None."""
        return self.record.read()

    @call.setter
    def call(self, value) -> None:   # core/process/isolation.py tells of its calls so
        self.record.call = value

    def _watch(self) -> None:
        while not self._stopped.wait(POLL_S):
            verdict = expiry(self.call, self.timeout_s, getattr(self.stop_request, "signal_name",
                                                                None))
            if verdict is not None:
                self.on_expire(*verdict)


def expiry(call, timeout_s: float | None, signal_name: str | None) -> tuple[str, int] | None:
    """(reason, exit code) when the FMI call under way, `call` = (what, component, simulated
    time, wall start) or None, has outlasted the step timeout, or the grace after a signal;
    else None. Shared by this thread and the supervisor of a run in a child process."""
    if call is None:
        return None
    what, component, time_s, started = call
    waited = time.monotonic() - started
    when = "" if time_s is None else f" at t = {time_s:.9g} s"
    if timeout_s and waited > timeout_s:
        return (f"{component}: {what}{when} did not return within the step timeout of "
                f"{timeout_s:g} s: the FMU hangs", 3)
    if signal_name and waited > SIGNAL_GRACE_S:
        return (f"interrupted by {signal_name} while {component} was inside {what}{when}, "
                f"which did not return within {SIGNAL_GRACE_S:g} s", 130)
    return None


class CallRecord:
    """The FMI call under way, (what, component, simulated time, start) or None, in a mapped
    file: told by the child of every call as core/watchdog.CallWatchdog is (`call_id` once
    per kind of call, then `begin` and `end`; core/fmu.py), read by the supervisor at any
    moment, even after the child died.

    Four native 8-byte numbers, each read and written whole, then a table of the calls'
    names ("what<TAB>component" lines, numbered in order): a count of calls begun and ended,
    odd while a call is under way; the number of that call; its simulated time; the table's
    length. `begin` writes the call and its time, then the count: the reader takes them as
    a whole when the count is the same before and after. A call costs the child four
    stores and no clock: the start of a call is when the reader first saw its count (it
    looks every POLL_S, so a call's duration is known to within that)."""

    _HEADER = 32

    def __init__(self, path: Path | None, create: bool = False):
        """`path`: the file mapped by both processes (made if `create`); None: memory of
        this process alone (CallWatchdog's)."""
        if path is None:
            self._map = mmap.mmap(-1, RECORD_BYTES)
        else:
            with open(path, "w+b" if create else "r+b") as file:
                if create:
                    file.truncate(RECORD_BYTES)
                self._map = mmap.mmap(file.fileno(), RECORD_BYTES)
        header = memoryview(self._map)[:self._HEADER]
        self._count_view = header[0:8].cast("Q")
        self._call_view = header[8:16].cast("q")
        self._time_view = header[16:24].cast("d")
        self._used_view = header[24:32].cast("Q")
        self._calls: dict[tuple[str, str], int] = {}
        self._count = 0
        self._seen = (None, 0.0)   # the reader's: a count, and when it first saw it
        self._header = None        # the header as a ctypes array, for the C loop

    # -- the child's side ------------------------------------------------------------------
    def call_id(self, what: str, component: str) -> int:
        number = self._calls.get((what, component))
        if number is None:
            line = "\t".join(" ".join(text.split()) for text in (what, component)) + "\n"
            data = line.encode("utf-8", "replace")
            start = self._HEADER + self._used_view[0]
            if start + len(data) > RECORD_BYTES:
                return -1   # the table is full: named "?"
            self._map[start:start + len(data)] = data
            self._used_view[0] += len(data)
            number = self._calls[(what, component)] = len(self._calls)
        return number

    def begin(self, call_id: int, time_s: float | None) -> None:
        self._call_view[0] = call_id
        self._time_view[0] = math.nan if time_s is None else time_s
        self._count += 1 + (self._count & 1)   # the next odd count: a call under way
        self._count_view[0] = self._count

    def end(self) -> None:
        self._count += self._count & 1         # even: no call (once, however often told)
        self._count_view[0] = self._count

    def header_addresses(self) -> tuple[int, int, int]:
        """The addresses of the count, the call's number and its time, for the step loop in
        C (core/step_loop.c), which tells of its calls as `begin` and `end` do; `resume`
        when it returns."""
        if self._header is None:
            self._header = (ctypes.c_uint64 * 3).from_buffer(self._map)
        base = ctypes.addressof(self._header)
        return base, base + 8, base + 16

    def resume(self) -> None:
        """Go on from the count the C loop left."""
        self._count = self._count_view[0]

    @property
    def call(self):
        return self.read()

    @call.setter
    def call(self, value) -> None:   # as CallWatchdog.call is set (core/process/isolation.py)
        if value is None:
            self.end()
        else:
            self.begin(self.call_id(value[0], value[1]), value[2])

    # -- the supervisor's side -------------------------------------------------------------
    def read(self, whole_only: bool = True):
        """The call under way, or None; with `whole_only`, also None when no whole record
        could be read (the child is writing it)."""
        for _attempt in range(64):
            count = self._count_view[0]
            number, time_s, used = self._call_view[0], self._time_view[0], self._used_view[0]
            if self._count_view[0] == count:
                break
        else:
            if whole_only:
                return None
        if count % 2 == 0:
            return None
        if self._seen[0] != count:
            self._seen = (count, time.monotonic())
        table = bytes(self._map[self._HEADER:self._HEADER + min(used, RECORD_BYTES)])
        lines = table.decode("utf-8", "replace").split("\n")
        names = lines[number].split("\t") if 0 <= number < len(lines) - 1 else []
        what, component = names if len(names) == 2 else ("?", "?")
        return what, component, None if math.isnan(time_s) else time_s, self._seen[1]

    def close(self) -> None:
        for view in (self._count_view, self._call_view, self._time_view, self._used_view):
            view.release()
        self._header = None   # the map cannot close while the array uses it
        self._map.close()
