"""What differs between running an FMI 2.0 and an FMI 3.0 co-simulation FMU: the C types of
the values, the name and signature of each function, the instantiation and its logger.
core/fmu.py drives either through one of the two classes here, chosen by the FMU's
fmiVersion, so the master and its wiring never look at the version. An object of either class
is the FMU's library (core/fmi_library.py) bound to one instance of the FMU: its ctypes
functions (`functions`, by FMI name) and the instance pointer they take (`component`).

Every call returns the FMI status (0 OK ... 4 Fatal, the same codes in both versions); the
caller checks it (core/fmu.FmuInstance).

Values are batched by their FMI type (a ModelVariable's `fmi_type`): FMI 2.0's Real,
Integer, Boolean and Enumeration (set and got as Integer), FMI 3.0's Float32, Float64, Int8
... UInt64, Boolean and Enumeration (as Int64); Strings are set one at a time
(`set_string`). Each class's `value_types` gives the C type of a batch's buffer.
"""
from ctypes import (CFUNCTYPE, POINTER, Structure, byref, c_bool, c_char_p, c_double,
                    c_float, c_int, c_int8, c_int16, c_int32, c_int64, c_size_t, c_uint,
                    c_uint8, c_uint16, c_uint32, c_uint64, c_void_p, cast)
import os
from pathlib import Path

from . import fmi_library

# FMI 3.0's value types and their C types (fmi3PlatformTypes.h); Enumeration is Int64.
FMI3_VALUE_TYPES = {"Float32": c_float, "Float64": c_double, "Int8": c_int8, "UInt8": c_uint8,
                    "Int16": c_int16, "UInt16": c_uint16, "Int32": c_int32,
                    "UInt32": c_uint32, "Int64": c_int64, "UInt64": c_uint64,
                    "Boolean": c_bool}
# The FMI type whose functions get and set another's values.
FMI2_FUNCTION_TYPES = {"Enumeration": "Integer"}
FMI3_FUNCTION_TYPES = {"Enumeration": "Int64"}
# The range of each integer type [min, max] (FMI 2.0's Integer is a 32-bit C int; an
# Enumeration's values are held to it in FMI 3.0 too).
INTEGER_RANGES = {"Integer": (-(1 << 31), (1 << 31) - 1),
                  **{f"Int{bits}": (-(1 << (bits - 1)), (1 << (bits - 1)) - 1)
                     for bits in (8, 16, 32, 64)},
                  **{f"UInt{bits}": (0, (1 << bits) - 1) for bits in (8, 16, 32, 64)},
                  "Enumeration": (-(1 << 31), (1 << 31) - 1)}
SUPPORTED_VERSIONS = ("2.0", "3.0")

STATUS = c_int        # fmi2Status and fmi3Status, C enums
INSTANCE = c_void_p   # fmi2Component, fmi3Instance
FMI2_CO_SIMULATION = 1   # fmi2Type
FMI2_LAST_SUCCESSFUL_TIME, FMI2_TERMINATED = 2, 3   # fmi2StatusKind

# fmi2FunctionTypes.h's callbacks. The logger is variadic in C; its format arguments are not
# read (the message is logged as the FMU gives it).
FMI2_LOGGER = CFUNCTYPE(None, c_void_p, c_char_p, STATUS, c_char_p, c_char_p)
FMI2_ALLOCATE = CFUNCTYPE(c_void_p, c_size_t, c_size_t)
FMI2_FREE = CFUNCTYPE(None, c_void_p)
# fmi3FunctionTypes.h's fmi3LogMessageCallback: (instanceEnvironment, status, category, message)
FMI3_LOG_MESSAGE = CFUNCTYPE(None, c_void_p, STATUS, c_char_p, c_char_p)


class Fmi2Callbacks(Structure):
    """fmi2CallbackFunctions."""
    _fields_ = [("logger", FMI2_LOGGER), ("allocateMemory", FMI2_ALLOCATE),
                ("freeMemory", FMI2_FREE), ("stepFinished", c_void_p),
                ("componentEnvironment", c_void_p)]


