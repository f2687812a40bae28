"""check_system against the FMUs' modelDescription, coerce_value and validate_fmu."""
import math
import zipfile

import pytest

from orchestrator.core.errors import ParameterError, SspError
from orchestrator.core.checks import check_system
from orchestrator.core.modeldescription import model_description, validate_fmu
from orchestrator.core.parameters import coerce_value, resolve_parameters
from orchestrator.core.ssp import load_ssp
from orchestrator.core.system import ParameterValue

from support.ssp_builders import (BOUNDS, DECLARED_TYPE, INPUTS, SINK_CONNECTORS,
                                  SOURCE_CONNECTORS, UNITS, connection, connector, fmus,  # noqa: F401
                                  reference_ssd, ssv_file, write_reference_ssp)


def load(tmp_path, fmu, ssd_text=None, sink_b=None):
    """The reference system with another SSD and/or another sink_b.ssv (sink's default set)."""
    files = {} if sink_b is None else {"resources/sink_b.ssv": ssv_file("B", sink_b)}
    archive = write_reference_ssp(tmp_path / "check.ssp", fmu, ssd_text, files)
    return load_ssp(archive, tmp_path / "work")


def checked(system, set_name=None, overrides=()):
    return check_system(system, resolve_parameters(system, set_name, list(overrides))).warnings


def interface_error(system) -> str:
    with pytest.raises(SspError) as caught:
        checked(system)
    return str(caught.value)


def parameter_error(system, overrides=()) -> str:
    with pytest.raises(ParameterError) as caught:
        checked(system, None, overrides)
    return str(caught.value)


# --------------------------------------------------------------------------------------------
# A consistent system
# --------------------------------------------------------------------------------------------

def expected_unconnected(connected):
    """Every FMU input (from the test FMU's definition) of both components, minus the fed ones."""
    return {f"{name}.{variable}" for name in ("source", "sink") for variable in INPUTS} - connected


@pytest.mark.parametrize("fmu_name", ["block", "raw", "typed"])
def test_consistent_system_warns_only_about_unconnected_inputs(fmus, tmp_path, fmu_name):
    """... and, for the raw FMU (pythonfmu's, without units), about each SSD unit it cannot
    confirm."""
    system = load(tmp_path, getattr(fmus, fmu_name))
    unit_warnings = [] if fmu_name != "raw" else [
        f"unit of connector {component}.{name}: SSD {UNITS[name]!r}, FMU none: the FMU's unit "
        f"cannot be checked" for component, name in (("source", "y"), ("sink", "u"))]
    for set_name in (None, "A", "B", "C", "S1"):
        warnings = checked(system, set_name, ["sink.label=3"])
        assert [w for w in warnings if w.startswith("unit of")] == unit_warnings
        warnings = [w for w in warnings if not w.startswith("unit of")]
        named = {warning.split()[1] for warning in warnings}
        assert named == expected_unconnected({"sink.u", "sink.k"})
        assert all("not connected" in warning for warning in warnings)


# --------------------------------------------------------------------------------------------
# Connectors against the modelDescription
# --------------------------------------------------------------------------------------------

def test_unknown_connector(fmus, tmp_path):  # noqa: F811
    text = reference_ssd(sink_connectors=SINK_CONNECTORS + (connector("nosuch", "input"),))
    message = interface_error(load(tmp_path, fmus.block, text))
    assert f"{tmp_path / 'check.ssp'}/SystemStructure.ssd" in message
    assert 'ssd:Connector name="nosuch" in ssd:Component name="sink"' in message
    assert "not found among the variables" in message and "(value: 'nosuch')" in message


def test_wrong_causality(fmus, tmp_path):  # noqa: F811
    text = reference_ssd(source_connectors=SOURCE_CONNECTORS + (connector("u", "output"),))
    message = interface_error(load(tmp_path, fmus.block, text))
    assert "SystemStructure.ssd" in message and 'ssd:Connector name="u"' in message
    assert "causality 'input'" in message and "(value: 'output')" in message


def test_parameter_kind_must_be_a_parameter(fmus, tmp_path):  # noqa: F811
    text = reference_ssd(source_connectors=SOURCE_CONNECTORS + (connector("u_time",
                                                                          "parameter"),))
    message = interface_error(load(tmp_path, fmus.block, text))
    assert 'ssd:Connector name="u_time"' in message and "(value: 'parameter')" in message


def test_wrong_type(fmus, tmp_path):  # noqa: F811
    sink = (connector("u", "input", unit="m"), connector("k", "input", "Real"))
    message = interface_error(load(tmp_path, fmus.block, reference_ssd(sink_connectors=sink)))
    assert 'ssd:Connector name="k" in ssd:Component name="sink"' in message
    assert "FMU's type 'Integer'" in message and "(value: 'Real')" in message


