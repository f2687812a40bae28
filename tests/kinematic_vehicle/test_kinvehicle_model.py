"""Kinematic vehicle against the analytic responses of its lags, the steady-turn sideslip of the
lag model, the vehicle model's small-angle sideslip, and its state handling and validation."""
import copy
import math

import pytest

import auh_kinvehicle_interface as ki
import auh_kinvehicle_model as km
import auh_vehicle_model as vm


def make(**params):
    model = km.KinematicVehicleModel(dict(params))
    return model


def test_heading_step_is_a_first_order_lag_and_course_the_cascaded_lag():
    """psi_d step of 1 rad from psi = chi = 0, constant input:
    psi(t) = 1 - e^{-t/Tp}; chi_dot = (psi - chi)/Tc gives
    chi(t) = 1 - (Tp e^{-t/Tp} - Tc e^{-t/Tc}) / (Tp - Tc)."""
    t_psi, t_chi = 2.0, 3.0
    model = make(T_psi=t_psi, T_chi=t_chi, U0=0.5)
    inputs = {"psi_d": 1.0, "U_d": 0.5}
    model.start(inputs)
    assert model.outputs["r"] == pytest.approx(1.0 / t_psi)
    for k in range(1, 101):
        model.step(inputs, 0.1)
        t = 0.1 * k
        psi = 1.0 - math.exp(-t / t_psi)
        chi = 1.0 - (t_psi * math.exp(-t / t_psi) - t_chi * math.exp(-t / t_chi)) / (t_psi - t_chi)
        assert model.outputs["psi"] == pytest.approx(psi, abs=1e-12)
        assert model.outputs["r"] == pytest.approx((1.0 - psi) / t_psi, abs=1e-12)
        assert model.outputs["beta"] == pytest.approx(chi - psi, abs=1e-12)


def test_equal_time_constants_and_very_fast_lags():
    """T_psi = T_chi = T: chi(t) = 1 - (1 + t/T) e^{-t/T} (the double pole). A lag far faster
    than the sub-step (T = 1e-4 s against 0.01 s) settles within one step instead of
    diverging."""
    model = make(T_psi=2.0, T_chi=2.0)
    inputs = {"psi_d": 1.0, "U_d": 0.0}
    model.start(inputs)
    for k in range(1, 61):
        model.step(inputs, 0.1)
        t = 0.1 * k
        chi = 1.0 - (1.0 + t / 2.0) * math.exp(-t / 2.0)
        assert model.states["state_chi_unwrapped"] == pytest.approx(chi, abs=1e-12)
    fast = make(T_psi=1e-4, T_chi=1e-4, T_U=1e-4, U0=0.0)
    fast.start({"psi_d": 2.0, "U_d": 0.4})
    fast.step({"psi_d": 2.0, "U_d": 0.4}, 0.01)
    assert fast.outputs["psi"] == pytest.approx(2.0, abs=1e-12)
    assert fast.outputs["U"] == pytest.approx(0.4, abs=1e-12)
    assert abs(fast.outputs["beta"]) < 1e-12


def test_heading_change_across_pi_turns_the_short_way():
    """psi = 179 deg, psi_d = -179 deg: the heading turns +2 deg through 180 deg, not -358."""
    model = make(psi0=math.radians(179.0))
    inputs = {"psi_d": math.radians(-179.0), "U_d": 0.0}
    model.start(inputs)
    assert model.outputs["r"] > 0.0
    previous = model.states["state_psi_unwrapped"]
    for _ in range(300):
        model.step(inputs, 0.1)
        unwrapped = model.states["state_psi_unwrapped"]
        assert previous <= unwrapped <= math.radians(181.0) + 1e-12
        assert abs(model.outputs["psi"]) >= math.radians(179.0) - 1e-12
        previous = unwrapped
    assert model.outputs["psi"] == pytest.approx(math.radians(-179.0), abs=1e-5)


def test_steady_turn_sideslip_is_minus_r_times_T_chi():
    """psi_d ramps at rate r: in the steady turn psi_dot = chi_dot = r, so wrap(psi - chi) =
    r T_chi, i.e. beta = chi - psi = -r T_chi (no small-angle approximation in the lag model).
    The held psi_d differs from the ramp by at most r h, and each unit-gain lag passes at most
    that on, so beta is within 2 r h of the ideal value."""
    rate, t_chi, h = 0.2, 2.7, 0.005
    model = make(T_psi=1.0, T_chi=t_chi, U0=0.5)
    model.start({"psi_d": 0.0, "U_d": 0.5})
    for k in range(8000):                       # 40 s: > 10 time constants of both lags
        model.step({"psi_d": rate * k * h, "U_d": 0.5}, h)
    assert model.outputs["beta"] == pytest.approx(-rate * t_chi, abs=2.0 * rate * h)
    assert model.outputs["beta"] < 0.0          # same sign as the vehicle's: r > 0 -> beta < 0
    assert model.outputs["U"] == pytest.approx(0.5, rel=1e-12)


