"""load_ssp on a valid archive, and resolve_parameters' rules (libcosim's)."""
import zipfile

import pytest

from orchestrator.core.errors import ParameterError, SspError
from orchestrator.core.parameters import resolve_parameters
from orchestrator.core.ssp import load_ssp
from orchestrator.core.system import Connection, Connector

from support.ssp_builders import (REFERENCE_FILES, binding, component, fmus,  # noqa: E402,F401
                                  parameter_set, ssd, write_reference_ssp, write_ssp)


@pytest.fixture
def reference(fmus, tmp_path):  # noqa: F811
    archive = write_reference_ssp(tmp_path / "reference.ssp", fmus.block)
    return load_ssp(archive, tmp_path / "work")


def test_components_and_connectors_are_read_as_written(reference, tmp_path):
    assert reference.name == "TestSystem"
    assert list(reference.components) == ["source", "sink"]
    source, sink = reference.components["source"], reference.components["sink"]
    assert source.source == sink.source == "resources/block.fmu"
    assert source.fmu_path == (tmp_path / "work" / "resources" / "block.fmu").resolve()
    assert source.fmu_path.is_file()
    assert source.connectors == {"y": Connector("y", "output", "Real", "m"),
                                 "n": Connector("n", "output", "Integer", None),
                                 "gain": Connector("gain", "parameter", "Real", None)}
    assert sink.connectors["u"] == Connector("u", "input", "Real", "m")
    assert reference.connections == [Connection("source", "y", "sink", "u"),
                                     Connection("source", "n", "sink", "k")]
    assert source.fmu_path.is_relative_to(tmp_path / "work")   # extracted there


def test_experiment_includes_the_osp_step_size(reference):
    assert reference.experiment.start_time == 1.0
    assert reference.experiment.stop_time == 151.0
    assert reference.experiment.step_size == 0.02


def test_experiment_defaults_without_default_experiment(fmus, tmp_path):  # noqa: F811
    text = ssd([component("a", "resources/block.fmu")], start=None)
    system = load_ssp(write_ssp(tmp_path / "a.ssp", text, fmus.block), tmp_path / "work")
    assert (system.experiment.start_time, system.experiment.stop_time,
            system.experiment.step_size) == (0.0, None, None)


def test_parameter_sets_in_document_order_component_level_first(reference):
    summary = [(ps.name, ps.component, ps.source) for ps in reference.parameter_sets]
    assert summary == [("A", "source", "resources/source_a.ssv"), ("B", "source", "inline"),
                       ("B", "sink", "resources/sink_b.ssv"), ("C", "sink", "resources/sink_c.ssv"),
                       ("S1", None, "resources/system_s1.ssv"),
                       ("B", None, "resources/source_b.ssv")]
    assert reference.set_names() == ["A", "B", "C", "S1"]


def test_parameter_values_are_typed(reference):
    first = reference.parameter_sets[0]
    typed = [(v.component, v.variable, v.type, v.value, type(v.value)) for v in first.values]
    assert typed == [("source", "gain", "Real", 2.5, float), ("source", "count", "Integer", 3, int),
                     ("source", "enabled", "Boolean", True, bool),
                     ("source", "label", "String", "hello", str)]
    assert "source_a.ssv" in first.values[0].origin and 'name="gain"' in first.values[0].origin


def test_system_level_names_split_into_component_and_variable(reference):
    system_level = [ps for ps in reference.parameter_sets if ps.component is None]
    # "sink.gain" written in the file; "gain" with prefix="source." on the binding.
    assert [(v.component, v.variable, v.value) for ps in system_level for v in ps.values] == [
        ("sink", "gain", 9.0), ("source", "gain", 5.0)]


def test_component_prefix_is_prepended(fmus, tmp_path):  # noqa: F811
    inline = parameter_set("P", [("ain", "Real", "3.0")], declare_namespace=False)
    text = ssd([component("a", "resources/block.fmu", bindings=[binding(prefix="g",
                                                                         inline=inline)])])
    system = load_ssp(write_ssp(tmp_path / "a.ssp", text, fmus.block), tmp_path / "work")
    assert [(v.component, v.variable) for v in system.parameter_sets[0].values] == [("a", "gain")]


