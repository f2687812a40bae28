"""autopilot_c.fmu refuses what the Python autopilot refuses, with the same words: every
parameter check (auh_autopilot_model.check_parameter) and the heading gains' contradictions
(heading_gains), reported when initialization ends as "<instance>: cannot initialise: <the
Python model's ValueError>", and between steps as "<instance>: <the ValueError>" with fmi2Error
and nothing changed (pythonfmu's autopilot.fmu cannot return fmi2Error: it logs and keeps the
old value)."""
import math

import pytest

import auh_autopilot_model as python_autopilot

from support.fmi_driver import FMI2_ERROR, FMI2_OK, Instance

INPUTS = {"psi_d": 1.0, "U_d": 0.5, "z_d": 2.0, "psi": 0.2, "r": 0.01, "u": 0.4, "z": 1.0,
          "w": 0.02, "r_d": 0.03}
BAD_PARAMETERS = [
    {"Kp_psi": -1.0}, {"Ki_psi": math.nan}, {"Kd_psi": math.inf}, {"N_r": -30.0},
    {"N_rr": -1e-9}, {"Kp_u": -0.5}, {"Ki_u": -math.inf}, {"X_u": -20.0}, {"X_uu": -1.0},
    {"Kp_z": -1.0}, {"Ki_z": -8.0}, {"Kd_z": -2.0}, {"arm_y": 0.0}, {"arm_y": -0.6},
    {"T_max_h": 0.0}, {"T_max_v": -200.0}, {"dt": 0.0}, {"dt": math.nan},
    {"heading_bandwidth": -1.0}, {"heading_damping": -0.1}, {"heading_design_inertia": -1.0},
    {"X_u": -1.0, "Kp_psi": -2.0},                       # the first bad one in table order
    {"heading_bandwidth": 0.5, "Kp_psi": 100.0},         # raw gain against the bandwidth
    {"heading_bandwidth": 0.5, "Kd_psi": 1.25e-7},
    {"heading_bandwidth": 0.01, "N_r": 300.0},           # the placed Kd would be negative
]


@pytest.fixture(scope="module")
def fmu(built):
    return built["fmus"]["autopilot_c.fmu"]


def python_refusal(params):
    """The Python model's refusal of the parameters given in table order (as an FMU holds
    them; the model checks its dict in the order given)."""
    in_table_order = {name: params[name] for name in python_autopilot.DEFAULT_PARAMETERS
                      if name in params}
    with pytest.raises(ValueError) as error:
        python_autopilot.AutopilotModel(in_table_order)
    return str(error.value)


@pytest.mark.parametrize("params", BAD_PARAMETERS, ids=repr)
def test_a_bad_parameter_is_refused_with_the_python_words(fmu, params):
    instance = Instance(fmu, "a")
    instance.set(params)
    instance.slave.setupExperiment(startTime=0.0)
    instance.slave.enterInitializationMode()
    instance.set(INPUTS)
    status = instance.raw("fmi2ExitInitializationMode")
    message = instance.messages()
    instance.free()
    assert status == FMI2_ERROR
    assert message == f"a: cannot initialise: {python_refusal(params)}"


@pytest.mark.parametrize("name, value", [("Kp_u", -1.0), ("T_max_h", 0.0), ("Kp_psi", 10.0)])
def test_a_tunable_parameter_set_between_steps_is_checked_with_the_others(fmu, name, value):
    """The Python model's set_parameter refuses the same value with the same words; Kp_psi
    is refused because heading_bandwidth is in use."""
    params = {"heading_bandwidth": 0.8}
    instance = Instance(fmu, "a")
    instance.start(params, INPUTS)
    model = python_autopilot.AutopilotModel(dict(params))
    with pytest.raises(ValueError) as error:
        model.set_parameter(name, value)
    assert instance.set_status({name: value}) == FMI2_ERROR
    assert instance.messages() == f"a: {error.value}"
    instance.free()


def test_the_fixed_internal_step_cannot_change_after_initialization(fmu):
    assert "dt" not in python_autopilot.TUNABLE_PARAMETERS
    instance = Instance(fmu, "a")
    instance.start({}, INPUTS)
    assert instance.set_status({"dt": 0.02}) == FMI2_ERROR
    assert "parameter dt is fixed" in instance.messages()
    instance.free()


def test_steps_and_a_retune_follow_the_python_model(fmu):
    """Open loop with inputs that saturate yaw and depth part of the time, every output and
    state bit for bit, a retune at step 100, a step shorter than 1e-9 dt (no sub-step)."""
    instance = Instance(fmu, "a")
    instance.start({}, INPUTS)
    model = python_autopilot.AutopilotModel({})
    model.start(dict(INPUTS))
    names = instance.outputs + instance.states
    for k in range(300):
        inputs = INPUTS | {"psi_d": 2.5 * math.sin(0.05 * k), "z_d": 8.0 * math.cos(0.03 * k),
                           "psi": 0.1 * k % 3.0, "r": 0.05 * math.cos(0.2 * k)}
        retune = {"Ki_psi": 50.0, "anti_windup": False} if k == 100 else {}
        h = 1e-13 if k == 200 else 0.07
        instance.set(inputs | retune)
        for parameter, value in retune.items():
            model.set_parameter(parameter, value)
        model.step(inputs, h)
        assert instance.step(0.07 * k, h) == FMI2_OK, instance.log
        python = [model.outputs[n] if n in model.outputs else model.states[n] for n in names]
        assert instance.get(names) == python, k
    instance.free()