@pytest.mark.parametrize("t_chi", [0.0, 1e-3])
def test_no_sideslip_dynamics_gives_no_sideslip(t_chi):
    rate, h = 0.2, 0.01
    model = make(T_psi=1.0, T_chi=t_chi, U0=0.5)
    model.start({"psi_d": 0.0, "U_d": 0.5})
    worst = 0.0
    for k in range(3000):
        model.step({"psi_d": rate * k * h, "U_d": 0.5}, h)
        worst = max(worst, abs(model.outputs["beta"]))
    if t_chi == 0.0:
        assert worst == 0.0
    else:   # |beta| <= max|r| T_chi, |r| <= (rate h + lag)/T_psi bounded by 0.21 rad/s here
        assert worst <= 0.21 * t_chi


def test_lag_sideslip_matches_vehicle_small_angle_sideslip():
    """The vehicle's steady turn has tan(beta) = -m11 r / (d1 + d2 U) = -r T_chi(U) with
    T_chi(U) = m11 / (d1 + d2 U); the lag model's -r T_chi agrees to O((r T_chi)^3)."""
    vehicle = vm.VehicleModel({})
    vehicle.start({})
    forces = {"tau_X": 150.0, "tau_Z": 0.0, "tau_N": 3.0}
    for _ in range(200):
        vehicle.step(forces, 1.0)
    o = vehicle.outputs
    p = vehicle.params
    t_chi = (p["mass"] + p["added_mass_surge_sway"]) / (
        p["damping_surge_sway_linear"] + p["damping_surge_sway_quadratic"] * o["U"])
    lag_beta = -o["r"] * t_chi
    assert abs(lag_beta) > 0.05                          # a real turn, not a trivial zero
    assert abs(o["beta"] - lag_beta) <= abs(lag_beta) ** 3 / 3.0 * 1.05


def test_default_time_constants_follow_from_the_vehicle_coefficients():
    d = vm.DEFAULT_PARAMETERS
    m11 = d["mass"] + d["added_mass_surge_sway"]
    m33 = d["mass"] + d["added_mass_heave"]
    k = km.DEFAULT_PARAMETERS
    speed = 0.5
    assert k["T_chi"] == pytest.approx(m11 / (d["damping_surge_sway_linear"]
                                             + d["damping_surge_sway_quadratic"] * speed), rel=1e-5)
    assert k["T_U"] == pytest.approx(m11 / (d["damping_surge_sway_linear"]
                                           + 2.0 * d["damping_surge_sway_quadratic"] * speed),
                                     rel=1e-5)
    assert k["T_z"] == pytest.approx(m33 / (d["damping_heave_linear"]
                                           + 2.0 * d["damping_heave_quadratic"] * 0.1), rel=1e-5)
    # heading: pi / T_psi does not exceed the steady yaw rate at full torque 240 N.m
    r_max = (-d["damping_yaw_linear"] + math.sqrt(d["damping_yaw_linear"] ** 2 + 4.0
             * d["damping_yaw_quadratic"] * 240.0)) / (2.0 * d["damping_yaw_quadratic"])
    assert math.pi / k["T_psi"] <= r_max


def test_speed_and_depth_lags():
    t_u, t_z = 1.5, 4.0
    model = make(T_U=t_u, T_z=t_z, follow_z_d=True, z0=3.0)
    inputs = {"psi_d": 0.0, "U_d": 0.3, "z_d": 4.0}
    model.start(inputs)
    for k in range(1, 51):
        model.step(inputs, 0.2)
        t = 0.2 * k
        assert model.outputs["U"] == pytest.approx(0.3 * (1.0 - math.exp(-t / t_u)), abs=1e-10)
        depth = 4.0 - math.exp(-t / t_z)
        assert model.outputs["z"] == pytest.approx(depth, abs=1e-10)
        assert model.outputs["w"] == pytest.approx((4.0 - depth) / t_z, abs=1e-10)
        assert model.outputs["x"] == pytest.approx(
            0.3 * (t - t_u * (1.0 - math.exp(-t / t_u))), abs=1e-10)
    fixed_depth = make(z0=3.0)
    fixed_depth.start(inputs)
    fixed_depth.step(inputs, 5.0)
    assert fixed_depth.outputs["z"] == 3.0 and fixed_depth.outputs["w"] == 0.0


def test_current_adds_to_the_velocity_over_ground():
    speed, direction, psi = 0.2, 2.5, 0.4
    model = make(current_speed=speed, current_direction=direction, psi0=psi, U0=0.0)
    inputs = {"psi_d": psi, "U_d": 0.0}
    model.start(inputs)
    model.step(inputs, 10.0)
    o = model.outputs
    assert o["x"] == pytest.approx(10.0 * speed * math.cos(direction), abs=1e-12)
    assert o["y"] == pytest.approx(10.0 * speed * math.sin(direction), abs=1e-12)
    assert o["u"] == pytest.approx(speed * math.cos(direction - psi), abs=1e-14)
    assert o["v"] == pytest.approx(speed * math.sin(direction - psi), abs=1e-14)
    assert o["chi"] == pytest.approx(direction, abs=1e-12)
    assert o["beta_r"] == 0.0 and o["U_r"] == 0.0


