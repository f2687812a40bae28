"""Builders shared by the test_ssp_* modules: a real pythonfmu FMU, SSD/SSV text, SSP archives.

Holds no tests. The FMU is built once per session with pythonfmu from a script with a module
name unique to these tests (`ssptest_block_fmu`), then "completed" the way the project's build
completes pythonfmu output: units, min/max and ModelStructure/InitialUnknowns written into its
modelDescription.xml.
"""
import struct
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

import pytest
from lxml import etree

BLOCK_SCRIPT = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Boolean, Integer, Real, String


class SsptestBlock(Fmi2Slave):
    """y = gain * u; n = count * k: just enough interface for SSP tests."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.gain = 1.0
        self.count = 1
        self.enabled = True
        self.label = "block"
        self.u = 0.0
        self.u_time = 0.0
        self.k = 0
        self.y = 0.0
        self.n = 0
        tunable = dict(causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable)
        self.register_variable(Real("gain", **tunable))
        self.register_variable(Integer("count", **tunable))
        self.register_variable(Boolean("enabled", **tunable))
        self.register_variable(String("label", **tunable))
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("u_time", causality=Fmi2Causality.input))
        self.register_variable(Integer("k", causality=Fmi2Causality.input,
                                       variability=Fmi2Variability.discrete))
        self.register_variable(Real("y", causality=Fmi2Causality.output))
        self.register_variable(Integer("n", causality=Fmi2Causality.output,
                                       variability=Fmi2Variability.discrete))

    def do_step(self, current_time, step_size):
        self.y = self.gain * self.u
        self.n = self.count * self.k
        return True
'''

# What the completed modelDescription declares (the independent truth the checks compare with).
UNITS = {"u": "m", "y": "m", "u_time": "s"}
BOUNDS = {"gain": ("0", "10"), "count": ("0", "5")}
INPUTS = ("u", "u_time", "k")


def build_raw_fmu(folder: Path) -> Path:
    """pythonfmu's FMU, as built (no units, no InitialUnknowns)."""
    folder.mkdir(parents=True, exist_ok=True)
    script = folder / "ssptest_block_fmu.py"
    script.write_text(BLOCK_SCRIPT)
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(script), "-d",
                    str(folder)], check=True, capture_output=True)
    return folder / "SsptestBlock.fmu"


def rewrite_model_description(source: Path, target: Path, edit) -> Path:
    """Copy an FMU, passing its modelDescription.xml (lxml root) through `edit`."""
    with zipfile.ZipFile(source) as original, zipfile.ZipFile(target, "w",
                                                              zipfile.ZIP_DEFLATED) as copy:
        for info in original.infolist():
            data = original.read(info)
            if info.filename == "modelDescription.xml":
                root = etree.fromstring(data)
                edit(root)
                data = etree.tostring(root, xml_declaration=True, encoding="UTF-8")
            copy.writestr(info, data)
    return target


def complete(root) -> None:
    """Units, bounds and InitialUnknowns, as the project's build writes them."""
    unit_definitions = etree.Element("UnitDefinitions")
    for unit in sorted(set(UNITS.values())):
        etree.SubElement(unit_definitions, "Unit", name=unit)
    # FMI 2.0 order: CoSimulation, UnitDefinitions, TypeDefinitions, LogCategories, ...
    root.insert(list(root).index(root.find("LogCategories")), unit_definitions)
    index_of = {}
    for index, variable in enumerate(root.find("ModelVariables"), start=1):
        name = variable.get("name")
        index_of[name] = index
        typed = variable[0]
        if name in UNITS:
            typed.set("unit", UNITS[name])
        if name in BOUNDS:
            typed.set("min", BOUNDS[name][0])
            typed.set("max", BOUNDS[name][1])
        if variable.get("causality") == "output" and typed.get("start") is None:
            variable.set("initial", "calculated")
    structure = root.find("ModelStructure")
    initial_unknowns = etree.SubElement(structure, "InitialUnknowns")
    for output in ("y", "n"):
        etree.SubElement(initial_unknowns, "Unknown", index=str(index_of[output]))


# In the "typed" variant, u takes its unit and bounds from a declaredType instead.
DECLARED_TYPE = ("Length", "m", "-5", "5")


