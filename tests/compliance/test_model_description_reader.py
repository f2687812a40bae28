"""The master's own modelDescription.xml reader (orchestrator/core/modeldescription.py) against
a second implementation, fmpy's `read_model_description(validate=False)`: the same records,
attribute by attribute, for every FMU the project builds (pythonfmu and C, FMI 2.0 and 3.0,
the C toy block with every type) and for synthetic descriptions of every FMI 2.0 and 3.0 type;
what leaves a variable undefined refused, naming the file, the element and the value; and a
reader that imports neither fmpy nor numpy nor attrs (`import fmpy` costs ~125 ms of start-up)."""
import pickle
import subprocess
import sys
from pathlib import Path

import pytest
from fmpy import read_model_description

from orchestrator.core.errors import SspError
from orchestrator.core.modeldescription import model_description

ROOT = Path(__file__).resolve().parents[2]

DESCRIPTION_ATTRIBUTES = ("fmiVersion", "modelName", "guid", "instantiationToken", "description",
                          "author", "version", "copyright", "license", "generationTool",
                          "generationDateAndTime", "variableNamingConvention")
CO_SIMULATION_ATTRIBUTES = ("modelIdentifier", "needsExecutionTool",
                            "canHandleVariableCommunicationStepSize",
                            "canBeInstantiatedOnlyOncePerProcess", "canGetAndSetFMUstate",
                            "canSerializeFMUstate")
VARIABLE_ATTRIBUTES = ("name", "valueReference", "causality", "variability", "initial",
                       "description", "start", "quantity", "unit", "displayUnit", "min", "max",
                       "nominal")
DECLARED_TYPE_ATTRIBUTES = ("name", "type", "quantity", "unit", "displayUnit", "min", "max",
                            "nominal")
# The master names the FMI 3.0 types it runs as FMI 2.0 does (modeldescription._name_types_as_fmi2).
# FMI 3.0's types as the master's `type` names them, SSP 1.0's connector types (its FMI type
# stays in `fmi_type`)
AS_FMI2 = {"Float64": "Real", "Float32": "Real",
           **{f"{sign}Int{bits}": "Integer" for sign in ("", "U") for bits in (8, 16, 32, 64)}}
# fmpy reads no quantity, min or max of FMI 3.0's unsigned types (it looks for names starting
# "Float" or "Int"); ours reads them as for every other number type.
FMPY_UNREAD_UNSIGNED = ("quantity", "min", "max")


def differences(ours, theirs) -> list[str]:
    """Every attribute the two readings give differently, as 'where: ours != fmpy's'."""
    found = []

    def compare(where, mine, other, attributes):
        for attribute in attributes:
            a, b = getattr(mine, attribute), getattr(other, attribute)
            if a != b:
                found.append(f"{where}.{attribute}: {a!r} != {b!r}")

    compare("description", ours, theirs, DESCRIPTION_ATTRIBUTES)
    if (ours.coSimulation is None) != (theirs.coSimulation is None):
        found.append(f"coSimulation: {ours.coSimulation!r} != {theirs.coSimulation!r}")
    elif ours.coSimulation is not None:
        compare("coSimulation", ours.coSimulation, theirs.coSimulation, CO_SIMULATION_ATTRIBUTES)
    if len(ours.modelVariables) != len(theirs.modelVariables):
        found.append(f"{len(ours.modelVariables)} variables != {len(theirs.modelVariables)}")
    for mine, other in zip(ours.modelVariables, theirs.modelVariables):
        unsigned = other.type.startswith("UInt")
        compare(mine.name, mine, other, [a for a in VARIABLE_ATTRIBUTES
                                         if not (unsigned and a in FMPY_UNREAD_UNSIGNED)])
        if hasattr(other, "fmi_type"):   # two of the master's own readings
            named, fmi_type = other.type, other.fmi_type
        else:   # fmpy's: its type names are the FMI types
            named = AS_FMI2.get(other.type, other.type) if ours.fmiVersion.startswith("3.") \
                else other.type
            fmi_type = other.type
        if (mine.type, mine.fmi_type) != (named, fmi_type):
            found.append(f"{mine.name}.type, fmi_type: {mine.type!r}, {mine.fmi_type!r} != "
                         f"{named!r}, {fmi_type!r}")
        if (mine.declaredType is None) != (other.declaredType is None):
            found.append(f"{mine.name}.declaredType: {mine.declaredType!r} != "
                         f"{other.declaredType!r}")
        elif mine.declaredType is not None:
            compare(f"{mine.name}.declaredType", mine.declaredType, other.declaredType,
                    DECLARED_TYPE_ATTRIBUTES)
    return found


