"""The master's own ctypes binding of the FMI functions (core/fmi_library.py,
core/fmi_versions.py, core/fmu.py): no fmpy imported to run FMUs; the same numbers as fmpy's
FMU2Slave and FMU3Slave (a second, independent implementation) driving the same FMU, bit for
bit; a missing binary, an archive that would write outside its folder and a call above
Warning each refused with a message that says what happened."""
import ctypes
import math
import stat
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
import fmpy
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

from orchestrator.core import fmi_library
from orchestrator.core.errors import SimulationError
from orchestrator.core.fmu import FmuInstance

FAULTY_BLOCK = Path(__file__).resolve().parents[1] / "orchestrator" / "blocks" / "faulty"
STEP_S, STEPS = 0.05, 60
# the vehicles' inputs over time: they drive, turn and dive, so every output moves
INPUTS = {"tau_X": lambda t: 150.0 + 40.0 * math.sin(t), "tau_Z": lambda t: -20.0,
          "tau_N": lambda t: 30.0 * math.cos(0.7 * t)}
PARAMETERS = {"psi0": 0.3, "current_speed": 0.2}


def test_loading_an_fmu_imports_no_fmpy():
    """A fresh interpreter that imports the modules a run's child drives FMUs with."""
    probe = ("import sys, orchestrator.core.fmu, orchestrator.core.fmi_versions, "
             "orchestrator.core.process.isolation, orchestrator.core.process.fmu_host; "
             "print(sorted(m for m in sys.modules if m.split('.')[0] == 'fmpy'))")
    found = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                           check=True).stdout.strip()
    assert found == "[]"


def test_the_platform_folders_are_fmpys():
    assert fmi_library.platform_folder("2.0") == fmpy.platform
    assert fmi_library.platform_folder("3.0") == fmpy.platform_tuple


# -- the same numbers as fmpy ----------------------------------------------------------------
def real_names(md, causality: str) -> list[str]:
    return [v.name for v in md.modelVariables
            if v.causality == causality and v.type in ("Real", "Float64")]


def through_our_binding(fmu: Path, unzip_root: Path) -> list[list[float]]:
    """The outputs after each step, the FMU driven by FmuInstance."""
    instance = FmuInstance("vehicle", fmu, unzip_root)
    instance.instantiate()
    for name, value in PARAMETERS.items():
        instance.set_start_value(name, value)
    instance.enter_initialization(0.0, None)
    instance.exit_initialization(0.0)
    (inputs, input_names), = instance.batches(real_names(instance.description, "input"))
    (outputs, _), = instance.batches(real_names(instance.description, "output"))
    rows = [instance.get(outputs, 0.0)]
    for k in range(STEPS):
        time = k * STEP_S
        instance.set(inputs, [INPUTS[name](time) for name in input_names], time)
        instance.do_step(time, STEP_S)
        rows.append(instance.get(outputs, time + STEP_S))
    instance.free()
    return rows


def through_fmpy(fmu: Path, unzipped: Path) -> list[list[float]]:
    """The same, the FMU driven by fmpy's FMU2Slave or FMU3Slave."""
    md = read_model_description(str(fmu))
    fmi3 = md.fmiVersion.startswith("3.")
    slave = (FMU3Slave if fmi3 else FMU2Slave)(
        guid=md.instantiationToken if fmi3 else md.guid, modelIdentifier=md.coSimulation
        .modelIdentifier, unzipDirectory=str(extract(str(fmu), str(unzipped))),
        instanceName="vehicle")
    get, put = (slave.getFloat64, slave.setFloat64) if fmi3 else (slave.getReal, slave.setReal)
    references = {v.name: v.valueReference for v in md.modelVariables}
    slave.instantiate(loggingOn=True)
    put([references[name] for name in PARAMETERS], list(PARAMETERS.values()))
    if not fmi3:
        slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode(startTime=0.0) if fmi3 else slave.enterInitializationMode()
    slave.exitInitializationMode()
    input_names = real_names(md, "input")
    outputs = [references[name] for name in real_names(md, "output")]
    rows = [get(outputs)]
    for k in range(STEPS):
        time = k * STEP_S
        put([references[name] for name in input_names],
            [INPUTS[name](time) for name in input_names])
        slave.doStep(time, STEP_S)
        rows.append(get(outputs))
    slave.terminate()
    slave.freeInstance()
    return rows


