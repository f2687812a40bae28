"""The main command runs the recommended COLOS, and it settles; the oscillation warning fires
for the paper's case 6 and stays silent for the recommended COLOS and LOS.

The thresholds are the issue's (item 4): the yaw rate's standard deviation over the last 50 s
under 1 deg/s, and the settled y_e MAE well below LOS's at its recommended set (taken here as
below half of it); each is computed by the test itself from the run's results.csv."""
import numpy as np
import pytest

from orchestrator import api
from orchestrator.core.results import read_csv
from orchestrator.studies import measures

SETTLING_S = 50.0   # simulate's default settling time


@pytest.fixture(scope="module")
def runs(built, tmp_path_factory):
    """The main command's run (no -p: each component's first set), LOS and case 6."""
    folder = tmp_path_factory.mktemp("recommended")
    return {name: api.simulate(built["ssp"]["circle"], name, output_dir=folder / str(name),
                               make_plots=False, log=lambda _m: None)
            for name in (None, "los", "case6")}


def columns_of(run) -> dict:
    return read_csv(run.csv_path)


def test_the_default_set_is_the_recommended_colos(built):
    """Without -p every component gets its first set (libcosim's rule, tested in the core):
    for the circle's guidance that is `colos`, with the FMU's own defaults for COLOS's vehicle
    model and gains (the FMU itself defaults to IELOS, which needs no surge force: a guidance
    dropped into a tool without that connection still works). Its `ielos` set is the FMU's
    default law and gains."""
    import auh_guidance_model as guidance
    info = api.inspect(built["ssp"]["circle"])
    sets = [s for s in info["parameter_sets"] if s["component"] == "guidance"]
    assert sets[0]["name"] == "colos"
    values = {k: float(v) for k, v in sets[0]["values"].items()}
    assert (values["law"], values["Delta"]) == (5, 3.0)
    defaults = guidance.DEFAULT_PARAMETERS
    for name in ("model_mass", "model_drag_linear", "model_drag_quadratic", "observer_bandwidth",
                 "k_trim", "trim_gate", "kappa"):
        assert defaults[name] == values[name], name
    ielos = {k: float(v) for k, v in next(s for s in sets if s["name"] == "ielos")["values"].items()}
    for name in ("law", "k_eso", "eso_heading", "Delta", "kappa", "r_td", "h_td"):
        assert defaults[name] == ielos[name], name


@pytest.mark.slow
def test_the_default_circle_run_settles(runs):
    columns = columns_of(runs[None])
    t = columns["time"]
    last_50_s = t >= t[-1] - 50.0
    assert np.degrees(np.std(columns["vehicle.r"][last_50_s])) < 1.0
    settled = t >= t[0] + SETTLING_S
    ours = np.mean(np.abs(columns["guidance.y_e"][settled]))
    los_columns = columns_of(runs["los"])
    los = np.mean(np.abs(los_columns["guidance.y_e"][los_columns["time"] >= SETTLING_S]))
    assert ours < 0.5 * los, (ours, los)


@pytest.mark.slow
def test_the_oscillation_warning_fires_for_case_6_only(runs):
    for name, run in runs.items():
        summary = run.summary
        # the measure, recomputed here: std of r - d(alpha)/dt over the last 50 s, less the
        # least-squares parabola through it (numpy's Polynomial.fit, another route)
        columns = columns_of(run)
        t = columns["time"]
        window = t >= t[-1] - measures.OSCILLATION_WINDOW_S
        turn = np.gradient(np.unwrap(columns["guidance.alpha"][window]), t[window])
        rate = columns["vehicle.r"][window] - turn
        trend = np.polynomial.Polynomial.fit(t[window], rate, 2)(t[window])
        deviation = np.degrees(np.std(rate - trend))
        assert summary["oscillation_deg_s"] == pytest.approx(deviation, rel=1e-6, abs=1e-9)
        warning = measures.format_summary(summary)
        if name == "case6":
            assert summary["oscillating"] and deviation > 10.0
            assert "WARNING: the run does not settle" in warning
            assert "orchestrator stability" in warning
        else:
            assert not summary["oscillating"] and deviation < 1.0
            assert "WARNING" not in warning


@pytest.mark.parametrize("swing_deg_s, period_s, oscillating", [
    (2.0, 126.0, False),   # a lap-periodic swing as a current forces it (std 1.4 deg/s)
    (2.0, 16.0, True),     # the same amplitude at a limit cycle's period
    (0.5, 16.0, False)])
def test_the_measure_takes_out_what_is_slow_over_its_window(swing_deg_s, period_s, oscillating):
    """Synthetic columns on a 10 m circle at 0.5 m/s: alpha turns at U/R, r at U/R plus a
    sinusoid; the std of a sinusoid of amplitude a is a/sqrt(2)."""
    t = np.arange(0.0, 150.0, 0.01)
    swing = np.radians(swing_deg_s) * np.sin(2 * np.pi * t / period_s)
    columns = {"time": t, "guidance.alpha": 0.05 * t, "vehicle.r": 0.05 + swing}
    summary = measures.summarize(columns, SETTLING_S)
    assert summary["oscillating"] is oscillating
    if period_s < 50.0:   # several periods in the window: the whole swing is measured
        assert summary["oscillation_deg_s"] == pytest.approx(swing_deg_s / np.sqrt(2), rel=0.05)
