"""A run that fails stops cleanly: where and when, the FMU's own words, nothing lost."""
import json
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np
import pytest

from orchestrator import api
from orchestrator.builder import fmubuild
from orchestrator.core.errors import SimulationError
from orchestrator.core import results

from support.faulty_system import BLOCK, SSD, SSV

@pytest.fixture(scope="module")
def faulty_ssp(built, project, tmp_path_factory):
    folder = tmp_path_factory.mktemp("faulty")
    fmu = fmubuild.build_fmu(BLOCK, folder / "faulty.fmu",
                             slave_base=fmubuild.slave_base_of(project.fmus_dir / "guidance"))
    archive = folder / "faulty.ssp"
    with zipfile.ZipFile(archive, "w") as zf:
        zf.writestr("SystemStructure.ssd", SSD)
        zf.writestr("resources/nan.ssv", SSV.format(name="nan", mode=0))
        zf.writestr("resources/raise.ssv", SSV.format(name="raise", mode=1))
        zf.write(fmu, "resources/faulty.fmu")
        zf.write(built["fmus"]["guidance.fmu"], "resources/guidance.fmu")
    return archive


def _leftover_temp_folders():
    return set(Path(tempfile.gettempdir()).glob("orchestrator_*"))


def test_a_non_finite_output_stops_the_run_where_and_when_it_happened(faulty_ssp, tmp_path,
                                                                      monkeypatch):
    private = tmp_path / "tmp"   # a temporary folder of this test's alone (and its children's)
    private.mkdir()
    monkeypatch.setenv("TMPDIR", str(private))
    monkeypatch.setattr(tempfile, "tempdir", None)
    output = tmp_path / "out"
    with pytest.raises(SimulationError) as error:
        api.simulate(faulty_ssp, "nan", output_dir=output, log=lambda _m: None)
    message = str(error.value)
    assert "plant" in message and "x" in message and "t = 1.01 s" in message
    # everything computed up to the fault is kept, under a name that says it is incomplete
    assert not (output / "results.csv").exists()
    data = results.read_csv(output / "results.incomplete.csv")
    assert data["time"][-1] == pytest.approx(1.0)
    assert np.allclose(data["plant.x"], 0.5 * data["time"])
    summary = json.loads((output / "summary.json").read_text())
    assert summary["complete"] is False and "t = 1.01 s" in summary["error"]
    assert _leftover_temp_folders() == set()  # temporary folders removed
    assert Path(tempfile.gettempdir()) == private


def test_an_fmu_that_fails_in_do_step_is_reported_with_its_own_log(faulty_ssp, tmp_path):
    with pytest.raises(SimulationError) as error:
        api.simulate(faulty_ssp, "raise", output_dir=tmp_path, log=lambda _m: None)
    message = str(error.value)
    assert "fmi2DoStep returned Discard" in message
    assert "failed on purpose" in message  # the FMU's own message
    assert "plant" in message and "t = 1" in message


def test_the_command_line_reports_a_failed_run_without_a_traceback(faulty_ssp, tmp_path):
    run = subprocess.run([sys.executable, "-m", "orchestrator", "simulate", str(faulty_ssp),
                          "-p", "nan", "-o", str(tmp_path), "--no-plots"],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 3
    assert "Traceback" not in run.stderr
    assert "error:" in run.stderr and "plant" in run.stderr
    assert "INCOMPLETE" in run.stdout
    assert (tmp_path / "results.incomplete.csv").exists()


@pytest.mark.slow
def test_compare_reports_every_law_that_failed_and_keeps_what_each_computed(faulty_ssp, tmp_path):
    run = subprocess.run([sys.executable, "-m", "orchestrator", "compare", str(faulty_ssp),
                          "-p", "nan", "--laws", "los,ielos", "-o", str(tmp_path)],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 3, run.stderr
    assert "Traceback" not in run.stderr
    assert "2 of 2 runs failed" in run.stderr and "t = 1.01 s" in run.stderr
    report = json.loads((tmp_path / "compare.json").read_text())
    for law in ("los", "ielos"):
        assert "not finite" in report["laws"][law]["error"]
        kept = results.read_csv(tmp_path / law / "results.incomplete.csv")
        assert kept["time"][-1] == pytest.approx(1.0)      # the rows up to the fault
    assert "LOS failed" in (tmp_path / "compare.md").read_text()


def test_compare_needs_a_guidance_component(faulty_ssp, tmp_path):
    lone = tmp_path / "lone.ssp"
    ssd = SSD.replace(SSD[SSD.index('      <ssd:Component name="guidance"'):
                          SSD.index("    </ssd:Elements>")], "")
    ssd = ssd.replace(ssd[ssd.index("    <ssd:Connections>"):
                          ssd.index("  </ssd:System>")], "")
    with zipfile.ZipFile(faulty_ssp) as source, zipfile.ZipFile(lone, "w") as zf:
        for name in source.namelist():
            if name != "resources/guidance.fmu":
                zf.writestr(name, ssd if name == "SystemStructure.ssd" else source.read(name))
    run = subprocess.run([sys.executable, "-m", "orchestrator", "compare", str(lone),
                          "-o", str(tmp_path / "out")], capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 2, run.stderr
    assert str(lone) in run.stderr and "no component has an Integer parameter 'law'" in run.stderr
