"""The start of a supervised run waits for no heavy import: the command reads and
checks the archive and hands its job to the run's child without importing numpy, which it
needs only to take and write the rows; the child, which steps and puts the rows into the
ring, imports no numpy at all; and neither process imports fmpy, whose FMI layer and
modelDescription reader the core replaces (core/fmi_versions.py, core/modeldescription.py).
Watched end to end: every process of `orchestrator simulate` notes when it first imports a
submodule of numpy or fmpy (import_watch/sitecustomize.py), beside the run's own moments
(core/timeline.py); the results are checked too, so that a run that skipped its work cannot
pass."""
import os
import subprocess
import sys
from pathlib import Path

from orchestrator.core import lazy

WATCH = Path(__file__).parent / "import_watch"


def _lines(path: Path) -> list[tuple[float, int, str]]:
    found = []
    for line in path.read_text().splitlines():
        when, pid, what = line.split(" ", 2)
        found.append((float(when), int(pid), what))
    return found


def test_the_job_is_handed_over_before_numpy_is_imported_and_fmpy_never_is(built, tmp_path):
    timeline, watch = tmp_path / "timeline.txt", tmp_path / "imports.txt"
    env = {**os.environ, "ORCHESTRATOR_TIMELINE": str(timeline), "IMPORT_WATCH": str(watch),
           "PYTHONPATH": os.pathsep.join([str(WATCH), os.environ.get("PYTHONPATH", "")])}
    run = subprocess.run([sys.executable, "-m", "orchestrator", "simulate",
                          str(built["ssp"]["circle"]), "--stop-time", "1", "--no-plots",
                          "-o", str(tmp_path / "out")], env=env, capture_output=True,
                         text=True, timeout=120)
    assert run.returncode == 0, run.stderr[-2000:]
    moments = {(pid, what): when for when, pid, what in _lines(timeline)}
    command = next(pid for pid, what in moments if what == "command started")
    child = next(pid for pid, what in moments if what == "job received")
    imports = _lines(watch)
    assert [what for _when, _pid, what in imports if what == "fmpy"] == []
    numpy_in_command = [when for when, pid, what in imports if pid == command]
    # the command writes rows, so it does import numpy: after the job is sent
    assert len(numpy_in_command) == 1
    assert numpy_in_command[0] > moments[(command, "job sent")]
    assert [what for _when, pid, what in imports if pid == child] == []
    assert (command, "results written") in moments and (child, "stepped") in moments
    rows = (tmp_path / "out" / "results.csv").read_text().splitlines()
    assert len(rows) == 1 + 101 and rows[-1].startswith("1.0,")   # header, t = 0 ... 1 s


def test_a_lazily_named_module_runs_at_its_first_use_and_is_then_the_module(tmp_path,
                                                                         monkeypatch):
    """Its code runs at the first attribute read, once; `import` gives the same object; a
    name that is not installed fails at once."""
    (tmp_path / "noisy_probe.py").write_text(
        "import os\nos.environ['NOISY_PROBE_RUNS'] = "
        "str(int(os.environ.get('NOISY_PROBE_RUNS', '0')) + 1)\nVALUE = 42\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "noisy_probe", raising=False)
    monkeypatch.delenv("NOISY_PROBE_RUNS", raising=False)
    probe = lazy.module("noisy_probe")
    assert "NOISY_PROBE_RUNS" not in os.environ
    assert probe.VALUE == 42 and os.environ["NOISY_PROBE_RUNS"] == "1"
    import noisy_probe
    assert noisy_probe is probe and noisy_probe.VALUE == 42
    assert os.environ["NOISY_PROBE_RUNS"] == "1" and lazy.module("noisy_probe") is probe
    try:
        lazy.module("no_such_module_anywhere")
    except ModuleNotFoundError as error:
        assert error.name == "no_such_module_anywhere"
    else:
        raise AssertionError("a missing module named lazily was accepted")
    monkeypatch.delitem(sys.modules, "noisy_probe")