def _value_functions(prefix: str, value_types: dict, reference_type, counts: int) -> dict:
    """The prototypes of fmiXGet<Type> and fmiXSet<Type>: (instance, references,
    nReferences, values) and, FMI 3.0 (`counts` 2), nValues after the values."""
    prototypes = {}
    for type_name, value_type in value_types.items():
        arguments = [INSTANCE, POINTER(reference_type), c_size_t, POINTER(value_type)]
        arguments += [c_size_t] * (counts - 1)
        for action in ("Get", "Set"):
            prototypes[f"{prefix}{action}{type_name}"] = (STATUS, arguments)
    return prototypes


class Binding:
    """The shared part of Fmi2 and Fmi3: the library loaded and its functions declared (on
    construction), the instance pointer (after `instantiate`), teardown."""

    version = ""
    prefix = ""
    prototypes: dict = {}
    optional_prototypes: dict = {}
    instantiation_failure = ""
    interface = "coSimulation"   # the ModelDescription's interface this binding drives

    def __init__(self, md, unzipped, instance_name: str):
        self.instance_name = instance_name
        self.unzipped = Path(unzipped).absolute()
        self.token = self._token(md)
        path = fmi_library.binary_path(
            self.unzipped, getattr(md, self.interface).modelIdentifier, self.version)
        self.library = fmi_library.load(path)
        try:
            self.functions = fmi_library.declare(self.library, self.prototypes)
            self.functions |= fmi_library.declare_present(self.library,
                                                          self.optional_prototypes)
        except fmi_library.LibraryError:
            fmi_library.unload(self.library)
            raise
        self.component = None
        self._kept = ()   # the callbacks and buffers the FMU may use while it lives

    def instantiate(self, log) -> None:
        """Instantiate with logging on; `log(status, message bytes)` receives every
        message. Raises RuntimeError when the FMU returns no instance."""
        component = self._instantiate(log)
        if not component:
            raise RuntimeError(self.instantiation_failure)
        self.component = component

    def exit_initialization(self) -> int:
        return self.functions[f"{self.prefix}ExitInitializationMode"](self.component)

    def terminate(self) -> int:
        return self.functions[f"{self.prefix}Terminate"](self.component)

    def free_instance(self) -> None:
        """Free the instance, then release the library (as every instance holds it)."""
        self.functions[f"{self.prefix}FreeInstance"](self.component)
        self.unload()

    def unload(self) -> None:
        fmi_library.unload(self.library)

    def _set_one_string(self, reference: int, text: str, *counts) -> int:
        references = (self.reference_type * 1)(reference)
        values = (c_char_p * 1)(text.encode("utf-8"))
        return self.functions[f"{self.prefix}SetString"](self.component, references, 1,
                                                          values, *counts)