LIVELY = dict(U0=0.4, psi0=3.0, T_psi=1.3, T_chi=2.0, current_speed=0.1, current_direction=1.0)
LIVELY_INPUTS = {"psi_d": -2.9, "U_d": 0.6}


def test_one_long_step_equals_five_short_ones_and_restore_is_exact():
    long_step = make(**LIVELY)
    long_step.start(LIVELY_INPUTS)
    long_step.step(LIVELY_INPUTS, 0.05)
    short = make(**LIVELY)
    short.start(LIVELY_INPUTS)
    for _ in range(5):
        short.step(LIVELY_INPUTS, 0.01)
    for name in km.STATE_NAMES:
        assert long_step.states[name] == pytest.approx(short.states[name], abs=1e-12)
    saved = copy.deepcopy(short.states), copy.deepcopy(short.outputs)
    expected = []
    for _ in range(20):
        short.step(LIVELY_INPUTS, 0.1)
        expected.append(dict(short.outputs))
    restored = make(**LIVELY)
    restored.start(LIVELY_INPUTS)
    restored.states.update(saved[0])
    restored.outputs.update(saved[1])
    for outputs in expected:
        restored.step(LIVELY_INPUTS, 0.1)
        assert restored.outputs == outputs


def test_fourth_order_convergence_of_the_position():
    """The lags are exact; x, y by Simpson's rule: error ratio ~ 2^4 per halving of dt."""
    def final(dt):
        model = make(**dict(LIVELY, dt_max=dt))
        model.start(LIVELY_INPUTS)
        model.step(LIVELY_INPUTS, 4.0)
        return [model.states[name] for name in km.STATE_NAMES]
    reference = final(0.004)
    errors = [max(abs(a - b) for a, b in zip(final(dt), reference)) for dt in (0.4, 0.2)]
    assert 12.0 < errors[0] / errors[1] < 20.0, errors


BAD_VALUES = [("T_psi", 0.0), ("T_psi", -1.0), ("T_U", 0.0), ("T_z", -2.0), ("T_chi", -0.1),
              ("dt_max", 0.0), ("current_speed", -0.2), ("follow_z_d", 2), ("U0", "fast")] + [
    (name, value) for name, default in km.DEFAULT_PARAMETERS.items()
    if not isinstance(default, bool) for value in (math.nan, math.inf)]


@pytest.mark.parametrize("name, value", BAD_VALUES)
def test_bad_parameter_raises_naming_it(name, value):
    with pytest.raises(ValueError) as error:
        km.KinematicVehicleModel({name: value})
    assert f"parameter {name} = {value!r}" in str(error.value)


def test_set_parameter_and_step_checks():
    model = make()
    model.start({"psi_d": 0.0, "U_d": 0.0})
    model.set_parameter("current_speed", 0.3)
    assert model.params["current_speed"] == 0.3
    with pytest.raises(ValueError, match="parameter T_psi = 1.0: fixed"):
        model.set_parameter("T_psi", 1.0)
    with pytest.raises(ValueError, match="h = nan"):
        model.step({"psi_d": 0.0, "U_d": 0.0}, math.nan)


def test_interface_table_covers_the_model():
    variables = {v.name: v for v in ki.VARIABLES}
    assert len(variables) == len(ki.VARIABLES)
    by_causality = lambda c: {v.name for v in ki.VARIABLES if v.causality == c}
    assert by_causality("parameter") == set(km.DEFAULT_PARAMETERS)
    assert by_causality("input") == set(km.INPUT_NAMES)
    assert by_causality("output") == set(km.OUTPUT_NAMES)
    assert by_causality("local") == set(km.STATE_NAMES)
    for name, default in km.DEFAULT_PARAMETERS.items():
        assert variables[name].start == default
        assert variables[name].type == ("Boolean" if isinstance(default, bool) else "Real")
        km.check_parameter(name, default)                   # every default is accepted
    assert set(km.TUNABLE_PARAMETERS) == {"current_speed", "current_direction"}
    assert {"x", "y", "z", "psi", "u", "v", "w", "r", "U", "beta"} <= set(km.OUTPUT_NAMES)
    assert set(ki.INITIAL_DEPENDENCIES) == set(km.OUTPUT_NAMES)
    for deps in ki.INITIAL_DEPENDENCIES.values():
        assert set(deps) <= set(km.INPUT_NAMES)
    # the vehicle and the kinematic vehicle are interchangeable plants for the guidance
    vehicle_outputs = {v.name for v in __import__("auh_vehicle_interface").VARIABLES
                       if v.causality == "output"}
    assert {"x", "y", "z", "psi", "u", "v", "w", "r", "U", "beta", "chi"} <= vehicle_outputs
