"""The SSDs of an archive, made from an SSP source folder: one SSD per case, each of which
every host reads the same way (the design and why: docs/ssp-reading.md, "Cases").

A component's parameter sets are the bindings its source SSD lists (the first is its default),
then every `resources/<component>_*.ssv` file the SSD does not list, by file name: adding a
case is adding its `.ssv` files. A case is a set name. The archive gets

- `SystemStructure.ssd`: each component bound to its default set only (the default case);
- `<case>.ssd` for every other case, named `<case>`: each component bound to its sets of that
  name, or to its default when it has none (a set shared by all cases, as the autopilot's);
- in every SSD, the `org.openmodelica` annotation naming OMSimulator's fixed-step master with
  the SSD's step, which OMSimulator needs on the root system before it loads anything.

Bindings of the system itself are kept as written, in every SSD.
"""
import copy
import re
from pathlib import Path
from typing import NamedTuple

from lxml import etree

from ..core.errors import OrchestratorError
from ..core.ssp import NS_OSP, NS_SSC, NS_SSD, NS_SSV, SSD_NAME
from ..core.xmlsafe import DEFAULT_LIMITS, read_xml_file

NS_OMS = "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"
OMS_ANNOTATION_TYPE = "org.openmodelica"
# OMSimulator's tolerances apply to its variable-step solvers only; the fixed-step master
# ("oms-ma") ignores them, but the annotation needs them.
OMS_TOLERANCE = "1e-4"
_CASE_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


class SetBinding(NamedTuple):
    """One parameter set of a component: its name and its binding element (as it goes into
    an SSD)."""

    name: str
    element: object


def _ssd(local: str) -> str:
    return f"{{{NS_SSD}}}{local}"


def _set_name(path: Path, label: str) -> str:
    root = read_xml_file(path, label, DEFAULT_LIMITS)
    if root.tag != f"{{{NS_SSV}}}ParameterSet" or not root.get("name"):
        raise OrchestratorError("a parameter file must hold one named ssv:ParameterSet",
                                file=label, element=root.tag, value=root.get("name"))
    return root.get("name")


def _binding_name(binding, source: Path, ssd_label: str) -> str:
    """The set name of an ssd:ParameterBinding of the source SSD (file or inline)."""
    inline = binding.find(f"{_ssd('ParameterValues')}/{{{NS_SSV}}}ParameterSet")
    if inline is not None:
        return inline.get("name") or ""
    relative = binding.get("source") or ""
    path = source.joinpath(*relative.split("/"))
    if not path.is_file():
        raise OrchestratorError("the SSD binds a parameter file that is not in the source "
                                "folder", file=ssd_label, element="ssd:ParameterBinding",
                                value=relative)
    return _set_name(path, str(path))


def _owner(stem: str, component_names) -> str | None:
    """The component a `resources/<component>_<case>.ssv` file is for (the longest name)."""
    matches = [name for name in component_names if stem.startswith(name + "_")]
    return max(matches, key=len) if matches else None


def component_sets(root, source: Path) -> dict[str, list[SetBinding]]:
    """component -> its parameter sets, default first (see the module docstring)."""
    ssd_label = str(source / SSD_NAME)
    components = {c.get("name"): c for c in root.iter(_ssd("Component"))}
    sets: dict[str, list[SetBinding]] = {name: [] for name in components}
    listed = set()
    for name, component in components.items():
        for binding in component.iter(_ssd("ParameterBinding")):
            listed.add(binding.get("source"))
            sets[name].append(SetBinding(_binding_name(binding, source, ssd_label), binding))
    listed.update(b.get("source") for b in root.iter(_ssd("ParameterBinding")))
    for path in sorted((source / "resources").glob("*.ssv")):
        relative = f"resources/{path.name}"
        if relative in listed:
            continue
        owner = _owner(path.stem, components)
        if owner is None:
            raise OrchestratorError(
                f"a parameter file must be named <component>_<case>.ssv for one of the "
                f"components ({', '.join(components)}), or be bound in the SSD",
                file=str(path), element="file name", value=path.name)
        binding = etree.Element(_ssd("ParameterBinding"), source=relative)
        sets[owner].append(SetBinding(_set_name(path, str(path)), binding))
    return sets


