"""vehicle_c.fmu as built by `orchestrator build`: valid for two third-party checkers, the
same contract as vehicle.fmu (its pythonfmu-built description is the reference), the whole
FMI 2.0 co-simulation API of the standard's header, a source FMU that compiles from its own
sources, and a deterministic build."""
import ctypes
import hashlib
import re
import subprocess
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

import auh_vehicle_model as python_plant_model
from orchestrator.builder import build, cbuild

from support.fmi_driver import Instance, fmutool_check

ROOT = Path(__file__).resolve().parents[2]

# FMI 2.0.4 standard, section 3.2: the Model Exchange functions, not part of a co-simulation FMU.
MODEL_EXCHANGE_ONLY = {
    "fmi2EnterEventMode", "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep", "fmi2SetTime", "fmi2SetContinuousStates",
    "fmi2GetDerivatives", "fmi2GetEventIndicators", "fmi2GetContinuousStates",
    "fmi2GetNominalsOfContinuousStates"}


@pytest.fixture(scope="module")
def fmu(built):
    return built["fmus"]["vehicle_c.fmu"]


def test_the_build_makes_it_from_the_c_block_folder(built, project):
    assert build.fmu_targets(project)["vehicle_c.fmu"] == ROOT / "fmus" / "vehicle_c"
    assert build.builder(ROOT / "fmus" / "vehicle_c") is cbuild
    sources = cbuild.source_files(ROOT / "fmus" / "vehicle_c")
    # the Python table and the coefficients it imports make the FMU stale too
    for path in ("fmus/vehicle_c/vehicle_c.c", "fmus/vehicle/auh_vehicle_interface.py",
                 "fmus/vehicle/auh_vehicle_coefficients.py", "orchestrator/builder/cbuild.py"):
        assert ROOT / path in sources, path


def test_fmpy_validation_finds_no_problem(fmu):
    assert validate_fmu(str(fmu)) == []


def test_fmutool_finds_no_problem(fmu):
    fmutool_check(fmu)


def _variables(md):
    return [(v.name, v.valueReference, v.type, v.causality, v.variability, v.initial,
             v.start is None, v.unit, v.min, v.max, v.description) for v in md.modelVariables]


def test_same_contract_as_the_python_plant(built, fmu):
    c_plant = read_model_description(str(fmu), validate=True)
    python_plant = read_model_description(str(built["fmus"]["vehicle.fmu"]), validate=True)
    assert _variables(c_plant) == _variables(python_plant)  # value references too
    # Start values: pythonfmu writes 16 significant digits (1862.976303016643 for the
    # default 1862.9763030166428), the C build the exact default of the model.
    defaults = python_plant_model.DEFAULT_PARAMETERS
    for c_variable, python_variable in zip(c_plant.modelVariables, python_plant.modelVariables):
        if c_variable.start is not None:
            assert float(c_variable.start) == pytest.approx(float(python_variable.start),
                                                            rel=1e-15, abs=0)
        if c_variable.name in defaults:
            assert float(c_variable.start) == defaults[c_variable.name]  # exact
    for kind in ("outputs", "initialUnknowns"):
        assert [(u.variable.name, [d.name for d in u.dependencies])
                for u in getattr(c_plant, kind)] == \
               [(u.variable.name, [d.name for d in u.dependencies])
                for u in getattr(python_plant, kind)], kind

    def units(md):
        return {u.name: tuple(getattr(u.baseUnit, k) for k in ("kg", "m", "s", "rad"))
                for u in md.unitDefinitions}
    assert units(c_plant) == units(python_plant)
    cs = c_plant.coSimulation
    assert cs.modelIdentifier == "vehicle_c"
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert not cs.canNotUseMemoryManagementFunctions and not cs.needsExecutionTool
    # the model, then the FMI glue shared by every C block (fmus/c_common/)
    assert c_plant.buildConfigurations[0].sourceFileSets[0].sourceFiles == \
        ["vehicle_c.c", *cbuild.SHARED_SOURCES]


def _api_of_the_standard_header():
    """Every FMI 2.0 function name the header fmi2Functions.h declares for co-simulation."""
    header = (cbuild.fmi2_header_folder() / "fmi2Functions.h").read_text()
    names = set(re.findall(r"#define\s+(fmi2\w+)\s+fmi2FullName\(", header))
    assert len(names) > 40  # the header was read
    return names - MODEL_EXCHANGE_ONLY


def _exported(binary):
    run = subprocess.run(["nm", "-D", "--defined-only", str(binary)], capture_output=True,
                         text=True, check=True)
    return {line.split()[-1] for line in run.stdout.splitlines() if " T " in line}


