"""The FMI 3.0 modelDescription.xml and buildDescription.xml of a C block, derived from its
completed FMI 2.0 description (cbuild.model_description), so that both builds of one block
declare the same variables, value references, start values, units, ranges, descriptions and
dependencies by construction.

The mapping (FMI 3.0.1, section 2.4): ScalarVariable + Real/Integer/Boolean/String become
Float64/Int32/Boolean/String elements (a String's start is a <Start value="..."/> child);
the independent variable time is added after the table's variables;
ModelStructure refers to value references instead of 1-based indices: an <Output> per
output, an <InitialUnknown> per output with its initial dependencies; the FMI 2.0
CoSimulation attributes are renamed where FMI 3.0 renamed them and dropped where it has none
(canInterpolateInputs, canRunAsynchronuously, canNotUseMemoryManagementFunctions: FMI 3.0 has
no input interpolation flag, no asynchronous mode and no memory callbacks); the source files
go to sources/buildDescription.xml (FMI 3.0, section 2.5.1).
"""
from xml.etree import ElementTree as ET

FMI3_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}
_RENAMED = {"canGetAndSetFMUstate": "canGetAndSetFMUState",
            "canSerializeFMUstate": "canSerializeFMUState",
            "providesDirectionalDerivative": "providesDirectionalDerivatives"}
_DROPPED = {"canInterpolateInputs", "canRunAsynchronuously", "canNotUseMemoryManagementFunctions"}
_VARIABLE_KEYS = ("name", "valueReference", "description", "causality", "variability", "initial")
_TYPED_KEYS = ("start", "unit", "min", "max")


def _variable(scalar: ET.Element) -> ET.Element:
    typed = scalar[0]
    element = ET.Element(FMI3_TYPES[typed.tag])
    for key in _VARIABLE_KEYS:
        if scalar.get(key) is not None:
            element.set(key, scalar.get(key))
    for key in _TYPED_KEYS:
        value = typed.get(key)
        if value is None:
            continue
        if typed.tag == "String" and key == "start":
            ET.SubElement(element, "Start", value=value)
        else:
            element.set(key, value)
    return element


def _model_structure(fmi2: ET.Element, references: list[str]) -> ET.Element:
    """Outputs and InitialUnknowns by value reference (FMI 2.0 used 1-based indices)."""
    structure = ET.Element("ModelStructure")
    old = fmi2.find("ModelStructure")
    for unknown in old.find("Outputs") if old.find("Outputs") is not None else ():
        ET.SubElement(structure, "Output", valueReference=references[int(unknown.get("index")) - 1])
    for unknown in old.find("InitialUnknowns") if old.find("InitialUnknowns") is not None else ():
        dependencies = " ".join(references[int(i) - 1] for i in unknown.get("dependencies").split())
        ET.SubElement(structure, "InitialUnknown",
                      valueReference=references[int(unknown.get("index")) - 1],
                      dependencies=dependencies)
    return structure


def model_description(fmi2: ET.Element) -> ET.Element:
    """The FMI 3.0 description (instantiationToken still empty) of a completed FMI 2.0 one."""
    root = ET.Element("fmiModelDescription", {"fmiVersion": "3.0"})
    for key in ("modelName", "description", "author", "license", "generationTool",
                "variableNamingConvention"):
        if fmi2.get(key) is not None:
            root.set(key, fmi2.get(key))
    root.set("instantiationToken", "")
    cosim_2 = fmi2.find("CoSimulation")
    cosim = ET.SubElement(root, "CoSimulation", modelIdentifier=cosim_2.get("modelIdentifier"))
    for key, value in cosim_2.attrib.items():
        if key != "modelIdentifier" and key not in _DROPPED:
            cosim.set(_RENAMED.get(key, key), value)
    cosim.set("hasEventMode", "false")
    cosim.set("providesIntermediateUpdate", "false")
    cosim.set("mightReturnEarlyFromDoStep", "false")
    units = fmi2.find("UnitDefinitions")  # the same content in FMI 3.0
    if units is None:
        units = ET.Element("UnitDefinitions")
    if not any(unit.get("name") == "s" for unit in units):  # the unit of time
        ET.SubElement(ET.SubElement(units, "Unit", name="s"), "BaseUnit", s="1")
    root.append(units)
    if fmi2.find("LogCategories") is not None:
        root.append(fmi2.find("LogCategories"))
    variables = ET.SubElement(root, "ModelVariables")
    references = []
    for scalar in fmi2.find("ModelVariables"):
        variables.append(_variable(scalar))
        references.append(scalar.get("valueReference"))
    # FMI 3.0 requires the independent variable; its value reference follows the table's
    # (fmu_instance.c answers it with the instance's time)
    ET.SubElement(variables, "Float64", name="time", valueReference=str(len(references)),
                  causality="independent", variability="continuous", unit="s",
                  description="Simulation time")
    root.append(_model_structure(fmi2, references))
    return root


def build_description(model_identifier: str, sources: list[str]) -> bytes:
    """sources/buildDescription.xml: one build configuration of C99 files."""
    root = ET.Element("fmiBuildDescription", fmiVersion="3.0")
    configuration = ET.SubElement(root, "BuildConfiguration", modelIdentifier=model_identifier)
    files = ET.SubElement(configuration, "SourceFileSet", language="C99")
    for name in sources:
        ET.SubElement(files, "SourceFile", name=name)
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"
