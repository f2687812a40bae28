"""Each built FMU through fmpy's FMU2Slave: refusal of bad parameters with a logged reason,
state get/set and serialization that continue bit for bit, independent instances, and the
third-party checker fmutool."""

import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

from support.fmi_driver import Instance, fmutool_check

from auh_guidance_laws import GuidanceLaw  # noqa: E402

# Inputs that make every FMU move (units per its interface table).
INPUTS = {
    "guidance.fmu": {"x": 1.0, "y": -2.0, "psi": 2.9, "u": 0.5, "v": -0.1},
    "vehicle.fmu": {"tau_X": 150.0, "tau_Z": -20.0, "tau_N": 30.0},
    "kinematic_vehicle.fmu": {"psi_d": -3.0, "U_d": 0.5, "z_d": 1.0},
    "autopilot.fmu": {"psi_d": 3.0, "U_d": 0.5, "z_d": 4.0, "psi": -3.0, "r": 0.01,
                      "u": 0.4, "z": 3.0, "w": 0.0},
}
# One parameter value each FMU must refuse, and the words its log must contain.
BAD = {
    "guidance.fmu": ("Delta", -1.0, ["Delta", "-1"]),
    "vehicle.fmu": ("mass", -750.0, ["mass", "-750"]),
    "kinematic_vehicle.fmu": ("T_psi", 0.0, ["T_psi", "0"]),
    "autopilot.fmu": ("T_max_h", 0.0, ["T_max_h", "0"]),
}


@pytest.fixture(params=sorted(INPUTS))
def fmu(request, built):
    return request.param, built["fmus"][request.param]


@pytest.mark.slow
def test_fmutool_finds_no_problem(fmu):
    _name, path = fmu
    fmutool_check(path)


def test_a_bad_parameter_is_refused_with_a_logged_reason(fmu):
    name, path = fmu
    parameter, value, words = BAD[name]
    instance = Instance(path)
    with pytest.raises(FMICallException,
                       match=r"^fmi2ExitInitializationMode failed with status 4 \(fatal\)"):
        instance.start({parameter: value}, INPUTS[name])
    logged = instance.messages(0)
    for word in words:
        assert word in logged, logged
    # pythonfmu reports the refusal as fmi2Fatal, after which FMI 2.0 allows no further call
    # (not even fmi2FreeInstance: with pythonfmu it corrupts the interpreter), so the
    # instance is left as it is.


def test_guidance_refuses_a_path_that_does_not_parse(built):
    instance = Instance(built["fmus"]["guidance.fmu"])
    instance.slave.setString([instance.vr["path"]], ["circel(R=10)"])
    with pytest.raises(FMICallException,
                       match=r"^fmi2ExitInitializationMode failed with status 4 \(fatal\)"):
        instance.start({}, INPUTS["guidance.fmu"])
    logged = instance.messages(0)
    assert "path" in logged and "circel" in logged, logged  # left unfreed: see above


def test_state_get_set_and_serialization_continue_bit_for_bit(fmu):
    name, path = fmu
    assert read_model_description(str(path)).coSimulation.canGetAndSetFMUstate
    original = Instance(path, "original")
    original.start({}, INPUTS[name])
    original.run(0.0, 20)
    state = original.slave.getFMUstate()
    serialized = original.slave.serializeFMUstate(state)
    continued = original.run(1.0, 20)
    original.slave.setFMUstate(state)
    restored = original.run(1.0, 20)
    assert restored == continued  # exact, not approximate
    assert continued[0] != continued[-1]  # the FMU moved
    original.slave.freeFMUstate(state)
    original.free(terminate=True)

    fresh = Instance(path, "fresh")
    fresh.start({}, INPUTS[name])
    fresh.slave.setFMUstate(fresh.slave.deSerializeFMUstate(serialized))
    assert fresh.run(1.0, 20) == continued
    fresh.free(terminate=True)


def test_two_instances_in_one_process_keep_independent_state(fmu):
    name, path = fmu
    inputs_b = {k: 0.5 * v for k, v in INPUTS[name].items()}
    alone_a, alone_b = Instance(path, "a"), Instance(path, "b")
    alone_a.start({}, INPUTS[name])
    expected_a = alone_a.run(0.0, 10)
    alone_a.free(terminate=True)
    alone_b.start({}, inputs_b)
    expected_b = alone_b.run(0.0, 10)
    alone_b.free(terminate=True)

    a, b = Instance(path, "a"), Instance(path, "b")
    a.start({}, INPUTS[name])
    b.start({}, inputs_b)
    rows_a, rows_b = [], []
    for k in range(10):  # interleaved
        rows_a += a.run(k * 0.05, 1)
        rows_b += b.run(k * 0.05, 1)
    assert rows_a == expected_a and rows_b == expected_b
    assert rows_a != rows_b
    a.free(terminate=True)
    b.free(terminate=True)


