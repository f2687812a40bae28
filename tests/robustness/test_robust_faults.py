"""Faults during a run stop it cleanly: where, when and which variable; the FMU's own words;
every other FMU terminated and freed as FMI 2.0 allows; temporary folders removed; the results
computed so far kept under results.incomplete.csv, every row finite, summary.json saying
complete = false.

Each run is the command line in a subprocess (observed/sitecustomize.py records the
fmi2Instantiate, fmi2Terminate and fmi2FreeInstance calls in every process): a Fatal pythonfmu instance must never be touched
again, and a subprocess keeps that away from the test process.

The systems: the faulty test plant (tests/orchestrator/blocks/faulty, x = 0.5 t until
t = 1 s, then the fault of its `mode`) alone or feeding guidance.x, a raw pythonfmu FMU that
overflows while reporting OK (conftest.py), and the circle with a parameter that makes the
plant blow up.
"""
import json
import math
from pathlib import Path

import pytest

from orchestrator.core.results import split_header_cell

from support.robust import (csv_lines, last_line_is_complete,
                            leftover_temporary_folders, run_cli)

STEP_S = 0.01        # the faulty system's baseStepSize
FAIL_TIME_S = 1.0    # the faulty block's default fail_time
SPEED_M_S = 0.5      # the faulty block's default speed
DIVERGENCE_FACTOR = 1e100  # auh_faulty_model.DIVERGENCE_FACTOR and the overflow FMU's growth


def multiplied(x0: float, factor: float, times: int) -> float:
    """x0 multiplied by `factor` `times` times in IEEE doubles (overflow gives inf; x0 *
    factor ** times would raise OverflowError instead)."""
    for _ in range(times):
        x0 *= factor
    return x0


def steps_to_overflow(x0: float, factor: float) -> int:
    return next(k for k in range(1, 20) if multiplied(x0, factor, k) == math.inf)


def failed_run(folder: Path, ssp: Path, *options, inject=None):
    """Run `simulate` expecting a failed run; check what every failure must leave."""
    output = folder / "out"
    run = run_cli(["simulate", ssp, "-o", output, "--no-plots", *options], folder,
                  inject=inject)
    assert run.returncode == 3, run.text
    assert "Traceback" not in run.text
    assert "INCOMPLETE" in run.stdout  # the summary of what was computed is printed
    assert leftover_temporary_folders(folder) == []
    assert run.writes_outside(output, folder / "tmp") == []
    assert not (output / "results.csv").exists()
    results = output / "results.incomplete.csv"
    assert last_line_is_complete(results)
    lines = csv_lines(results)
    rows = [[float(cell) for cell in line.split(",")] for line in lines[1:]]
    assert all(math.isfinite(value) for row in rows for value in row)
    summary = json.loads((output / "summary.json").read_text())
    assert summary["complete"] is False
    assert summary["samples"] == len(rows)
    error_line = next(line for line in run.stderr.splitlines() if line.startswith("error: "))
    assert error_line[len("error: "):] in summary["error"]
    header = [split_header_cell(cell)[0] for cell in lines[0].split(",")]  # no units
    return run, header, rows


def life_cycle(run) -> dict[str, list[str]]:
    """Instance name -> its life-cycle calls, in order."""
    calls: dict[str, list[str]] = {}
    for name, call in run.calls:
        calls.setdefault(name, []).append(call)
    return calls


# --------------------------------------------------------------------------------------------
# Non-finite values: the first one stops the run
# --------------------------------------------------------------------------------------------

def test_a_plant_that_diverges_stops_at_its_first_non_finite_value(plant_alone_ssp, tmp_path):
    """Mode 3: x(1 s) = 0.5, then x *= 1e100 per step: 5e99, 5e199, 5e299 and inf at 1.04 s."""
    run, header, rows = failed_run(tmp_path, plant_alone_ssp, "--set", "plant.mode=3")
    x_at_fault = SPEED_M_S * FAIL_TIME_S
    steps = steps_to_overflow(x_at_fault, DIVERGENCE_FACTOR)
    failure_time = FAIL_TIME_S + steps * STEP_S
    for fragment in ("plant", f"t = {failure_time:.9g} s", "output x = inf is not finite",
                     "fmi2DoStep returned Discard", "resources/faulty.fmu"):
        assert fragment in run.stderr, (fragment, run.stderr)
    time, x = rows[-1][header.index("time")], rows[-1][header.index("plant.x")]
    assert time == pytest.approx(failure_time - STEP_S)
    assert x == multiplied(x_at_fault, DIVERGENCE_FACTOR, steps - 1)
    assert len(rows) == round((failure_time - STEP_S) / STEP_S) + 1  # every step before it
    assert life_cycle(run) == {"plant": ["instantiate", "terminate", "freeInstance"]}


