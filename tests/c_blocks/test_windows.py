"""The native FMUs on Windows: every one carries a win64 DLL beside its linux binary, built by
`orchestrator build` with the mingw-w64 cross compiler (Debian's gcc-mingw-w64-x86-64), and
tested under wine (Debian's wine64) by the win64 build of the project's C test host
(tests/compliance/c_host/system_host.c): each DLL alone gives its linux binary's outputs to
1e-12 relative (the two C libraries' libm differ in the last bits), the whole native circles
end where the linux ones end, and the FMUs' sources/ build for win64 from what their
descriptions list (the FMI 2.0 SourceFiles, FMI 3.0's buildDescription.xml).

Measured (2026-12-25, Debian 12's mingw-w64 12 and wine 8.0): the largest relative difference
of a DLL alone 1.8e-15 (the guidance), 5.6e-17 (the vehicle), 0 (the autopilot: no libm
function but remainder), the same for FMI 2.0 and 3.0; of the whole 150 s circle 8.1e-13
(autopilot.tau_N: a closed loop carries last-bit differences along), 8.9e-15 m in position."""
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

from orchestrator.builder import build, cbuild
from orchestrator.builder.project import Project

from support import system_host
from support.system_host import LINUX, NATIVE_RUNS, WIN64

pytestmark = pytest.mark.hosts   # a third-party host runs: the slow tier

ROOT = Path(__file__).resolve().parents[2]
NATIVE_FMUS = [f"{block}{suffix}.fmu" for block in sorted(NATIVE_RUNS) for suffix in ("", "_fmi3")]
ALONE_TOLERANCE = 1e-12    # relative to max(1, |value|): the bound
CIRCLE_TOLERANCE = 1e-9    # a closed loop of 150 s (see the module docstring)
WINDOWS_LIBRARIES = {"KERNEL32.dll", "msvcrt.dll"}   # the system's own, on every Windows
CIRCLE_OUTPUTS = ["vehicle.x", "vehicle.y", "vehicle.psi", "guidance.y_e", "autopilot.tau_N"]


@pytest.fixture(scope="module")
def hosts(tmp_path_factory):
    if cbuild.cross_compiler() is None:
        pytest.skip(f"{cbuild.CROSS_COMPILER} is not installed (Debian: gcc-mingw-w64-x86-64)")
    folder = tmp_path_factory.mktemp("hosts")
    return {LINUX: system_host.compile_host(folder, LINUX),
            WIN64: system_host.compile_host(folder, WIN64)}


def windows_binary(fmu: Path) -> str:
    return next(n for n in zipfile.ZipFile(fmu).namelist() if n.endswith(".dll"))


def relative_difference(a: np.ndarray, b: np.ndarray) -> float:
    assert a.shape == b.shape
    return float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(a))))


@pytest.mark.parametrize("name", NATIVE_FMUS)
def test_every_native_fmu_carries_a_win64_dll_needing_only_windows_itself(built, hosts, name,
                                                                         tmp_path):
    fmu = built["fmus"][name]
    platform = "x86_64-windows" if name.endswith("_fmi3.fmu") else "win64"
    identifier = name.removesuffix(".fmu").removesuffix(cbuild.FMI3_SUFFIX)
    assert windows_binary(fmu) == f"binaries/{platform}/{identifier}.dll"
    with zipfile.ZipFile(fmu) as archive:
        archive.extract(windows_binary(fmu), tmp_path)
    dump = subprocess.run(["objdump", "-p", str(tmp_path / windows_binary(fmu))],
                          capture_output=True, text=True, check=True).stdout
    assert set(re.findall(r"DLL Name: (\S+)", dump)) == WINDOWS_LIBRARIES
    prefix = "fmi3" if platform == "x86_64-windows" else "fmi2"
    assert f"{prefix}DoStep" in dump and f"{prefix}Instantiate" in dump   # exported


def test_without_the_cross_compiler_the_build_says_it_skipped_win64(monkeypatch, tmp_path):
    project = tmp_path / "project"
    for name in ("autopilot", "autopilot_c", "c_common"):
        shutil.copytree(ROOT / "fmus" / name, project / "fmus" / name)
    shutil.copy(ROOT / "fmus" / "table_slave.py", project / "fmus")
    (project / "ssp").mkdir()
    monkeypatch.setattr(cbuild, "cross_compiler", lambda: None)
    said = []
    built = build.build_fmus(Project.at(project), ["autopilot_c.fmu"], log=said.append)
    assert [n for n in zipfile.ZipFile(built[0]).namelist() if n.startswith("binaries/")] == \
        ["binaries/linux64/autopilot_c.so"]
    assert said[-1] == ("autopilot_c.fmu: skipped win64 (x86_64-w64-mingw32-gcc is not "
                        "installed: Debian's gcc-mingw-w64-x86-64); the FMU has its linux "
                        "binary only")


