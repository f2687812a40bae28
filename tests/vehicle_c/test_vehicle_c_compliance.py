"""vehicle_c.fmu against the FMI 2.0 rules (FMI 2.0.4 standard, sections 2.1 and 4.2): the
compliance checks of tests/compliance applied to the C plant, and the state machine's
refusals, through fmpy's FMU2Slave."""
import ctypes
import math

import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2FMUstate, fmi2Real, fmi2ValueReference

import auh_vehicle_model as python_plant

from support.fmi_driver import FMI2_DISCARD, FMI2_ERROR, FMI2_OK, Instance

INPUTS = {"tau_X": 150.0, "tau_Z": -20.0, "tau_N": 30.0}  # the vehicle moves and turns


@pytest.fixture(scope="module")
def fmu(built):
    return built["fmus"]["vehicle_c.fmu"]


def test_a_bad_parameter_is_refused_with_a_logged_reason(fmu):
    instance = Instance(fmu, "vehicle")
    with pytest.raises(FMICallException,
                       match=r"^fmi2ExitInitializationMode failed with status 3 \(error\)"):
        instance.start({"mass": -750.0}, INPUTS)
    assert instance.log[-1] == (FMI2_ERROR,
                                "vehicle: cannot initialise: parameter mass = -750.0: must be > 0")
    # an Error, not a Fatal: the instance can be reset and used (FMI 2.0, 2.1.3)
    assert instance.raw("fmi2Reset") == FMI2_OK
    instance.start({}, INPUTS)
    assert instance.run(0.0, 5)[-1] != instance.run(0.25, 1)[-1]
    instance.free()
    assert instance.allocated == {}  # every byte taken from allocateMemory was given back


def test_state_get_set_and_serialization_continue_bit_for_bit(fmu):
    original = Instance(fmu, "original")
    original.start({"psi0": 3.0, "current_speed": 0.2}, INPUTS)
    original.run(0.0, 20, inputs=lambda t: INPUTS)
    state = original.slave.getFMUstate()
    serialized = original.slave.serializeFMUstate(state)
    continued = original.run(1.0, 20, inputs=lambda t: {"tau_N": -40.0 * t})
    original.slave.setFMUstate(state)
    restored = original.run(1.0, 20, inputs=lambda t: {"tau_N": -40.0 * t})
    assert restored == continued  # exact, every variable: parameters, inputs, outputs, states
    assert continued[0] != continued[-1]
    original.slave.freeFMUstate(state)
    original.free()
    assert original.allocated == {}

    fresh = Instance(fmu, "fresh")
    fresh.start({}, INPUTS)  # other parameters: the state brings its own
    fresh.slave.setFMUstate(fresh.slave.deSerializeFMUstate(serialized))
    assert fresh.run(1.0, 20, inputs=lambda t: {"tau_N": -40.0 * t}) == continued
    fresh.free()

    # FMI 2.0, 2.1.3: an instance in the error state restarts from a saved state
    failed = Instance(fmu, "failed")
    assert failed.step(0.0, 0.05) == FMI2_ERROR  # before initialization
    failed.slave.setFMUstate(failed.slave.deSerializeFMUstate(serialized))
    assert failed.run(1.0, 20, inputs=lambda t: {"tau_N": -40.0 * t}) == continued
    failed.free()


def test_serialized_states_of_another_fmu_or_size_are_refused(fmu):
    instance = Instance(fmu, "c")
    instance.start({}, INPUTS)
    state = instance.slave.getFMUstate()
    serialized = instance.slave.serializeFMUstate(state)
    foreign = bytes([serialized[0], serialized[1] ^ 1]) + serialized[2:]  # a GUID digit
    for data, words in ((foreign, "state of another FMU"), (serialized[:-8], "bytes")):
        target = fmi2FMUstate()
        buffer = ctypes.create_string_buffer(data, len(data))
        assert instance.raw("fmi2DeSerializeFMUstate", buffer, len(data),
                            ctypes.byref(target)) == FMI2_ERROR
        assert words in instance.messages()
        assert instance.raw("fmi2SetFMUstate", state) == FMI2_OK  # recovers
    instance.slave.freeFMUstate(state)
    instance.free()
    assert instance.allocated == {}


def test_two_instances_in_one_process_keep_independent_state(fmu):
    half = {k: 0.5 * v for k, v in INPUTS.items()}
    alone_a, alone_b = Instance(fmu, "a"), Instance(fmu, "b")
    alone_a.start({"psi0": 1.0}, INPUTS)
    expected_a = alone_a.run(0.0, 10, inputs=lambda t: INPUTS)
    alone_a.free()
    alone_b.start({"current_speed": 0.3}, half)
    expected_b = alone_b.run(0.0, 10, inputs=lambda t: half)
    alone_b.free()

    a, b = Instance(fmu, "a"), Instance(fmu, "b")
    a.start({"psi0": 1.0}, INPUTS)
    b.start({"current_speed": 0.3}, half)
    rows_a, rows_b = [], []
    for k in range(10):  # interleaved
        rows_a += a.run(k * 0.05, 1, inputs=lambda t: INPUTS)
        rows_b += b.run(k * 0.05, 1, inputs=lambda t: half)
    assert rows_a == expected_a and rows_b == expected_b
    assert rows_a != rows_b
    a.free()
    b.free()


