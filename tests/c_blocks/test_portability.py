"""The C FMUs' binaries load on old Linux and need no C++ runtime, and `fmpy compile` rebuilds
each source FMU (FMI 2.0 and FMI 3.0) from its own sources/ to the same behaviour.

glibc 2.17 (CentOS 7, 2012) is the oldest still found; a binary that asks for a newer symbol
version (vehicle_c asked for hypot@GLIBC_2.35 before fmus/c_common/fmu_math.c) does not load
there. objdump -T lists every dynamic symbol with the version it needs."""
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest
from fmpy import extract, read_model_description, simulate_fmu

C_FMUS = ["guidance_c.fmu", "guidance_c_fmi3.fmu", "vehicle_c.fmu", "vehicle_c_fmi3.fmu",
          "autopilot_c.fmu", "autopilot_c_fmi3.fmu"]
OLDEST_GLIBC = (2, 17)
LIBRARIES_ALLOWED = {"libc.so.6", "libm.so.6"}
START_VALUES = {"guidance_c": {"x": 3.0, "y": -1.0, "u": 0.5, "v": 0.05, "law": 4},
                "vehicle_c": {"tau_X": 100.0, "tau_N": 20.0, "current_speed": 0.2},
                "autopilot_c": {"psi_d": 1.0, "U_d": 0.5, "z_d": 2.0, "u": 0.3}}


def binary_of(fmu: Path, folder: Path) -> Path:
    with zipfile.ZipFile(fmu) as archive:
        name = next(n for n in archive.namelist() if n.startswith("binaries/") and
                    n.endswith(".so"))
        archive.extract(name, folder)
    return folder / name


def objdump(*arguments) -> str:
    if shutil.which("objdump") is None:
        pytest.skip("objdump (binutils) is not installed: the symbol versions cannot be read")
    return subprocess.run(["objdump", *arguments], capture_output=True, text=True,
                          check=True).stdout


@pytest.mark.parametrize("name", C_FMUS)
def test_the_binary_needs_glibc_2_17_at_most_and_no_cxx_runtime(built, name, tmp_path):
    binary = binary_of(built["fmus"][name], tmp_path)
    versions = set(re.findall(r"GLIBC_(\d+)\.(\d+)", objdump("-T", str(binary))))
    assert versions, "objdump listed no glibc symbol: the check would prove nothing"
    newest = max((int(major), int(minor)) for major, minor in versions)
    assert newest <= OLDEST_GLIBC, f"needs GLIBC_{newest[0]}.{newest[1]}"
    needed = set(re.findall(r"NEEDED\s+(\S+)", objdump("-p", str(binary))))
    assert needed <= LIBRARIES_ALLOWED, needed
    assert "GLIBCXX" not in objdump("-T", str(binary))


def outputs(fmu: Path, model: str):
    result = simulate_fmu(str(fmu), stop_time=20.0, output_interval=0.05,
                          start_values=START_VALUES[model])
    return {name: list(result[name]) for name in result.dtype.names}


@pytest.mark.slow
@pytest.mark.parametrize("name", C_FMUS)
def test_fmpy_compile_rebuilds_the_fmu_from_its_sources(built, name, tmp_path):
    if shutil.which("cmake") is None:
        pytest.skip("cmake is not installed: fmpy compile needs it")
    from fmpy.build import build_platform_binary
    from fmpy.util import create_zip_archive

    fmu = built["fmus"][name]
    unzipped = Path(extract(str(fmu), str(tmp_path / "unzipped")))
    old_binary = next((unzipped / "binaries").rglob("*.so"))
    old_binary.unlink()  # the rebuilt FMU can only run the binary fmpy compiles
    build_platform_binary(unzipdir=str(unzipped))
    assert old_binary.exists()
    rebuilt = tmp_path / name
    create_zip_archive(str(rebuilt), str(unzipped))
    model = read_model_description(str(fmu)).coSimulation.modelIdentifier
    assert outputs(rebuilt, model) == outputs(fmu, model)


def test_the_pythonfmu_guidance_needs_what_the_native_one_does_not(built, tmp_path):
    """The README's table: guidance.fmu's binary needs the C++ runtime and a Python
    interpreter in the host process (undefined Py* symbols), and a newer glibc."""
    binary = binary_of(built["fmus"]["guidance.fmu"], tmp_path)
    symbols = objdump("-T", str(binary))
    assert "libstdc++.so.6" in set(re.findall(r"NEEDED\s+(\S+)", objdump("-p", str(binary))))
    undefined_python = re.findall(r"\*UND\*.*\s(_?Py\w+)$", symbols, flags=re.MULTILINE)
    assert len(undefined_python) > 10
    newest = max((int(a), int(b)) for a, b in re.findall(r"GLIBC_(\d+)\.(\d+)", symbols))
    assert newest > OLDEST_GLIBC