def test_a_third_party_fmu_that_overflows_without_a_word(overflow_ssp, tmp_path):
    """The master's own check: the FMU reports OK while x = 0.5 (1e100)^k reaches inf."""
    run, header, rows = failed_run(tmp_path, overflow_ssp)
    steps = steps_to_overflow(0.5, DIVERGENCE_FACTOR)
    failure_time = steps * STEP_S
    for fragment in (f"at t = {failure_time:.9g} s: output x is not finite (inf)",
                     "resources/faulty.fmu", "plant.x"):
        assert fragment in run.stderr, (fragment, run.stderr)
    assert rows[-1][header.index("time")] == pytest.approx(failure_time - STEP_S)
    assert rows[-1][header.index("plant.x")] == multiplied(0.5, DIVERGENCE_FACTOR, steps - 1)
    assert life_cycle(run) == {"plant": ["instantiate", "terminate", "freeInstance"]}


def test_a_parameter_that_makes_the_plant_blow_up(circle, tmp_path):
    """A vehicle of 1 mg without added mass: its surge and sway accelerate at the autopilot's
    forces over 1e-6 kg (RK4 at 0.01 s is then unstable); the first non-finite value stops the
    run within a few steps."""
    run, header, rows = failed_run(tmp_path, circle, "--stop-time", "5", "--set",
                                   "vehicle.mass=1e-6", "--set",
                                   "vehicle.added_mass_surge_sway=0")
    assert "is not finite" in run.stderr or "step failed" in run.stderr
    assert "fmi2DoStep returned Discard" in run.stderr and " t = " in run.stderr
    assert rows[-1][header.index("time")] < 1.0  # it did not run on with garbage
    assert not run.unfreed(), run.calls


# --------------------------------------------------------------------------------------------
# An FMU that fails: Discard, Error, Fatal
# --------------------------------------------------------------------------------------------

def test_an_fmu_that_raises_in_do_step_returns_discard(faulty_ssp, tmp_path):
    run, header, rows = failed_run(tmp_path, faulty_ssp, "-p", "raise")
    for fragment in ("plant", f"at t = {FAIL_TIME_S:.9g} s", "fmi2DoStep returned Discard",
                     "FMU log:", "the faulty plant failed on purpose"):
        assert fragment in run.stderr, (fragment, run.stderr)
    assert rows[-1][header.index("time")] == pytest.approx(FAIL_TIME_S)
    calls = life_cycle(run)
    # after Discard an FMU may still be terminated (FMI 2.0, section 4.2.4)
    assert calls["plant"] == calls["guidance"] == ["instantiate", "terminate", "freeInstance"]


def test_an_fmu_that_returns_error(faulty_ssp, tmp_path):
    """fmi2Error injected in the plant's step from 0.5 s (the driver returns it in place of
    the call): after Error only fmi2FreeInstance is allowed (FMI 2.0, section 2.1.3)."""
    run, header, rows = failed_run(tmp_path, faulty_ssp, "--set", "plant.mode=2",
                                   inject="plant:3:0.5")
    for fragment in ("plant", "at t = 0.5 s", "fmi2DoStep returned Error",
                     "resources/faulty.fmu"):
        assert fragment in run.stderr, (fragment, run.stderr)
    assert rows[-1][header.index("time")] == pytest.approx(0.5)
    calls = life_cycle(run)
    assert calls["plant"] == ["instantiate", "freeInstance"]
    assert calls["guidance"] == ["instantiate", "terminate", "freeInstance"]


def test_an_fmu_that_fails_fatally(faulty_ssp, tmp_path):
    """Mode 4 raises an error the adapter does not expect: pythonfmu returns fmi2Fatal. That
    instance gets no further call (FMI 2.0, section 2.1.3); the others are terminated and
    freed; the process ends normally."""
    run, header, rows = failed_run(tmp_path, faulty_ssp, "--set", "plant.mode=4")
    for fragment in ("plant", f"at t = {FAIL_TIME_S:.9g} s", "fmi2DoStep returned Fatal",
                     "the faulty plant failed fatally on purpose"):
        assert fragment in run.stderr, (fragment, run.stderr)
    assert rows[-1][header.index("time")] == pytest.approx(FAIL_TIME_S)
    calls = life_cycle(run)
    assert calls["plant"] == ["instantiate"]
    assert calls["guidance"] == ["instantiate", "terminate", "freeInstance"]


def test_an_injected_fatal_in_the_second_fmu(faulty_ssp, tmp_path):
    """Fatal from the component stepped last: the one stepped before it is still freed."""
    run, _header, rows = failed_run(tmp_path, faulty_ssp, "--set", "plant.mode=2",
                                    inject="guidance:4:0.2")
    assert "guidance" in run.stderr and "fmi2DoStep returned Fatal" in run.stderr
    calls = life_cycle(run)
    assert calls["guidance"] == ["instantiate"]
    assert calls["plant"] == ["instantiate", "terminate", "freeInstance"]
    assert rows[-1][0] == pytest.approx(0.2)
