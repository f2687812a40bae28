"""The per-call benchmark of the pythonfmu FMUs keeps working (tests/benchmarks/fmu_calls.py),
and its figures are consistent: every FMI call contains the Python call it makes."""
import json
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).parent


def test_the_per_call_benchmark_times_every_call_of_every_block(built, tmp_path):
    report_path = tmp_path / "calls.json"
    fmus = next(iter(built["fmus"].values())).parent
    run = subprocess.run([sys.executable, str(HERE / "fmu_calls.py"), "--fmus", str(fmus),
                          "--calls", "200", "--repeats", "3", "--json", str(report_path)],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    report = json.loads(report_path.read_text())
    assert set(report["blocks"]) == {"guidance", "vehicle", "autopilot"}
    for block in report["blocks"].values():
        assert block["outputs"] > 0 and block["inputs"] > 0
        assert all(us > 0 for us in block["us_per_call"].values())
    step = report["step_without_models_us"]
    assert step["fmi"] > step["python"] > 0   # the glue runs inside pythonfmu's calls
    assert "a step's nine calls" in run.stdout
