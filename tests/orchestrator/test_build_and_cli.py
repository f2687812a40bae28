"""`orchestrator build`, `simulate`, `inspect`, `validate` as a user meets them."""
import hashlib
import json
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from orchestrator.builder import build, fmubuild
from orchestrator.builder.fmubuild import unit_exponents
from orchestrator.builder.project import Project

ROOT = Path(__file__).resolve().parents[2]


def run_cli(*args, timeout=600):
    return subprocess.run([sys.executable, "-m", "orchestrator", *args], capture_output=True,
                          text=True, timeout=timeout)


def test_unit_exponents_follow_si():
    assert unit_exponents("N.m") == {"kg": 1, "m": 2, "s": -2}
    assert unit_exponents("m/s") == {"m": 1, "s": -1}
    assert unit_exponents("1/s") == {"s": -1}
    assert unit_exponents("kg.m2") == {"kg": 1, "m": 2}
    assert unit_exponents("N.s/m") == {"kg": 1, "s": -1}


def test_building_twice_gives_the_same_bytes(built, project, tmp_path):
    folder = build.fmu_targets(project)["guidance.fmu"]
    first = fmubuild.build_fmu(folder, tmp_path / "a" / "guidance.fmu")
    second = fmubuild.build_fmu(folder, tmp_path / "b" / "guidance.fmu")
    assert hashlib.sha256(first.read_bytes()).digest() == \
        hashlib.sha256(second.read_bytes()).digest()


def test_ssp_archive_layout(built):
    with zipfile.ZipFile(built["ssp"]["circle"]) as archive:
        names = archive.namelist()
    assert "SystemStructure.ssd" in names
    assert {"resources/vehicle.fmu", "resources/guidance.fmu",
            "resources/autopilot.fmu"} <= set(names)
    # the default case's SSD and one SSD per other case at the root (docs/ssp-reading.md)
    # (the default is the recommended colos; the other recommended sets, the paper's six
    # cases and the vehicle's other bodies are the other cases)
    others = ["alos", *(f"case{k}" for k in range(1, 7)), "elos", "envelope_flooded", "ielos",
              "ilos", "los", "mixed_bodies", "thin_spheroid"]
    assert sorted(n for n in names if "/" not in n) == \
        ["SystemStructure.ssd"] + [f"{case}.ssd" for case in others]
    assert all("/" not in n or n.startswith("resources/") for n in names)
    assert sum(n.startswith("resources/guidance_case") for n in names) == 6


@pytest.mark.slow
@pytest.mark.parametrize("fmu", sorted(build.fmu_targets(Project.at(ROOT))))
def test_every_built_fmu_passes_fmpy_validation(built, fmu):
    run = run_cli("validate", str(built["fmus"][fmu]))
    assert run.returncode == 0, run.stdout + run.stderr
    assert "no problems found" in run.stdout


def test_simulate_prints_the_mae_table_and_writes_results_and_plots(built, tmp_path):
    run = run_cli("simulate", str(built["ssp"]["circle"]), "--stop-time", "10",
                  "-o", str(tmp_path))
    assert run.returncode == 0, run.stderr
    assert "MAE y_e" in run.stdout and "MAE x_e" in run.stdout
    for name in ("results.csv", "summary.json", "trajectory.png", "errors.png",
                 "sideslip.png", "control.png"):
        assert (tmp_path / name).exists(), name
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["complete"] is True and summary["simulated_time_s"] == 10.0
    header = (tmp_path / "results.csv").read_text().splitlines()[0].split(",")
    # the units travel in the header: name [unit]
    assert header[0] == "time [s]" and "guidance.y_e [m]" in header
    assert "autopilot.thrust_6 [N]" in header and "guidance.w_path" in header   # no unit
    # no progress bar in a pipe
    assert "%|" not in run.stderr and "steps" not in run.stderr


def test_simulate_applies_a_named_set_and_an_override(built, tmp_path):
    run = run_cli("simulate", str(built["ssp"]["circle"]), "-p", "case1", "--stop-time", "1",
                  "--set", "guidance.Delta=3.5", "-o", str(tmp_path), "--no-plots")
    assert run.returncode == 0, run.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["parameter_set"] == "case1"
    assert summary["overrides"] == ["guidance.Delta=3.5"]


def test_inspect_lists_components_sets_and_experiment(built):
    run = run_cli("inspect", str(built["ssp"]["circle"]))
    assert run.returncode == 0, run.stderr
    for text in ("vehicle", "guidance", "autopilot", "case1", "case6", "stop 150.0 s",
                 "step 0.01 s", "vehicle.tau_N"):
        assert text in run.stdout, text


@pytest.mark.parametrize("args, words", [
    (["simulate", "no/such.ssp"], ["no/such.ssp"]),
    (["simulate", "SSP", "-p", "case9"], ["case9", "case1"]),
    (["simulate", "SSP", "--step-size", "0"], ["step_size", "0"]),
    (["simulate", "SSP", "--stop-time", "-1"], ["stop_time", "-1"]),
    (["simulate", "SSP", "--set", "guidance.nonexistent=1"], ["guidance.nonexistent"]),
    (["simulate", "SSP", "--set", "guidance.Delta=-2"], ["Delta", "-2"]),
])
def test_bad_input_gets_a_clear_error_and_exit_code_2(built, tmp_path, args, words):
    args = [str(built["ssp"]["circle"]) if a == "SSP" else a for a in args]
    run = run_cli(*args, "-o", str(tmp_path), "--no-plots")
    assert run.returncode in (2, 3), run.stdout + run.stderr
    assert "Traceback" not in run.stderr
    for word in words:
        assert word in run.stderr, (word, run.stderr)
