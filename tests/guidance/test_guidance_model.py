"""GuidanceModel API: start values, parameter validation, sub-stepping, state restore, and the
consistency of the interface table with the model."""
import math
import re

import pytest

import auh_guidance_interface as interface
import auh_guidance_laws as laws
from auh_guidance_laws import GuidanceLaw
from auh_guidance_model import ALOS, ELOS, IELOS, ILOS, LOS, GuidanceModel

PAPER_START = {"x": 0.0, "y": 0.0, "psi": 0.0, "u": 0.5, "v": 0.0}
PARAMETERS = [v for v in interface.VARIABLES if v.causality == "parameter"]
REAL_PARAMETERS = [v.name for v in PARAMETERS if v.type == "Real"]
TUNABLE = [v.name for v in PARAMETERS if v.variability == "tunable"]


def drive(model, steps, step_size, t0=0.0):
    """Feed a moving, side-slipping vehicle (inputs depend on time only) for `steps` steps."""
    for index in range(steps):
        t = t0 + index * step_size
        model.step({"x": 0.4 * t, "y": 1.0 + 0.2 * math.sin(t), "psi": 0.3 * math.cos(0.5 * t),
                    "u": 0.5, "v": 0.1 * math.sin(0.3 * t)}, step_size)


# ------------------------------------------------------------------ start


PAPER_LAWS = [law for law in GuidanceLaw if law != GuidanceLaw.COLOS]


@pytest.mark.parametrize("law", PAPER_LAWS)
def test_start_at_the_papers_initial_condition(law):
    """(0,0) at the centre of the R = 10 ccw circle, w0 = 0: x_e = 0, y_e = 10, alpha = pi/2,
    path point (10, 0); every sideslip estimate is 0, so psi_d = pi/2 + atan(-10/2) for all laws;
    p(0) = -k y_e(0) so that g_hat(0) = 0 (fmus/guidance/README.md)."""
    model = GuidanceModel({"law": law, "k_eso": 2.0, "Delta": 2.0})   # the paper's case 6
    model.start(PAPER_START)
    out = model.outputs
    assert out["y_e"] == pytest.approx(10.0, abs=1e-14) and out["x_e"] == pytest.approx(0.0, abs=1e-14)
    assert out["alpha"] == pytest.approx(math.pi / 2, abs=1e-15)
    assert (out["x_p"], out["y_p"], out["w_path"]) == (10.0, 0.0, 0.0)
    assert out["psi_d"] == pytest.approx(math.pi / 2 + math.atan(-5.0), abs=1e-15)
    assert out["beta_hat"] == 0.0 and out["g_hat"] == 0.0 and out["beta_eso"] == 0.0
    assert (out["U_d"], out["z_d"]) == (0.5, 0.0)
    assert model.states["p_eso"] == pytest.approx(-20.0, abs=1e-13)
    assert (model.states["td_v1"], model.states["td_v2"]) == (0.0, 0.0)
    # u_p = U cos(psi_d - alpha) + kappa x_e = 0.5 cos(atan(-5)) = 0.5 / sqrt(26).
    assert out["u_p"] == pytest.approx(0.5 / math.sqrt(26.0), rel=1e-14)


def test_pass_through_set_points_and_w0():
    model = GuidanceModel({"U_ref": 0.3, "z_ref": 4.0, "w0": 1.0, "path": "circle(R=5)"})
    model.start(PAPER_START)
    assert (model.outputs["U_d"], model.outputs["z_d"]) == (0.3, 4.0)
    assert model.outputs["x_p"] == pytest.approx(5.0 * math.cos(1.0), abs=1e-14)
    model.set_parameter("U_ref", 0.7)
    drive(model, 1, 0.05)
    assert model.outputs["U_d"] == 0.7


