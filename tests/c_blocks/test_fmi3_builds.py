"""The FMI 3.0 builds of the C blocks (guidance_c_fmi3.fmu, vehicle_c_fmi3.fmu,
autopilot_c_fmi3.fmu) and the master running them: the FMI 3.0 builds compute what the FMI 2.0
builds of the same sources compute, bit for bit (circle_fmi3 against circle_native); the
native circle (C guidance, C plant, C autopilot) equals the circle with the same C plant and
the Python guidance and autopilot; validate, inspect, parameter sets and overrides work on
FMI 3.0 FMUs."""
import shutil
import zipfile
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

import orchestrator
from orchestrator.core.results import read_csv

from support.fmi_driver import fmutool_check

import auh_guidance_model as python_guidance

TOLERANCE = 1e-12  # circle_native against circle_c; measured: 0 (identical)
SHORT = {"stop_time": 40.0}  # s: long enough for every block to leave its start values


def results(run_dir: Path) -> dict[str, list[float]]:
    """The columns by their bare names (the header also gives units)."""
    return {name: values.tolist() for name, values in read_csv(run_dir / "results.csv").items()}


def run(archive, output, parameter_set=None, **options):
    orchestrator.simulate(str(archive), parameter_set, output_dir=str(output), make_plots=False,
                          log=lambda _message: None, **(SHORT | options))
    return results(output)


@pytest.mark.parametrize("name", ["guidance_c_fmi3.fmu", "vehicle_c_fmi3.fmu",
                                  "autopilot_c_fmi3.fmu"])
def test_the_fmi3_builds_are_valid_fmi3_source_fmus(built, name):
    fmu = built["fmus"][name]
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    assert md.fmiVersion == "3.0" and md.instantiationToken and md.coSimulation is not None
    assert md.buildConfigurations[0].sourceFileSets[0].sourceFiles[-1] == "fmi3_glue.c"
    two = read_model_description(str(built["fmus"][name.replace("_fmi3", "")]))
    fmi2_names = {"Float64": "Real", "Int32": "Integer", "Boolean": "Boolean", "String": "String"}
    assert [(v.name, v.valueReference, fmi2_names[v.type], v.causality, v.variability, v.start,
             v.unit, v.min, v.max, v.description) for v in md.modelVariables
            if v.causality != "independent"] == \
        [(v.name, v.valueReference, v.type, v.causality, v.variability, v.start, v.unit, v.min,
          v.max, v.description) for v in two.modelVariables]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["guidance_c_fmi3.fmu", "vehicle_c_fmi3.fmu",
                                  "autopilot_c_fmi3.fmu"])
def test_fmutool_finds_the_fmi3_builds_compliant(built, name):
    fmutool_check(built["fmus"][name], "3.0")


@pytest.mark.slow
def test_the_fmi3_build_equals_the_fmi2_build_bit_for_bit(built, tmp_path):
    """circle_fmi3 is circle_native with the FMI 3.0 builds: the same numbers in every column,
    for the default set and for another set with an override."""
    for parameter_set, overrides in ((None, ()), ("case3", ("guidance.Delta=3",))):
        fmi2 = run(built["ssp"]["circle_native"], tmp_path / f"native-{parameter_set}",
                   parameter_set, overrides=list(overrides))
        fmi3 = run(built["ssp"]["circle_fmi3"], tmp_path / f"fmi3-{parameter_set}",
                   parameter_set, overrides=list(overrides))
        assert list(fmi2) == list(fmi3)
        assert fmi2 == fmi3, parameter_set
        assert len(fmi2["time"]) == 4001


def test_fmi3_fmus_run_beside_an_fmi2_fmu(built, project, tmp_path):
    """circle_fmi3 with the pythonfmu autopilot (FMI 2.0) in place of autopilot_c_fmi3.fmu:
    the master runs FMI 3.0 and FMI 2.0 FMUs in one system, with the numbers of circle_fmi3
    (the two autopilots compute alike, tests/autopilot_c)."""
    from orchestrator.builder import build
    source = tmp_path / "mixed"
    shutil.copytree(Path(__file__).resolve().parents[2] / "ssp" / "circle_fmi3", source)
    ssd = source / "SystemStructure.ssd"
    fmi3_autopilot = 'source="resources/autopilot_c_fmi3.fmu"'
    assert fmi3_autopilot in ssd.read_text()
    ssd.write_text(ssd.read_text().replace(fmi3_autopilot, 'source="resources/autopilot.fmu"'))
    archive = build.pack_ssp(project, source, tmp_path / "mixed.ssp")
    versions = {name: orchestrator.inspect(str(archive))["components"][name]
                for name in ("guidance", "autopilot")}
    assert versions == {"guidance": "resources/guidance_c_fmi3.fmu",
                        "autopilot": "resources/autopilot.fmu"}
    assert run(archive, tmp_path / "mixed-run") == run(built["ssp"]["circle_fmi3"],
                                                       tmp_path / "fmi3-run")