def test_system_level_name_matches_the_longest_component_name(fmus, tmp_path):  # noqa: F811
    files = {"resources/s.ssv": REFERENCE_FILES["resources/system_s1.ssv"].replace(
        "sink.gain", "sink.x.gain")}
    text = ssd([component("sink", "resources/block.fmu"),
                component("sink.x", "resources/block.fmu")],
               system_bindings=[binding("resources/s.ssv")])
    system = load_ssp(write_ssp(tmp_path / "a.ssp", text, fmus.block, files), tmp_path / "work")
    value = system.parameter_sets[0].values[0]
    assert (value.component, value.variable) == ("sink.x", "gain")


def test_unpacked_directory_is_read_in_place(fmus, tmp_path):  # noqa: F811
    archive = write_reference_ssp(tmp_path / "reference.ssp", fmus.block)
    folder = tmp_path / "unpacked"
    with zipfile.ZipFile(archive) as zf:
        zf.extractall(folder)
    system = load_ssp(folder, tmp_path / "unused")
    assert system.components["sink"].fmu_path == (folder / "resources" / "block.fmu").resolve()
    assert len(system.parameter_sets) == 6
    assert not (tmp_path / "unused").exists()


# --------------------------------------------------------------------------------------------
# resolve_parameters
# --------------------------------------------------------------------------------------------

def resolved(system, set_name, overrides=()):
    return [(v.component, v.variable, v.value)
            for v in resolve_parameters(system, set_name, list(overrides))]


A_VALUES = [("source", "gain", 2.5), ("source", "count", 3), ("source", "enabled", True),
            ("source", "label", "hello")]


def test_no_set_named_takes_each_owners_first_binding(reference):
    # source: A; sink: its first, B; system: its first, S1 (applied after the components).
    assert resolved(reference, None) == A_VALUES + [("sink", "gain", 7.0), ("sink", "gain", 9.0)]


def test_named_set_takes_that_name_at_every_level(reference):
    # source: B (inline); sink: B; system: B (prefix "source.") last.
    assert resolved(reference, "B") == [("source", "gain", 4.0), ("sink", "gain", 7.0),
                                        ("source", "gain", 5.0)]


def test_named_set_falls_back_to_the_first_binding(reference):
    # source has no C: its first (A); sink: C; system has no C: its first (S1).
    assert resolved(reference, "C") == A_VALUES + [("sink", "gain", 8.0), ("sink", "gain", 9.0)]


def test_system_level_wins_when_applied_in_order(reference):
    final = {}
    for value in resolve_parameters(reference, "C", []):
        final[(value.component, value.variable)] = value.value
    assert final[("sink", "gain")] == 9.0  # S1 (system) over C (component, 8.0)


def test_overrides_come_last_as_text(reference):
    values = resolve_parameters(reference, "B", ["sink.gain=1.5", "source.label=a=b"])
    assert [(v.component, v.variable, v.type, v.value, v.origin) for v in values[-2:]] == [
        ("sink", "gain", None, "1.5", "--set"), ("source", "label", None, "a=b", "--set")]
    assert len(values) == 5


def test_unknown_set_name_lists_the_available_names(reference):
    with pytest.raises(ParameterError) as caught:
        resolve_parameters(reference, "nosuch", [])
    message = str(caught.value)
    assert "nosuch" in message and "reference.ssp" in message
    for name in ("'A'", "'B'", "'C'", "'S1'"):
        assert name in message


@pytest.mark.parametrize("override, named", [
    ("sink.gain", "sink.gain"),          # no '='
    ("gain=2", "gain"),                  # no component prefix
    ("nosuch.gain=2", "nosuch.gain"),    # unknown component
])
def test_malformed_override_is_named(reference, override, named):
    with pytest.raises(ParameterError) as caught:
        resolve_parameters(reference, None, [override])
    message = str(caught.value)
    assert message.startswith("--set: ") and named in message


def test_unknown_component_in_system_level_name(fmus, tmp_path):  # noqa: F811
    files = {"resources/s.ssv": REFERENCE_FILES["resources/system_s1.ssv"].replace(
        "sink.gain", "other.gain")}
    text = ssd([component("sink", "resources/block.fmu")],
               system_bindings=[binding("resources/s.ssv")])
    with pytest.raises(SspError) as caught:
        load_ssp(write_ssp(tmp_path / "a.ssp", text, fmus.block, files), tmp_path / "work")
    message = str(caught.value)
    assert "resources/s.ssv" in message and 'ssv:Parameter name="other.gain"' in message
    assert "'other.gain'" in message
