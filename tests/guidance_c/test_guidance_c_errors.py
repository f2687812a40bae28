"""guidance_c.fmu refuses what the Python guidance refuses, with the same words: every error of
the path grammar (auh_guidance_paths.parse_path) and of the parameter checks
(auh_guidance_model.check_parameter and the combinations), reported when initialization ends
as "<instance>: cannot initialise: <the Python model's ValueError>"; and it accepts, and
follows identically, every valid way of writing a path."""
import ctypes
import math

import pytest

import auh_guidance_model as python_guidance

from support.fmi_driver import FMI2_ERROR, FMI2_OK, Instance

INPUTS = {"x": 1.0, "y": -2.0, "psi": 0.2, "u": 0.5, "v": 0.02}

# One text per message branch of auh_guidance_paths (tokenizer, parser, binding, each type).
MALFORMED_PATHS = [
    "", "   ", "circle(R=10", "circle(", "circle", "circle R=10", "(circle)", "5(1)",
    "circle(R=10) x", "circle(R=10))", "square(1)", "Circle(1)", "circle(cx=1, cx=2)",
    "circle(cx=1, 2)", "circle(1, 2, 3, ccw, 5)", "circle(r=10)", "circle(1, cx=2)",
    "circle(R=-1)", "circle(R=0)", "circle(dir=left)", "circle(dir=5)", "circle(dir=(1, 2))",
    "circle(cx=cw)", "circle(cx=(1, 2))", "circle(R=1e999)", "circle(R=-1e400)",
    "circle(R=10; dir=ccw)", "circle(R=10, dir=ccw) # note", "circle(R=1.5.2)",
    "circle(R=+)", "circle(R=.)", "circle(R=1e)", "circle(R=)", "circle(R=10,)",
    "circle(,)", "circle(R 10)", "circle(R==10)", "line(0, 0, 1)", "line(0, 0, 0, 0)",
    "line(x0=1, y0=2, x1=1, y1=2)", "line(0, 0, 1, 1, 2)", "line(a=1)", "line(0, 0, 1, up)",
    "waypoints()", "waypoints((0, 0))", "waypoints((0, 0), (0, 0))",
    "waypoints((0, 0), (1, 1), (1, 1))", "waypoints((0, 0), 5)", "waypoints((0, 0), x)",
    "waypoints(a=(0, 0))", "waypoints((0, 0), (1))", "waypoints((0, 0), (1, 2, 3))",
    "waypoints((0, 0), (1, x))", "waypoints((0, 0) (1, 1))", "waypoints((0, 0), (-0.0, 0))",
    "lemniscate(a=0)", "lemniscate(a=-3)", "lemniscate(1, 2, 3, 4)", "lemniscate(b=1)",
    "lemniscate(a=x)", "circle(R=10)\x01", "circle(R='10')", 'circle(R="10")',
    "circle(R=10\\)", "circle(dir=it's)", "circle(R=10, dir=ccw, extra=1)", "circle(é=1)",
    "circle(R=10)\té", "circle(cx=1e-7, R=-1e16)", "circle(R=-123456789012)",
]
VALID_PATHS = [
    "circle()", " circle ( 1 , 2 , 3 , cw ) ", "circle(dir=cw, R=4, cy=-1, cx=2)",
    "circle(1, 2, dir=ccw)", "circle(+1.5e1, -.5, 1.)", "line(0, 0, 10, 0)",
    "line(x1=-3, y1=4, x0=1, y0=1)", "waypoints((0,0),(10,0))",
    "waypoints((0, 0), (5, 5), (10, 0), (-1e1, 2.5e0))", "lemniscate()", "lemniscate(2, -3)",
    "lemniscate(a=7.25, cy=1)", "circle(\n)",
]


@pytest.fixture(scope="module")
def fmu(built):
    return built["fmus"]["guidance_c.fmu"]


def python_refusal(params):
    with pytest.raises(ValueError) as error:
        python_guidance.GuidanceModel(dict(params))
    return str(error.value)


def c_refusal(fmu, params):
    instance = Instance(fmu, "g")
    instance.set(params)
    instance.slave.setupExperiment(startTime=0.0)
    instance.slave.enterInitializationMode()
    instance.set(INPUTS)
    status = instance.raw("fmi2ExitInitializationMode")
    message = instance.messages()
    instance.free()
    assert status == FMI2_ERROR
    return message