@pytest.mark.parametrize("name", ["vehicle.fmu", "vehicle_c.fmu", "vehicle_c_fmi3.fmu"])
def test_an_fmu_gives_fmpys_numbers_bit_for_bit(built, tmp_path, name):
    """The pythonfmu FMI 2.0 plant, its C FMI 2.0 build and its C FMI 3.0 build."""
    fmu = built["fmus"][name]
    ours = through_our_binding(fmu, tmp_path / "ours")
    truth = through_fmpy(fmu, tmp_path / "fmpy")
    assert [[float.hex(v) for v in row] for row in ours] == \
        [[float.hex(v) for v in row] for row in truth]
    assert ours[0] != ours[-1] and len(ours[0]) >= 5   # the outputs moved


# -- refusals --------------------------------------------------------------------------------
def copy_of(fmu: Path, target: Path, drop=lambda name: False, extra=()) -> Path:
    """`fmu` rewritten to `target` without the members `drop` selects, with `extra` members
    (ZipInfo, bytes) added."""
    with zipfile.ZipFile(fmu) as source, zipfile.ZipFile(target, "w") as copy:
        for member in source.infolist():
            if not drop(member.filename):
                copy.writestr(member, source.read(member))
        for info, data in extra:
            copy.writestr(info, data)
    return target


@pytest.mark.parametrize("name, folder", [("vehicle_c.fmu", "linux64"),
                                          ("vehicle_c_fmi3.fmu", "x86_64-linux")])
def test_a_missing_binary_is_named(built, tmp_path, name, folder):
    if fmpy.platform != "linux64":
        pytest.skip("the expected folder names are Linux x86_64's")
    fmu = copy_of(built["fmus"][name], tmp_path / name, lambda n: n.startswith("binaries/"))
    instance = FmuInstance("plant", fmu, tmp_path / "unzipped")
    with pytest.raises(SimulationError) as refused:
        instance.instantiate()
    expected = tmp_path / "unzipped" / "plant" / "binaries" / folder / "vehicle_c.so"
    assert refused.value.message == (
        f"cannot load the FMU's binary: no binary for this platform: {expected} not found "
        "(it has no binaries/ folder (a source-only FMU must be compiled first))")
    assert instance.binding is None


def test_a_binary_of_other_platforms_only_is_named_with_those_it_has(built, tmp_path):
    fmu = copy_of(built["fmus"]["vehicle_c.fmu"], tmp_path / "v.fmu",
                  lambda n: n.startswith("binaries/"),
                  [(zipfile.ZipInfo("binaries/win64/vehicle_c.dll"), b"MZ")])
    instance = FmuInstance("plant", fmu, tmp_path / "unzipped")
    with pytest.raises(SimulationError, match=r"vehicle_c\.so not found \(it has binaries "
                                              r"for: win64\)"):
        instance.instantiate()


def symbolic_link(name: str) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name)
    info.create_system = 3   # Unix: external_attr holds the mode
    info.external_attr = (stat.S_IFLNK | 0o777) << 16
    return info


@pytest.mark.parametrize("member, data, reason", [
    ("../evil", b"out", "a '..' in its path"),
    ("resources/../../evil", b"out", "a '..' in its path"),
    ("{absolute}/evil", b"out", "an absolute path"),
    ("resources\\..\\..\\evil", b"out",
     "a backslash in its path (FMU paths use forward slashes)"),
    ("resources/link", b"/etc/passwd", "a symbolic link"),
])
def test_an_archive_that_would_write_outside_its_folder_is_refused(built, tmp_path, member,
                                                                   data, reason):
    member = member.format(absolute=tmp_path)
    info = symbolic_link(member) if reason == "a symbolic link" else zipfile.ZipInfo(member)
    (tmp_path / "archives").mkdir()
    fmu = copy_of(built["fmus"]["vehicle_c.fmu"], tmp_path / "archives" / "bad.fmu",
                  extra=[(info, data)])
    unzip_root = tmp_path / "run" / "fmus"
    with pytest.raises(SimulationError) as refused:
        FmuInstance("plant", fmu, unzip_root)
    assert refused.value.message == \
        f"cannot read or unpack the FMU: member {member!r}: {reason}"
    assert refused.value.element == "plant"
    # nothing was written, inside the folder or out of it
    assert not (tmp_path / "evil").exists() and not (tmp_path / "run").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["archives"]


