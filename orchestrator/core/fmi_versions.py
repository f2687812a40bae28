"""What differs between running an FMI 2.0 and an FMI 3.0 co-simulation FMU: fmpy's slave
class, the instantiation and its logger, the name and signature of each call, the C types
of the values. core/fmu.py drives either through one of the two objects here, chosen by
the FMU's fmiVersion, so the master and its wiring never look at the version.

The master names value types as FMI 2.0 does (Real, Integer, Boolean, String);
core/modeldescription.py gives an FMI 3.0 FMU's Float64, Int32, Boolean and String variables
those names, and FMI 3.0's other types (Float32, Int8 ... UInt64, Binary, Clock) keep theirs,
which the checks refuse.
"""
from ctypes import byref

from fmpy import calloc, free
from fmpy.fmi2 import (FMU2Slave, fmi2Boolean, fmi2CallbackAllocateMemoryTYPE,
                       fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE, fmi2Integer, fmi2Real, fmi2ValueReference)
from fmpy.fmi3 import FMU3Slave, fmi3Boolean, fmi3Float64, fmi3Int32, fmi3ValueReference

# The master's type name -> FMI 3.0's (core/modeldescription.py maps them back).
FMI3_TYPE_NAMES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean",
                   "String": "String"}
SUPPORTED_VERSIONS = ("2.0", "3.0")


class Fmi2:
    """FMI 2.0 co-simulation through fmpy's FMU2Slave."""

    version = "2.0"
    reference_type = fmi2ValueReference
    value_types = {"Real": fmi2Real, "Integer": fmi2Integer, "Boolean": fmi2Boolean}

    @staticmethod
    def function(action: str, vtype: str) -> str:
        """The FMI function that gets or sets values of a type: fmi2GetReal, ..."""
        return f"fmi2{action}{vtype}"

    @staticmethod
    def slave(md, unzipped: str, name: str):
        return FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                         modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)

    @staticmethod
    def instantiate(slave, log) -> object:
        """Instantiate with logging on; `log(status, message bytes)` receives every message.
        Returns what must be kept alive as long as the instance lives."""
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(
            lambda _env, _instance, status, _category, message: log(status, message))
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        slave.instantiate(loggingOn=True, callbacks=callbacks)
        return callbacks

    @staticmethod
    def values_arguments(slave, batch) -> tuple:
        """The arguments of the C function that gets or sets a batch's values."""
        return slave.component, batch.refs, batch.count, batch.values

    @staticmethod
    def set_string(slave, reference: int, text: str) -> None:
        slave.setString([reference], [text])

    @staticmethod
    def initialization_calls(slave, start_time: float, stop_time: float | None) -> list:
        """(name, call) of the calls that set up the experiment and enter initialization."""
        return [("fmi2SetupExperiment",
                 lambda: slave.setupExperiment(startTime=start_time, stopTime=stop_time)),
                ("fmi2EnterInitializationMode", slave.enterInitializationMode)]

    @staticmethod
    def do_step(slave, time: float, step: float) -> None:
        slave.fmi2DoStep(slave.component, time, step, 1)


class Fmi3:
    """FMI 3.0 co-simulation (no event mode, no early return) through fmpy's FMU3Slave."""

    version = "3.0"
    reference_type = fmi3ValueReference
    value_types = {"Real": fmi3Float64, "Integer": fmi3Int32, "Boolean": fmi3Boolean}

    @staticmethod
    def function(action: str, vtype: str) -> str:
        return f"fmi3{action}{FMI3_TYPE_NAMES[vtype]}"

    @staticmethod
    def slave(md, unzipped: str, name: str):
        return FMU3Slave(guid=md.instantiationToken, unzipDirectory=unzipped,
                         modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)

    @staticmethod
    def instantiate(slave, log) -> object:
        slave.instantiate(loggingOn=True,
                          logMessage=lambda _env, status, _category, message: log(status, message))
        return slave.logMessage  # fmpy keeps the ctypes callback there

    @staticmethod
    def values_arguments(slave, batch) -> tuple:
        return slave.component, batch.refs, batch.count, batch.values, batch.count

    @staticmethod
    def set_string(slave, reference: int, text: str) -> None:
        slave.setString([reference], [text])

    @staticmethod
    def initialization_calls(slave, start_time: float, stop_time: float | None) -> list:
        return [("fmi3EnterInitializationMode",  # it takes the experiment's times
                 lambda: slave.enterInitializationMode(startTime=start_time, stopTime=stop_time))]

    @staticmethod
    def do_step(slave, time: float, step: float) -> None:
        event, terminate, early, last = fmi3Boolean(), fmi3Boolean(), fmi3Boolean(), fmi3Float64()
        slave.fmi3DoStep(slave.component, time, step, fmi3Boolean(True), byref(event),
                         byref(terminate), byref(early), byref(last))


def standard_of(md):
    """The driver of an FMU's FMI version (the checks refuse the versions it has none of)."""
    return Fmi3 if md.fmiVersion.startswith("3.") else Fmi2
