"""Fixtures of the robustness tests: the circle archive, the faulty test system and a raw
pythonfmu FMU that overflows without telling (so that the master's own check is exercised)."""
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from support.faulty_system import BLOCK as FAULTY_BLOCK
from support.faulty_system import SSD as FAULTY_SSD
from support.faulty_system import SSV as FAULTY_SSV


@pytest.fixture(scope="session")
def circle(built, tmp_path_factory) -> Path:
    """A private copy of ssp/circle.ssp, as `<folder>/ssp/circle.ssp`. Outside the project's
    ssp/ folder it has no sources beside it, so running it never triggers a rebuild."""
    folder = tmp_path_factory.mktemp("circle") / "ssp"
    folder.mkdir()
    return Path(shutil.copy2(built["ssp"]["circle"], folder / "circle.ssp"))


@pytest.fixture(scope="session")
def faulty_fmu(built, project, tmp_path_factory) -> Path:
    from orchestrator.builder import fmubuild
    folder = tmp_path_factory.mktemp("faulty_fmu")
    return fmubuild.build_fmu(FAULTY_BLOCK, folder / "faulty.fmu",
                              slave_base=fmubuild.slave_base_of(project.fmus_dir / "guidance"))


def faulty_members(plant_fmu: Path, guidance_fmu: Path, ssd_text: str = FAULTY_SSD) -> dict:
    """The members of the faulty system (tests/orchestrator/test_run_failures.py): plant.x ->
    guidance.x, sets "nan" (mode 0, the default) and "raise" (mode 1), 3 s at 0.01 s."""
    return {"SystemStructure.ssd": ssd_text,
            "resources/nan.ssv": FAULTY_SSV.format(name="nan", mode=0),
            "resources/raise.ssv": FAULTY_SSV.format(name="raise", mode=1),
            "resources/faulty.fmu": plant_fmu.read_bytes(),
            "resources/guidance.fmu": guidance_fmu.read_bytes()}


def _write(path: Path, members: dict) -> Path:
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    return path


@pytest.fixture(scope="session")
def faulty_ssp(built, faulty_fmu, tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("faulty_ssp")
    return _write(folder / "faulty.ssp", faulty_members(faulty_fmu, built["fmus"]["guidance.fmu"]))


def plant_alone(ssd_text: str = FAULTY_SSD) -> str:
    """The faulty system's SSD without the guidance component and the connection."""
    text = re.sub(r'\s*<ssd:Component name="guidance".*?</ssd:Component>', "", ssd_text,
                  flags=re.S)
    return re.sub(r"\s*<ssd:Connections>.*?</ssd:Connections>", "", text, flags=re.S)


@pytest.fixture(scope="session")
def plant_alone_ssp(built, faulty_fmu, tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("plant_alone")
    members = faulty_members(faulty_fmu, built["fmus"]["guidance.fmu"], plant_alone())
    del members["resources/guidance.fmu"]
    return _write(folder / "plant.ssp", members)


OVERFLOW_SCRIPT = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real


class RobusttestOverflow(Fmi2Slave):
    """x = 0.5 at the start, multiplied by `growth` every step, and every step reports OK:
    a third-party plant that diverges without a word. `mode` is unused; it exists so that the
    faulty system's SSD and parameter sets bind this FMU unchanged."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.mode = 0
        self.growth = 1e100
        self.x = 0.5
        self.register_variable(Integer("mode", causality=Fmi2Causality.parameter,
                                       variability=Fmi2Variability.fixed))
        self.register_variable(Real("growth", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed))
        self.register_variable(Real("x", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.x = self.x * self.growth
        return True
'''


@pytest.fixture(scope="session")
def overflow_ssp(built, tmp_path_factory) -> Path:
    """The faulty plant-alone system with the raw overflowing FMU as its plant (alone, so that
    no FMU downstream trips over the huge values first)."""
    folder = tmp_path_factory.mktemp("overflow")
    script = folder / "robusttest_overflow_fmu.py"
    script.write_text(OVERFLOW_SCRIPT)
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(script), "-d",
                    str(folder)], check=True, capture_output=True)
    fmu = folder / "RobusttestOverflow.fmu"
    members = faulty_members(fmu, built["fmus"]["guidance.fmu"], plant_alone())
    del members["resources/guidance.fmu"]
    return _write(folder / "overflow.ssp", members)