def fmpy_as_the_master_names_types(path: Path):
    """fmpy's reading (its type names are the FMI types; `differences` compares the
    master's `type` with their SSP names, its `fmi_type` with them)."""
    return read_model_description(str(path), validate=False)   # `differences` renames


def extracted(folder: Path, text: str) -> Path:
    """An extracted FMU (a folder) holding just this modelDescription.xml."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "modelDescription.xml").write_text(text, encoding="utf-8")
    return folder


# --------------------------------------------------------------------------------------------
# The FMUs the project builds
# --------------------------------------------------------------------------------------------

def test_every_built_fmu_reads_as_fmpy_reads_it(built, toy_fmus):
    fmus = list(built["fmus"].values()) + list(toy_fmus.values())
    versions = set()
    for fmu in fmus:
        ours = model_description(fmu)
        versions.add(ours.fmiVersion)
        assert ours.modelVariables, fmu
        assert differences(ours, fmpy_as_the_master_names_types(fmu)) == [], fmu
    assert versions == {"2.0", "3.0"} and len(fmus) >= 10


# --------------------------------------------------------------------------------------------
# Synthetic descriptions: every type, declared types, defaults
# --------------------------------------------------------------------------------------------

FMI2_EVERY_TYPE = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="every" guid="{{1234}}" description="All types"
    author="me" version="1.2" copyright="c" license="MIT" generationTool="hand"
    generationDateAndTime="2024-01-01T00:00:00Z" variableNamingConvention="structured">
  {co_simulation}
  <UnitDefinitions><Unit name="m"/><Unit name="m/s"/></UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Length"><Real quantity="Length" unit="m" min="0" max="10"
        nominal="2" displayUnit="m"/></SimpleType>
    <SimpleType name="Ratio" description="no unit"><Real min="-1" max="1"/></SimpleType>
    <SimpleType name="Count"><Integer min="0" max="9" quantity="N"/></SimpleType>
    <SimpleType name="Mode"><Enumeration><Item name="a" value="1"/><Item name="b" value="2"/>
      </Enumeration></SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="length" valueReference="0" causality="parameter"
        variability="fixed" initial="exact" description="a length">
      <Real declaredType="Length" start="1.5"/></ScalarVariable>
    <ScalarVariable name="ratio" valueReference="1" causality="input">
      <Real declaredType="Ratio" start="0"/></ScalarVariable>
    <ScalarVariable name="speed" valueReference="2" causality="output">
      <Real unit="m/s" displayUnit="m/s" min="-5" max="5" nominal="3" quantity="Velocity"
          derivative="1"/></ScalarVariable>
    <ScalarVariable name="state" valueReference="3"><Real/></ScalarVariable>
    <ScalarVariable name="count" valueReference="4" causality="parameter" variability="tunable">
      <Integer declaredType="Count" start="3" min="1"/></ScalarVariable>
    <ScalarVariable name="flag" valueReference="5" causality="parameter" variability="fixed">
      <Boolean start="true"/></ScalarVariable>
    <ScalarVariable name="label" valueReference="6" causality="parameter" variability="fixed"
        description="a text"><String start="hello"/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="7" causality="parameter" variability="fixed">
      <Enumeration declaredType="Mode" start="2" min="1" max="2"/></ScalarVariable>
    <ScalarVariable name="limit" valueReference="8" causality="calculatedParameter"
        variability="fixed"><Real/></ScalarVariable>
    <ScalarVariable name="pi" valueReference="9" variability="constant"><Real start="3.14"/>
      </ScalarVariable>
    <ScalarVariable name="time" valueReference="10" causality="independent"><Real/>
      </ScalarVariable>
    <ScalarVariable name="tick" valueReference="011" causality="output" variability="discrete"
        initial="exact"><Integer start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="3" dependencies="2"/><Unknown index="12" dependencies=""/></Outputs>
    <Derivatives><Unknown index="3"/></Derivatives>
    <InitialUnknowns><Unknown index="3"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""
FMI2_CO_SIMULATION = """<CoSimulation modelIdentifier="every" needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true" canBeInstantiatedOnlyOncePerProcess="1"
    canGetAndSetFMUstate="true" canSerializeFMUstate="false"/>"""

FMI3_EVERY_TYPE = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="every3" instantiationToken="{{abcd}}"
    description="All FMI 3.0 types" generationTool="hand" version="3">
  {co_simulation}
  <TypeDefinitions>
    <Float64Type name="Angle" quantity="Angle" unit="rad" min="-4" max="4" nominal="1"/>
    <Float32Type name="Plain"/>
    <Int32Type name="Steps" min="0" max="100"/>
    <UInt16Type name="Small" max="7"/>
    <EnumerationType name="Law"><Item name="los" value="1"/><Item name="ilos" value="2"/>
      </EnumerationType>
  </TypeDefinitions>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="angle" valueReference="1" causality="parameter" declaredType="Angle"
        start="0.5" description="an angle"><Alias name="heading" description="the same"/>
      <Alias name="bearing" displayUnit="deg"/></Float64>
    <Float64 name="rate" valueReference="2" causality="output" unit="rad/s" derivative="1"/>
    <Float64 name="state" valueReference="3"/>
    <Float32 name="gain" valueReference="4" causality="input" declaredType="Plain" start="1"/>
    <Int8 name="i8" valueReference="5" causality="parameter" start="-8" min="-9" max="9"/>
    <UInt8 name="u8" valueReference="6" causality="parameter" start="8" min="1" max="9"/>
    <Int16 name="i16" valueReference="7" causality="input" start="-16"/>
    <UInt16 name="u16" valueReference="8" causality="parameter" declaredType="Small" start="6"/>
    <Int32 name="steps" valueReference="9" causality="parameter" variability="tunable"
        declaredType="Steps" start="10"/>
    <UInt32 name="u32" valueReference="10" causality="output"/>
    <Int64 name="i64" valueReference="11" causality="parameter" start="-64"/>
    <UInt64 name="u64" valueReference="12" causality="parameter" start="64"/>
    <Boolean name="on" valueReference="13" causality="parameter" start="true"/>
    <String name="label" valueReference="14" causality="parameter" start="ignored">
      <Start value="hello"/></String>
    <String name="empty" valueReference="15" causality="parameter"/>
    <Binary name="blob" valueReference="16" causality="parameter"><Start value="0a0b"/></Binary>
    <Clock name="tick" valueReference="17" causality="input" intervalVariability="triggered"/>
    <Enumeration name="law" valueReference="18" causality="parameter" declaredType="Law"
        start="2"/>
    <Float64 name="fixed" valueReference="19" causality="calculatedParameter"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies="1 4"/>
    <Output valueReference="10"/>
    <InitialUnknown valueReference="2"/>
  </ModelStructure>
</fmiModelDescription>
"""
FMI3_CO_SIMULATION = """<CoSimulation modelIdentifier="every3" canGetAndSetFMUState="true"
    canSerializeFMUState="true" canHandleVariableCommunicationStepSize="true"/>"""


