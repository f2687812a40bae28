"""The FMI 2.0 and 3.0 Model Exchange functions of an FMU, as core/fmi_versions.py binds the
co-simulation ones: the same value functions, instantiation as Model Exchange, and the calls a
solver needs (time, continuous states, derivatives, event indicators, nominals, the completed
integrator step, event mode and the update of discrete states). core/model_exchange.py drives
them.

Every call returns the FMI status; the caller checks it. The methods take ctypes arrays of
doubles (`states`, `derivatives`, `indicators`) of the sizes the modelDescription gives.
"""
import os
from ctypes import (POINTER, Structure, byref, c_bool, c_char_p, c_double, c_int, c_size_t,
                    c_void_p, cast)
from typing import NamedTuple

from . import fmi_library, fmi_versions
from .fmi_versions import FMI2_LOGGER, FMI3_LOG_MESSAGE, INSTANCE, STATUS, Fmi2Callbacks

FMI2_MODEL_EXCHANGE = 0   # fmi2Type
DOUBLES = POINTER(c_double)


class Fmi2EventInfo(Structure):
    """fmi2EventInfo."""
    _fields_ = [("newDiscreteStatesNeeded", c_int), ("terminateSimulation", c_int),
                ("nominalsOfContinuousStatesChanged", c_int),
                ("valuesOfContinuousStatesChanged", c_int), ("nextEventTimeDefined", c_int),
                ("nextEventTime", c_double)]


class EventUpdate(NamedTuple):
    """What one update of the discrete states answered (fmi2NewDiscreteStates,
    fmi3UpdateDiscreteStates)."""
    status: int
    needs_more: bool          # another update is needed before continuous time
    terminate: bool           # the FMU asks to end the run
    nominals_changed: bool
    values_changed: bool      # the continuous states jumped: the solver starts again
    next_event_time: float | None   # [s] the next time event, None: none


def _array_functions(prefix: str, names: tuple[str, ...]) -> dict:
    """(instance, double array, size) -> status prototypes."""
    return {f"{prefix}{name}": (STATUS, [INSTANCE, DOUBLES, c_size_t]) for name in names}


def _without(prototypes: dict, *names: str) -> dict:
    return {name: prototype for name, prototype in prototypes.items() if name not in names}


class Me2(fmi_versions.Fmi2):
    """FMI 2.0 Model Exchange."""

    interface = "modelExchange"
    prototypes = {
        **_without(fmi_versions.Fmi2.prototypes, "fmi2DoStep"),
        "fmi2SetTime": (STATUS, [INSTANCE, c_double]),
        "fmi2SetContinuousStates": (STATUS, [INSTANCE, DOUBLES, c_size_t]),
        **_array_functions("fmi2", ("GetContinuousStates", "GetDerivatives",
                                    "GetEventIndicators", "GetNominalsOfContinuousStates")),
        "fmi2CompletedIntegratorStep": (STATUS, [INSTANCE, c_int, POINTER(c_int),
                                                 POINTER(c_int)]),
        "fmi2EnterEventMode": (STATUS, [INSTANCE]),
        "fmi2NewDiscreteStates": (STATUS, [INSTANCE, POINTER(Fmi2EventInfo)]),
        "fmi2EnterContinuousTimeMode": (STATUS, [INSTANCE]),
    }
    optional_prototypes = {}

    def _instantiate(self, log):
        callbacks = Fmi2Callbacks()
        callbacks.logger = FMI2_LOGGER(
            lambda _environment, _instance, status, _category, message: log(status, message))
        callbacks.allocateMemory = fmi_versions.FMI2_ALLOCATE(
            cast(fmi_library.calloc, c_void_p).value)
        callbacks.freeMemory = fmi_versions.FMI2_FREE(cast(fmi_library.free, c_void_p).value)
        self._kept = (callbacks,)
        resources = (self.unzipped / "resources").as_uri()
        return self.functions["fmi2Instantiate"](
            self.instance_name.encode("utf-8"), FMI2_MODEL_EXCHANGE,
            self.token.encode("utf-8"), resources.encode("utf-8"), byref(callbacks), 0, 1)

    def set_time(self, time_s: float) -> int:
        return self.functions["fmi2SetTime"](self.component, time_s)

    def set_states(self, states) -> int:
        return self.functions["fmi2SetContinuousStates"](self.component, states, len(states))

    def get(self, what: str, array) -> int:
        """Fill `array` with the continuous states, derivatives, event indicators or
        nominals (`what`: the function's name after fmi2Get)."""
        return self.functions[f"fmi2Get{what}"](self.component, array, len(array))

    def completed_step(self) -> tuple[int, bool, bool]:
        """(status, enter event mode, terminate) after an accepted integrator step."""
        enter, terminate = c_int(0), c_int(0)
        status = self.functions["fmi2CompletedIntegratorStep"](self.component, 1, byref(enter),
                                                               byref(terminate))
        return status, bool(enter.value), bool(terminate.value)

    def enter_event_mode(self) -> int:
        return self.functions["fmi2EnterEventMode"](self.component)

    def update_discrete_states(self) -> EventUpdate:
        info = Fmi2EventInfo()
        status = self.functions["fmi2NewDiscreteStates"](self.component, byref(info))
        return EventUpdate(status, bool(info.newDiscreteStatesNeeded),
                           bool(info.terminateSimulation),
                           bool(info.nominalsOfContinuousStatesChanged),
                           bool(info.valuesOfContinuousStatesChanged),
                           info.nextEventTime if info.nextEventTimeDefined else None)

    def enter_continuous_time_mode(self) -> int:
        return self.functions["fmi2EnterContinuousTimeMode"](self.component)