# -- statuses above Warning ------------------------------------------------------------------
@pytest.fixture(scope="module")
def faulty_fmu(built, project, tmp_path_factory) -> Path:
    """The robustness tests' faulty plant: its steps fail from `fail_time` on, as `mode`
    says (1: Discard, 4: Fatal)."""
    from orchestrator.builder import fmubuild
    folder = tmp_path_factory.mktemp("faulty_fmu")
    return fmubuild.build_fmu(FAULTY_BLOCK, folder / "faulty.fmu",
                              slave_base=fmubuild.slave_base_of(project.fmus_dir / "guidance"))


def watched_teardown(instance: FmuInstance) -> list[str]:
    """The teardown calls `instance.free()` makes, recorded (and made)."""
    made, binding = [], instance.binding
    for method in ("terminate", "free_instance"):
        original = getattr(binding, method)
        setattr(binding, method, lambda original=original, method=method:
                (made.append(method), original())[1])
    return made


@pytest.mark.parametrize("mode, status", [(1, "Discard"), (4, "Fatal")])
def test_a_refused_step_raises_with_the_status_name(faulty_fmu, tmp_path, mode, status):
    instance = FmuInstance(f"faulty{mode}", faulty_fmu, tmp_path)
    instance.instantiate()
    instance.set_start_value("mode", mode)
    instance.set_start_value("fail_time", 0.1)
    instance.enter_initialization(0.0, 1.0)
    instance.exit_initialization(0.0)
    instance.do_step(0.0, 0.1)
    with pytest.raises(SimulationError) as refused:
        instance.do_step(0.1, 0.1)
    assert refused.value.message.startswith(f"at t = 0.1 s: fmi2DoStep returned {status}")
    assert "failed" in refused.value.message   # the FMU's own words, from its log
    assert instance.worst_status == {"Discard": 2, "Fatal": 4}[status]
    made = watched_teardown(instance)
    instance.free()   # after Fatal nothing may be called (FMI 2.0, 2.1.3)
    assert made == ([] if status == "Fatal" else ["terminate", "free_instance"])


@pytest.mark.parametrize("name, prefix", [("vehicle_c.fmu", "fmi2"),
                                          ("vehicle_c_fmi3.fmu", "fmi3")])
def test_an_error_in_initialization_raises_and_frees_only(built, tmp_path, name, prefix):
    instance = FmuInstance("vehicle", built["fmus"][name], tmp_path)
    instance.instantiate()
    instance.set_start_value("mass", -750.0)
    instance.enter_initialization(0.0, None)
    with pytest.raises(SimulationError) as refused:
        instance.exit_initialization(0.0)
    assert refused.value.message == (
        f"at t = 0 s: {prefix}ExitInitializationMode returned Error -- FMU log: [Error] "
        "vehicle: cannot initialise: parameter mass = -750.0: must be > 0")
    made = watched_teardown(instance)
    instance.free()   # after Error only FreeInstance
    assert made == ["free_instance"] and instance.binding is None


def test_a_null_instance_is_an_instantiation_failure(built, tmp_path, monkeypatch):
    """vehicle_c refuses a GUID that is not its own: fmi2Instantiate returns NULL."""
    instance = FmuInstance("vehicle", built["fmus"]["vehicle_c.fmu"], tmp_path)
    monkeypatch.setattr(instance.description, "instantiationToken",   # FMI 2.0: its guid
                        "{00000000-0000-0000-0000-000000000000}")
    with pytest.raises(SimulationError) as refused:
        instance.instantiate()
    assert refused.value.message.startswith(
        "fmi2Instantiate failed: Failed to instantiate model -- FMU log: [Error] ")
    assert "does not match" in refused.value.message and instance.binding is None


def test_the_step_loop_in_c_is_given_the_fmus_own_functions(built, tmp_path):
    if fmpy.platform_tuple != "x86_64-linux":
        pytest.skip("the binary's folder is Linux x86_64's")
    instance = FmuInstance("vehicle", built["fmus"]["vehicle_c_fmi3.fmu"], tmp_path)
    instance.instantiate()
    own = ctypes.CDLL(str(tmp_path / "vehicle" / "binaries" / "x86_64-linux" / "vehicle_c.so"))
    for name in ("fmi3DoStep", "fmi3GetFloat64", "fmi3SetBoolean"):
        assert instance.native_function(name) == \
            ctypes.cast(getattr(own, name), ctypes.c_void_p).value
    assert instance.native_function("fmi3GetClock") is None
    instance.free()
