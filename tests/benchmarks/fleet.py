"""A fleet of N AUHs in one system, made from the circle archive (for the benchmark).

    python tests/benchmarks/fleet.py N OUT.ssp

Every component of the circle's default SSD (vehicle, guidance, autopilot) is repeated N times
as `<name>_<i>`, with its connections; vehicle i follows a circle of radius 10 + 2 i m about
the origin, so that no two systems are the same run. Each guidance copy gets a parameter file
of its own: the circle's default guidance values with `path` replaced. The FMUs are the
archive's own, shared by the copies (one file, N instances).
"""
import copy
import sys
import xml.etree.ElementTree as ElementTree
import zipfile
from pathlib import Path

SSD = "SystemStructure.ssd"
NAMESPACES = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
              "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
              "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
              "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations"}
RADIUS_M = 10.0        # the first vehicle's circle: the paper's (section 4.2)
RADIUS_STEP_M = 2.0    # each next vehicle's circle is this much larger
GUIDANCE_FMU = "resources/guidance.fmu"


def _q(prefix: str, tag: str) -> str:
    return f"{{{NAMESPACES[prefix]}}}{tag}"


def _path_parameter_set(ssv_text: bytes, path: str) -> bytes:
    """The parameter set with its `path` parameter set to `path` (added if absent)."""
    root = ElementTree.fromstring(ssv_text)
    parameters = root.find("ssv:Parameters", NAMESPACES)
    for parameter in parameters.findall("ssv:Parameter", NAMESPACES):
        if parameter.get("name") == "path":
            parameters.remove(parameter)
    parameter = ElementTree.SubElement(parameters, _q("ssv", "Parameter"), name="path")
    ElementTree.SubElement(parameter, _q("ssv", "String"), value=path)
    return ElementTree.tostring(root, encoding="utf-8", xml_declaration=True)


def make_fleet(circle_archive: Path, count: int, output: Path) -> Path:
    """Write the fleet archive of `count` AUHs to `output`."""
    for prefix, uri in NAMESPACES.items():
        ElementTree.register_namespace(prefix, uri)
    with zipfile.ZipFile(circle_archive) as source:
        members = {name: source.read(name) for name in source.namelist()}
    root = ElementTree.fromstring(members[SSD])
    system = root.find("ssd:System", NAMESPACES)
    elements = system.find("ssd:Elements", NAMESPACES)
    connections = system.find("ssd:Connections", NAMESPACES)
    originals = list(elements)
    links = list(connections)
    for element in originals:
        elements.remove(element)
    for link in links:
        connections.remove(link)
    for i in range(count):
        radius = RADIUS_M + RADIUS_STEP_M * i
        for element in originals:
            twin = copy.deepcopy(element)
            twin.set("name", f"{element.get('name')}_{i}")
            if element.get("source") == GUIDANCE_FMU:
                _bind_path(twin, members, i, f"circle(cx=0, cy=0, R={radius:g}, dir=ccw)")
            elements.append(twin)
        for link in links:
            twin = copy.deepcopy(link)
            for end in ("startElement", "endElement"):
                twin.set(end, f"{link.get(end)}_{i}")
            connections.append(twin)
    system.set("name", f"fleet{count}")
    members[SSD] = ElementTree.tostring(root, encoding="utf-8", xml_declaration=True)
    output.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(output, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    return output


def _bind_path(component, members: dict, index: int, path: str) -> None:
    """Give a guidance copy its own parameter file: its default set with `path` replaced."""
    bindings = component.find("ssd:ParameterBindings", NAMESPACES)
    if bindings is None:
        bindings = ElementTree.SubElement(component, _q("ssd", "ParameterBindings"))
    first = bindings.find("ssd:ParameterBinding", NAMESPACES)
    name = f"resources/fleet_guidance_{index}.ssv"
    base = members[first.get("source")] if first is not None else (
        b'<ssv:ParameterSet xmlns:ssv="' + NAMESPACES["ssv"].encode() +
        b'" version="1.0" name="fleet"><ssv:Parameters/></ssv:ParameterSet>')
    members[name] = _path_parameter_set(base, path)
    for binding in list(bindings):
        bindings.remove(binding)
    ElementTree.SubElement(bindings, _q("ssd", "ParameterBinding"), source=name)


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    from orchestrator import api
    circle = api.ensure_built(Path(__file__).resolve().parents[2] / "ssp" / "circle.ssp",
                              log=lambda _m: None)
    print(make_fleet(circle, int(sys.argv[1]), Path(sys.argv[2])))
