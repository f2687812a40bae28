"""Shared test set-up: the FMUs' plain-Python model modules are importable by their unique names."""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for block in ("guidance", "vehicle", "kinematic_vehicle", "autopilot"):
    folder = str(ROOT / "fmus" / block)
    if folder not in sys.path:
        sys.path.insert(0, folder)


import pytest  # noqa: E402

from orchestrator.core import pythonfmu_exit  # noqa: E402

# the test process loads pythonfmu FMUs itself: guard its exit (orchestrator/pythonfmu_exit.py)
pythonfmu_exit.install()


@pytest.fixture(scope="session")
def built():
    """Build every FMU and SSP archive that is missing or out of date; return the paths."""
    from orchestrator.builder import build

    for name in build.fmu_targets():
        if build.fmu_is_stale(name):
            build.build_fmus([name], log=lambda _m: None)
    archives = {}
    for source in build.ssp_sources():
        archive = source.with_suffix(".ssp")
        if build.ssp_is_stale(archive):
            build.pack_ssp(source, archive)
        archives[source.name] = archive
    return {"fmus": {n: build.BUILD_DIR / n for n in build.fmu_targets()}, "ssp": archives}


def preload_tbb():
    """Load the venv's libtbb globally so that ecospy's library finds it without
    LD_LIBRARY_PATH (pip's tbb package installs it into <venv>/lib)."""
    import ctypes

    for folder in (Path(sys.prefix) / "lib", Path(sys.base_prefix) / "lib"):
        for lib in sorted(folder.glob("libtbb.so*")):
            ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)
            return True
    return False