def test_reset_then_reuse_gives_the_trajectory_of_a_fresh_instance(fmu):
    name, path = fmu
    fresh = Instance(path, "fresh")
    fresh.start({}, INPUTS[name])
    expected = fresh.run(0.0, 10)
    fresh.free(terminate=True)
    reused = Instance(path, "reused")
    reused.start({}, {k: -v for k, v in INPUTS[name].items()})
    reused.run(0.0, 7)
    reused.slave.reset()
    reused.start({}, INPUTS[name])
    assert reused.run(0.0, 10) == expected
    reused.free(terminate=True)


def test_varying_communication_steps_give_the_same_state(fmu):
    """With inputs held, 0.05 s in one step or in steps of 0.02 + 0.03 s is the same
    integration on the FMUs' fixed 0.01 s internal grid."""
    name, path = fmu
    one, two = Instance(path, "one"), Instance(path, "two")
    for instance in (one, two):
        instance.start({}, INPUTS[name])
    one.slave.doStep(0.0, 0.05)
    two.slave.doStep(0.0, 0.02)
    two.slave.doStep(0.02, 0.03)
    a, b = one.read(), two.read()
    assert max(abs(x - y) for x, y in zip(a, b)) < 1e-12
    one.slave.doStep(0.05, 0.3)  # and a long step is sub-stepped, not taken whole
    for k in range(6):
        two.slave.doStep(0.05 + 0.05 * k, 0.05)
    assert max(abs(x - y) for x, y in zip(one.read(), two.read())) < 1e-9
    one.free(terminate=True)
    two.free(terminate=True)


TUNABLE = {  # a tunable parameter each FMU accepts between steps, and an output it moves
    "guidance.fmu": ("U_ref", 0.8, "U_d", 0.8),
    "vehicle.fmu": ("current_speed", 0.3, None, None),
    "kinematic_vehicle.fmu": ("current_speed", 0.3, None, None),
    "autopilot.fmu": ("T_max_h", 50.0, "thrust_1", None),
}


def test_a_tunable_parameter_changes_between_steps(fmu):
    name, path = fmu
    parameter, value, output, expected = TUNABLE[name]
    base, tuned = Instance(path, "base"), Instance(path, "tuned")
    for instance in (base, tuned):
        instance.start({}, INPUTS[name])
        instance.run(0.0, 4)
    tuned.set({parameter: value})
    assert tuned.slave.getReal([tuned.vr[parameter]]) == [value]
    a, b = base.run(0.2, 4)[-1], tuned.run(0.2, 4)[-1]
    assert a != b
    if output is not None:
        got = b[tuned.outputs.index(output)]
        if expected is not None:
            assert got == expected
        else:  # a limit: the output now respects it
            assert abs(got) <= value + 1e-9
    base.free(terminate=True)
    tuned.free(terminate=True)


def test_a_fixed_parameter_set_after_initialization_is_refused_and_ignored(built):
    """pythonfmu cannot answer fmi2Error: the FMU logs an Error and keeps the old value."""
    path = built["fmus"]["guidance.fmu"]
    instance = Instance(path)
    instance.start({}, INPUTS["guidance.fmu"])
    before = instance.slave.getInteger([instance.vr["law"]])
    instance.slave.setInteger([instance.vr["law"]], [GuidanceLaw.LOS])  # default: IELOS
    assert instance.slave.getInteger([instance.vr["law"]]) == before
    assert any("law is fixed" in m for _status, m in instance.log)
    delta = instance.slave.getReal([instance.vr["Delta"]])
    instance.slave.setReal([instance.vr["Delta"]], [-1.0])  # tunable, but out of range
    assert instance.slave.getReal([instance.vr["Delta"]]) == delta
    assert any("Delta" in m and "ignored" in m for _status, m in instance.log)
    instance.run(0.0, 2)  # and it still runs
    instance.free(terminate=True)


def test_do_step_before_initialization_is_answered_with_a_status_not_a_crash(fmu):
    """pinned pythonfmu behaviour: fmi2DoStep before initialization gives fmi2Discard with a
    logged Error (pythonfmu cannot return fmi2Error)."""
    _name, path = fmu
    instance = Instance(path)
    with pytest.raises(FMICallException, match=r"^fmi2DoStep failed with status 2 \(discard\)"):
        instance.slave.doStep(0.0, 0.1)
    assert any("before initialization" in m for _status, m in instance.log)
    instance.start({}, {})  # the instance is still usable
    instance.run(0.0, 2)
    instance.free(terminate=True)