def test_circle_native_equals_the_circle_with_the_same_plant(built, tmp_path):
    """The C guidance and autopilot against the Python ones, each with the C plant."""
    native = run(built["ssp"]["circle_native"], tmp_path / "native")
    python = run(built["ssp"]["circle_c"], tmp_path / "circle_c")
    assert set(native) == set(python)
    worst = max(abs(a - b) for name in python for a, b in zip(native[name], python[name]))
    assert worst <= TOLERANCE


def test_validate_and_inspect_take_fmi3_fmus(built):
    assert orchestrator.validate(str(built["ssp"]["circle_fmi3"]), log=lambda _m: None) == []
    components = orchestrator.inspect(str(built["ssp"]["circle_fmi3"]))["components"]
    assert components["guidance"] == "resources/guidance_c_fmi3.fmu"
    info = orchestrator.inspect(str(built["fmus"]["guidance_c_fmi3.fmu"]))
    assert info["fmi_version"] == "3.0" and info["guid"].startswith("{")
    assert {row["name"]: row["type"] for row in info["variables"]}["path"] == "String"


def test_an_fmi3_instance_refuses_a_bad_path_with_the_python_words(built, tmp_path):
    fmu = built["fmus"]["guidance_c_fmi3.fmu"]
    md = read_model_description(str(fmu))
    log = []
    slave = FMU3Slave(guid=md.instantiationToken, unzipDirectory=extract(str(fmu), str(tmp_path)),
                      modelIdentifier="guidance_c", instanceName="g3")
    slave.instantiate(loggingOn=True,
                      logMessage=lambda _env, status, _category, text: log.append(text.decode()))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave.setString([vr["path"]], ["circle(R=-1, dir=up)"])
    slave.enterInitializationMode(startTime=0.0)
    with pytest.raises(Exception):
        slave.exitInitializationMode()
    slave.freeInstance()
    with pytest.raises(ValueError) as error:
        python_guidance.GuidanceModel({"path": "circle(R=-1, dir=up)"})
    assert log[-1] == f"g3: cannot initialise: {error.value}"


class Driver:
    """The same calls on an FMI 2.0 (FMU2Slave) or FMI 3.0 (FMU3Slave) instance of an FMU."""

    def __init__(self, fmu, folder, name):
        from fmpy.fmi2 import FMU2Slave

        self.md = read_model_description(str(fmu))
        self.three = self.md.fmiVersion == "3.0"
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.outputs = [self.vr[v.name] for v in self.md.modelVariables
                        if v.causality in ("output", "local")]
        slave_class = FMU3Slave if self.three else FMU2Slave
        self.slave = slave_class(guid=self.md.instantiationToken or self.md.guid,
                                 unzipDirectory=extract(str(fmu), str(folder / name)),
                                 modelIdentifier="guidance_c", instanceName=name)
        self.slave.instantiate()

    def start(self, path):
        self.slave.setString([self.vr["path"]], [path])
        if self.three:
            self.slave.enterInitializationMode(startTime=0.0)
        else:
            self.slave.setupExperiment(startTime=0.0)
            self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()

    def step(self, k):
        values = [1.0 + 0.1 * k, -0.5 * k, 0.01 * k, 0.5, 0.02]
        refs = [self.vr[n] for n in ("x", "y", "psi", "u", "v")]
        (self.slave.setFloat64 if self.three else self.slave.setReal)(refs, values)
        self.slave.doStep(0.05 * k, 0.05)
        return list((self.slave.getFloat64 if self.three else self.slave.getReal)(self.outputs))

    def serialize(self):
        if self.three:
            return self.slave.serializeFMUState(self.slave.getFMUState())
        return self.slave.serializeFMUstate(self.slave.getFMUstate())

    def restore(self, data):
        if self.three:
            self.slave.setFMUState(self.slave.deserializeFMUState(data))
        else:
            self.slave.setFMUstate(self.slave.deSerializeFMUstate(data))

    def path(self):
        return self.slave.getString([self.vr["path"]])[0]