@pytest.mark.parametrize("name", NATIVE_FMUS)
def test_each_dll_under_wine_gives_the_linux_binarys_outputs(built, hosts, name, tmp_path):
    block = name.removesuffix(".fmu").removesuffix(cbuild.FMI3_SUFFIX)
    values, outputs = NATIVE_RUNS[block]
    rows = {target: system_host.run_host(
                hosts[target], system_host.alone(built["fmus"][name], block, values, outputs,
                                                 tmp_path, target), target)
            for target in (LINUX, WIN64)}
    assert rows[LINUX].shape == (system_host.STEPS + 1, len(outputs) + 1)
    assert relative_difference(rows[LINUX], rows[WIN64]) <= ALONE_TOLERANCE
    assert np.ptp(rows[WIN64][:, 1]) > 1e-3   # the block moved


@pytest.mark.parametrize("system", ["circle_native", "circle_fmi3"])
def test_the_whole_native_circle_under_wine_ends_where_the_linux_one_ends(built, hosts, system,
                                                                         tmp_path):
    rows = {target: system_host.run_host(hosts[target], system_host.ssp_statement_file(
                tmp_path / f"{system}_{target.executable}.txt", built["ssp"][system], None,
                150.0, CIRCLE_OUTPUTS, target), target)
            for target in (LINUX, WIN64)}
    assert rows[LINUX].shape == (15001, len(CIRCLE_OUTPUTS) + 1)
    assert relative_difference(rows[LINUX], rows[WIN64]) <= CIRCLE_TOLERANCE
    assert np.ptp(rows[WIN64][:, 1]) > 5.0   # the vehicle went round the circle


def description_sources(unzipped: Path, fmi3: bool) -> list[str]:
    """The C files the FMU's description says to compile: FMI 3.0's
    sources/buildDescription.xml, FMI 2.0's modelDescription.xml SourceFiles."""
    from xml.etree import ElementTree as ET
    if fmi3:
        root = ET.parse(unzipped / "sources" / "buildDescription.xml").getroot()
        return [f.get("name") for f in root.iter("SourceFile")]
    root = ET.parse(unzipped / "modelDescription.xml").getroot()
    return [f.get("name") for f in root.iter("File")]


@pytest.mark.parametrize("name", ["guidance_c.fmu", "autopilot_c_fmi3.fmu"])
def test_the_sources_build_for_win64_from_what_the_description_lists(built, hosts, name,
                                                                     tmp_path):
    """As a Windows user's tool would: the listed files of sources/, the standard's headers and
    nothing else (no flags of ours but C99 and -O2); the DLL built so runs as the shipped one
    does (measured: identical rows)."""
    fmu = built["fmus"][name]
    fmi3 = name.endswith("_fmi3.fmu")
    unzipped = tmp_path / "unzipped"
    zipfile.ZipFile(fmu).extractall(unzipped)
    shipped = unzipped / windows_binary(fmu)
    shipped.unlink()
    subprocess.run([cbuild.CROSS_COMPILER, "-std=c99", "-O2", "-shared",
                    f"-I{system_host.fmi_headers()}", "-o", str(shipped),
                    *description_sources(unzipped, fmi3), "-lm"],
                   cwd=unzipped / "sources", check=True, capture_output=True, text=True)
    rebuilt = tmp_path / name
    with zipfile.ZipFile(rebuilt, "w") as archive:
        for path in sorted(unzipped.rglob("*")):
            archive.write(path, path.relative_to(unzipped).as_posix())
    block = name.removesuffix(".fmu").removesuffix(cbuild.FMI3_SUFFIX)
    values, outputs = NATIVE_RUNS[block]
    rows = []
    for label, fmu_file in (("shipped", fmu), ("rebuilt", rebuilt)):
        (tmp_path / label).mkdir()
        statements = system_host.alone(fmu_file, block, values, outputs, tmp_path / label, WIN64)
        rows.append(system_host.run_host(hosts[WIN64], statements, WIN64))
    assert relative_difference(rows[0], rows[1]) <= ALONE_TOLERANCE