def test_the_binary_exports_the_whole_co_simulation_api_and_nothing_else(fmu, tmp_path):
    with zipfile.ZipFile(fmu) as archive:
        archive.extract("binaries/linux64/vehicle_c.so", tmp_path)
    binary = tmp_path / "binaries" / "linux64" / "vehicle_c.so"
    assert _exported(binary) == _api_of_the_standard_header()
    library = ctypes.CDLL(str(binary))
    library.fmi2GetVersion.restype = ctypes.c_char_p
    library.fmi2GetTypesPlatform.restype = ctypes.c_char_p
    assert library.fmi2GetVersion() == b"2.0"
    assert library.fmi2GetTypesPlatform() == b"default"


def test_the_source_fmu_compiles_from_its_own_sources_to_the_same_behaviour(fmu, tmp_path):
    with zipfile.ZipFile(fmu) as archive:
        entries = {name: archive.read(name) for name in archive.namelist()}
        archive.extractall(tmp_path / "unzipped")
    binary = tmp_path / "vehicle_c.so"
    source_files = read_model_description(str(fmu)).buildConfigurations[0] \
        .sourceFileSets[0].sourceFiles
    subprocess.run(["gcc", "-std=c99", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra",
                    "-Werror", f"-I{cbuild.fmi2_header_folder()}", "-o", str(binary),
                    *[str(tmp_path / "unzipped" / "sources" / f) for f in source_files],
                    "-lm"], check=True, capture_output=True)
    rebuilt = tmp_path / "rebuilt.fmu"
    with zipfile.ZipFile(rebuilt, "w") as archive:
        for name, data in entries.items():
            archive.writestr(name, binary.read_bytes() if name.endswith(".so") else data)
    rows = []
    for path in (fmu, rebuilt):  # the packed binary, then the one just compiled
        instance = Instance(path, "c")
        instance.start({"psi0": 3.1, "current_speed": 0.2}, {"tau_X": 100.0, "tau_N": 40.0})
        rows.append(instance.run(0.0, 40))
        instance.free()
    assert rows[0] == rows[1]


@pytest.mark.slow
def test_building_twice_gives_the_same_bytes_and_the_guid_is_compiled_in(tmp_path):
    folder = ROOT / "fmus" / "vehicle_c"
    first = cbuild.build_fmu(folder, tmp_path / "a" / "vehicle_c.fmu")
    second = cbuild.build_fmu(folder, tmp_path / "b" / "vehicle_c.fmu")
    assert hashlib.sha256(first.read_bytes()).digest() == \
        hashlib.sha256(second.read_bytes()).digest()
    with zipfile.ZipFile(first) as archive:
        names = archive.namelist()
        header = archive.read("sources/fmu_interface.h").decode()
        binaries = [archive.read(n) for n in names if n.startswith("binaries/")]
        dates = {info.date_time for info in archive.infolist()}
    assert names == sorted(names) and dates == {(1980, 1, 1, 0, 0, 0)}
    shared = {f"sources/{path.name}" for path in (ROOT / "fmus" / "c_common").iterdir()
              if path.suffix == ".h" or path.name in cbuild.SHARED_SOURCES}
    # the win64 DLL where the cross compiler is installed (tests/c_blocks/test_windows.py)
    windows = {"binaries/win64/vehicle_c.dll"} if cbuild.cross_compiler() else set()
    assert set(names) == {"modelDescription.xml", "binaries/linux64/vehicle_c.so",
                          "sources/vehicle_c.c", "sources/fmu_interface.h",
                          "documentation/README.md", "documentation/index.html", *shared,
                          *windows}
    guid = read_model_description(str(first)).guid
    assert f'#define FMU_GUID "{guid}"' in header
    assert len(binaries) == 1 + len(windows)
    assert all(guid.encode() in binary for binary in binaries)


def test_the_circle_with_the_c_plant_differs_from_the_circle_by_one_source():
    python_circle = ROOT / "ssp" / "circle"
    c_circle = ROOT / "ssp" / "circle_c"
    expected = (python_circle / "SystemStructure.ssd").read_text().replace(
        'source="resources/vehicle.fmu"', 'source="resources/vehicle_c.fmu"')
    assert (c_circle / "SystemStructure.ssd").read_text() == expected
    resources = sorted(p.name for p in (python_circle / "resources").iterdir())
    assert sorted(p.name for p in (c_circle / "resources").iterdir()) == resources
    for name in resources:
        assert (c_circle / "resources" / name).read_bytes() == \
            (python_circle / "resources" / name).read_bytes(), name
