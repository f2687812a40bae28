"""An SSP fuzzer: SSD variants generated from the circle's (hypothesis) either simulate a short
run or fail with one of the documented errors (an OrchestratorError subclass, see
docs/errors.md) -- never any other exception.

Each example applies one to four mutations to the circle's SystemStructure.ssd: drop, rename
or duplicate connectors, connections and components; change kinds, types, units and sources;
rewire or reverse connections; break the experiment's numbers; add unknown elements and
attributes; shuffle; bind parameters that do not exist, of the wrong type or out of range,
or a parameter file that is not there; and, at the text level, truncate the document, insert
stray bytes or a DOCTYPE. The archive's other members (FMUs, .ssv files) are the circle's.
The run goes through orchestrator.api.simulate for 0.05 s (5 steps), without plots.

Values are drawn from lists that keep a run short: no step size or internal step below 0.01 s
(a step of 1e-300 s is valid input that would simply run for ever). The module runs with a
temporary directory of its own, checked empty after every example: whatever the outcome, the
orchestrator's temporary folders are removed.
"""
import copy
import random
import tempfile
import zipfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from lxml import etree

from orchestrator import api
from orchestrator.core.errors import OrchestratorError

SSD = "SystemStructure.ssd"
NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations"}


def q(prefix: str, local: str) -> str:
    return f"{{{NS[prefix]}}}{local}"


KINDS = ["input", "output", "parameter", "calculatedParameter", "inout", "sideways"]
TYPES = ["Real", "Integer", "Boolean", "String", "Enumeration", "Binary", None]
UNITS = [None, "m", "km", "s", "rad", "m/s", "N", "N.m", "1/s", "", "furlong"]
NAMES = ["x", "y", "psi", "u", "v", "r", "w", "z", "psi_d", "U_d", "z_d", "tau_X", "tau_N",
         "tau_Z", "Delta", "law", "path", "r_d", "x_e", "nosuch", "", "x y", "ünï"]
COMPONENT_NAMES = ["vehicle", "guidance", "autopilot", "plant", "vehicle2", "", "a.b"]
SOURCES = ["resources/vehicle.fmu", "resources/guidance.fmu", "resources/autopilot.fmu",
           "resources/nosuch.fmu", "resources/guidance_case1.ssv", "../vehicle.fmu",
           "file:///etc/hostname", "http://example.org/x.fmu", "", "resources/",
           "resources%2Fvehicle.fmu", "resources/vehicle.fmu#frag"]
NUMBERS = ["0.01", "0.02", "0.05", "1", "0", "-0.01", "nan", "NaN", "INF", "-INF", "abc", "",
           "1e309", "0x10", "1,5", " 0.01 ", "-0.5", "10"]
PARAMETER_NAMES = ["Delta", "kappa", "law", "path", "k_eso", "dt_internal", "U_ref", "mass",
                   "dt_max", "current_speed", "Kp_psi", "anti_windup", "x0", "x_e", "psi_d",
                   "nosuch", "tau_X", ""]
PARAMETER_TYPES = ["Real", "Integer", "Boolean", "String"]
PARAMETER_VALUES = ["0", "-1", "0.5", "1", "2.5", "4", "7", "1e6", "INF", "NaN", "abc", "true",
                    "false", "", "circle(R=", "line(0, 0, 10, 0)"]
SET_NAMES = [None, "case1", "case6", "nope", "fuzz"]


def elements(root, path: str):
    return root.findall(path, NS)


def pick(data, items, label):
    return data.draw(st.sampled_from(items), label=label) if items else None


def connectors(root):
    return elements(root, ".//ssd:Connector")


def connections(root):
    return elements(root, ".//ssd:Connection")


def components(root):
    return elements(root, ".//ssd:Component")


# --------------------------------------------------------------------------------------------
# Mutations of the tree: each draws what it needs from `data`
# --------------------------------------------------------------------------------------------

def drop(root, data, kind):
    target = pick(data, {"connector": connectors, "connection": connections,
                         "component": components}[kind](root), f"drop {kind}")
    if target is not None:
        target.getparent().remove(target)


def duplicate(root, data, kind):
    target = pick(data, {"connector": connectors, "connection": connections,
                         "component": components}[kind](root), f"duplicate {kind}")
    if target is not None:
        twin = copy.deepcopy(target)
        if kind == "component" and data.draw(st.booleans(), label="rename twin"):
            twin.set("name", pick(data, COMPONENT_NAMES, "twin name"))
        target.addnext(twin)


