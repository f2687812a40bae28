"""vehicle_c.fmu against the second implementation of the same model, the Python plant
auh_vehicle_model.VehicleModel: trajectories, initial values and parameter checks."""
import ctypes
import math

import numpy as np
import pytest

import auh_vehicle_model as python_plant

from support.fmi_driver import FMI2_DISCARD, FMI2_ERROR, FMI2_OK, Instance

TOLERANCE = 1e-6  # the agreement criterion; measured: 0 (every output and state identical)


@pytest.fixture(scope="module")
def fmu(built):
    return built["fmus"]["vehicle_c.fmu"]


def demanding_inputs(t):
    """Thrust and torque steps and sinusoids: surge thrust switched on then reversed, heave
    sinusoid with a pulse, a yaw torque that spins the vehicle (steady r about 0.5 rad/s at
    45 N.m: 30 r + 120 r^2 = 45) through +-pi one way, then the other."""
    tau_X = (120.0 if t >= 2.0 else 0.0) - (200.0 if t >= 45.0 else 0.0) \
        + 60.0 * math.sin(0.9 * t)
    tau_Z = 150.0 * math.sin(0.35 * t) - (200.0 if 20.0 <= t < 25.0 else 0.0)
    tau_N = (45.0 if t < 50.0 else -70.0) + 80.0 * math.sin(0.25 * t)
    return {"tau_X": tau_X, "tau_Z": tau_Z, "tau_N": tau_N}


CURRENT_START = {"current_speed": 0.3, "current_direction": 2.0}
CURRENT_CHANGE_TIME = 30.0  # s: the current turns and weakens (tunable parameters)
CURRENT_LATER = {"current_speed": 0.15, "current_direction": -1.2}

CASES = {
    # h, duration [s], parameters
    "h=0.05 (5 sub-steps)": (0.05, 80.0, {"psi0": 3.0, "u0": 0.3, "v0": -0.1, "r0": 0.2}),
    "h=0.01 (1 sub-step)": (0.01, 30.0, {"psi0": -3.0, "u0": 0.5, "z0": 2.0}),
    # other coefficients, dt_max = 0.02: h = 0.03 gives ceil(1.5) = 2 sub-steps of 0.015 s
    "h=0.03, other vehicle": (0.03, 60.0, {
        "mass": 500.0, "Iz": 180.0, "added_mass_surge_sway": 40.0, "added_inertia_yaw": 0.0,
        "damping_surge_sway_quadratic": 300.0, "damping_yaw_linear": 10.0,
        "damping_heave_quadratic": 0.0, "dt_max": 0.02, "psi0": 1.0, "w0": 0.2}),
}


def both_plants(fmu, h, duration, params):
    """(C rows, Python rows): every output and state at t = 0 and after each step."""
    c_plant = Instance(fmu, "c")
    names = c_plant.outputs + c_plant.states
    c_plant.start(params | CURRENT_START, demanding_inputs(0.0))
    model = python_plant.VehicleModel(dict(params | CURRENT_START))
    model.start(demanding_inputs(0.0))

    def python_row():
        return [model.outputs[n] if n in model.outputs else model.states[n] for n in names]

    c_rows, python_rows = [c_plant.get(names)], [python_row()]
    for k in range(round(duration / h)):
        t = k * h
        if k == round(CURRENT_CHANGE_TIME / h):
            c_plant.set(CURRENT_LATER)
            for name, value in CURRENT_LATER.items():
                model.set_parameter(name, value)
        inputs = demanding_inputs(t)
        c_plant.set(inputs)
        assert c_plant.step(t, h) == FMI2_OK, c_plant.log
        model.step(inputs, h)
        c_rows.append(c_plant.get(names))
        python_rows.append(python_row())
    c_plant.free()
    return names, np.array(c_rows), np.array(python_rows)


@pytest.mark.parametrize("case", sorted(CASES))
def test_trajectories_agree_with_the_python_plant(fmu, case):
    h, duration, params = CASES[case]
    names, c_rows, python_rows = both_plants(fmu, h, duration, params)
    difference = np.abs(c_rows - python_rows)
    worst = np.unravel_index(np.argmax(difference), difference.shape)
    assert difference.max() < TOLERANCE, \
        f"{names[worst[1]]} differs by {difference.max():.3g} at row {worst[0]}"
    # the history is demanding: the heading wraps through +-pi (both ways in the longer
    # cases), the vehicle slides, dives and surfaces, and the current is felt
    jumps = np.abs(np.diff(c_rows[:, names.index("psi")]))
    assert np.sum(jumps > math.pi) >= (1 if duration < 60.0 else 4)
    assert np.max(np.abs(c_rows[:, names.index("beta")])) > 0.3
    assert np.ptp(c_rows[:, names.index("w")]) > 0.05
    assert np.max(np.abs(c_rows[:, names.index("u")] - c_rows[:, names.index("u_r")])) > 0.1


