"""Integration and state handling of the vehicle model: RK4 order, sub-stepping, exact restore,
heading wrap, parameter validation and the interface table."""
import copy
import math

import pytest

import auh_vehicle_interface as vi
import auh_vehicle_model as vm

FORCES = {"tau_X": 150.0, "tau_Z": 40.0, "tau_N": 60.0}
LIVELY_START = dict(u0=1.0, v0=-0.6, w0=0.3, r0=1.2, current_speed=0.25, current_direction=0.8)


def run(params, h, steps, forces=FORCES):
    model = vm.VehicleModel(dict(params))
    model.start({})
    for _ in range(steps):
        model.step(forces, h)
    return model


def state_vector(model):
    return [model.states[name] for name in vm.STATE_NAMES]


def test_rk4_error_falls_sixteen_fold_per_halving():
    """Global error of a 4th-order method ~ dt^4: halving dt divides it by 2^4 = 16. The
    reference uses a step 50 times finer (its own error is ~6e6 times smaller). Large steps
    (0.2, 0.1 s) keep the error well above rounding."""
    duration = 4.0

    def final_state(dt):
        model = run(dict(LIVELY_START, dt_max=dt), duration, 1)
        return state_vector(model)

    reference = final_state(0.002)
    errors = []
    for dt in (0.2, 0.1):
        errors.append(max(abs(a - b) for a, b in zip(final_state(dt), reference)))
    ratio = errors[0] / errors[1]
    assert 12.0 < ratio < 20.0, (errors, ratio)
    assert errors[1] > 1e-9     # well above rounding: the ratio measures truncation error


def test_substep_count_rule():
    assert vm.substep_count(0.05, 0.01) == 5
    assert vm.substep_count(0.1, 0.01) == 10          # 0.1/0.01 = 10.000000000000002
    assert vm.substep_count(0.015, 0.01) == 2
    assert vm.substep_count(1e-12, 0.01) == 0          # below 1e-9 dt_max: the model takes one


def test_a_step_shorter_than_the_rounding_still_integrates():
    model = vm.VehicleModel({"u0": 0.5})
    model.start({})
    model.step(FORCES, 1e-12)
    assert model.states["state_x"] == pytest.approx(0.5e-12, rel=1e-6)


def test_one_long_step_equals_five_short_ones():
    long_step = run(LIVELY_START, 0.05, 1)
    short_steps = run(LIVELY_START, 0.01, 5)
    for a, b in zip(state_vector(long_step), state_vector(short_steps)):
        assert a == pytest.approx(b, abs=1e-12)
    for name in vm.OUTPUT_NAMES:
        assert long_step.outputs[name] == pytest.approx(short_steps.outputs[name], abs=1e-12)


def test_restored_state_continues_bit_for_bit():
    original = run(LIVELY_START, 0.1, 30)
    saved_states = copy.deepcopy(original.states)
    saved_outputs = copy.deepcopy(original.outputs)
    continued = []
    for _ in range(20):
        original.step(FORCES, 0.1)
        continued.append(dict(original.outputs))
    restored = vm.VehicleModel(dict(LIVELY_START))
    restored.start({})
    restored.states.update(saved_states)
    restored.outputs.update(saved_outputs)
    for expected in continued:
        restored.step(FORCES, 0.1)
        assert restored.outputs == expected          # exact equality, every output


def test_heading_wraps_while_position_stays_continuous():
    """A spinning, moving vehicle: psi stays in (-pi, pi] and jumps by 2 pi at the wrap, while
    x and y move by no more than U h per step."""
    model = vm.VehicleModel({})
    model.start({})
    h = 0.1
    wraps = 0
    previous = dict(model.outputs)
    for _ in range(400):
        model.step({"tau_X": 150.0, "tau_Z": 0.0, "tau_N": 120.0}, h)
        o = model.outputs
        assert -math.pi < o["psi"] <= math.pi
        if abs(o["psi"] - previous["psi"]) > math.pi:
            wraps += 1
            assert abs(o["psi"] - previous["psi"]) == pytest.approx(2.0 * math.pi, abs=0.2)
        bound = 1.01 * h * max(o["U"], previous["U"])
        assert math.hypot(o["x"] - previous["x"], o["y"] - previous["y"]) <= bound
        previous = dict(o)
    assert wraps >= 5
    assert model.states["state_psi_unwrapped"] > 5 * 2.0 * math.pi


def test_wrap_to_pi_range():
    assert vm.wrap_to_pi(math.pi) == math.pi
    assert vm.wrap_to_pi(-math.pi) == math.pi
    assert vm.wrap_to_pi(3.0 * math.pi / 2.0) == pytest.approx(-math.pi / 2.0)
    assert vm.wrap_to_pi(-7.0) == pytest.approx(-7.0 + 2.0 * math.pi)