def test_connector_unit_mismatch_is_a_warning_naming_both_units(fmus, tmp_path):  # noqa: F811
    sink = (connector("u", "input", unit="s"), connector("k", "input", "Integer"))
    warnings = checked(load(tmp_path, fmus.block, reference_ssd(sink_connectors=sink)))
    assert f"unit of connector sink.u: SSD 's', FMU {UNITS['u']!r}: values pass unconverted" \
        in warnings


def test_connector_unit_from_the_declared_type(fmus, tmp_path):  # noqa: F811
    sink = (connector("u", "input", unit="km"), connector("k", "input", "Integer"))
    warnings = checked(load(tmp_path, fmus.typed, reference_ssd(sink_connectors=sink)))
    assert f"unit of connector sink.u: SSD 'km', FMU {DECLARED_TYPE[1]!r}: values pass " \
        f"unconverted" in warnings
    same = (connector("u", "input", unit=DECLARED_TYPE[1]), connector("k", "input", "Integer"))
    (tmp_path / "same").mkdir()
    assert not [w for w in checked(load(tmp_path / "same", fmus.typed,
                                        reference_ssd(sink_connectors=same)))
                if w.startswith("unit of")]


# --------------------------------------------------------------------------------------------
# Connections
# --------------------------------------------------------------------------------------------

SINK_ALL = SINK_CONNECTORS + (connector("u_time", "input"), connector("y", "output"))


def test_connection_unit_mismatch(fmus, tmp_path):  # noqa: F811
    text = reference_ssd(sink_connectors=SINK_ALL,
                         connections=(connection("source.y", "sink.u_time"),))
    message = interface_error(load(tmp_path, fmus.block, text))
    assert "source.y -> sink.u_time" in message and "different units" in message
    assert f"{UNITS['y']} -> {UNITS['u_time']}" in message


def test_connection_type_mismatch(fmus, tmp_path):  # noqa: F811
    text = reference_ssd(connections=(connection("source.n", "sink.u"),))
    message = interface_error(load(tmp_path, fmus.block, text))
    assert "source.n -> sink.u" in message and "different types" in message
    assert "Integer -> Real" in message


def test_connection_must_go_output_to_input(fmus, tmp_path):  # noqa: F811
    text = reference_ssd(sink_connectors=SINK_ALL, connections=(connection("sink.u", "sink.y"),))
    message = interface_error(load(tmp_path, fmus.block, text))
    assert "sink.u -> sink.y" in message and "output -> input" in message
    assert "'sink.u'" in message


def test_input_connected_twice(fmus, tmp_path):  # noqa: F811
    text = reference_ssd(sink_connectors=SINK_ALL,
                         connections=(connection("source.y", "sink.u"),
                                      connection("sink.y", "sink.u")))
    message = interface_error(load(tmp_path, fmus.block, text))
    assert "sink.y -> sink.u" in message and "more than once" in message
    assert "source.y -> sink.u" in message and "'sink.u'" in message


def test_fmu_that_is_not_a_zip(fmus, tmp_path):  # noqa: F811
    broken = tmp_path / "broken.fmu"
    broken.write_text("not an FMU")
    message = interface_error(load(tmp_path, broken))
    assert f"{tmp_path / 'check.ssp'}/resources/block.fmu" in message
    assert "modelDescription.xml" in message


# --------------------------------------------------------------------------------------------
# Parameter values
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("parameter, fragment", [
    (("nosuch", "Real", "1.0"), "no such variable"),
    (("count", "Real", "1.5"), "Real value cannot set the Integer variable"),
    (("gain", "Boolean", "true"), "Boolean value cannot set the Real variable"),
    (("label", "Integer", "3"), "Integer value cannot set the String variable"),
    (("enabled", "String", "true"), "String value cannot set the Boolean variable"),
    (("gain", "Real", "INF"), "must be finite"),
    (("gain", "Real", "NaN"), "must be finite"),
    (("gain", "Real", "10.5"), f"above the FMU's max = {BOUNDS['gain'][1]}"),
    (("count", "Integer", "-1"), f"below the FMU's min = {BOUNDS['count'][0]}"),
    (("y", "Real", "1.0"), "not settable before initialization"),
])
def test_bad_ssv_value(fmus, tmp_path, parameter, fragment):  # noqa: F811
    message = parameter_error(load(tmp_path, fmus.block, sink_b=[parameter]))
    name, _, text = parameter
    assert f"{tmp_path / 'check.ssp'}/resources/sink_b.ssv" in message
    assert f'ssv:Parameter name="{name}"' in message and f"sink.{name}" in message
    assert fragment in message and "(value: " in message


