"""Read an SSP 1.0 archive into a `System`, safely: `load_ssp(archive, workdir, *, limits=None)`.

The archive is untrusted input: entries that leave the archive, links, duplicates and zip bombs
are refused, XML is parsed by `xmlsafe`, the SSD and SSV files are validated against the SSP 1.0
schemas, and what is not supported (nested systems, signal dictionaries, mappings...) is refused,
never ignored. The rules are in docs/ssp-reading.md. Resolving the parameter sets is
`parameters`' job, checking the system against its FMUs `checks`'.
"""
from __future__ import annotations

import posixpath
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import unquote, urlsplit

from lxml import etree

from .errors import ParameterError, SspError
from .parameters import component_for, convert_text
from .bare_fmu import fmu_system, is_bare_fmu
from .ssp_archive import extract
from .ssp_xml import (NS_OSP, NS_SSC, NS_SSD, NS_SSV, SSD_SCHEMA, SSV_SCHEMA, describe_element,
                      qualified_name, tag, validate_against_schema)
from .system import (SOLVER_METHODS, Component, Connection, Connector, Experiment, ParameterSet,
                     ParameterValue, Solver, System)
from .xmlsafe import DEFAULT_LIMITS, ArchiveLimits, read_xml_file

SSD_NAME = "SystemStructure.ssd"

OSP_ANNOTATION_TYPE = "com.opensimulationplatform"
# The run's default recording, an annotation of ssd:DefaultExperiment (docs/ssp-reading.md):
#   <ssc:Annotation type="orchestrator.output">
#     <out:Output xmlns:out="urn:orchestrator:output" interval="0.1" variables="a.* b.y"/>
OUTPUT_ANNOTATION_TYPE = "orchestrator.output"
NS_OUTPUT = "urn:orchestrator:output"
FMU_MIME_TYPE = "application/x-fmu-sharedlibrary"
PARAMETER_SET_MIME_TYPE = "application/x-ssp-parameter-set"
SCALAR_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary")
# How a Model Exchange component is integrated, an annotation of its ssd:Component
# (core/system.Solver, docs/ssp-reading.md):
#   <ssc:Annotation type="orchestrator.solver">
#     <slv:Solver xmlns:slv="urn:orchestrator:solver" method="cvode" relativeTolerance="1e-6"
#                 absoluteTolerance="1e-9" step="0.001"/>
SOLVER_ANNOTATION_TYPE = "orchestrator.solver"
NS_SOLVER = "urn:orchestrator:solver"
IMPLEMENTATIONS = {"any": None, "CoSimulation": "CoSimulation",
                   "ModelExchange": "ModelExchange"}


def _referenced_entries(ssd_path: Path, label: str, limits: ArchiveLimits) -> set[str]:
    """The archive entries the SSD refers to (components' and parameter bindings' `source=`),
    as normalized names; one that is not a plain relative reference is left for
    `resolve_source` to refuse, with its message, when the SSD is read."""
    root = read_xml_file(ssd_path, f"{label}/{ssd_path.name}", limits)
    names = set()
    for element in root.iter(tag(NS_SSD, "Component"), tag(NS_SSD, "ParameterBinding")):
        parts = urlsplit(element.get("source") or "")
        if parts.path and not (parts.scheme or parts.netloc or parts.query or parts.fragment):
            names.add(posixpath.normpath(unquote(parts.path)))
    return names


# --------------------------------------------------------------------------------------------
# SSD reading
# --------------------------------------------------------------------------------------------

@dataclass
class _Context:
    """Where the SSD lives, for resolving sources and naming files in messages."""

    archive: Path
    root: Path  # folder of the SSD (the archive root), resolved
    limits: ArchiveLimits
    ssd_name: str = SSD_NAME   # the SSD read: SystemStructure.ssd or a case's <case>.ssd
    # Where the SSD's structural problems go, each as found (validate lists them all), the
    # element at fault left out; None: the first one is raised (a run stops at it).
    problems: list | None = None

    def found(self, error: SspError) -> None:
        """One structural problem: raised, or listed and the reading goes on."""
        if self.problems is None:
            raise error
        self.problems.append(error)

    def label(self, relative: str) -> str:
        """How a file inside the archive is named in messages: `<archive>/<entry>`."""
        return f"{self.archive}/{relative}"

    @property
    def ssd_label(self) -> str:
        return self.label(self.ssd_name)