@pytest.mark.parametrize("law", list(GuidanceLaw))
@pytest.mark.parametrize("eso_heading", [0, 1])
def test_initial_outputs_depend_only_on_the_declared_inputs(law, eso_heading):
    """INITIAL_DEPENDENCIES: changing an input not listed for an output leaves it unchanged."""
    params = {"law": law, "eso_heading": eso_heading, "path": "lemniscate(cx=1, cy=-2, a=8)", "w0": 0.7}
    base = {"x": 3.0, "y": -1.0, "psi": 2.0, "u": 0.4, "v": -0.2}
    reference = GuidanceModel(params)
    reference.start(base)
    changed_any = set()
    for name in interface.INITIAL_DEPENDENCIES:
        assert name in reference.outputs
    for input_name in base:
        other = GuidanceModel(params)
        other.start(dict(base, **{input_name: base[input_name] + 0.7}))
        for output, dependencies in interface.INITIAL_DEPENDENCIES.items():
            if input_name not in dependencies:
                assert other.outputs[output] == reference.outputs[output], (output, input_name)
            elif other.outputs[output] != reference.outputs[output]:
                changed_any.add((output, input_name))
    # COLOS's u_p = max(0, V.t + kappa x_e) is 0 here (the vehicle moves against the path);
    # its psi_d depends on the velocity instead.
    expected = ("psi_d", "u") if law == GuidanceLaw.COLOS else ("u_p", "u")
    assert {("psi_d", "x"), ("y_e", "y"), expected} <= changed_any


# ------------------------------------------------------------------ validation

BAD_VALUES = [
    ("Delta", 0.0), ("Delta", -1.0), ("k_eso", 0.0), ("k_eso", -2.0), ("kappa", -0.1),
    ("l_alos", -0.005), ("sigma_ilos", -0.2), ("r_td", 0.0), ("r_td", -30.0), ("h_td", 0.0),
    ("h_td", -0.05), ("beta_max", 0.0), ("beta_max", -1.0), ("dt_internal", 0.0),
    ("dt_internal", -0.01), ("U_ref", -0.5), ("eso_min_denominator", 0.0), ("td_step", -0.01),
    ("td_step", 0.02),        # > the default dt_internal = 0.005
    ("k_eso", 400.0),         # k_eso * dt_internal = 2 at the default 0.005 s: explicit Euler unstable
    ("kappa", 500.0),
    ("law", 6), ("law", -1), ("law", 2.5), ("law", True), ("law", "4"),
    ("eso_heading", 2), ("eso_heading", -1),
    ("Delta", "2"), ("Delta", None), ("Delta", True),
] + [(name, bad) for name in REAL_PARAMETERS for bad in (math.nan, math.inf, -math.inf)]


@pytest.mark.parametrize("name, value", BAD_VALUES)
def test_bad_parameter_raises_value_error_naming_it(name, value):
    with pytest.raises(ValueError) as caught:
        GuidanceModel({name: value})
    assert str(caught.value).startswith(f"parameter {name} = {value!r}: ")


@pytest.mark.parametrize("name, value, fragment", [
    ("Delta", -1.0, "parameter Delta = -1.0: must be > 0.0"),
    ("kappa", -0.1, "parameter kappa = -0.1: must be >= 0.0"),
    ("law", 7, "parameter law = 7: must be one of 0, 1, 2, 3, 4, 5"),
    ("h_td", math.nan, "parameter h_td = nan: must be finite"),
])
def test_messages_read_well(name, value, fragment):
    with pytest.raises(ValueError, match="^" + re.escape(fragment)):
        GuidanceModel({name: value})


def test_bad_path_strings_raise_naming_path():
    for text in ("circel(R=10)", "circle(R=0)", "waypoints((1,1))", "line(0,0,1,1", "circle(R=-3)"):
        with pytest.raises(ValueError, match="^" + re.escape(f"parameter path = {text!r}: ")):
            GuidanceModel({"path": text})


def test_unknown_parameter_name_is_refused():
    with pytest.raises(ValueError, match=r"^parameter Delta_typo = 2\.0: unknown parameter"):
        GuidanceModel({"Delta_typo": 2.0})


@pytest.mark.parametrize("k_eso, dt_internal", [(150.0, 0.01), (300.0, 0.005)])
def test_dt_internal_can_be_raised_for_large_gains(k_eso, dt_internal):
    """Explicit Euler on the ESO is stable for k_eso dt_internal < 2: a gain far above the
    paper's runs at a step that keeps k dt = 1.5 (error factor |1 - k dt| = 0.5 per step) and
    its estimate agrees with a run at a quarter of the step; twice the step (k dt = 3) is
    refused, naming the gain."""
    estimates = []
    for step in (dt_internal, dt_internal / 4.0):
        # the ESO on psi_d as printed (the default before the recommendation): the Euler
        # limit does not depend on the heading, but this drive excites psi_d's ESO
        model = GuidanceModel({"law": ELOS, "k_eso": k_eso, "dt_internal": step,
                               "eso_heading": 0, "Delta": 2.0})
        assert (model.k_eso, model.dt_internal) == (k_eso, step)
        model.start(PAPER_START)
        drive(model, 200, 0.05)
        assert all(math.isfinite(value) for value in model.outputs.values())
        estimates.append(model.outputs["g_hat"])
    assert abs(estimates[0]) > 0.1  # a disturbance is being estimated
    assert estimates[0] == pytest.approx(estimates[1], rel=1e-2)
    with pytest.raises(ValueError, match=rf"^parameter k_eso = {k_eso!r}: k_eso \* dt_internal "
                                         r"must be < 2\.0"):
        GuidanceModel({"law": ELOS, "k_eso": k_eso, "dt_internal": 2.0 * dt_internal})