def test_sideslip_is_zero_at_rest_and_over_ground():
    model = vm.VehicleModel({"psi0": 1.0})
    model.start({})
    assert model.outputs["U"] == 0.0 and model.outputs["beta"] == 0.0
    assert model.outputs["chi"] == pytest.approx(1.0)
    drifting = vm.VehicleModel({"psi0": 0.0, "current_speed": 0.2,
                                "current_direction": math.pi / 2.0})
    drifting.start({})       # at rest over ground: the current does not show in u, v
    assert drifting.outputs["U"] == 0.0 and drifting.outputs["beta"] == 0.0
    assert drifting.outputs["v_r"] == pytest.approx(-0.2)


def test_current_change_keeps_velocity_through_water():
    model = run(LIVELY_START, 0.1, 10)
    relative = (model.states["state_u_r"], model.states["state_v_r"])
    model.set_parameter("current_speed", 0.0)
    model.step(FORCES, 0.0)
    assert (model.states["state_u_r"], model.states["state_v_r"]) == relative
    assert model.outputs["u"] == model.outputs["u_r"]


BAD_VALUES = [
    ("mass", 0.0), ("mass", -750.0), ("Iz", 0.0), ("Iz", -1.0), ("dt_max", 0.0),
    ("dt_max", -0.01), ("current_speed", -0.1), ("added_mass_surge_sway", -1.0),
    ("added_mass_heave", -1.0), ("added_inertia_yaw", -1.0),
    ("damping_surge_sway_linear", -1.0), ("damping_surge_sway_quadratic", -1.0),
    ("damping_heave_linear", -1.0), ("damping_heave_quadratic", -1.0),
    ("damping_yaw_linear", -1.0), ("damping_yaw_quadratic", -1.0), ("x0", "north"),
] + [(name, value) for name in vm.DEFAULT_PARAMETERS
     for value in (math.nan, math.inf, -math.inf)]


@pytest.mark.parametrize("name, value", BAD_VALUES)
def test_bad_parameter_raises_naming_it(name, value):
    with pytest.raises(ValueError) as error:
        vm.VehicleModel({name: value})
    assert f"parameter {name} = {value!r}" in str(error.value)


def test_bad_values_caught_at_start_and_set_parameter():
    model = vm.VehicleModel({})
    model.params["mass"] = -1.0        # written by a host between instantiate and initialize
    with pytest.raises(ValueError, match="parameter mass = -1.0"):
        model.start({})
    model = vm.VehicleModel({})
    model.start({})
    with pytest.raises(ValueError, match="parameter current_speed = -0.5"):
        model.set_parameter("current_speed", -0.5)
    with pytest.raises(ValueError, match="parameter mass = 800.0: fixed"):
        model.set_parameter("mass", 800.0)
    with pytest.raises(ValueError, match="parameter wingspan"):
        vm.VehicleModel({"wingspan": 1.0})
    with pytest.raises(ValueError, match="h = -0.1"):
        model.step(FORCES, -0.1)


def test_interface_table_covers_the_model():
    variables = {v.name: v for v in vi.VARIABLES}
    assert len(variables) == len(vi.VARIABLES)                    # unique names
    for variable in vi.VARIABLES:
        assert variable.type in ("Real", "Integer", "Boolean", "String")
    by_causality = lambda c: {v.name for v in vi.VARIABLES if v.causality == c}
    assert by_causality("parameter") == set(vm.DEFAULT_PARAMETERS)
    assert by_causality("input") == set(vm.INPUT_NAMES)
    assert by_causality("output") == set(vm.OUTPUT_NAMES)
    assert by_causality("local") == set(vm.STATE_NAMES)
    assert set(vm.TUNABLE_PARAMETERS) == {"current_speed", "current_direction"}
    for name, default in vm.DEFAULT_PARAMETERS.items():
        assert variables[name].start == default
        vm.check_parameter(name, default)                         # every default is accepted
    # the outputs of the connector contract
    spec_outputs = {"x", "y", "z", "psi", "u", "v", "w", "r", "U", "beta"}
    assert spec_outputs <= set(vm.OUTPUT_NAMES)
    assert {"tau_X", "tau_Z", "tau_N"} == set(vm.INPUT_NAMES)
    assert set(vi.INITIAL_DEPENDENCIES) == set(vm.OUTPUT_NAMES)
    assert all(deps == () for deps in vi.INITIAL_DEPENDENCIES.values())
    model = vm.VehicleModel({})
    model.start({})
    assert set(model.states) == set(vm.STATE_NAMES)
    assert set(model.outputs) == set(vm.OUTPUT_NAMES)


def test_sideslip_stays_in_the_half_open_range_for_a_signed_zero_sway():
    # backwards with sway -0.0: atan2(-0.0, -0.5) is -pi, outside (-pi, pi]; the model wraps it
    model = vm.VehicleModel({"current_speed": 0.0, "current_direction": -1.0})
    model.start({})
    model.states["state_u_r"], model.states["state_v_r"] = -0.5, -0.0
    model._update_outputs()
    assert math.copysign(1.0, model.outputs["v"]) == -1.0       # the signed zero reached v
    assert model.outputs["beta"] == math.pi