def resolve_source(source: str, context: _Context, file: str, element: str) -> tuple[str, Path]:
    """The archive-relative name and the path of a `source=` URI; refused if outside the archive."""
    parts = urlsplit(source)
    if parts.scheme or parts.netloc:
        raise SspError("source must be a relative reference inside the archive (URI schemes, "
                       "file: URIs and absolute paths are refused)", file=file, element=element,
                       value=source)
    if parts.query or parts.fragment:
        raise SspError("source must not carry a query or a fragment", file=file, element=element,
                       value=source)
    path_text = unquote(parts.path)
    if not path_text or "\\" in path_text or "\x00" in path_text or path_text.startswith("/"):
        raise SspError("source must be a relative path with '/' separators", file=file,
                       element=element, value=source)
    relative = posixpath.normpath(path_text)
    if relative == ".." or relative.startswith("../"):
        raise SspError("source leaves the archive", file=file, element=element, value=source)
    path = context.root.joinpath(*relative.split("/"))
    resolved = path.resolve()
    if not resolved.is_relative_to(context.root):
        raise SspError("source leaves the archive", file=file, element=element, value=source)
    if not resolved.is_file():
        raise SspError("source not found in the archive", file=file, element=element,
                       value=source)
    return relative, resolved


def _children(element, namespace: str, local: str):
    return element.iterchildren(tag(namespace, local))


def _child(element, namespace: str, local: str):
    return element.find(tag(namespace, local))


def _scalar_type_element(element, file: str):
    """The (type name, type element) of an `ssc:`/`ssv:` typed element, refusing other types."""
    for child in element.iterchildren():
        if not isinstance(child.tag, str):
            continue
        qname = etree.QName(child)
        if qname.namespace not in (NS_SSC, NS_SSV):
            continue
        if qname.localname in SCALAR_TYPES:
            return qname.localname, child
    return None, None


def _read_connector(element, file: str) -> Connector:
    name = element.get("name")
    type_name, type_element = _scalar_type_element(element, file)
    if type_name is None:
        raise SspError("connector has no type: declare it with a child <ssc:Real/>, "
                       "<ssc:Integer/>, <ssc:Boolean/>, <ssc:String/>, <ssc:Enumeration/> or "
                       "<ssc:Binary/>", file=file, element=describe_element(element),
                       value=name)
    unit = type_element.get("unit") if type_name == "Real" else None
    return Connector(name=name, kind=element.get("kind"), type=type_name, unit=unit)


def _read_component(element, context: _Context, broken: set) -> tuple[Component, object]:
    """A component and its element; the names of its connectors that could not be read are
    added to `broken`."""
    file = context.ssd_label
    name = element.get("name")
    where = describe_element(element)
    mime_type = element.get("type", FMU_MIME_TYPE)
    if mime_type != FMU_MIME_TYPE:
        raise SspError(f"only FMU components ({FMU_MIME_TYPE}) are supported: only flat "
                       f"component-to-component systems are supported", file=file,
                       element=where, value=mime_type)
    implementation = element.get("implementation", "any")
    if implementation not in IMPLEMENTATIONS:
        raise SspError(f"implementation must be one of {', '.join(IMPLEMENTATIONS)}",
                       file=file, element=where, value=implementation)
    solver = _read_solver_annotation(element, file)
    source = element.get("source")
    _, fmu_path = resolve_source(source, context, file, where)
    connectors: dict[str, Connector] = {}
    connectors_element = _child(element, NS_SSD, "Connectors")
    if connectors_element is not None:
        for connector_element in _children(connectors_element, NS_SSD, "Connector"):
            try:
                connector = _read_connector(connector_element, file)
                if connector.name in connectors:
                    raise SspError("duplicate connector name", file=file,
                                   element=describe_element(connector_element),
                                   value=connector.name)
            except SspError as error:
                context.found(error)   # left out: the connections to it are not listed
                if connector_element.get("name") not in connectors:
                    broken.add(connector_element.get("name"))
                continue
            connectors[connector.name] = connector
    return Component(name=name, source=source, fmu_path=fmu_path, connectors=connectors,
                     interface=IMPLEMENTATIONS[implementation], solver=solver), element