@pytest.mark.parametrize("name", TUNABLE)
def test_tunable_parameters_are_checked_on_set(name):
    model = GuidanceModel({})
    model.start(PAPER_START)
    good = interface_start(name) * 1.5 + (0.1 if name == "z_ref" else 0.0)
    model.set_parameter(name, good)
    assert model.params[name] == good
    bad = math.nan
    with pytest.raises(ValueError, match=rf"^parameter {name} = nan"):
        model.set_parameter(name, bad)
    assert model.params[name] == good  # a refused value changes nothing


def interface_start(name):
    return next(v.start for v in interface.VARIABLES if v.name == name)


@pytest.mark.parametrize("name, value", [("law", LOS), ("path", "circle(R=5)"), ("dt_internal", 0.02),
                                         ("w0", 1.0), ("eso_heading", 1), ("td_step", 0.005)])
def test_fixed_parameters_cannot_be_set(name, value):
    model = GuidanceModel({})
    with pytest.raises(ValueError, match=rf"^parameter {name} = .*fixed"):
        model.set_parameter(name, value)


def interface_default(name):
    return next(v.start for v in interface.VARIABLES if v.name == name)


def test_set_parameter_checks_the_euler_limit_with_the_current_step():
    model = GuidanceModel({"dt_internal": 0.05})
    with pytest.raises(ValueError, match=r"^parameter k_eso = 40\.0: k_eso \* dt_internal"):
        model.set_parameter("k_eso", 40.0)
    assert model.k_eso == interface_default("k_eso")   # the refused value is not kept


def test_negative_step_is_refused():
    model = GuidanceModel({})
    model.start(PAPER_START)
    with pytest.raises(ValueError, match="step size"):
        model.step(PAPER_START, -0.01)


# ------------------------------------------------------------------ sub-stepping and restore

SCENARIOS = [
    {"law": IELOS},
    {"law": IELOS, "eso_heading": 1, "k_eso": 10.0, "td_step": 0.0025},
    {"law": ELOS},
    {"law": ELOS, "eso_heading": 1},
    {"law": ILOS, "path": "waypoints((0,0), (3,0), (3,4), (-2,6))"},
    {"law": ALOS, "path": "lemniscate(a=6)", "l_alos": 0.1},
    {"law": LOS, "path": "line(0, 1, 5, 2)"},
]


@pytest.mark.parametrize("params", SCENARIOS)
def test_one_step_of_0_05_equals_five_steps_of_0_01(params):
    """n = ceil(h/dt_internal - 1e-9): h = 0.05 with the default dt_internal = 0.005 is ten
    sub-steps of 0.005 s, exactly what five communication steps of 0.01 s (two sub-steps each)
    with the same held inputs do."""
    inputs = {"x": 1.0, "y": 2.0, "psi": 0.4, "u": 0.5, "v": 0.15}
    coarse, fine = GuidanceModel(dict(params)), GuidanceModel(dict(params))
    coarse.start(inputs)
    fine.start(inputs)
    for _ in range(40):
        inputs = dict(inputs, x=inputs["x"] + 0.02, y=inputs["y"] - 0.01)
        coarse.step(inputs, 0.05)
        for _ in range(5):
            fine.step(inputs, 0.01)
    for name, value in coarse.states.items():
        assert value == pytest.approx(fine.states[name], abs=1e-12), name
    for name, value in coarse.outputs.items():
        assert value == pytest.approx(fine.outputs[name], abs=1e-12), name


def test_substep_count_rule():
    """A step that is not a multiple of dt_internal uses ceil(h/dt) equal sub-steps: 0.025 s with
    dt_internal = 0.01 is three steps of 1/120 s; compare with a model whose dt_internal is 1/120."""
    inputs = {"x": 1.0, "y": 2.0, "psi": 0.4, "u": 0.5, "v": 0.15}
    rule = GuidanceModel({"law": IELOS, "dt_internal": 0.01})
    explicit = GuidanceModel({"law": IELOS, "dt_internal": 0.025 / 3})
    rule.start(inputs)
    explicit.start(inputs)
    for _ in range(20):
        rule.step(inputs, 0.025)
        explicit.step(inputs, 0.025)
    assert rule.states == explicit.states