@pytest.mark.parametrize("name", ["guidance_c.fmu", "guidance_c_fmi3.fmu"])
def test_a_serialized_state_carries_the_path_and_restores_the_run_exactly(built, name,
                                                                          tmp_path):
    """A state saved by an instance following a lemniscate, restored into one instantiated
    with the default circle: the second continues as the first, path (String) included."""
    first, second = Driver(built["fmus"][name], tmp_path, "a"), \
        Driver(built["fmus"][name], tmp_path, "b")
    first.start("lemniscate(cx=1, a=20)")
    second.start("circle()")
    for k in range(40):
        first.step(k)
    second.restore(first.serialize())
    assert second.path() in ("lemniscate(cx=1, a=20)", b"lemniscate(cx=1, a=20)")
    for k in range(40, 80):
        assert second.step(k) == first.step(k)


@pytest.mark.parametrize("system", ["circle", "circle_native", "circle_fmi3"])
def test_a_bad_path_stops_every_build_with_the_same_words(built, system, tmp_path):
    """The master reports the FMU's refusal the same way for the three guidance builds (exit
    code 2: a parameter value the FMU refused at initialization)."""
    from orchestrator.core.errors import InitializationRefused

    with pytest.raises(InitializationRefused) as error:
        orchestrator.simulate(str(built["ssp"][system]), None, output_dir=str(tmp_path),
                              overrides=["guidance.path=circle(R=-1)"], stop_time=1.0,
                              make_plots=False, log=lambda _m: None)
    assert error.value.exit_code == 2
    assert "guidance: cannot initialise: parameter path = 'circle(R=-1)': circle radius " \
           "R = -1.0: must be > 0" in str(error.value)


def test_the_fmi3_glue_refuses_what_it_does_not_provide(built, tmp_path):
    """Wrong instantiation token, a step before initialization, a type without variables, an
    array count that is not the reference count, event mode: each is logged and refused."""
    import ctypes

    from fmpy.fmi3 import fmi3Float32, fmi3Float64, fmi3ValueReference

    fmu = built["fmus"]["guidance_c_fmi3.fmu"]
    md = read_model_description(str(fmu))
    unzipped = extract(str(fmu), str(tmp_path))
    log = []

    def slave(token):
        instance = FMU3Slave(guid=token, unzipDirectory=unzipped, modelIdentifier="guidance_c",
                             instanceName="g3")
        instance.instantiate(logMessage=lambda _e, status, _c, text: log.append(text.decode()))
        return instance

    with pytest.raises(Exception):
        slave("{00000000-0000-0000-0000-000000000000}")
    assert "does not match" in log[-1]
    instance = slave(md.instantiationToken)
    dll, component = instance.dll, instance.component
    references = (fmi3ValueReference * 1)(0)
    assert dll.fmi3DoStep(component, ctypes.c_double(0.0), ctypes.c_double(0.1), 1, None, None,
                          None, None) == 3
    assert "not allowed in the state 'instantiated'" in log[-1]
    assert dll.fmi3Reset(component) == 0
    instance.enterInitializationMode(startTime=0.0)
    assert dll.fmi3GetFloat32(component, references, 1, (fmi3Float32 * 1)(), 1) == 3
    assert "no Float32 variable has the value reference 0" in log[-1]
    dll.fmi3Reset(component)
    instance.enterInitializationMode(startTime=0.0)
    reference = (fmi3ValueReference * 1)(md.modelVariables[2].valueReference)  # Delta
    assert dll.fmi3GetFloat64(component, reference, 1, (fmi3Float64 * 2)(), 2) == 3
    assert "2 values for 1 value references" in log[-1]
    dll.fmi3Reset(component)
    assert dll.fmi3EnterEventMode(component) == 3 and "no event mode" in log[-1]
    instance.freeInstance()


@pytest.mark.slow
def test_building_the_fmi3_build_twice_gives_the_same_bytes(tmp_path):
    from orchestrator.builder import cbuild

    folder = Path(__file__).resolve().parents[2] / "fmus" / "guidance_c"
    first = cbuild.build_fmu(folder, tmp_path / "a" / "guidance_c_fmi3.fmu")
    second = cbuild.build_fmu(folder, tmp_path / "b" / "guidance_c_fmi3.fmu")
    assert first.read_bytes() == second.read_bytes()
    token = read_model_description(str(first)).instantiationToken
    with zipfile.ZipFile(first) as archive:  # the binary checks the token it was built with
        assert token.encode() in archive.read("binaries/x86_64-linux/guidance_c.so")