def test_reset_then_reuse_gives_the_trajectory_of_a_fresh_instance(fmu):
    params = {"psi0": -3.0, "u0": 0.4}
    fresh = Instance(fmu, "c")
    fresh.start(params, INPUTS)
    expected = fresh.run(0.0, 30, inputs=lambda t: INPUTS)
    fresh.free()

    reused = Instance(fmu, "c")
    reused.start({"mass": 900.0, "psi0": 2.0, "current_speed": 0.5}, {"tau_X": -100.0})
    reused.run(0.0, 30)
    reused.slave.terminate()
    assert reused.raw("fmi2Reset") == FMI2_OK
    # after the reset the start values are back: only `params` differ from the defaults
    defaults = dict(python_plant.DEFAULT_PARAMETERS)
    assert reused.raw("fmi2SetupExperiment", 0, ctypes.c_double(0.0), ctypes.c_double(0.0),
                      0, ctypes.c_double(0.0)) == FMI2_OK
    assert reused.raw("fmi2EnterInitializationMode") == FMI2_OK
    assert reused.get(list(defaults)) == list(defaults.values())
    assert reused.get(list(INPUTS)) == [0.0, 0.0, 0.0]
    reused.set(params | INPUTS)
    reused.slave.exitInitializationMode()
    assert reused.run(0.0, 30, inputs=lambda t: INPUTS) == expected
    reused.free()


def _setup(instance):
    return instance.raw("fmi2SetupExperiment", 0, ctypes.c_double(0.0), ctypes.c_double(0.0),
                        0, ctypes.c_double(0.0))


def _one_real(value):
    return (fmi2Real * 1)(value)


def _refs(*refs):
    return (fmi2ValueReference * len(refs))(*refs)


# (state to reach, the wrong call, words of its logged reason)
WRONG_CALLS = {
    "doStep before initialization": (
        "instantiated", lambda i: i.step(0.0, 0.05), "fmi2DoStep"),
    "doStep in initialization mode": (
        "initialization", lambda i: i.step(0.0, 0.05), "initialization mode"),
    "exitInitializationMode before entering it": (
        "instantiated", lambda i: i.raw("fmi2ExitInitializationMode"),
        "fmi2ExitInitializationMode"),
    "setupExperiment after initialization": (
        "stepping", _setup, "fmi2SetupExperiment"),
    "enterInitializationMode twice": (
        "initialization", lambda i: i.raw("fmi2EnterInitializationMode"),
        "fmi2EnterInitializationMode"),
    "terminate before initialization": (
        "instantiated", lambda i: i.raw("fmi2Terminate"), "fmi2Terminate"),
    "getReal before initialization mode": (
        "instantiated", lambda i: i.raw("fmi2GetReal", _refs(0), 1, _one_real(0.0)),
        "fmi2GetReal"),
    "doStep after terminate": (
        "terminated", lambda i: i.step(1.0, 0.05), "terminated"),
    "a negative step": (
        "stepping", lambda i: i.step(0.0, -0.05), "-0.05"),
    "a non-finite step": (
        "stepping", lambda i: i.step(0.0, math.inf), "inf"),
    "setting an output": (
        "stepping", lambda i: i.set_status({"x": 1.0}), "output x"),
    "setting a state": (
        "stepping", lambda i: i.set_status({"state_r": 1.0}), "state state_r"),
    "an unknown value reference": (
        "stepping", lambda i: i.raw("fmi2GetReal", _refs(10_000), 1, _one_real(0.0)), "10000"),
    "an Integer variable": (
        "stepping", lambda i: i.raw("fmi2GetInteger", _refs(0), 1,
                                    (ctypes.c_int * 1)(0)), "no Integer variable"),
    "a String variable": (
        "instantiated", lambda i: i.raw("fmi2SetString", _refs(3), 1,
                                        (ctypes.c_char_p * 1)(b"x")), "no String variable"),
    "cancelStep with no step pending": (
        "stepping", lambda i: i.raw("fmi2CancelStep"), "fmi2CancelStep"),
    "directional derivatives": (
        "stepping", lambda i: i.raw("fmi2GetDirectionalDerivative", _refs(25), 1, _refs(22),
                                    1, _one_real(1.0), _one_real(0.0)),
        "providesDirectionalDerivative"),
    "input derivatives": (
        "stepping", lambda i: i.raw("fmi2SetRealInputDerivatives", _refs(22), 1,
                                    (ctypes.c_int * 1)(1), _one_real(1.0)),
        "canInterpolateInputs"),
    "an unknown log category": (
        "instantiated", lambda i: i.raw("fmi2SetDebugLogging", 1, 1,
                                        (ctypes.c_char_p * 1)(b"logEverything")),
        "logEverything"),
}


