"""pythonfmu 0.7.0's export library releases its interpreter state twice at process exit
(orchestrator/core/pythonfmu_exit.py says how); the intermittent "corrupted double-linked list"
abort of `orchestrator crosscheck` and the segfaults of third-party hosts at exit were this.

Whether the double release crashes depends on the heap, so a crash cannot be provoked at
will; memcheck sees the read of freed memory every time. Each probe loads an FMU with fmpy,
runs a step, frees it and exits, under valgrind: without the guard the fault is reported in
the FMU's library, with it nothing is."""
import ast
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

PROBE = Path(__file__).with_name("pythonfmu_exit_probe.py")
pytestmark = pytest.mark.skipif(shutil.which("valgrind") is None, reason="needs valgrind")


def memcheck_errors_in_fmu_library(fmu: Path, mode: str, log: Path) -> list[str]:
    """The memcheck error reports whose stack passes through the FMU's binary."""
    env = dict(os.environ, PYTHONMALLOC="malloc")   # let memcheck see Python's allocations
    run = subprocess.run(["valgrind", f"--log-file={log}", "--num-callers=12",
                          sys.executable, str(PROBE), str(fmu), mode],
                         capture_output=True, text=True, timeout=600, env=env)
    assert run.returncode == 0 and "freed" in run.stdout, run.stderr[-2000:]
    reports = re.split(r"==\d+== \n", log.read_text())
    return [r for r in reports if "binaries/linux64/" in r or "finalizePythonInterpreter" in r]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["guidance.fmu", "vehicle.fmu"])
def test_the_exit_fault_is_there_without_the_guard_and_gone_with_it(built, tmp_path, name):
    fmu = built["fmus"][name]
    unguarded = memcheck_errors_in_fmu_library(fmu, "unguarded", tmp_path / "unguarded.log")
    assert any("finalizePythonInterpreter" in r and "free'd" in r for r in unguarded), \
        "the upstream fault was not seen: has pythonfmu changed? " + "".join(unguarded)[:2000]
    guarded = memcheck_errors_in_fmu_library(fmu, "guarded", tmp_path / "guarded.log")
    assert guarded == [], "".join(guarded)[:4000]


def test_the_guard_releases_the_fmus_library_and_no_other(built):
    run = subprocess.run([sys.executable, str(PROBE), str(built["fmus"]["guidance.fmu"]),
                          "report"], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    released = ast.literal_eval(run.stdout.strip().splitlines()[-1])   # the printed paths
    assert [Path(path).name for path in released] == ["Guidance.so"]