def rename_connector(root, data):
    target = pick(data, connectors(root), "connector")
    if target is not None:
        target.set("name", pick(data, NAMES, "new name"))


def set_kind(root, data):
    target = pick(data, connectors(root), "connector")
    if target is not None:
        target.set("kind", pick(data, KINDS, "kind"))


def set_type(root, data):
    target = pick(data, connectors(root), "connector")
    if target is None:
        return
    for child in list(target):
        target.remove(child)
    type_name = pick(data, TYPES, "type")
    if type_name is not None:
        etree.SubElement(target, q("ssc", type_name))


def set_unit(root, data):
    target = pick(data, connectors(root), "connector")
    if target is None or len(target) == 0:
        return
    unit = pick(data, UNITS, "unit")
    if unit is None:
        target[0].attrib.pop("unit", None)
    else:
        target[0].set("unit", unit)


def rewire(root, data):
    target = pick(data, connections(root), "connection")
    if target is None:
        return
    end = pick(data, ["start", "end"], "which end")
    if data.draw(st.booleans(), label="rewire component"):
        target.set(f"{end}Element", pick(data, COMPONENT_NAMES, "component"))
    else:
        target.set(f"{end}Connector", pick(data, NAMES, "connector name"))


def reverse(root, data):
    target = pick(data, connections(root), "connection")
    if target is not None:
        start = target.get("startElement"), target.get("startConnector")
        target.set("startElement", target.get("endElement"))
        target.set("startConnector", target.get("endConnector"))
        target.set("endElement", start[0])
        target.set("endConnector", start[1])


def set_source(root, data):
    target = pick(data, components(root), "component")
    if target is not None:
        target.set("source", pick(data, SOURCES, "source"))


def set_component_type(root, data):
    target = pick(data, components(root), "component")
    if target is not None:
        target.set("type", pick(data, ["application/x-ssp-package", "text/plain",
                                       "application/x-fmu-sharedlibrary"], "mime type"))


def break_experiment(root, data):
    experiment = root.find("ssd:DefaultExperiment", NS)
    algorithm = root.find(".//osp:FixedStepAlgorithm", NS)
    choice = pick(data, ["startTime", "stopTime", "baseStepSize", "drop"], "what")
    if choice == "drop":
        if experiment is not None:
            root.remove(experiment)
    elif choice == "baseStepSize":
        if algorithm is not None:
            algorithm.set("baseStepSize", pick(data, NUMBERS, "step"))
    elif experiment is not None:
        experiment.set(choice, pick(data, NUMBERS, choice))


def add_unknown(root, data):
    parent = pick(data, [root, *components(root), *connections(root), *connectors(root),
                         root.find("ssd:System", NS)], "parent")
    if data.draw(st.booleans(), label="element or attribute"):
        tag = pick(data, [q("ssd", "Gizmo"), q("ssc", "Real"), "{urn:unknown}Gizmo", "Gizmo"],
                   "unknown tag")
        parent.insert(data.draw(st.integers(0, len(parent)), label="position"),
                      etree.Element(tag))
    else:
        parent.set(pick(data, ["gizmo", "{urn:unknown}gizmo", "name", "kind"], "attribute"),
                   pick(data, NAMES, "attribute value"))


def shuffle(root, data):
    parent = pick(data, [root.find(".//ssd:Elements", NS), root.find(".//ssd:Connections", NS),
                         *elements(root, ".//ssd:Connectors")], "container")
    if parent is None:
        return
    children = list(parent)
    random.Random(data.draw(st.integers(0, 2 ** 16), label="seed")).shuffle(children)
    for child in children:
        parent.remove(child)
        parent.append(child)


def bind_parameter(root, data):
    """An inline parameter set on a component: a parameter of a drawn name, type and value."""
    target = pick(data, components(root), "component")
    if target is None:
        return
    bindings = target.find("ssd:ParameterBindings", NS)
    if bindings is None:
        bindings = etree.SubElement(target, q("ssd", "ParameterBindings"))
    binding = etree.Element(q("ssd", "ParameterBinding"))
    if data.draw(st.booleans(), label="missing file"):
        binding.set("source", pick(data, ["resources/nosuch.ssv", "resources/vehicle.fmu",
                                          "../outside.ssv"], "binding source"))
    else:
        values = etree.SubElement(binding, q("ssd", "ParameterValues"))
        parameter_set = etree.SubElement(values, q("ssv", "ParameterSet"), version="1.0",
                                         name=pick(data, ["fuzz", "case1", ""], "set name"))
        parameters = etree.SubElement(parameter_set, q("ssv", "Parameters"))
        parameter = etree.SubElement(parameters, q("ssv", "Parameter"),
                                     name=pick(data, PARAMETER_NAMES, "parameter"))
        etree.SubElement(parameter, q("ssv", pick(data, PARAMETER_TYPES, "value type")),
                         value=pick(data, PARAMETER_VALUES, "value"))
    where = data.draw(st.integers(0, len(bindings)), label="binding position")
    bindings.insert(where, binding)