def _read_solver_annotation(element, file: str) -> Solver | None:
    """A component's solver annotation (SOLVER_ANNOTATION_TYPE), or None."""
    annotations = _child(element, NS_SSD, "Annotations")
    if annotations is None:
        return None
    for annotation in _children(annotations, NS_SSC, "Annotation"):
        if annotation.get("type") != SOLVER_ANNOTATION_TYPE:
            continue
        for given in annotation.iter(tag(NS_SOLVER, "Solver")):
            where = describe_element(given)
            method = given.get("method", "cvode")
            if method not in SOLVER_METHODS:
                raise SspError(f"unknown solver (expected one of {', '.join(SOLVER_METHODS)})",
                               file=file, element=where, value=method)
            numbers = {key: _float_attribute(given, attribute, file) for key, attribute in (
                ("step_s", "step"), ("relative_tolerance", "relativeTolerance"),
                ("absolute_tolerance", "absoluteTolerance"))}
            for key, value in numbers.items():
                if value is not None and not value > 0:
                    raise ParameterError("must be > 0", file=file, element=where,
                                         value=value)
            return Solver(method=method, step_s=numbers["step_s"],
                          relative_tolerance=numbers["relative_tolerance"] or 1e-5,
                          absolute_tolerance=numbers["absolute_tolerance"])
    return None


def _read_connection(element, components: dict[str, Component], file: str,
                     left_out=frozenset()) -> Connection | None:
    """A connection; None if it ends on a component or connector in `left_out` (names, or
    (component, connector) pairs), whose problem is listed already."""
    where = describe_element(element)
    start_element = element.get("startElement")
    end_element = element.get("endElement")
    start_connector = element.get("startConnector")
    end_connector = element.get("endConnector")
    if not start_element or not end_element:
        missing = "startElement" if not start_element else "endElement"
        raise SspError(f"connection to the system's own connectors (no {missing}): only flat "
                       f"component-to-component systems are supported", file=file, element=where,
                       value=start_connector if not start_element else end_connector)
    for transformation in ("LinearTransformation", "BooleanMappingTransformation",
                           "IntegerMappingTransformation", "EnumerationMappingTransformation"):
        if _child(element, NS_SSC, transformation) is not None:
            raise SspError("connection transformations are not supported", file=file,
                           element=where, value=transformation)
    for component_name, connector_name in ((start_element, start_connector),
                                           (end_element, end_connector)):
        if component_name in left_out or (component_name, connector_name) in left_out:
            return None   # its end is a problem listed already
        component = components.get(component_name)
        if component is None:
            raise SspError("connection names an unknown component", file=file, element=where,
                           value=component_name)
        if connector_name not in component.connectors:
            raise SspError(f"connection names a connector not declared on component "
                           f"{component_name!r} in the SSD", file=file, element=where,
                           value=f"{component_name}.{connector_name}")
    return Connection(start_element, start_connector, end_element, end_connector)


def _float_attribute(element, attribute: str, file: str) -> float | None:
    text = element.get(attribute)
    if text is None:
        return None
    try:
        value = convert_text("Real", text)
    except ValueError:
        raise SspError(f"{attribute} is not a number", file=file,
                       element=describe_element(element), value=text) from None
    if value != value or value in (float("inf"), float("-inf")):
        raise ParameterError(f"{attribute} must be finite", file=file,
                             element=describe_element(element), value=text)
    return value