class Fmi2(Binding):
    """FMI 2.0 co-simulation."""

    version = "2.0"
    prefix = "fmi2"
    reference_type = c_uint   # fmi2ValueReference
    value_types = {"Real": c_double, "Integer": c_int, "Boolean": c_int,   # fmi2Boolean: int
                   "Enumeration": c_int, "String": c_char_p}
    instantiation_failure = "Failed to instantiate model"
    prototypes = {
        "fmi2Instantiate": (INSTANCE, [c_char_p, c_int, c_char_p, c_char_p,
                                       POINTER(Fmi2Callbacks), c_int, c_int]),
        "fmi2SetupExperiment": (STATUS, [INSTANCE, c_int, c_double, c_double, c_int,
                                         c_double]),
        "fmi2EnterInitializationMode": (STATUS, [INSTANCE]),
        "fmi2ExitInitializationMode": (STATUS, [INSTANCE]),
        "fmi2DoStep": (STATUS, [INSTANCE, c_double, c_double, c_int]),
        "fmi2Terminate": (STATUS, [INSTANCE]),
        "fmi2FreeInstance": (None, [INSTANCE]),
        **_value_functions("fmi2", {"Real": c_double, "Integer": c_int, "Boolean": c_int,
                                    "String": c_char_p}, c_uint, 1),
    }
    # what says why fmi2DoStep returned Discard (fmi2Terminated: the FMU asks to stop)
    optional_prototypes = {
        "fmi2GetBooleanStatus": (STATUS, [INSTANCE, c_int, POINTER(c_int)]),
        "fmi2GetRealStatus": (STATUS, [INSTANCE, c_int, POINTER(c_double)]),
    }

    @staticmethod
    def function(action: str, vtype: str) -> str:
        """The FMI function that gets or sets values of an FMI type: fmi2GetReal, ..."""
        return f"fmi2{action}{FMI2_FUNCTION_TYPES.get(vtype, vtype)}"

    @staticmethod
    def _token(md) -> str:
        return md.guid

    def _instantiate(self, log):
        callbacks = Fmi2Callbacks()
        callbacks.logger = FMI2_LOGGER(
            lambda _environment, _instance, status, _category, message: log(status, message))
        # the C library's own functions, called by the FMU without a detour through Python
        callbacks.allocateMemory = FMI2_ALLOCATE(cast(fmi_library.calloc, c_void_p).value)
        callbacks.freeMemory = FMI2_FREE(cast(fmi_library.free, c_void_p).value)
        self._kept = (callbacks,)
        resources = (self.unzipped / "resources").as_uri()   # FMI 2.0: a file URI
        return self.functions["fmi2Instantiate"](
            self.instance_name.encode("utf-8"), FMI2_CO_SIMULATION, self.token.encode("utf-8"),
            resources.encode("utf-8"), byref(callbacks), 0, 1)   # not visible, logging on

    def values_arguments(self, batch) -> tuple:
        """The arguments of the C function that gets or sets a batch's values."""
        return self.component, batch.refs, batch.count, batch.values

    def set_string(self, reference: int, text: str) -> int:
        return self._set_one_string(reference, text)

    def initialization_calls(self, start_time: float, stop_time: float | None) -> list:
        """(name, call) of the calls that set up the experiment and enter initialization;
        no tolerance is given, a stop time only if there is one."""
        functions, component = self.functions, self.component
        stop_defined = stop_time is not None
        return [("fmi2SetupExperiment",
                 lambda: functions["fmi2SetupExperiment"](
                     component, 0, 0.0, start_time, int(stop_defined),
                     stop_time if stop_defined else 0.0)),
                ("fmi2EnterInitializationMode",
                 lambda: functions["fmi2EnterInitializationMode"](component))]

    def step_arguments(self) -> list:
        """fmi2DoStep's arguments, the two times (items 1 and 2) to be filled in; no state
        is ever set back to before the step's start."""
        return [self.component, 0.0, 0.0, 1]

    def asks_to_stop(self, status: int, t_next: float) -> float | None:
        """After fmi2DoStep to `t_next`: the time [s] at which the FMU asks the host to end
        the run, or None. It asks by returning Discard with fmi2Terminated true (FMI 2.0,
        4.2.3); the time is its fmi2LastSuccessfulTime, else the step's end."""
        if status != 2 or "fmi2GetBooleanStatus" not in self.functions:
            return None
        terminated = c_int(0)
        if self.functions["fmi2GetBooleanStatus"](self.component, FMI2_TERMINATED,
                                                  byref(terminated)) > 1 or not terminated:
            return None
        last = c_double(t_next)
        if "fmi2GetRealStatus" in self.functions and self.functions["fmi2GetRealStatus"](
                self.component, FMI2_LAST_SUCCESSFUL_TIME, byref(last)) > 1:
            last = c_double(t_next)
        return last.value


