"""Shared test set-up: the project's fixtures, and the markers that make the fast tier. The
FMUs' plain-Python model modules and tests/support are importable by their names (pytest's
`pythonpath`, pyproject.toml)."""
import sys
from pathlib import Path

import pytest

from orchestrator.core import pythonfmu_exit

ROOT = Path(__file__).resolve().parents[1]


def pytest_collection_modifyitems(items):
    """What runs a third-party host or a long endurance run is slow too: `-m "not slow"`
    leaves it out with the rest of the slow tier."""
    for item in items:
        if item.get_closest_marker("hosts") or item.get_closest_marker("endurance"):
            item.add_marker(pytest.mark.slow)

# the test process loads pythonfmu FMUs itself: guard its exit (orchestrator/core/pythonfmu_exit.py)
pythonfmu_exit.install()


@pytest.fixture(scope="session")
def project():
    """This checkout as a project (its fmus/ and ssp/ folders)."""
    from orchestrator.builder.project import Project
    return Project.at(ROOT)


@pytest.fixture(scope="session")
def built(project):
    """Build every FMU and SSP archive that is missing or out of date; return the paths."""
    from orchestrator.builder import build

    archives = build.build_stale(project, log=lambda _m: None)
    return {"fmus": {n: project.build_dir / n for n in build.fmu_targets(project)},
            "ssp": archives}


def preload_tbb():
    """Load the venv's libtbb globally so that ecospy's library finds it without
    LD_LIBRARY_PATH (pip's tbb package installs it into <venv>/lib)."""
    import ctypes

    for folder in (Path(sys.prefix) / "lib", Path(sys.base_prefix) / "lib"):
        for lib in sorted(folder.glob("libtbb.so*")):
            ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)
            return True
    return False


@pytest.fixture(scope="session")
def omsimulator():
    """OMSimulator's install folder: $OMSIMULATOR, else ../shared/tools/omsimulator beside the
    checkout (it is not a pip package; its README says why); skips the test without it."""
    import os

    folder = Path(os.environ.get("OMSIMULATOR", ROOT.parent / "shared" / "tools" / "omsimulator"))
    if not (folder / "bin" / "OMSimulator").is_file():
        pytest.skip("OMSimulator not found (set OMSIMULATOR or put it in ../shared/tools)")
    return folder


@pytest.fixture(scope="session")
def omsimulator_env(omsimulator):
    """The environment of a Python process that imports OMSimulator's Python API (its
    lib/x86_64-linux-gnu on PYTHONPATH and LD_LIBRARY_PATH)."""
    import os

    lib = str(omsimulator / "lib" / "x86_64-linux-gnu")
    env = dict(os.environ)
    for name in ("PYTHONPATH", "LD_LIBRARY_PATH"):
        env[name] = os.pathsep.join(filter(None, [lib, env.get(name)]))
    return env


@pytest.fixture(scope="session")
def toy_fmus(tmp_path_factory):
    """The C toy block (tests/c_blocks/toy_block: Boolean, Integer and String variables)
    built in FMI 2.0 and 3.0, from a fmus/ folder of the toy and the shared glue: by FMI
    version, the FMU's path."""
    import shutil
    from orchestrator.builder import cbuild
    toy = ROOT / "tests" / "c_blocks" / "toy_block"
    fmus = tmp_path_factory.mktemp("fmus")
    shutil.copytree(ROOT / "fmus" / "c_common", fmus / "c_common")
    (fmus / "toy").mkdir()
    (fmus / "toy_c").mkdir()
    for name in ("toy_interface.py", "toy_fmu.py"):
        shutil.copy(toy / name, fmus / "toy" / name)
    for name in ("toy_c.c", "build.toml"):
        shutil.copy(toy / name, fmus / "toy_c" / name)
    out = tmp_path_factory.mktemp("built")
    return {version: cbuild.build_fmu(fmus / "toy_c", out / f"toy_c{suffix}.fmu")
            for version, suffix in (("2.0", ""), ("3.0", cbuild.FMI3_SUFFIX))}