@pytest.mark.parametrize("text, co_simulation", [
    (FMI2_EVERY_TYPE, FMI2_CO_SIMULATION), (FMI2_EVERY_TYPE, ""),
    (FMI3_EVERY_TYPE, FMI3_CO_SIMULATION), (FMI3_EVERY_TYPE, "")],
    ids=["fmi2", "fmi2 without CoSimulation", "fmi3", "fmi3 without CoSimulation"])
def test_every_type_reads_as_fmpy_reads_it(tmp_path, text, co_simulation):
    fmu = extracted(tmp_path / "fmu", text.format(co_simulation=co_simulation))
    ours = model_description(fmu)
    theirs = fmpy_as_the_master_names_types(fmu / "modelDescription.xml")
    assert differences(ours, theirs) == []
    assert (ours.coSimulation is None) == (co_simulation == "")


def test_the_synthetic_descriptions_hold_what_the_comparison_must_see(tmp_path):
    """The comparison above compares values, not just Nones: the texts give each attribute."""
    two = model_description(extracted(tmp_path / "two", FMI2_EVERY_TYPE.format(
        co_simulation=FMI2_CO_SIMULATION)))
    three = model_description(extracted(tmp_path / "three", FMI3_EVERY_TYPE.format(
        co_simulation=FMI3_CO_SIMULATION)))
    by_name = {v.name: v for v in two.modelVariables + three.modelVariables}
    assert {v.type for v in two.modelVariables} == {"Real", "Integer", "Boolean", "String",
                                                    "Enumeration"}
    assert {v.type for v in three.modelVariables} == {
        "Real", "Integer", "Boolean", "String", "Binary", "Clock", "Enumeration"}
    assert {v.fmi_type for v in three.modelVariables} == {
        "Float64", "Float32", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64",
        "UInt64", "Boolean", "String", "Binary", "Clock", "Enumeration"}
    assert (by_name["ratio"].causality, by_name["state"].causality) == ("input", "local")
    assert by_name["state"].variability == "continuous" and by_name["state"].initial == \
        "calculated"
    assert (by_name["time"].initial, by_name["pi"].initial, by_name["limit"].initial) == \
        (None, "exact", "calculated")
    assert (by_name["fixed"].variability, by_name["on"].variability, by_name["i16"].variability,
            by_name["i16"].initial) == ("fixed", "fixed", "discrete", "exact")
    assert by_name["length"].declaredType.unit == "m" and by_name["ratio"].declaredType.unit \
        is None and by_name["ratio"].declaredType.min == "-1"
    assert by_name["angle"].declaredType.unit == "rad" and by_name["gain"].declaredType.unit \
        is None
    assert (by_name["label"].start, by_name["blob"].start, by_name["empty"].start) == \
        ("hello", "0a0b", None)
    assert by_name["speed"].unit == "m/s" and by_name["speed"].min == "-5"
    assert by_name["tick"].valueReference == 11 or by_name["tick"].type == "Clock"
    assert by_name["heading"].description == "the same" and by_name["bearing"].description \
        == "an angle" and by_name["bearing"].valueReference == 1
    assert (by_name["u8"].min, by_name["u8"].max) == ("1", "9")   # fmpy leaves them None
    assert two.guid == "{1234}" and three.guid == three.instantiationToken == "{abcd}"
    assert two.coSimulation.canGetAndSetFMUstate and three.coSimulation.canSerializeFMUstate