class Me3(fmi_versions.Fmi3):
    """FMI 3.0 Model Exchange."""

    interface = "modelExchange"
    prototypes = {
        **_without(fmi_versions.Fmi3.prototypes, "fmi3DoStep", "fmi3InstantiateCoSimulation"),
        "fmi3InstantiateModelExchange": (INSTANCE, [c_char_p, c_char_p, c_char_p, c_bool,
                                                    c_bool, c_void_p, FMI3_LOG_MESSAGE]),
        "fmi3SetTime": (STATUS, [INSTANCE, c_double]),
        "fmi3SetContinuousStates": (STATUS, [INSTANCE, DOUBLES, c_size_t]),
        **_array_functions("fmi3", ("GetContinuousStates", "GetContinuousStateDerivatives",
                                    "GetEventIndicators", "GetNominalsOfContinuousStates")),
        "fmi3CompletedIntegratorStep": (STATUS, [INSTANCE, c_bool, POINTER(c_bool),
                                                 POINTER(c_bool)]),
        "fmi3EnterEventMode": (STATUS, [INSTANCE]),
        "fmi3UpdateDiscreteStates": (STATUS, [INSTANCE, *[POINTER(c_bool)] * 5,
                                              POINTER(c_double)]),
        "fmi3EnterContinuousTimeMode": (STATUS, [INSTANCE]),
    }

    def _instantiate(self, log):
        logger = FMI3_LOG_MESSAGE(
            lambda _environment, status, _category, message: log(status, message))
        self._kept = (logger,)
        resources = str(self.unzipped / "resources") + os.sep
        return self.functions["fmi3InstantiateModelExchange"](
            self.instance_name.encode("utf-8"), self.token.encode("utf-8"),
            resources.encode("utf-8"), False, True, None, logger)   # not visible, logging on

    def set_time(self, time_s: float) -> int:
        return self.functions["fmi3SetTime"](self.component, time_s)

    def set_states(self, states) -> int:
        return self.functions["fmi3SetContinuousStates"](self.component, states, len(states))

    def get(self, what: str, array) -> int:
        """As Me2.get; FMI 3.0 calls the derivatives ContinuousStateDerivatives."""
        name = "ContinuousStateDerivatives" if what == "Derivatives" else what
        return self.functions[f"fmi3Get{name}"](self.component, array, len(array))

    def completed_step(self) -> tuple[int, bool, bool]:
        enter, terminate = c_bool(False), c_bool(False)
        status = self.functions["fmi3CompletedIntegratorStep"](self.component, True,
                                                               byref(enter), byref(terminate))
        return status, enter.value, terminate.value

    def enter_event_mode(self) -> int:
        return self.functions["fmi3EnterEventMode"](self.component)

    def update_discrete_states(self) -> EventUpdate:
        flags = [c_bool(False) for _ in range(5)]
        next_time = c_double(0.0)
        status = self.functions["fmi3UpdateDiscreteStates"](
            self.component, *(byref(flag) for flag in flags), byref(next_time))
        needs_more, terminate, nominals, values, defined = (flag.value for flag in flags)
        return EventUpdate(status, needs_more, terminate, nominals, values,
                           next_time.value if defined else None)

    def enter_continuous_time_mode(self) -> int:
        return self.functions["fmi3EnterContinuousTimeMode"](self.component)


def me_standard_of(md):
    """The Model Exchange binding of an FMU's FMI version."""
    return Me3 if md.fmiVersion.startswith("3.") else Me2