def test_outputs_in_initialization_mode_follow_the_parameters(fmu):
    params = {"psi0": -2.5, "u0": 0.4, "v0": 0.1, "w0": -0.05, "r0": 0.3, "x0": 1.5,
              "current_speed": 0.25, "current_direction": 0.7}
    instance = Instance(fmu, "c")
    names = instance.outputs + instance.states
    instance.slave.setupExperiment(startTime=0.0)
    instance.slave.enterInitializationMode()
    instance.set({"mass": -1.0})  # while a parameter is bad: the start values
    assert instance.get(names) == [0.0] * len(names)
    instance.set(params | {"mass": 750.0})
    preview = instance.get(names)
    model = python_plant.VehicleModel(dict(params))
    model.start({})
    expected = [model.outputs[n] if n in model.outputs else model.states[n] for n in names]
    np.testing.assert_allclose(preview, expected, rtol=0, atol=1e-15)
    assert preview[names.index("u")] == pytest.approx(0.4)  # over ground, as set
    instance.slave.exitInitializationMode()
    assert instance.get(names) == preview
    instance.free()


# Values on each side of every rule, and negative numbers of every written form (so that the
# C plant's messages are Python's repr word for word: "-750.0", "-1e-05", "-1.5e+16", ...).
PROBES = (-1.0, -1e-300, 0.0, 1e-300, 2.5, math.nan, math.inf, -math.inf, -750.0, -0.1,
          -1e-05, -0.00012345, -123456.789, -125.6715719558307, -1.5e16, -9999999999999998.0,
          -5e-324)
PARAMETERS = [name for name in python_plant.DEFAULT_PARAMETERS]


def exit_status(instance, params):
    """fmi2ExitInitializationMode's status after a reset and these parameters."""
    assert instance.raw("fmi2Reset") == FMI2_OK
    instance.set(params)
    assert instance.raw("fmi2SetupExperiment", 0, ctypes.c_double(0.0),
                        ctypes.c_double(0.0), 0, ctypes.c_double(0.0)) == FMI2_OK
    assert instance.raw("fmi2EnterInitializationMode") == FMI2_OK
    return instance.raw("fmi2ExitInitializationMode")


def test_parameter_checks_are_the_python_models_word_for_word(fmu):
    instance = Instance(fmu, "probe")
    assert set(PARAMETERS) == {v.name for v in instance.md.modelVariables
                               if v.causality == "parameter"}
    refused = 0
    for name in PARAMETERS:
        for value in PROBES:
            instance.log.clear()
            try:
                python_plant.VehicleModel({name: value})
                python_error = None
            except ValueError as error:
                python_error = str(error)
            status = exit_status(instance, {name: value})
            if python_error is None:
                assert status == FMI2_OK, (name, value, instance.log)
            else:
                refused += 1
                assert status == FMI2_ERROR, (name, value)
                assert instance.messages() == f"probe: cannot initialise: {python_error}"
    assert refused > len(PARAMETERS) * 3  # every parameter refuses nan, inf and -inf
    instance.free()


def test_tunable_current_is_checked_like_set_parameter_and_fixed_ones_refused(fmu):
    instance = Instance(fmu, "c")
    model = python_plant.VehicleModel({})
    for name, value in (("current_speed", -0.5), ("current_direction", math.inf)):
        instance.raw("fmi2Reset")
        instance.log.clear()
        instance.start()
        with pytest.raises(ValueError) as python_error:
            model.set_parameter(name, value)
        assert instance.set_status({name: value}) == FMI2_ERROR
        assert instance.messages() == f"c: {python_error.value}"
    instance.raw("fmi2Reset")
    instance.log.clear()
    instance.start()
    assert instance.set_status({"current_speed": 0.4, "current_direction": -1.0}) == FMI2_OK
    assert instance.set_status({"mass": 800.0}) == FMI2_ERROR
    assert "parameter mass is fixed" in instance.messages()
    instance.free()


def test_a_non_finite_input_discards_the_step_and_says_which(fmu):
    instance = Instance(fmu, "c")
    instance.start({"u0": 0.5})
    instance.run(0.0, 10, 0.05, demanding_inputs)
    instance.set({"tau_N": math.nan})
    assert instance.step(0.5, 0.05) == FMI2_DISCARD
    assert "c: t = 0.55 s: input tau_N = nan is not finite" in instance.messages()
    terminated = ctypes.c_int(0)
    last_time = ctypes.c_double(-1.0)
    assert instance.raw("fmi2GetBooleanStatus", 3, ctypes.byref(terminated)) == FMI2_OK
    assert instance.raw("fmi2GetRealStatus", 2, ctypes.byref(last_time)) == FMI2_OK
    assert terminated.value == 1 and last_time.value == pytest.approx(0.5, abs=1e-12)
    # the Python plant fails the same way: a nan state
    model = python_plant.VehicleModel({"u0": 0.5})
    model.start({})
    model.step({"tau_X": 0.0, "tau_Z": 0.0, "tau_N": math.nan}, 0.05)
    assert math.isnan(model.states["state_r"])
    assert instance.step(0.55, 0.05) == FMI2_ERROR  # no step after a failed one
    instance.free()
