"""Property-based tests (hypothesis) of the model code behind the FMUs: for random parameters
in their documented ranges, random states and random held inputs, over a few communication
steps of random length, no exception, every output finite, every angle output wrapped to
(-pi, pi], every saturation respected, and the identities the interfaces document.

Ranges. Where the interface tables (fmus/*/auh_*_interface.py) give only a sign (> 0, >= 0)
the sampled span is stated next to each strategy; the combined limits the tables document
are kept (guidance: k_eso dt_internal < 2 and kappa dt_internal < 2, td_step <= dt_internal).
The vehicle's physical coefficients are its documented defaults (fmus/vehicle/README.md)
scaled by 1/5 to 5: a disk of 150 to 3750 kg, not a vehicle of 1 mg (which an explicit RK4 at
dt_max cannot integrate, and which test_robust_faults.py feeds to the master on purpose).

Headings (psi, psi_d, alpha, chi, heading_error, beta_r) are wrapped to (-pi, pi]; the
sideslips beta = atan2(v, u) of the plants are only inside their declared [-pi, pi]: atan2
gives -pi for v = -0.0 (or a negligible negative v) and u < 0, which hypothesis finds.
"""
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import auh_autopilot_model as autopilot_model
import auh_guidance_model as guidance_model
import auh_kinvehicle_model as kinvehicle_model
import auh_vehicle_model as vehicle_model