class Fmi3(Binding):
    """FMI 3.0 co-simulation: no event mode, no early return, no intermediate update."""

    version = "3.0"
    prefix = "fmi3"
    reference_type = c_uint32   # fmi3ValueReference
    value_types = FMI3_VALUE_TYPES | {"Enumeration": c_int64, "String": c_char_p,
                                      "Binary": c_void_p}   # fmi3Binary: const uint8_t *
    instantiation_failure = "Failed to instantiate FMU"
    prototypes = {
        "fmi3InstantiateCoSimulation": (INSTANCE, [
            c_char_p, c_char_p, c_char_p, c_bool, c_bool, c_bool, c_bool, POINTER(c_uint32),
            c_size_t, c_void_p, FMI3_LOG_MESSAGE, c_void_p]),
        "fmi3EnterInitializationMode": (STATUS, [INSTANCE, c_bool, c_double, c_double, c_bool,
                                                 c_double]),
        "fmi3ExitInitializationMode": (STATUS, [INSTANCE]),
        "fmi3DoStep": (STATUS, [INSTANCE, c_double, c_double, c_bool, POINTER(c_bool),
                                POINTER(c_bool), POINTER(c_bool), POINTER(c_double)]),
        "fmi3Terminate": (STATUS, [INSTANCE]),
        "fmi3FreeInstance": (None, [INSTANCE]),
        **_value_functions("fmi3", FMI3_VALUE_TYPES | {"String": c_char_p}, c_uint32, 2),
        # (instance, references, nReferences, valueSizes, values, nValues)
        **{f"fmi3{action}Binary": (STATUS, [INSTANCE, POINTER(c_uint32), c_size_t,
                                            POINTER(c_size_t), POINTER(c_void_p), c_size_t])
           for action in ("Get", "Set")},
    }

    # structural parameters are set in configuration mode
    optional_prototypes = {"fmi3EnterConfigurationMode": (STATUS, [INSTANCE]),
                           "fmi3ExitConfigurationMode": (STATUS, [INSTANCE])}

    @staticmethod
    def function(action: str, vtype: str) -> str:
        return f"fmi3{action}{FMI3_FUNCTION_TYPES.get(vtype, vtype)}"

    def enter_configuration(self) -> int:
        return self.functions["fmi3EnterConfigurationMode"](self.component)

    def exit_configuration(self) -> int:
        return self.functions["fmi3ExitConfigurationMode"](self.component)

    @staticmethod
    def _token(md) -> str:
        return md.instantiationToken

    def _instantiate(self, log):
        logger = FMI3_LOG_MESSAGE(
            lambda _environment, status, _category, message: log(status, message))
        no_intermediate_variables = (c_uint32 * 0)()
        self._kept = (logger, no_intermediate_variables)
        # FMI 3.0 gives the resources as a folder path ending in its separator, not a URI
        resources = str(self.unzipped / "resources") + os.sep
        return self.functions["fmi3InstantiateCoSimulation"](
            self.instance_name.encode("utf-8"), self.token.encode("utf-8"),
            resources.encode("utf-8"), False, True, False, False,  # visible, loggingOn,
            no_intermediate_variables, 0, None, logger, None)     # eventMode, earlyReturn

    def values_arguments(self, batch) -> tuple:
        if batch.type == "Binary":   # the values' sizes beside them
            return self.component, batch.refs, len(batch.ref_list), batch.sizes, \
                batch.values, batch.count
        return self.component, batch.refs, len(batch.ref_list), batch.values, batch.count

    def set_string(self, reference: int, text: str) -> int:
        return self._set_one_string(reference, text, 1)

    def initialization_calls(self, start_time: float, stop_time: float | None) -> list:
        function, component = self.functions["fmi3EnterInitializationMode"], self.component
        stop_defined = stop_time is not None
        return [("fmi3EnterInitializationMode",   # it takes the experiment's times
                 lambda: function(component, False, 0.0, start_time, stop_defined,
                                  stop_time if stop_defined else 0.0))]

    def step_arguments(self) -> list:
        """fmi3DoStep's arguments, the two times (items 1 and 2) to be filled in, then
        where it reports back (event, terminate, early return, last successful time: read
        by `asks_to_stop`)."""
        reported = (c_bool(), c_bool(), c_bool(), c_double())
        self._kept += reported
        self._reported = reported
        return [self.component, 0.0, 0.0, True, *(byref(value) for value in reported)]

    def asks_to_stop(self, status: int, t_next: float) -> float | None:
        """After fmi3DoStep to `t_next`: the time [s] at which the FMU asks the host to end
        the run (terminateSimulation), or None: its lastSuccessfulTime if it returned early,
        else the step's end."""
        _event, terminate, early, last = self._reported
        if status > 2 or not terminate.value:   # with Discard, terminate still asks
            return None
        return last.value if early.value and last.value < t_next else t_next


def standard_of(md):
    """The driver of an FMU's FMI version (the checks refuse the versions it has none of)."""
    return Fmi3 if md.fmiVersion.startswith("3.") else Fmi2