def _read_experiment(root, file: str) -> Experiment:
    element = _child(root, NS_SSD, "DefaultExperiment")
    if element is None:
        return Experiment()
    start_time = _float_attribute(element, "startTime", file)
    stop_time = _float_attribute(element, "stopTime", file)
    step_size = None
    output = {}
    annotations = _child(element, NS_SSD, "Annotations")
    if annotations is not None:
        for annotation in _children(annotations, NS_SSC, "Annotation"):
            if annotation.get("type") == OUTPUT_ANNOTATION_TYPE:
                output = _read_output_annotation(annotation, file)
            if annotation.get("type") != OSP_ANNOTATION_TYPE:
                continue
            for algorithm in annotation.iter(tag(NS_OSP, "FixedStepAlgorithm")):
                if algorithm.get("baseStepSize") is None:
                    raise SspError("osp:FixedStepAlgorithm has no baseStepSize", file=file,
                                   element=describe_element(algorithm))
                step_size = _float_attribute(algorithm, "baseStepSize", file)
                if step_size <= 0.0:
                    raise ParameterError("baseStepSize must be > 0", file=file,
                                         element=describe_element(algorithm),
                                         value=algorithm.get("baseStepSize"))
    start_time = 0.0 if start_time is None else start_time
    if stop_time is not None and stop_time <= start_time:
        raise ParameterError(f"stopTime must be > startTime = {start_time}", file=file,
                             element=describe_element(element), value=element.get("stopTime"))
    return Experiment(start_time=start_time, stop_time=stop_time, step_size=step_size,
                      **output)


def _read_output_annotation(annotation, file: str) -> dict:
    """The default recording of an output annotation: {output_interval, output_variables}."""
    found = {}
    for output in annotation.iter(tag(NS_OUTPUT, "Output")):
        if output.get("interval") is not None:
            interval = _float_attribute(output, "interval", file)
            if interval <= 0.0:
                raise ParameterError("interval must be > 0", file=file,
                                     element=describe_element(output),
                                     value=output.get("interval"))
            found["output_interval"] = interval
        if output.get("variables") is not None:
            found["output_variables"] = tuple(output.get("variables").split())
    return found


# --------------------------------------------------------------------------------------------
# Parameter values
# --------------------------------------------------------------------------------------------

def _read_parameter_set(set_element, file: str, source: str, component: str | None,
                        prefix: str, component_names) -> ParameterSet:
    """Values of one schema-valid `ssv:ParameterSet` bound to `component` or to the system."""
    if etree.QName(set_element) != etree.QName(NS_SSV, "ParameterSet"):
        raise SspError("parameter source is not an ssv:ParameterSet", file=file,
                       element=describe_element(set_element), value=qualified_name(set_element))
    parameter_set = ParameterSet(name=set_element.get("name"), component=component, source=source)
    parameters = _child(set_element, NS_SSV, "Parameters")
    for parameter in _children(parameters, NS_SSV, "Parameter"):
        name = parameter.get("name")
        origin = f'{file}: ssv:Parameter name="{name}" (line {parameter.sourceline})'
        type_name, type_element = _scalar_type_element(parameter, file)
        if type_name is None:
            raise SspError("parameter has no value element", file=file,
                           element=describe_element(parameter), value=name)
        text = type_element.get("value")
        try:
            value = convert_text(type_name, text)
        except ValueError:
            raise SspError(f"value does not convert to {type_name}", file=file,
                           element=describe_element(parameter), value=text) from None
        full_name = prefix + name
        if component is None:
            owner = component_for(full_name, component_names)
            if owner is None:
                raise SspError("system-level parameter name must be 'component.variable' with a "
                               "known component", file=file, element=describe_element(parameter),
                               value=full_name)
            variable = full_name[len(owner) + 1:]
        else:
            owner, variable = component, full_name
        parameter_set.values.append(ParameterValue(component=owner, variable=variable,
                                                   type=type_name, value=value, origin=origin))
    return parameter_set