@pytest.mark.parametrize("params", SCENARIOS)
@pytest.mark.parametrize("call_start", [True, False])
def test_restoring_states_and_outputs_continues_bit_for_bit(params, call_start):
    original = GuidanceModel(dict(params))
    original.start(PAPER_START)
    drive(original, 60, 0.05)
    saved_states, saved_outputs = dict(original.states), dict(original.outputs)
    restored = GuidanceModel(dict(params))
    if call_start:
        restored.start({"x": 9.0, "y": -9.0, "psi": 3.0, "u": 0.0, "v": 0.0})
    restored.states.update(saved_states)
    restored.outputs.update(saved_outputs)
    assert restored.outputs == original.outputs
    drive(original, 60, 0.05, t0=3.0)
    drive(restored, 60, 0.05, t0=3.0)
    assert restored.states == original.states
    assert restored.outputs == original.outputs


def test_zero_step_keeps_the_states_and_refreshes_the_outputs():
    model = GuidanceModel({"law": ELOS})
    model.start(PAPER_START)
    drive(model, 10, 0.05)
    states = dict(model.states)
    moved = dict(PAPER_START, x=1.0)
    model.step(moved, 0.0)
    assert model.states == states
    check = GuidanceModel({"law": ELOS})
    check.states.update(states)
    check.step(moved, 0.0)
    assert model.outputs == check.outputs and model.outputs["y_e"] != 0.0


@pytest.mark.parametrize("td_step, td_substeps", [(0.0, 1), (0.0025, 4), (0.003, 4), (0.01, 1)])
def test_td_step_subdivides_the_tracking_differentiator_only(td_step, td_substeps):
    """With td_step > 0 each internal step runs ceil(dt/td_step - 1e-9) TD steps of equal length
    with the ESO estimate held. The output beta_eso after a step is that estimate at the final
    states; stepping again with the same inputs must apply exactly those TD updates to it."""
    import auh_guidance_td as td
    inputs = {"x": 0.0, "y": 0.0, "psi": 0.3, "u": 0.5, "v": 0.1}
    model = GuidanceModel({"law": IELOS, "td_step": td_step, "dt_internal": 0.01})  # one internal step per 0.01 s
    model.start(inputs)
    for _ in range(30):
        model.step(inputs, 0.01)
    signal = model.outputs["beta_eso"]
    assert abs(signal - model.states["td_v1"]) > 1e-3  # the TD is still moving
    v1, v2 = model.states["td_v1"], model.states["td_v2"]
    for _ in range(td_substeps):
        v1, v2 = td.td_update(v1, v2, signal, 30.0, 0.05, 0.01 / td_substeps)
    model.step(inputs, 0.01)
    assert (model.states["td_v1"], model.states["td_v2"]) == (v1, v2)


# ------------------------------------------------------------------ interface table


def test_interface_table_is_consistent_with_the_model():
    names = [v.name for v in interface.VARIABLES]
    assert len(names) == len(set(names))
    for variable in interface.VARIABLES:
        assert variable._fields == ("name", "type", "causality", "variability", "start", "unit",
                                    "min", "max", "description")
        assert variable.type in ("Real", "Integer", "Boolean", "String")
        assert variable.causality in ("parameter", "input", "output", "local")
        if variable.causality == "parameter":
            assert variable.variability in ("fixed", "tunable")
        else:
            assert variable.variability == ("continuous" if variable.type == "Real"
                                            else "discrete")
    model = GuidanceModel({})
    model.start(PAPER_START)
    by_causality = lambda c: {v.name for v in interface.VARIABLES if v.causality == c}
    assert set(model.outputs) == by_causality("output")
    assert set(model.states) == by_causality("local")
    assert set(interface.INITIAL_DEPENDENCIES) == by_causality("output")
    for dependencies in interface.INITIAL_DEPENDENCIES.values():
        assert set(dependencies) <= by_causality("input")
    spec_outputs = {"psi_d", "U_d", "z_d", "x_e", "y_e", "beta_hat", "alpha", "w_path", "x_p", "y_p"}
    assert spec_outputs <= by_causality("output")
    assert by_causality("input") == {"x", "y", "psi", "u", "v", "tau_X"}
    spec_parameters = {"law", "Delta", "kappa", "l_alos", "sigma_ilos", "k_eso", "r_td", "h_td",
                       "beta_max", "w0", "path"}
    assert spec_parameters <= by_causality("parameter")


