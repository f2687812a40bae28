"""A test plant that fails on purpose: x = speed * t until `fail_time`, then the fault `mode`.

mode 0: x becomes NaN; mode 1: the model raises ArithmeticError (the adapter catches it and the
FMU returns Discard); mode 2: never fails; mode 3: x diverges, multiplied by
DIVERGENCE_FACTOR every step, until it overflows to inf (the adapter's non-finite check then
returns Discard); mode 4: the model raises RuntimeError, an error the adapter does not expect
(pythonfmu reports it as fmi2Fatal); mode 5: starts a thread that never ends (not a daemon),
as an FMU with a background worker of its own might, and goes on; mode 6: the step never
returns (it sleeps); mode 7: the step never returns (it busy-loops); mode 8: the process
ends (os._exit(1)); mode 9: a segmentation fault (ctypes reads address 0); mode 10: the FMU
kills its own process (SIGKILL); mode 11: the FMU changes the process's working folder
(os.chdir to the file system's root) and goes on.
"""
import ctypes
import os
import signal
import threading
import time

# 1e100 per step: from x = 0.5 the third step gives 5e299 (finite, below the largest double
# 1.8e308), the fourth overflows to inf.
DIVERGENCE_FACTOR = 1e100


class FaultyModel:
    def __init__(self, params):
        if params["speed"] != params["speed"]:
            raise ValueError(f"parameter speed = {params['speed']!r}: must be finite")
        self.params = params
        self.states = {"t": 0.0}
        self.outputs = {"x": 0.0}

    def start(self, inputs):
        self.states["t"] = 0.0
        self.outputs["x"] = 0.0

    def step(self, inputs, h):
        self.states["t"] += h
        t = self.states["t"]
        if t > self.params["fail_time"] + 1e-12:
            mode = self.params["mode"]
            if mode == 0:
                self.outputs["x"] = float("nan")
                return
            if mode == 1:
                raise ArithmeticError("the faulty plant failed on purpose")
            if mode == 3:
                self.outputs["x"] *= DIVERGENCE_FACTOR
                return
            if mode == 4:
                raise RuntimeError("the faulty plant failed fatally on purpose")
            while mode == 6:
                time.sleep(3600.0)
            while mode == 7:
                pass
            if mode == 8:
                os._exit(1)
            if mode == 9:
                ctypes.string_at(0)
            if mode == 10:
                os.kill(os.getpid(), signal.SIGKILL)
            if mode == 11:
                os.chdir(os.sep)
            if mode == 5 and not hasattr(self, "_thread"):
                self._thread = threading.Thread(target=lambda: time.sleep(1e6), daemon=False)
                self._thread.start()
        self.outputs["x"] = self.params["speed"] * t

    def set_parameter(self, name, value):
        self.params[name] = value