@pytest.mark.slow
@pytest.mark.parametrize("text", MALFORMED_PATHS)
def test_a_malformed_path_is_refused_with_the_python_words(fmu, text):
    expected = python_refusal({"path": text})
    assert expected.startswith("parameter path = ")
    assert c_refusal(fmu, {"path": text}) == f"g: cannot initialise: {expected}"


BAD_PARAMETERS = [
    {"law": -1}, {"eso_heading": 2}, {"Delta": 0.0}, {"Delta": -2.5},
    {"Delta": math.nan}, {"kappa": -1e-3}, {"l_alos": -1.0}, {"sigma_ilos": -0.2},
    {"k_eso": 0.0}, {"k_eso": math.inf}, {"r_td": -30.0}, {"h_td": 0.0}, {"beta_max": 0.0},
    {"U_ref": -0.5}, {"z_ref": -math.inf}, {"w0": math.nan}, {"dt_internal": 0.0},
    {"eso_min_denominator": 0.0}, {"td_step": -0.001}, {"td_step": 0.01},
    {"k_eso": 400.0}, {"kappa": 400.0}, {"kappa": 40.0, "dt_internal": 0.05},
    {"k_eso": 1e-5, "law": 9, "path": "square()"},  # the first bad one in table order
    {"path": "circle(R=-1)", "Delta": -1.0},
    # COLOS's parameters
    {"law": 6}, {"current_observer": 2}, {"model_mass": -1.0}, {"model_drag_linear": 0.0},
    {"model_drag_quadratic": -0.5}, {"observer_bandwidth": 0.0}, {"current_max": 0.0},
    {"k_trim": -0.01}, {"trim_gate": 0.0}, {"r_d_max": -0.1}, {"model_mass": math.nan},
    {"model_mass": 0.0}, {"model_mass": 0.0, "current_observer": 0, "law": 7},
    {"observer_bandwidth": 200.0}, {"observer_bandwidth": 20.0, "dt_internal": 0.05},
    {"acceleration_filter": 0.0}, {"acceleration_filter": 0.002}, {"acceleration_filter": -1.0},
]


@pytest.mark.parametrize("params", BAD_PARAMETERS, ids=repr)
def test_a_bad_parameter_is_refused_with_the_python_words(fmu, params):
    assert c_refusal(fmu, params) == f"g: cannot initialise: {python_refusal(params)}"


@pytest.mark.parametrize("text", VALID_PATHS)
def test_every_valid_spelling_of_a_path_gives_the_same_path(fmu, text):
    params = {"path": text, "law": 4}
    instance = Instance(fmu, "g")
    instance.start(params, INPUTS)
    model = python_guidance.GuidanceModel(dict(params))
    model.start(INPUTS)
    rows = []
    for k in range(200):
        inputs = INPUTS | {"x": 1.0 + 0.05 * k, "psi": 0.2 + 0.01 * k}
        instance.set(inputs)
        assert instance.step(0.05 * k, 0.05) == FMI2_OK, instance.log
        model.step(inputs, 0.05)
        rows.append((instance.read(), [model.outputs[n] for n in instance.outputs]))
    instance.free()
    assert all(c == python for c, python in rows)


def test_a_tunable_parameter_set_between_steps_is_checked_with_the_others(fmu):
    """set_parameter's checks: a bad value is refused (fmi2Error, the old value stays in the
    Python model), a combination too (k_eso * dt_internal < 2)."""
    for name, value in (("Delta", -1.0), ("k_eso", 500.0), ("kappa", math.nan)):
        instance = Instance(fmu, "g")
        instance.start({}, INPUTS)
        model = python_guidance.GuidanceModel({})
        with pytest.raises(ValueError) as error:
            model.set_parameter(name, value)
        assert instance.set_status({name: value}) == FMI2_ERROR
        assert instance.messages() == f"g: {error.value}"
        instance.free()


def test_a_fixed_parameter_cannot_change_after_initialization(fmu):
    instance = Instance(fmu, "g")
    instance.start({}, INPUTS)
    status = instance.raw("fmi2SetString", (ctypes.c_uint * 1)(instance.vr["path"]), 1,
                          (ctypes.c_char_p * 1)(b"line(0, 0, 1, 0)"))
    assert status == FMI2_ERROR
    assert "parameter path is fixed: it cannot be set to 'line(0, 0, 1, 0)'" in instance.messages()
    instance.free()