def _read_bindings(owner_element, component: str | None, context: _Context,
                   component_names) -> list[ParameterSet]:
    """The parameter sets of the `ssd:ParameterBindings` of a component or of the system."""
    bindings = _child(owner_element, NS_SSD, "ParameterBindings")
    if bindings is None:
        return []
    ssd_file = context.ssd_label
    sets: list[ParameterSet] = []
    for binding in _children(bindings, NS_SSD, "ParameterBinding"):
        where = describe_element(binding)
        mime_type = binding.get("type", PARAMETER_SET_MIME_TYPE)
        if mime_type != PARAMETER_SET_MIME_TYPE:
            raise SspError(f"only {PARAMETER_SET_MIME_TYPE} bindings are supported",
                           file=ssd_file, element=where, value=mime_type)
        if binding.get("sourceBase", "SSD") != "SSD":
            raise SspError('sourceBase="component" is not supported', file=ssd_file,
                           element=where, value=binding.get("sourceBase"))
        if _child(binding, NS_SSD, "ParameterMapping") is not None:
            raise SspError("parameter mappings are not supported", file=ssd_file, element=where,
                           value="ssd:ParameterMapping")
        prefix = binding.get("prefix", "")
        source = binding.get("source")
        inline = _child(binding, NS_SSD, "ParameterValues")
        if source and inline is not None:
            raise SspError("a binding has either source= or inline ssd:ParameterValues, not both",
                           file=ssd_file, element=where, value=source)
        if source:
            relative, path = resolve_source(source, context, ssd_file, where)
            file = context.label(relative)
            set_element = read_xml_file(path, file, context.limits)
            validate_against_schema(set_element, SSV_SCHEMA, file)
            sets.append(_read_parameter_set(set_element, file, relative, component, prefix,
                                            component_names))
        elif inline is not None:
            set_elements = [child for child in inline.iterchildren() if isinstance(child.tag, str)]
            if len(set_elements) != 1:
                raise SspError("inline ssd:ParameterValues must hold exactly one "
                               "ssv:ParameterSet", file=ssd_file, element=where,
                               value=len(set_elements))
            validate_against_schema(set_elements[0], SSV_SCHEMA, ssd_file)
            sets.append(_read_parameter_set(set_elements[0], ssd_file, "inline", component,
                                            prefix, component_names))
        else:
            raise SspError("parameter binding has neither source= nor inline values",
                           file=ssd_file, element=where)
    return sets


def _read_ssd(context: _Context, archive: Path, variants: list[str]) -> System:
    ssd_path = context.root / context.ssd_name
    if not (context.root / SSD_NAME).is_file():
        raise SspError(f"no {SSD_NAME} at the root of the archive", file=str(archive),
                       element=SSD_NAME)
    file = context.ssd_label
    root = read_xml_file(ssd_path, file, context.limits)
    validate_against_schema(root, SSD_SCHEMA, file)
    system_element = _child(root, NS_SSD, "System")
    if _child(system_element, NS_SSD, "SignalDictionaries") is not None:
        context.found(SspError("signal dictionaries are not supported", file=file,
                               element=describe_element(system_element),
                               value="ssd:SignalDictionaries"))

    components: dict[str, Component] = {}
    left_out: set = set()   # components and (component, connector)s whose problem is listed
    component_elements = []
    elements = _child(system_element, NS_SSD, "Elements")
    for element in (elements.iterchildren() if elements is not None else ()):
        if not isinstance(element.tag, str):
            continue
        local = etree.QName(element).localname
        if local != "Component":
            context.found(SspError(f"ssd:{local} inside the system: only flat "
                                   f"component-to-component systems are supported", file=file,
                                   element=describe_element(element),
                                   value=element.get("name")))
            left_out.add(element.get("name"))
            continue
        try:
            broken: set = set()
            component, component_element = _read_component(element, context, broken)
            left_out.update((component.name, name) for name in broken)
            if component.name in components:
                raise SspError("duplicate component name", file=file,
                               element=describe_element(element), value=component.name)
        except SspError as error:
            context.found(error)
            if element.get("name") not in components:   # not the first of a duplicate
                left_out.add(element.get("name"))
            continue
        components[component.name] = component
        component_elements.append(component_element)
    connections = _read_connections(system_element, components, context, left_out)
    parameter_sets: list[ParameterSet] = []
    for owner, name in [*((e, e.get("name")) for e in component_elements),
                        (system_element, None)]:
        try:
            parameter_sets += _read_bindings(owner, name, context, components)
        except SspError as error:
            context.found(error)

    return System(archive=archive, name=system_element.get("name"), components=components,
                  connections=connections, parameter_sets=parameter_sets,
                  experiment=_read_experiment(root, file), ssd_name=context.ssd_name,
                  variants=variants)


