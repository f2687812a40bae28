"""The benchmark keeps working (its short form, as CI runs it), and the fleet it times is N
independent AUHs: each vehicle of a fleet follows its own circle exactly as that vehicle alone
in the circle system does (the master's order, step and wiring do not mix the copies)."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from orchestrator import api

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))
from fleet import RADIUS_M, RADIUS_STEP_M, make_fleet  # noqa: E402


@pytest.mark.slow
def test_the_short_benchmark_runs_and_reports_every_contender(built, tmp_path):
    report_path = tmp_path / "bench.json"
    run = subprocess.run([sys.executable, str(HERE / "bench.py"), "--quick", "--json",
                          str(report_path)], capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr[-3000:]
    report = json.loads(report_path.read_text())
    table = report["sets"]["ielos"]
    for name in ("plain", "c-loop", "c-loop-prepared", "command", "gs", "gs-here", "jacobi",
                 "isolated", "native"):
        assert "error" not in table[name], (name, table[name])
        assert table[name]["us_per_step"] > 0 and table[name]["peak_mib"] > 0
    assert table["plain"]["x_plain_per_step"] == 1.0   # one round: the ratio of its own times
    assert table["gs"]["x_plain_per_step"] == pytest.approx(
        table["gs"]["us_per_step"] / table["plain"]["us_per_step"], rel=1e-12)
    assert set(report["fleets"]) == {"1", "2"}
    parts = report["breakdown"]["parts_s"]
    assert {"inside vehicle's FMI calls", "(result writing)", "(the master's own code)"} <= \
        set(parts)
    assert "where the" in run.stdout and "fleets" in run.stdout
    # the native circle against the physics alone and against the pythonfmu circle
    assert "the all-native circle against its baselines" in run.stdout
    long = report["long_runs"]   # one round: the ratios of its own figures
    assert long["x_wall"] == pytest.approx(long["circle_native"]["wall_s"] /
                                           long["circle"]["wall_s"], rel=1e-12)
    assert long["x_c_loop_per_step"] == pytest.approx(
        long["circle_native"]["us_per_step"] / long["c-loop"]["us_per_step"], rel=1e-12)
    assert "inside autopilot's FMI calls" in report["breakdown_native"]["parts_s"]
    # the command's timeline (core/timeline.py): each moment after those that cause it ("job
    # sent" is marked once the send returned, which the child's "job received" can precede)
    moments = table["command"]["moments_s"]
    causes = [("command started", "child started"), ("child started", "child imported"),
              ("command imported", "archive read"), ("archive read", "archive checked"),
              ("archive checked", "job sent"), ("archive checked", "job received"),
              ("child imported", "job received"), ("job received", "FMUs instantiated"),
              ("FMUs instantiated", "initialized"), ("initialized", "stepped"),
              ("stepped", "FMUs freed"), ("FMUs freed", "results written"),
              ("results written", "summary written"), ("summary written", "command done")]
    for cause, effect in causes:
        assert moments[cause] <= moments[effect], (cause, effect, moments)
    assert moments["command done"] < table["command"]["wall_s"]
    assert 0 < moments["command started"] < moments["command imported"]


def test_each_vehicle_of_a_fleet_runs_as_it_would_alone(built, tmp_path):
    circle = built["ssp"]["circle"]
    fleet = make_fleet(circle, 2, tmp_path / "fleet2.ssp")
    stop = 10.0
    together = api.simulate(fleet, stop_time=stop, output_dir=tmp_path / "fleet",
                            make_plots=False, log=lambda _m: None).columns
    for i in range(2):
        radius = RADIUS_M + RADIUS_STEP_M * i
        alone = api.simulate(circle, stop_time=stop, output_dir=tmp_path / f"alone{i}",
                             make_plots=False, log=lambda _m: None, overrides=[
                                 f"guidance.path=circle(cx=0, cy=0, R={radius:g}, dir=ccw)"]
                             ).columns
        for name in ("vehicle.x", "vehicle.y", "guidance.y_e", "autopilot.tau_N"):
            component, variable = name.split(".")
            assert np.array_equal(together[f"{component}_{i}.{variable}"], alone[name]), name
    # the two vehicles follow different circles: the copies are not one run twice
    assert not np.array_equal(together["guidance_0.y_e"], together["guidance_1.y_e"])


def test_the_c_loop_baseline_runs_the_native_circle_itself(built, tmp_path):
    """The benchmark's C loop (the three C models without FMI) computes the run the
    orchestrator makes of circle_native with its Gauss-Seidel master, to the last bit: the
    baseline is the cost of the same physics, not of another computation."""
    import bench
    binary = bench.build_c_loop(built["fmus"]["vehicle_c.fmu"].parent, tmp_path)
    stop = 20.0
    command = bench.c_loop_command(binary, built["ssp"]["circle_native"], "case6", stop, False)
    loop = json.loads(subprocess.run(command, capture_output=True, text=True,
                                     check=True).stdout)
    ours = api.simulate(built["ssp"]["circle_native"], "case6", stop_time=stop,
                        output_dir=tmp_path / "ours", make_plots=False,
                        log=lambda _m: None).columns
    assert (loop["x_m"], loop["y_m"]) == (ours["vehicle.x"][-1], ours["vehicle.y"][-1])
    assert np.hypot(loop["x_m"], loop["y_m"]) > 5.0   # the vehicle left the centre
    assert loop["step_s"] > 0