def test_the_records_survive_pickling_as_a_supervised_run_hands_them_over(tmp_path):
    ours = model_description(extracted(tmp_path / "fmu", FMI3_EVERY_TYPE.format(
        co_simulation=FMI3_CO_SIMULATION)))
    again = pickle.loads(pickle.dumps(ours, protocol=pickle.HIGHEST_PROTOCOL))
    assert differences(again, ours) == []
    assert again.modelVariables[1].declaredType.unit == "rad"


# --------------------------------------------------------------------------------------------
# What is refused
# --------------------------------------------------------------------------------------------

MINIMAL = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="{version}" modelName="m" guid="g" instantiationToken="g">
  <CoSimulation modelIdentifier="m"/>
  <ModelVariables>
    {variables}
  </ModelVariables>
  <ModelStructure>{structure}</ModelStructure>
</fmiModelDescription>
"""
GOOD_2 = '<ScalarVariable name="x" valueReference="0" causality="output"><Real/></ScalarVariable>'
GOOD_3 = '<Float64 name="x" valueReference="0" causality="output"/>'


def fmi2(variables=GOOD_2, structure="", version="2.0"):
    return MINIMAL.format(version=version, variables=variables, structure=structure)


def fmi3(variables=GOOD_3, structure=""):
    return MINIMAL.format(version="3.0", variables=variables, structure=structure)


# (description, what the message must name, whether fmpy's reader refused it too)
REFUSED = [
    pytest.param(fmi2('<ScalarVariable valueReference="7"><Real/></ScalarVariable>'),
                 ["variable without a name", "ScalarVariable (line 5)", "'7'"], False,
                 id="no name"),
    pytest.param(fmi2('<ScalarVariable name="x"><Real/></ScalarVariable>'),
                 ["without a valueReference", "ScalarVariable name='x'"], True,
                 id="no valueReference"),
    pytest.param(fmi2('<ScalarVariable name="x" valueReference="a1"><Real/></ScalarVariable>'),
                 ["not an unsigned 32-bit integer", "ScalarVariable name='x'", "'a1'"], True,
                 id="valueReference not a number"),
    pytest.param(fmi2('<ScalarVariable name="x" valueReference="-1"><Real/></ScalarVariable>'),
                 ["not an unsigned 32-bit integer", "ScalarVariable name='x'", "'-1'"], False,
                 id="negative valueReference"),
    pytest.param(fmi3('<Float64 name="x" valueReference="4294967296"/>'),
                 ["not an unsigned 32-bit integer", "Float64 name='x'", "'4294967296'"], False,
                 id="valueReference over 32 bits"),
    pytest.param(fmi2('<ScalarVariable name="x" valueReference="0"><Float64/></ScalarVariable>'),
                 ["without a type element", "ScalarVariable name='x'", "'Float64'"], True,
                 id="FMI 2.0 unknown type element"),
    pytest.param(fmi2('<ScalarVariable name="x" valueReference="0"/>'),
                 ["without a type element", "ScalarVariable name='x'"], True,
                 id="FMI 2.0 no type element"),
    pytest.param(fmi3('<Double name="x" valueReference="0"/>'),
                 ["not an FMI 3.0 variable element", "Double name='x'", "'Double'"], True,
                 id="FMI 3.0 unknown type element"),
    pytest.param(fmi2('<ScalarVariable name="x" valueReference="0"><Real declaredType="Len"/>'
                      '</ScalarVariable>'),
                 ["declaredType names no type", "ScalarVariable name='x'", "'Len'"], True,
                 id="undeclared type"),
    pytest.param(fmi2('<ScalarVariable name="x" valueReference="0" causality="parameter">'
                      '<Real/></ScalarVariable>'),
                 ["must state an initial", "ScalarVariable name='x'", "'parameter continuous'"],
                 True, id="parameter continuous without initial"),
    pytest.param(fmi2(version="1.0"), ["unsupported fmiVersion", "fmiVersion", "'1.0'"], False,
                 id="FMI 1.0"),
    pytest.param(fmi2(version="4.0"), ["unsupported fmiVersion", "fmiVersion", "'4.0'"], True,
                 id="FMI 4.0"),
    pytest.param(fmi2().replace("fmiModelDescription", "fmiModelDescriptio"),
                 ["not fmiModelDescription", "'fmiModelDescriptio'"], False, id="wrong root"),
    pytest.param(fmi2().replace("ModelVariables", "Variables"),
                 ["no ModelVariables element", "fmiModelDescription"], True,
                 id="no ModelVariables"),
    pytest.param(fmi2(structure='<Outputs><Unknown index="2"/></Outputs>'),
                 ["index names no variable", "Unknown (line 7)", "'2'"], True,
                 id="FMI 2.0 output index out of range"),
    pytest.param(fmi2(structure='<Outputs><Unknown index="1" dependencies="1 x"/></Outputs>'),
                 ["dependencies names no variable", "Unknown (line 7)", "'1 x'"], True,
                 id="FMI 2.0 dependency not an index"),
    pytest.param(fmi3(structure='<Output valueReference="5"/>'),
                 ["valueReference names no variable", "Output (line 7)", "'5'"], True,
                 id="FMI 3.0 output of no variable"),
    pytest.param(fmi3('<Float64 name="x" valueReference="0" derivative="9"/>'),
                 ["derivative names no variable", "Float64 name='x'", "'9'"], True,
                 id="FMI 3.0 derivative of no variable"),
]


@pytest.mark.parametrize("text, fragments, fmpy_refuses", REFUSED)
def test_what_leaves_the_fmu_undefined_is_refused_naming_element_and_value(
        tmp_path, text, fragments, fmpy_refuses):
    fmu = extracted(tmp_path / "fmu", text)
    with pytest.raises(SspError) as error:
        model_description(fmu, label="bad.fmu")
    message = str(error.value)
    assert message.startswith("bad.fmu/modelDescription.xml: "), message
    for fragment in fragments:
        assert fragment in message, message
    if fmpy_refuses:   # the reader refuses at least what fmpy's refused
        with pytest.raises(Exception):
            read_model_description(str(fmu / "modelDescription.xml"), validate=False)


@pytest.mark.parametrize("text", [fmi2(), fmi3()], ids=["fmi2", "fmi3"])
def test_the_minimal_descriptions_are_accepted(tmp_path, text):
    """The refused texts above differ from these by what the message names."""
    variables = model_description(extracted(tmp_path / "fmu", text)).modelVariables
    assert [(v.name, v.valueReference, v.type) for v in variables] == [("x", 0, "Real")]


# --------------------------------------------------------------------------------------------
# What reading costs at start-up
# --------------------------------------------------------------------------------------------

def test_reading_a_description_imports_neither_fmpy_nor_numpy_nor_attrs(tmp_path):
    fmu = extracted(tmp_path / "fmu", FMI3_EVERY_TYPE.format(co_simulation=FMI3_CO_SIMULATION))
    probe = ("import sys\n"
             "from orchestrator.core.modeldescription import model_description\n"
             f"assert model_description({str(fmu)!r}).modelVariables\n"
             "print(sorted(m for m in ('fmpy', 'numpy', 'attrs') if m in sys.modules))\n")
    run = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         cwd=ROOT, timeout=60)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "[]"