def test_law_codes_are_listed_in_the_description_of_law():
    """The studies read the law codes from the "N NAME" pairs of this description."""
    law = next(v for v in interface.VARIABLES if v.name == "law")
    assert law.description == (
        "Guidance law: 0 LOS (eq. 30), 1 ALOS (eq. 31, Fossen 2015), 2 ILOS (Caharija 2016), "
        "3 ELOS (ESO eq. 8, Liu 2016), 4 IELOS (ESO + TD + saturation, eqs. 8-13), "
        "5 COLOS (course LOS + current observer + turning lead, not in the paper)")
    assert re.findall(r"(\d) ([A-Z]+) \(", law.description) == [
        (str(int(code)), code.name) for code in GuidanceLaw]
    assert (law.start, law.min, law.max) == (IELOS, LOS, GuidanceLaw.COLOS)
    assert set(laws.LAW_SOURCES) == set(GuidanceLaw)


def test_readme_documents_every_variable():
    from pathlib import Path
    readme = (Path(interface.__file__).parent / "README.md").read_text()
    for variable in interface.VARIABLES:
        assert f"| `{variable.name}` |" in readme, variable.name


def full_parameter_dict(**changes):
    params = {v.name: v.start for v in PARAMETERS}
    params.update(changes)
    return params


@pytest.mark.parametrize("make_params", [dict, full_parameter_dict])
def test_tunable_written_into_params_acts_like_set_parameter(make_params):
    """The adapter keeps the params dict the model refers to and writes into it directly when
    it restores an FMU state; the model takes such values up at the next step."""
    direct, via_api = GuidanceModel(make_params(law=IELOS)), GuidanceModel(make_params(law=IELOS))
    for model in (direct, via_api):
        model.start(PAPER_START)
        drive(model, 20, 0.05)
    direct.params["Delta"] = 3.5
    direct.params["k_eso"] = 5.0
    via_api.set_parameter("Delta", 3.5)
    via_api.set_parameter("k_eso", 5.0)
    for model in (direct, via_api):
        drive(model, 20, 0.05, t0=1.0)
    assert direct.states == via_api.states and direct.outputs == via_api.outputs
    assert direct.Delta == 3.5


def test_bad_value_written_into_params_fails_the_next_step():
    model = GuidanceModel(full_parameter_dict())
    model.start(PAPER_START)
    model.params["beta_max"] = -1.0
    with pytest.raises(ValueError, match=r"^parameter beta_max = -1\.0: must be > 0\.0"):
        model.step(PAPER_START, 0.05)


def test_restore_after_a_tunable_change_continues_bit_for_bit():
    """Save (params, states, outputs), change Delta and run on, then put the saved values back
    the way the adapter does (plain dict writes): the run continues as if nothing happened."""
    reference = GuidanceModel(full_parameter_dict(law=ELOS))
    reference.start(PAPER_START)
    drive(reference, 30, 0.05)
    saved = (dict(reference.params), dict(reference.states), dict(reference.outputs))
    model = GuidanceModel(full_parameter_dict(law=ELOS))
    model.start(PAPER_START)
    drive(model, 30, 0.05)
    model.set_parameter("Delta", 6.0)
    drive(model, 10, 0.05, t0=1.5)
    model.params.update(saved[0])
    model.states.update(saved[1])
    model.outputs.update(saved[2])
    drive(reference, 30, 0.05, t0=1.5)
    drive(model, 30, 0.05, t0=1.5)
    assert model.states == reference.states and model.outputs == reference.outputs


def test_alpha_of_a_path_along_minus_x_with_a_signed_zero_is_plus_pi():
    # y1 = -0.0 makes the tangent (-1, -0.0), and atan2(-0.0, -1) = -pi: alpha must be +pi
    model = GuidanceModel({"path": "line(0, 0, -10, -0.0)"})
    model.start({"x": 0.0, "y": 1.0, "psi": 0.0, "u": 0.5, "v": 0.0})
    assert model.outputs["alpha"] == math.pi
    assert model.outputs["y_e"] == pytest.approx(-1.0, abs=1e-15)  # east of a southbound path (x north)