def complete_with_declared_type(root) -> None:
    """As `complete`, then u's unit moves onto a SimpleType with min/max that u declares."""
    complete(root)
    name, unit, low, high = DECLARED_TYPE
    type_definitions = etree.Element("TypeDefinitions")
    simple_type = etree.SubElement(type_definitions, "SimpleType", name=name)
    etree.SubElement(simple_type, "Real", unit=unit, min=low, max=high)
    root.insert(list(root).index(root.find("LogCategories")), type_definitions)
    for variable in root.find("ModelVariables"):
        if variable.get("name") == "u":
            del variable[0].attrib["unit"]
            variable[0].set("declaredType", name)


class Fmus:
    """Paths of the session's FMUs."""

    def __init__(self, folder: Path):
        self.raw = build_raw_fmu(folder / "raw")
        self.block = rewrite_model_description(self.raw, folder / "block.fmu", complete)
        self.typed = rewrite_model_description(self.raw, folder / "typed.fmu",
                                               complete_with_declared_type)


@pytest.fixture(scope="session")
def fmus(tmp_path_factory) -> Fmus:
    return Fmus(tmp_path_factory.mktemp("ssp_fmus"))


# --------------------------------------------------------------------------------------------
# SSD / SSV text
# --------------------------------------------------------------------------------------------

NAMESPACES = ('xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
              'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
              'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" '
              'xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations"')


def connector(name, kind, type_name="Real", unit=None):
    unit_attribute = f" unit={quoteattr(unit)}" if unit else ""
    return (f'        <ssd:Connector name={quoteattr(name)} kind="{kind}">'
            f'<ssc:{type_name}{unit_attribute}/></ssd:Connector>')


def binding(source=None, prefix=None, inline=None):
    attributes = ""
    if source is not None:
        attributes += f" source={quoteattr(source)}"
    if prefix is not None:
        attributes += f" prefix={quoteattr(prefix)}"
    if inline is None:
        return f"        <ssd:ParameterBinding{attributes}/>"
    return (f"        <ssd:ParameterBinding{attributes}>\n"
            f"          <ssd:ParameterValues>\n{inline}\n          </ssd:ParameterValues>\n"
            f"        </ssd:ParameterBinding>")


def parameter_set(name, parameters, declare_namespace=True):
    """An ssv:ParameterSet; parameters: (name, type, value text) triples."""
    lines = [f'<ssv:ParameterSet {NAMESPACES if declare_namespace else ""} version="1.0" '
             f'name={quoteattr(name)}>', "  <ssv:Parameters>"]
    for parameter, type_name, value in parameters:
        lines += [f"    <ssv:Parameter name={quoteattr(parameter)}>",
                  f"      <ssv:{type_name} value={quoteattr(value)}/>",
                  "    </ssv:Parameter>"]
    lines += ["  </ssv:Parameters>", "</ssv:ParameterSet>"]
    return "\n".join(lines)


def ssv_file(name, parameters):
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + parameter_set(name, parameters)


def component(name, source, connectors=(), bindings=()):
    lines = [f"      <ssd:Component name={quoteattr(name)} source={quoteattr(source)}>"]
    if connectors:
        lines += ["      <ssd:Connectors>", *connectors, "      </ssd:Connectors>"]
    if bindings:
        lines += ["      <ssd:ParameterBindings>", *bindings, "      </ssd:ParameterBindings>"]
    lines.append("      </ssd:Component>")
    return "\n".join(lines)


def connection(start, end):
    start_element, start_connector = start.split(".")
    end_element, end_connector = end.split(".")
    return (f'      <ssd:Connection startElement="{start_element}" '
            f'startConnector="{start_connector}" endElement="{end_element}" '
            f'endConnector="{end_connector}"/>')


