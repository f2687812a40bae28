"""A watchdog for FMU calls that do not return: an FMU that hangs (or busy-loops) inside a call
cannot be interrupted from Python, and would otherwise ignore Ctrl-C and SIGTERM for ever.

Each FMI call sets `call` (what, component, simulated time, wall start; core/fmu.py, through
`begin` and `end`) while it runs; a thread checks every `POLL_S`. When one call has
lasted longer than the step timeout, or a stop was asked (a signal) and the call has not
returned `SIGNAL_GRACE_S` later, the watchdog ends the run from its own thread: the main thread
is then inside the FMU, not in the master's code, so the results file can be closed under its
incomplete name, summary.json written with the component, the time and the reason, and the
process ended (`on_expire`). Nothing of the FMU's is touched.
"""
import threading
import time

POLL_S = 0.1
SIGNAL_GRACE_S = 2.0   # a call under way when a signal came gets this long to return
DEFAULT_STEP_TIMEOUT_S = 300.0   # one FMI call longer than this is taken as hung


class CallWatchdog:
    """Watches the FMI call under way; `on_expire(reason, exit_code)` ends the run."""

    def __init__(self, timeout_s: float | None, stop_request, on_expire):
        self.timeout_s = timeout_s
        self.stop_request = stop_request
        self.on_expire = on_expire
        self.call = None   # the FMI call under way: (what, component, simulated time, start)
        self._stopped = threading.Event()
        self._thread = threading.Thread(target=self._watch, name="fmu-call-watchdog",
                                        daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._stopped.set()

    # What core/fmu.py tells of each call: `call_id` once per kind of call, then `begin`
    # and `end` around every call (the cheapest way that still names the call).
    @staticmethod
    def call_id(what: str, component: str) -> tuple[str, str]:
        return what, component

    def begin(self, call_id: tuple[str, str], time_s: float | None) -> None:
        self.call = (call_id[0], call_id[1], time_s, time.monotonic())

    def end(self) -> None:
        self.call = None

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
