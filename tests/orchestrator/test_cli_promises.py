"""What the command line promises a user: its version, a start time, "did you mean" for a
misspelled name, and a refusal of a value that a connection would overwrite."""
import sys

import pytest

from orchestrator import __version__
from support.cli import run_cli




def test_version():
    run = run_cli("--version")
    assert run.returncode == 0 and run.stdout.strip() == f"orchestrator {__version__}"
    assert __version__[0].isdigit()


@pytest.mark.parametrize("options, fragment", [
    (["-p", "cse3"], "unknown parameter set (did you mean 'case3'?)"),
    (["--set", "guidance.Deltaa=3"], "(did you mean 'Delta'?)"),
    (["--set", "guidnce.Delta=3"], "unknown component (did you mean 'guidance'?)"),
    (["--set", "guidance.x=3"],
     "this input is set by its connection vehicle.x -> guidance.x: a value changes nothing"),
])
def test_a_misspelled_or_pointless_name_is_refused_with_a_hint(built, tmp_path, options,
                                                               fragment):
    run = run_cli("simulate", built["ssp"]["circle"], "-o", tmp_path, "--no-plots", *options)
    assert run.returncode == 2, run.stderr
    assert fragment in run.stderr and "Traceback" not in run.stderr


def test_the_start_time_can_be_set(built, tmp_path):
    run = run_cli("simulate", built["ssp"]["circle"], "-o", tmp_path, "--no-plots",
                  "--start-time", "5", "--stop-time", "6")
    assert run.returncode == 0, run.stderr
    rows = (tmp_path / "results.csv").read_text().splitlines()
    assert rows[1].split(",")[0] == "5.0" and rows[-1].split(",")[0] == "6.0"
    assert len(rows) == 1 + 101   # the header, t = 5.00 .. 6.00 in steps of 0.01 s


def test_inspect_shows_a_bare_fmu_and_what_an_ssp_lets_you_set(built):
    fmu = run_cli("inspect", built["fmus"]["guidance.fmu"])
    assert fmu.returncode == 0, fmu.stderr
    assert fmu.stdout.startswith("FMU guidance (FMI 2.0")
    law = next(line for line in fmu.stdout.splitlines() if line.split()[:1] == ["law"])
    assert "Integer" in law and "= 4" in law and "in [0, 5]" in law
    system = run_cli("inspect", built["ssp"]["circle"])
    assert system.returncode == 0, system.stderr
    settable = system.stdout.split("Parameters (--set COMPONENT.NAME=VALUE):")[1]
    assert "  guidance:" in settable and "  vehicle:" in settable
    assert any(line.split()[:2] == ["Delta", "Real"] for line in settable.splitlines())


def test_inspect_into_a_pipe_closed_early_ends_quietly(built):
    import subprocess as sp
    process = sp.Popen([sys.executable, "-m", "orchestrator", "inspect", "--json",
                        str(built["ssp"]["circle"])], stdout=sp.PIPE, stderr=sp.PIPE)
    process.stdout.close()   # `| head -0`: the reader is gone before anything is written
    stderr = process.communicate(timeout=120)[1].decode()
    assert process.returncode == 0 and "Traceback" not in stderr, stderr