@pytest.mark.parametrize("override, fragment", [
    ("sink.nosuch=1", "no such variable"),
    ("sink.count=1.5", "does not convert to Integer"),
    ("sink.enabled=maybe", "does not convert to Boolean"),
    ("sink.gain=ten", "does not convert to Real"),
    ("sink.gain=inf", "must be finite"),
    ("sink.gain=-Infinity", "must be finite"),
    ("sink.gain=nan", "must be finite"),
    ("sink.gain=11", f"above the FMU's max = {BOUNDS['gain'][1]}"),
    ("sink.count=6", f"above the FMU's max = {BOUNDS['count'][1]}"),
])
def test_bad_override(fmus, tmp_path, override, fragment):  # noqa: F811
    message = parameter_error(load(tmp_path, fmus.block), [override])
    variable, text = override.split("=")
    assert message.startswith(f"--set: {variable}: ") and fragment in message
    assert f"(value: {text!r})" in message


def test_bound_from_the_declared_type(fmus, tmp_path):  # noqa: F811
    message = parameter_error(load(tmp_path, fmus.typed), ["sink.u=5.5"])
    assert f"above the FMU's max = {DECLARED_TYPE[3]}" in message and "sink.u" in message


def test_bounds_are_inclusive(fmus, tmp_path):  # noqa: F811
    """Each bound itself is accepted, in a set and as an override, with no more warnings than
    the system has anyway; the next float beyond it is refused naming the variable."""
    low, high = BOUNDS["gain"]
    system = load(tmp_path, fmus.block, sink_b=[("gain", "Real", high), ("count", "Integer", "0")])
    plain = checked(system)
    assert checked(system, None, [f"sink.gain={low}"]) == plain
    assert checked(system, None, [f"sink.gain={high}"]) == plain
    for beyond, side in ((math.nextafter(float(low), -math.inf), "below"),
                         (math.nextafter(float(high), math.inf), "above")):
        message = parameter_error(system, [f"sink.gain={beyond!r}"])
        assert f"{side} the FMU's" in message and "sink.gain" in message


def variable(fmu, name):
    return next(v for v in model_description(fmu).modelVariables if v.name == name)


@pytest.mark.parametrize("name, value_type, value, expected", [
    ("gain", None, "3", 3.0), ("gain", None, "2.5e-1", 0.25), ("gain", "Integer", 3, 3.0),
    ("count", None, "+4", 4), ("enabled", None, "false", False), ("enabled", None, "1", True),
    ("label", None, "3", "3"), ("label", "String", "x y", "x y"),
])
def test_coerce_value_types_for_the_fmu(fmus, name, value_type, value, expected):  # noqa: F811
    parameter = ParameterValue("sink", name, value_type, value, "--set")
    typed = coerce_value(parameter, variable(fmus.block, name))
    assert typed == expected and type(typed) is type(expected)


def test_model_description_is_cached_per_file(fmus):  # noqa: F811
    assert model_description(fmus.block) is model_description(fmus.block)
    assert model_description(fmus.block) is not model_description(fmus.typed)


# --------------------------------------------------------------------------------------------
# validate_fmu
# --------------------------------------------------------------------------------------------

def test_validate_fmu_reports_pythonfmus_missing_initial_unknowns(fmus):  # noqa: F811
    problems = validate_fmu(fmus.raw)
    assert len(problems) == 1 and "InitialUnknowns" in problems[0]


def test_validate_fmu_is_clean_on_a_completed_fmu(fmus):  # noqa: F811
    assert validate_fmu(fmus.block) == []
    assert validate_fmu(fmus.typed) == []


def test_validate_fmu_on_missing_and_broken_files(tmp_path):
    assert validate_fmu(tmp_path / "absent.fmu") == [f"{tmp_path / 'absent.fmu'}: file not found"]
    broken = tmp_path / "broken.fmu"
    broken.write_text("not a zip")
    problems = validate_fmu(broken)
    assert len(problems) == 1 and str(broken) in problems[0]


def test_validate_fmu_refuses_a_doctype(fmus, tmp_path):  # noqa: F811
    target = tmp_path / "doctype.fmu"
    with zipfile.ZipFile(fmus.block) as original, zipfile.ZipFile(target, "w") as copy:
        for info in original.infolist():
            data = original.read(info)
            if info.filename == "modelDescription.xml":
                declaration, rest = data.split(b"\n", 1)
                data = declaration + b'\n<!DOCTYPE fmiModelDescription SYSTEM "x.dtd">\n' + rest
            copy.writestr(info, data)
    problems = validate_fmu(target)
    assert len(problems) == 1 and "DOCTYPE" in problems[0] and "modelDescription.xml" in problems[0]