def _read_connections(system_element, components: dict[str, Component], context: _Context,
                      left_out: set) -> list[Connection]:
    """The system's connections, each problem found (context.found)."""
    connections: list[Connection] = []
    connections_element = _child(system_element, NS_SSD, "Connections")
    for element in () if connections_element is None else \
            _children(connections_element, NS_SSD, "Connection"):
        try:
            connection = _read_connection(element, components, context.ssd_label, left_out)
        except SspError as error:
            context.found(error)
            continue
        if connection is not None:
            connections.append(connection)
    return connections


def _case_ssds(entry_names) -> list[str]:
    """The cases of an archive: the stems of the SSDs at its root other than the default."""
    return sorted(posixpath.splitext(name)[0] for name in entry_names
                  if "/" not in name and name.endswith(".ssd") and name != SSD_NAME)


def load_ssp(archive: Path, workdir: Path, *, limits: ArchiveLimits | None = None,
             case: str | None = None, problems: list | None = None) -> System:
    """Read an SSP archive (or a directory holding SystemStructure.ssd) into a System.

    With `case`, the archive's `<case>.ssd` is read when it has one (one SSD per case,
    docs/ssp-reading.md), else its SystemStructure.ssd, whose parameter bindings then name
    the case (`parameters.resolve_parameters`).
    The archive is extracted under `workdir` (created if needed; use a fresh directory); a
    directory is read in place (`workdir` unused). Raises SspError (unreadable, unsafe or
    unsupported input) or ParameterError (experiment settings out of range).

    With `problems` (a list), the SSD's structural problems (its components, connectors,
    connections and bindings) are appended to it, each an SspError, and the System holds
    what could be read; else the first one is raised. What makes the SSD unreadable (no
    SSD, bad XML, the schema) is raised either way.
    """
    archive = Path(archive)
    limits = DEFAULT_LIMITS if limits is None else limits
    if not archive.exists():
        raise SspError("SSP archive not found", file=str(archive))
    if is_bare_fmu(archive):   # an FMU alone: a system of one component (core/bare_fmu.py)
        return fmu_system(archive)
    case_ssd = f"{case}.ssd" if case else SSD_NAME
    if archive.is_dir():
        root = archive.resolve()
        variants = _case_ssds(p.name for p in root.glob("*.ssd"))
    else:   # the SSDs first, then only what one refers to: an unused member is never unpacked
        names = extract(archive, Path(workdir), limits, wanted={SSD_NAME, case_ssd})
        variants = _case_ssds(names)
        root = Path(workdir).resolve()
    ssd_name = case_ssd if case in variants else SSD_NAME
    if not archive.is_dir() and (root / ssd_name).is_file():
        extract(archive, Path(workdir), limits,
                 wanted=_referenced_entries(root / ssd_name, str(archive), limits))
    return _read_ssd(_Context(archive=archive, root=root, limits=limits, ssd_name=ssd_name,
                              problems=problems), archive, variants)
