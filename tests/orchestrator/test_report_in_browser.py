"""report.html and compare.html opened in headless chromium: they load with no script error,
every chart is drawn by plotly.js with the run's own numbers, hovering shows values with
their units, the trajectory keeps equal axes; a screenshot of each page is kept
(tests/artifacts/, or $AUH_TEST_ARTIFACTS). Skipped only when chromium is not installed."""

import numpy as np
import pytest

from orchestrator.core import results
from orchestrator.studies import html_report, measures

from support import browser
from support.cli import run_cli

# the circle is flown level: z_d and the four vertical thrusts stay 0, and the page leaves
# out a line that is 0 throughout (but y_e and z)
RUN_CHARTS = {"trajectory": ["path", "vehicle"], "chart0": ["x_e", "y_e"],
              "chart1": ["psi", "psi_d"], "chart2": ["U", "U_d"], "chart3": ["z"],
              "chart4": ["r"], "chart5": ["beta", "beta_hat"], "chart6": ["tau_N"],
              "chart7": ["thrust_1", "thrust_2"]}


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    browser.chromium()   # skip before running anything when there is no browser
    return tmp_path_factory.mktemp("browser")


def assert_drawn(charts: dict, expected: dict) -> None:
    """Each expected chart drawn with its named lines, one SVG line and legend entry each."""
    assert sorted(charts) == sorted(expected)
    for chart_id, names in expected.items():
        chart = charts[chart_id]
        assert [trace["name"] for trace in chart["traces"]] == names, chart_id
        assert chart["lines"] == len(names) and chart["legend"] == len(names), chart_id


def test_the_run_report_draws_the_runs_data(scratch, built):
    folder = scratch / "run"
    run = run_cli("simulate", built["ssp"]["circle"], "-o", folder, "--stop-time", "30")
    assert run.returncode == 0, run.stderr
    page = browser.drawn(folder / "report.html", scratch)
    assert page["errors"] == []
    assert_drawn(page["charts"], RUN_CHARTS)
    columns = results.read_csv(folder / "results.csv")
    stride = measures.stride_for_points(columns, html_report.MAX_POINTS)
    vehicle = page["charts"]["trajectory"]["traces"][1]
    assert np.allclose(vehicle["x"], columns["vehicle.y"][::stride], rtol=1e-5, atol=1e-9)
    assert np.allclose(vehicle["y"], columns["vehicle.x"][::stride], rtol=1e-5, atol=1e-9)
    errors = page["charts"]["chart0"]["traces"]
    assert np.allclose(errors[0]["x"], columns["time"][::stride])
    assert np.allclose(errors[1]["y"], columns["guidance.y_e"][::stride], rtol=1e-5, atol=1e-9)
    heading = np.array(page["charts"]["chart1"]["traces"][0]["y"])
    assert np.abs(np.diff(heading)).max() < 90   # unwrapped: no jump across +-180 deg
    beta_hat = np.array(page["charts"]["chart5"]["traces"][1]["y"])
    assert np.abs(beta_hat).max() <= 180   # wrapped (the run's beta_hat jumps by 2 pi at 27 s)
    east, north = page["charts"]["trajectory"]["pixels_per_unit"]
    assert east == pytest.approx(north, rel=1e-6)   # one metre as long on both axes
    assert " m" in page["charts"]["trajectory"]["hover"] and "t = " in page["charts"][
        "trajectory"]["hover"]
    hover = page["charts"]["chart0"]["hover"]   # the time and every line's value at it
    assert hover.startswith("t = ") and " s" in hover
    assert "x_e: " in hover and "y_e: " in hover and hover.endswith(" m")
    assert "psi: " in page["charts"]["chart1"]["hover"] and " deg" in page["charts"][
        "chart1"]["hover"]
    browser.screenshot(folder / "report.html", scratch, page["height"])


def test_the_comparison_page_draws_each_laws_run(scratch, built):
    folder = scratch / "compare"
    run = run_cli("compare", built["ssp"]["circle"], "--laws", "los,ielos", "--stop-time",
                  "20", "-o", folder)
    assert run.returncode == 0, run.stderr
    page = browser.drawn(folder / "compare.html", scratch)
    assert page["errors"] == []
    laws = ["LOS", "IELOS"]
    assert_drawn(page["charts"], {"trajectory": ["path", *laws], "compare_y_e": laws,
                                  "compare_x_e": laws, "compare_tau_N": laws})
    for law, trace in zip(("los", "ielos"), page["charts"]["compare_y_e"]["traces"]):
        columns = results.read_csv(folder / law / "results.csv")
        assert trace["y"][-1] == pytest.approx(columns["guidance.y_e"][-1], rel=1e-5,
                                               abs=1e-9), law
        assert trace["x"][-1] == pytest.approx(20.0)
    east, north = page["charts"]["trajectory"]["pixels_per_unit"]
    assert east == pytest.approx(north, rel=1e-6)
    assert "N.m" in page["charts"]["compare_tau_N"]["hover"]
    browser.screenshot(folder / "compare.html", scratch, page["height"])