MUTATIONS = {
    "drop connector": lambda r, d: drop(r, d, "connector"),
    "drop connection": lambda r, d: drop(r, d, "connection"),
    "drop component": lambda r, d: drop(r, d, "component"),
    "duplicate connector": lambda r, d: duplicate(r, d, "connector"),
    "duplicate connection": lambda r, d: duplicate(r, d, "connection"),
    "duplicate component": lambda r, d: duplicate(r, d, "component"),
    "rename connector": rename_connector,
    "kind": set_kind,
    "type": set_type,
    "unit": set_unit,
    "rewire": rewire,
    "reverse": reverse,
    "source": set_source,
    "component type": set_component_type,
    "experiment": break_experiment,
    "unknown": add_unknown,
    "shuffle": shuffle,
    "bind parameter": bind_parameter,
}


def text_mutation(text: bytes, data) -> bytes:
    kind = pick(data, ["none", "none", "none", "truncate", "garbage", "doctype"], "text")
    if kind == "truncate":
        return text[:data.draw(st.integers(0, len(text)), label="cut at")]
    if kind == "garbage":
        at = data.draw(st.integers(0, len(text)), label="insert at")
        junk = data.draw(st.binary(min_size=1, max_size=8), label="junk")
        return text[:at] + junk + text[at:]
    if kind == "doctype":
        return text.replace(b"<ssd:SystemStructureDescription",
                            b'<!DOCTYPE x [<!ENTITY e "e">]>\n<ssd:SystemStructureDescription',
                            1)
    return text


# --------------------------------------------------------------------------------------------
# The property
# --------------------------------------------------------------------------------------------

class Fuzzer:
    def __init__(self, circle: Path, folder: Path):
        with zipfile.ZipFile(circle) as archive:
            self.members = {info.filename: archive.read(info) for info in archive.infolist()}
        self.folder = folder
        self.count = 0
        self.outcomes: dict[str, int] = {}

    def archive(self, ssd_bytes: bytes) -> Path:
        self.count += 1
        path = self.folder / f"fuzz{self.count}.ssp"
        with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
            for name, data in self.members.items():
                archive.writestr(name, ssd_bytes if name == SSD else data)
        return path


@pytest.mark.slow
@given(data=st.data())
@settings(max_examples=80, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
def test_every_ssd_variant_simulates_or_fails_with_a_documented_error(fuzzer, data):
    root = etree.fromstring(fuzzer.members[SSD])
    names = data.draw(st.lists(st.sampled_from(sorted(MUTATIONS)), min_size=1, max_size=4),
                      label="mutations")
    for name in names:
        MUTATIONS[name](root, data)
    text = text_mutation(etree.tostring(root, xml_declaration=True, encoding="UTF-8"), data)
    archive = fuzzer.archive(text)
    output = fuzzer.folder / f"out{fuzzer.count}"
    try:
        run = api.simulate(archive, pick(data, SET_NAMES, "parameter set"), stop_time=0.05,
                           output_dir=output, make_plots=False, log=lambda _message: None)
    except OrchestratorError as error:  # the documented errors (docs/errors.md)
        assert str(error).strip(), type(error)
        outcome = type(error).__name__
    else:
        assert run.summary["complete"] is True
        assert run.time[-1] == 0.05
        outcome = "simulated"
    fuzzer.outcomes[outcome] = fuzzer.outcomes.get(outcome, 0) + 1
    assert list(fuzzer.tmp.iterdir()) == []
    archive.unlink()


@pytest.fixture(scope="module")
def fuzzer(circle, tmp_path_factory):
    state = Fuzzer(circle, tmp_path_factory.mktemp("fuzz"))
    state.tmp = state.folder / "tmp"
    state.tmp.mkdir()
    previous, tempfile.tempdir = tempfile.tempdir, str(state.tmp)
    try:
        yield state
    finally:
        tempfile.tempdir = previous
    print(f"SSP fuzzer outcomes: {state.outcomes}")