def case_names(sets: dict[str, list[SetBinding]]) -> tuple[list[str], list[str]]:
    """(the set names of the default case, the other cases in order of first appearance)."""
    defaults = [own[0].name for own in sets.values() if own]
    others: list[str] = []
    for own in sets.values():
        others += [s.name for s in own if s.name not in defaults and s.name not in others]
    return defaults, others


def _step_size(root, ssd_label: str) -> str:
    for algorithm in root.iter(f"{{{NS_OSP}}}FixedStepAlgorithm"):
        if algorithm.get("baseStepSize"):
            return algorithm.get("baseStepSize")
    raise OrchestratorError("OMSimulator's annotation needs the step: give the "
                            "DefaultExperiment an osp:FixedStepAlgorithm baseStepSize",
                            file=ssd_label, element="ssd:DefaultExperiment")


def add_omsimulator_annotation(root, ssd_label: str) -> None:
    """Name OMSimulator's fixed-step master on the root system (unless the SSD does)."""
    system = root.find(_ssd("System"))
    annotations = system.find(_ssd("Annotations"))
    if annotations is None:
        last = system[len(system) - 1] if len(system) else None
        annotations = etree.SubElement(system, _ssd("Annotations"))
        if last is not None:   # the new element on a line of its own, like its siblings
            annotations.tail, last.tail = last.tail, system.text
    if any(a.get("type") == OMS_ANNOTATION_TYPE for a in annotations):
        return
    annotation = etree.SubElement(annotations, f"{{{NS_SSC}}}Annotation",
                                  type=OMS_ANNOTATION_TYPE)
    oms = etree.SubElement(annotation, f"{{{NS_OMS}}}Annotations", nsmap={"oms": NS_OMS})
    information = etree.SubElement(oms, f"{{{NS_OMS}}}SimulationInformation")
    etree.SubElement(information, f"{{{NS_OMS}}}FixedStepMaster", description="oms-ma",
                     stepSize=_step_size(root, ssd_label), absoluteTolerance=OMS_TOLERANCE,
                     relativeTolerance=OMS_TOLERANCE)


def _rebind(bindings, chosen: list[SetBinding]) -> None:
    """Replace the children of an ssd:ParameterBindings, keeping the source's layout."""
    children = list(bindings)
    between = children[0].tail if len(children) > 1 else bindings.text
    last_tail = children[-1].tail if children else None
    for old in children:
        bindings.remove(old)
    for index, set_binding in enumerate(chosen):
        element = copy.deepcopy(set_binding.element)
        element.tail = last_tail if index == len(chosen) - 1 else between
        bindings.append(element)


def _case_ssd(source_root, sets: dict[str, list[SetBinding]], case: str | None,
              ssd_label: str) -> bytes:
    """One SSD of the archive: each component bound to its sets of `case` (None: the
    default), else to its default set."""
    # a copy, with the comments around the root
    root = etree.fromstring(etree.tostring(source_root.getroottree()))
    tree = root.getroottree()
    for component in root.iter(_ssd("Component")):
        own = sets[component.get("name")]
        bindings = component.find(_ssd("ParameterBindings"))
        if bindings is None and own:
            bindings = etree.SubElement(component, _ssd("ParameterBindings"))
        if bindings is not None:
            _rebind(bindings, [s for s in own if s.name == case] or own[:1])
    if case is not None:
        root.set("name", case)
    add_omsimulator_annotation(root, ssd_label)
    return etree.tostring(tree, xml_declaration=True, encoding="UTF-8") + b"\n"


def archive_ssds(source: Path) -> dict[str, bytes]:
    """The SSD entries of the archive of the source folder `source`: `SystemStructure.ssd`
    and one `<case>.ssd` per case other than the default."""
    ssd_label = str(source / SSD_NAME)
    root = read_xml_file(source / SSD_NAME, ssd_label, DEFAULT_LIMITS)
    sets = component_sets(root, source)
    _defaults, others = case_names(sets)
    entries = {SSD_NAME: _case_ssd(root, sets, None, ssd_label)}
    for case in others:
        if not _CASE_NAME.fullmatch(case) or case == Path(SSD_NAME).stem:
            raise OrchestratorError("a case name must be an identifier (letters, digits, _), "
                                    "as it names the case's SSD", file=ssd_label,
                                    element="ssv:ParameterSet name", value=case)
        entries[f"{case}.ssd"] = _case_ssd(root, sets, case, ssd_label)
    return entries