PI = math.pi
SETTINGS = settings(max_examples=150, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


def finite(low, high):
    return st.floats(low, high, allow_nan=False, allow_infinity=False)


def log_uniform(low, high):
    """Positive values spread evenly over the decades from low to high."""
    return finite(math.log10(low), math.log10(high)).map(lambda e: 10.0 ** e)


def assert_wrapped(outputs, names):
    for name in names:
        assert -PI < outputs[name] <= PI, (name, outputs[name])


def assert_within_declared_range(outputs, names):
    """[-pi, pi]: the min and max the interface declares for a sideslip atan2(v, u), which is
    -pi for v = -0.0 or a v too small to matter against u < 0 (not a heading: not wrapped)."""
    for name in names:
        assert -PI <= outputs[name] <= PI, (name, outputs[name])


def assert_all_finite(values: dict):
    bad = {name: value for name, value in values.items()
           if isinstance(value, float) and not math.isfinite(value)}
    assert not bad, bad


def steps(inputs_strategy, longest_s):
    """One to five communication steps: (h [s], the inputs held over it)."""
    return st.lists(st.tuples(finite(0.0, longest_s), inputs_strategy), min_size=1, max_size=5)


# --------------------------------------------------------------------------------------------
# Guidance
# --------------------------------------------------------------------------------------------

COORDINATE = finite(-100.0, 100.0)


def _number(value: float) -> str:
    return repr(float(value))


@st.composite
def paths(draw):
    """A path string of the grammar of auh_guidance_paths, with its geometry for checks."""
    kind = draw(st.sampled_from(["circle", "line", "waypoints", "lemniscate"]))
    if kind == "circle":
        cx, cy = draw(COORDINATE), draw(COORDINATE)
        radius = draw(finite(0.5, 100.0))
        sense = draw(st.sampled_from(["ccw", "cw"]))
        text = f"circle(cx={_number(cx)}, cy={_number(cy)}, R={_number(radius)}, dir={sense})"
        return text, ("circle", cx, cy, radius)
    if kind == "lemniscate":
        cx, cy, a = draw(COORDINATE), draw(COORDINATE), draw(finite(0.5, 50.0))
        return f"lemniscate({_number(cx)}, {_number(cy)}, a={_number(a)})", ("lemniscate",)
    count = 2 if kind == "line" else draw(st.integers(2, 6))
    points = [(draw(COORDINATE), draw(COORDINATE))]
    while len(points) < count:
        point = (draw(COORDINATE), draw(COORDINATE))
        if math.dist(point, points[-1]) >= 0.1:  # documented: consecutive points distinct
            points.append(point)
    if kind == "line":
        (x0, y0), (x1, y1) = points
        return (f"line({_number(x0)}, {_number(y0)}, {_number(x1)}, {_number(y1)})",
                ("line",))
    body = ", ".join(f"({_number(x)}, {_number(y)})" for x, y in points)
    return f"waypoints({body})", ("waypoints",)


@st.composite
def guidance_parameters(draw):
    dt_internal = draw(finite(0.001, 0.05))          # > 0 (table); 1 to 50 ms
    euler_limit = 2.0 / dt_internal                  # k dt_internal < 2 (table)
    td_step = draw(st.one_of(st.just(0.0), finite(0.1, 1.0).map(lambda f: f * dt_internal)))
    path_text, geometry = draw(paths())
    params = {
        "law": draw(st.integers(0, 4)),
        "path": path_text,
        "Delta": draw(log_uniform(0.1, 50.0)),       # > 0
        "kappa": draw(finite(0.0, 0.95)) * euler_limit,
        "l_alos": draw(finite(0.0, 1.0)),            # >= 0 (paper: 0.005, pool 0.2)
        "sigma_ilos": draw(finite(0.0, 2.0)),        # >= 0 (default 0.2)
        "k_eso": draw(finite(0.001, 0.95)) * euler_limit,
        "r_td": draw(log_uniform(0.1, 100.0)),       # > 0 (paper: 30)
        "h_td": draw(log_uniform(0.001, 1.0)),       # > 0 (paper: 0.05, pool 0.1)
        "beta_max": draw(finite(0.01, PI)),          # > 0 (paper: pi)
        "U_ref": draw(finite(0.0, 3.0)),             # >= 0 (paper: 0.5, pool 0.3)
        "z_ref": draw(finite(-10.0, 1500.0)),        # any (AUH rated to 1500 m)
        "w0": draw(finite(-10.0, 10.0)),
        "dt_internal": dt_internal,
        "eso_heading": draw(st.integers(0, 1)),
        "eso_min_denominator": draw(log_uniform(0.001, 1.0)),   # > 0 (default 0.05)
        "td_step": td_step,
    }
    return params, geometry


GUIDANCE_INPUTS = st.fixed_dictionaries({
    "x": finite(-200.0, 200.0), "y": finite(-200.0, 200.0),
    "psi": finite(-10.0, 10.0),                      # a heading input need not be wrapped
    "u": finite(-3.0, 3.0), "v": finite(-3.0, 3.0)})


def check_guidance_outputs(model, params, geometry, inputs):
    out = model.outputs
    assert_all_finite(out)
    assert_all_finite(model.states)
    assert_wrapped(out, ("psi_d", "alpha"))
    assert out["U_d"] == params["U_ref"] and out["z_d"] == params["z_ref"]
    if params["law"] == guidance_model.LOS:
        assert out["beta_hat"] == 0.0
    if params["law"] == guidance_model.IELOS:  # eq. 12: the saturated TD output is used
        beta_max = params["beta_max"]
        assert out["beta_hat"] == max(-beta_max, min(beta_max, out["beta_td"]))
    # the path-frame errors are a rotation of the offset from the path point (eq. 2)
    offset = math.hypot(inputs["x"] - out["x_p"], inputs["y"] - out["y_p"])
    assert math.hypot(out["x_e"], out["y_e"]) == pytest.approx(offset, rel=1e-9, abs=1e-9)
    if geometry[0] == "circle":
        _kind, cx, cy, radius = geometry
        assert math.hypot(out["x_p"] - cx, out["y_p"] - cy) == pytest.approx(radius, rel=1e-9)


@SETTINGS
@given(guidance_parameters(), GUIDANCE_INPUTS, steps(GUIDANCE_INPUTS, 0.5))
def test_guidance_outputs_are_finite_wrapped_and_saturated(parameters, start_inputs, run):
    params, geometry = parameters
    model = guidance_model.GuidanceModel(dict(params))
    model.start(start_inputs)
    check_guidance_outputs(model, params, geometry, start_inputs)
    for h, inputs in run:
        model.step(inputs, h)
        check_guidance_outputs(model, params, geometry, inputs)


# --------------------------------------------------------------------------------------------
# Vehicle (4-DOF maneuvering model)
# --------------------------------------------------------------------------------------------

_VEHICLE_COEFFICIENTS = ("mass", "Iz", "added_mass_surge_sway", "added_mass_heave",
                         "added_inertia_yaw", "damping_surge_sway_linear",
                         "damping_surge_sway_quadratic", "damping_heave_linear",
                         "damping_heave_quadratic", "damping_yaw_linear",
                         "damping_yaw_quadratic")
SCALE = log_uniform(0.2, 5.0)


@st.composite
def vehicle_parameters(draw):
    defaults = vehicle_model.DEFAULT_PARAMETERS
    params = {name: defaults[name] * draw(SCALE) for name in _VEHICLE_COEFFICIENTS}
    params.update({
        "x0": draw(COORDINATE), "y0": draw(COORDINATE), "z0": draw(finite(0.0, 1500.0)),
        "psi0": draw(finite(-10.0, 10.0)),
        "u0": draw(finite(-2.0, 2.0)), "v0": draw(finite(-2.0, 2.0)),
        "w0": draw(finite(-1.0, 1.0)), "r0": draw(finite(-1.5, 1.5)),
        "current_speed": draw(finite(0.0, 1.5)),     # >= 0; strong tidal current 1.5 m/s
        "current_direction": draw(finite(-10.0, 10.0)),
        "dt_max": draw(finite(0.001, 0.05)),         # > 0 (default 0.01, first estimates)
    })
    return params


# What the six propellers can realise (first estimates): 2 x 200 N surge, 4 x 200 N heave,
# 2 x 200 N x 0.6 m yaw.
VEHICLE_INPUTS = st.fixed_dictionaries({
    "tau_X": finite(-400.0, 400.0), "tau_Z": finite(-800.0, 800.0),
    "tau_N": finite(-240.0, 240.0)})


def check_vehicle_outputs(model):
    out = model.outputs
    assert_all_finite(out)
    assert_all_finite(model.states)
    assert_wrapped(out, ("psi", "chi"))
    assert_within_declared_range(out, ("beta",))
    assert out["U"] == pytest.approx(math.hypot(out["u"], out["v"]), rel=1e-12, abs=1e-15)
    assert out["U_r"] == pytest.approx(math.hypot(out["u_r"], out["v_r"]), rel=1e-12,
                                       abs=1e-15)
    assert out["w"] == out["w_r"]  # the current is horizontal


@SETTINGS
@given(vehicle_parameters(), steps(VEHICLE_INPUTS, 1.0))
def test_vehicle_outputs_are_finite_and_wrapped(params, run):
    model = vehicle_model.VehicleModel(dict(params))
    model.start({})
    check_vehicle_outputs(model)
    for h, inputs in run:
        model.step(inputs, h)
        check_vehicle_outputs(model)


# --------------------------------------------------------------------------------------------
# Kinematic vehicle (exact first-order lags: stable for any time constant)
# --------------------------------------------------------------------------------------------

TIME_CONSTANT = log_uniform(1e-4, 1e4)


@st.composite
def kinvehicle_parameters(draw):
    return {
        "x0": draw(COORDINATE), "y0": draw(COORDINATE), "z0": draw(finite(0.0, 1500.0)),
        "psi0": draw(finite(-10.0, 10.0)), "U0": draw(finite(0.0, 3.0)),
        "T_psi": draw(TIME_CONSTANT), "T_U": draw(TIME_CONSTANT), "T_z": draw(TIME_CONSTANT),
        "T_chi": draw(st.one_of(st.just(0.0), TIME_CONSTANT)),   # >= 0; 0: no sideslip
        "follow_z_d": draw(st.booleans()),
        "current_speed": draw(finite(0.0, 1.5)),
        "current_direction": draw(finite(-10.0, 10.0)),
        "dt_max": draw(finite(0.001, 0.1)),
    }


KINVEHICLE_INPUTS = st.fixed_dictionaries({
    "psi_d": finite(-10.0, 10.0), "U_d": finite(0.0, 3.0), "z_d": finite(0.0, 1500.0)})


def check_kinvehicle_outputs(model):
    out = model.outputs
    assert_all_finite(out)
    assert_all_finite(model.states)
    assert_wrapped(out, ("psi", "chi", "beta_r"))
    assert_within_declared_range(out, ("beta",))
    assert out["U"] >= 0.0
    assert out["U"] == pytest.approx(math.hypot(out["u"], out["v"]), rel=1e-12, abs=1e-15)


@SETTINGS
@given(kinvehicle_parameters(), KINVEHICLE_INPUTS, steps(KINVEHICLE_INPUTS, 2.0))
def test_kinematic_vehicle_is_stable_for_any_time_constant(params, start_inputs, run):
    model = kinvehicle_model.KinematicVehicleModel(dict(params))
    model.start(start_inputs)
    check_kinvehicle_outputs(model)
    for h, inputs in run:
        speed_before = model.outputs["U_r"]
        model.step(inputs, h)
        check_kinvehicle_outputs(model)
        # U_dot = (U_d - U)/T_U with U_d held: U moves monotonically from U towards U_d
        low, high = sorted((speed_before, inputs["U_d"]))
        assert low - 1e-12 <= model.outputs["U_r"] <= high + 1e-12


# --------------------------------------------------------------------------------------------
# Autopilot (control, yaw-first allocation, saturation)
# --------------------------------------------------------------------------------------------

@st.composite
def autopilot_parameters(draw):
    defaults = autopilot_model.DEFAULT_PARAMETERS
    params = {}
    for name, default in defaults.items():
        if isinstance(default, bool):
            params[name] = draw(st.booleans())
        elif name in ("arm_y",):
            params[name] = draw(finite(0.1, 2.0))    # > 0 (the first estimate: 0.6 m)
        elif name in ("T_max_h", "T_max_v"):
            params[name] = draw(finite(1.0, 1000.0))  # > 0 (the first estimate: 200 N)
        elif name == "dt":
            params[name] = draw(finite(0.001, 0.1))   # > 0 (default 0.01)
        else:
            params[name] = draw(finite(0.0, 10.0)) * default  # gains >= 0, up to 10 x
    return params


AUTOPILOT_INPUTS = st.fixed_dictionaries({
    "psi_d": finite(-10.0, 10.0), "psi": finite(-10.0, 10.0), "r": finite(-3.0, 3.0),
    "U_d": finite(0.0, 3.0), "u": finite(-3.0, 3.0), "z_d": finite(0.0, 1500.0),
    "z": finite(0.0, 1500.0), "w": finite(-2.0, 2.0), "r_d": finite(-1.0, 1.0)})


def check_autopilot_outputs(model, params):
    out = model.outputs
    assert_all_finite(out)
    assert_all_finite(model.states)
    assert_wrapped(out, ("heading_error",))
    horizontal_limit, vertical_limit = params["T_max_h"], params["T_max_v"]
    thrusts = [out[f"thrust_{i}"] for i in range(1, 7)]
    assert all(abs(t) <= horizontal_limit for t in thrusts[:2]), thrusts
    assert all(abs(t) <= vertical_limit for t in thrusts[2:]), thrusts
    # realized forces from the thrusts (README "Allocation")
    arm = params["arm_y"]
    assert out["tau_X"] == pytest.approx(thrusts[0] + thrusts[1], abs=1e-9)
    assert out["tau_N"] == pytest.approx(arm * (thrusts[0] - thrusts[1]), abs=1e-9)
    assert out["tau_Z"] == pytest.approx(sum(thrusts[2:]), abs=1e-9)
    # yaw before surge: a feasible yaw demand is realised whatever the surge demand
    yaw_capacity = 2.0 * arm * horizontal_limit
    demand = out["tau_N_demand"]
    tolerance = 1e-9 * (1.0 + abs(demand))
    if abs(demand) <= yaw_capacity:
        assert out["tau_N"] == pytest.approx(demand, abs=tolerance)
    else:
        assert abs(out["tau_N"]) == pytest.approx(yaw_capacity, rel=1e-12)


@SETTINGS
@given(autopilot_parameters(), AUTOPILOT_INPUTS, steps(AUTOPILOT_INPUTS, 1.0))
def test_autopilot_outputs_are_finite_and_saturations_respected(params, start_inputs, run):
    model = autopilot_model.AutopilotModel(dict(params))
    model.start(start_inputs)
    check_autopilot_outputs(model, params)
    for h, inputs in run:
        model.step(inputs, h)
        check_autopilot_outputs(model, params)