def ssd(components, connections=(), system_bindings=(), start="1.0", stop="151.0",
        step="0.02", system_name="TestSystem"):
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             f'<ssd:SystemStructureDescription {NAMESPACES} version="1.0" name="test">',
             f"  <ssd:System name={quoteattr(system_name)}>"]
    if system_bindings:  # the schema puts an element's bindings before its contents
        lines += ["    <ssd:ParameterBindings>", *system_bindings, "    </ssd:ParameterBindings>"]
    lines += ["    <ssd:Elements>", *components, "    </ssd:Elements>"]
    if connections:
        lines += ["    <ssd:Connections>", *connections, "    </ssd:Connections>"]
    lines.append("  </ssd:System>")
    if start is not None:
        lines += [f'  <ssd:DefaultExperiment startTime="{start}" stopTime="{stop}">',
                  "    <ssd:Annotations>",
                  '      <ssc:Annotation type="com.opensimulationplatform">',
                  f'        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="{step}"/>'
                  "</osp:Algorithm>",
                  "      </ssc:Annotation>",
                  "    </ssd:Annotations>",
                  "  </ssd:DefaultExperiment>"]
    lines.append("</ssd:SystemStructureDescription>")
    return "\n".join(lines) + "\n"


# The reference system: source.y -> sink.u and source.n -> sink.k, with parameter sets
#   source: A (source_a.ssv), B (inline);  sink: B (sink_b.ssv), C (sink_c.ssv);
#   system: S1 (system_s1.ssv, names "sink.gain"), B (source_b.ssv with prefix "source.").
SOURCE_CONNECTORS = (connector("y", "output", unit="m"), connector("n", "output", "Integer"),
                     connector("gain", "parameter"))
SINK_CONNECTORS = (connector("u", "input", unit="m"), connector("k", "input", "Integer"),
                   connector("gain", "parameter"))
REFERENCE_CONNECTIONS = (connection("source.y", "sink.u"), connection("source.n", "sink.k"))
REFERENCE_FILES = {
    "resources/source_a.ssv": ssv_file("A", [("gain", "Real", "2.5"), ("count", "Integer", "3"),
                                             ("enabled", "Boolean", "true"),
                                             ("label", "String", "hello")]),
    "resources/sink_b.ssv": ssv_file("B", [("gain", "Real", "7")]),
    "resources/sink_c.ssv": ssv_file("C", [("gain", "Real", "8.0")]),
    "resources/system_s1.ssv": ssv_file("S1", [("sink.gain", "Real", "9.0")]),
    "resources/source_b.ssv": ssv_file("B", [("gain", "Real", "5.0")]),
}


def reference_ssd(source_connectors=SOURCE_CONNECTORS, sink_connectors=SINK_CONNECTORS,
                  connections=REFERENCE_CONNECTIONS, **experiment):
    source_bindings = (binding("resources/source_a.ssv"),
                       binding(inline=parameter_set("B", [("gain", "Real", "4.0")],
                                                    declare_namespace=False)))
    sink_bindings = (binding("resources/sink_b.ssv"), binding("resources/sink_c.ssv"))
    system_bindings = (binding("resources/system_s1.ssv"),
                       binding("resources/source_b.ssv", prefix="source."))
    return ssd([component("source", "resources/block.fmu", source_connectors, source_bindings),
                component("sink", "resources/block.fmu", sink_connectors, sink_bindings)],
               connections, system_bindings, **experiment)


def write_ssp(path: Path, ssd_text, fmu: Path | None, files=None) -> Path:
    """An .ssp with SystemStructure.ssd (when not None), resources/block.fmu and `files`."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        if ssd_text is not None:
            archive.writestr("SystemStructure.ssd", ssd_text)
        if fmu is not None:
            archive.write(fmu, "resources/block.fmu")
        for name, content in (files or {}).items():
            archive.writestr(name, content)
    return path


def write_reference_ssp(path: Path, fmu: Path, ssd_text=None, extra_files=None) -> Path:
    files = dict(REFERENCE_FILES)
    files.update(extra_files or {})
    return write_ssp(path, reference_ssd() if ssd_text is None else ssd_text, fmu, files)


def lie_about_size(archive: Path, entry: str, declared: int) -> None:
    """Patch the uncompressed size in the local and central headers of `entry`."""
    data = bytearray(archive.read_bytes())
    name = entry.encode()
    for signature, size_offset, name_offset in ((b"PK\x03\x04", 22, 30), (b"PK\x01\x02", 24, 46)):
        at = data.find(signature)
        while at >= 0:
            if data[at + name_offset:at + name_offset + len(name)] == name:
                data[at + size_offset:at + size_offset + 4] = struct.pack("<I", declared)
            at = data.find(signature, at + 1)
    archive.write_bytes(bytes(data))