def _reach(instance, state):
    assert instance.raw("fmi2Reset") == FMI2_OK
    if state == "instantiated":
        return
    assert _setup(instance) == FMI2_OK
    assert instance.raw("fmi2EnterInitializationMode") == FMI2_OK
    if state == "initialization":
        return
    assert instance.raw("fmi2ExitInitializationMode") == FMI2_OK
    assert instance.step(0.0, 0.05) == FMI2_OK
    if state == "terminated":
        assert instance.raw("fmi2Terminate") == FMI2_OK


def test_calls_in_the_wrong_state_are_errors_with_a_reason_not_crashes(fmu):
    instance = Instance(fmu, "c")
    for label, (state, call, words) in WRONG_CALLS.items():
        _reach(instance, state)
        instance.log.clear()
        assert call(instance) == FMI2_ERROR, label
        assert words in instance.messages(), (label, instance.log)
        # FMI 2.0, 2.1.3: after fmi2Error the instance is in the error state
        assert instance.step(0.0, 0.05) == FMI2_ERROR, label
    # and reset brings it back to life
    _reach(instance, "stepping")
    assert instance.step(0.05, 0.05) == FMI2_OK
    instance.free()
    assert instance.allocated == {}


def test_a_null_instance_is_refused_by_every_call_without_crashing(fmu):
    instance = Instance(fmu, "c")
    dll = instance.slave.dll
    value = _one_real(0.0)
    state = fmi2FMUstate()
    calls = {
        "fmi2SetupExperiment": (0, ctypes.c_double(0.0), ctypes.c_double(0.0), 0,
                                ctypes.c_double(1.0)),
        "fmi2EnterInitializationMode": (), "fmi2ExitInitializationMode": (),
        "fmi2DoStep": (ctypes.c_double(0.0), ctypes.c_double(0.1), 1),
        "fmi2GetReal": (_refs(0), 1, value), "fmi2SetReal": (_refs(0), 1, value),
        "fmi2GetFMUstate": (ctypes.byref(state),), "fmi2Terminate": (), "fmi2Reset": (),
        "fmi2CancelStep": (),
    }
    for name, arguments in calls.items():
        assert getattr(dll, name)(None, *arguments) == FMI2_ERROR, name
    dll.fmi2FreeInstance(None)  # a no-op
    instance.free()


def test_instantiation_checks_the_guid_and_the_fmu_type(fmu):
    # fmpy raises a bare Exception when fmi2Instantiate returns NULL
    with pytest.raises(Exception, match="^Failed to instantiate model$"):
        Instance(fmu, "c", guid="{00000000-0000-0000-0000-000000000000}")
    instance = Instance(fmu, "c")
    log = []

    def logger(env, name, status, category, message):
        log.append(message.decode())

    callbacks = type(instance.callbacks)()
    callbacks.logger = type(instance.callbacks.logger)(logger)
    callbacks.allocateMemory = instance.callbacks.allocateMemory
    callbacks.freeMemory = instance.callbacks.freeMemory
    wrong_guid = instance.slave.dll.fmi2Instantiate(
        b"c", 1, b"{00000000-0000-0000-0000-000000000000}", b"", ctypes.byref(callbacks), 0, 1)
    model_exchange = instance.slave.dll.fmi2Instantiate(
        b"c", 0, instance.md.guid.encode(), b"", ctypes.byref(callbacks), 0, 1)
    assert not wrong_guid and not model_exchange
    assert "does not match" in log[0] and "co-simulation" in log[1]
    instance.free()


def test_memory_comes_from_the_host_and_goes_back_to_it(fmu):
    instance = Instance(fmu, "c")
    assert len(instance.allocated) == 4  # the instance, its name, its callbacks, the workspace
    instance.start({}, INPUTS)
    first = instance.slave.getFMUstate()
    second = instance.slave.getFMUstate()
    assert len(instance.allocated) == 6
    instance.slave.freeFMUstate(first)
    instance.slave.freeFMUstate(second)
    assert len(instance.allocated) == 4
    instance.free()
    assert instance.allocated == {}


def test_debug_logging_switches_categories_and_discards_are_reported(fmu):
    instance = Instance(fmu, "c", logging_on=False)
    instance.start({}, INPUTS)
    assert instance.log == []  # no event messages without loggingOn
    on = (ctypes.c_char_p * 1)(b"logEvents")
    assert instance.raw("fmi2SetDebugLogging", 1, 1, on) == FMI2_OK
    assert instance.raw("fmi2Reset") == FMI2_OK
    assert instance.log == [(FMI2_OK, "c: reset")]
    instance.start({}, INPUTS)
    instance.set({"tau_X": math.nan})
    instance.log.clear()
    assert instance.step(0.0, 0.05) == FMI2_DISCARD  # failures are logged even so
    assert instance.log == [(FMI2_DISCARD, "c: t = 0.05 s: input tau_X = nan is not finite")]
    instance.free()
