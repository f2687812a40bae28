"""A campaign's table is the measures of its runs made one by one with `simulate`, exactly:
however the campaign runs them (in a worker process kept from one run to the next, recording
only the columns its measures read, without writing a results.csv), every measure of every
row equals, bit for bit, the one `simulate` gives the same run from a fresh process."""
from pathlib import Path

import pytest

from orchestrator import api
from orchestrator.core import campaign
from orchestrator.studies import measures, sweep

pytestmark = pytest.mark.slow   # each runs the FMUs or a Dask cluster, 2 s or more

STOP_TIME = 6.0
SETTLING_TIME = 2.0
# two parameters, six runs: the circle's default set (colos), in a current that turns
GRIDS = ("guidance.Delta=2,3.5,5", "vehicle.current_direction=0,1.5708")
OVERRIDES = ("vehicle.current_speed=0.15",)


def request(ssp, **changes) -> sweep.SweepRequest:
    return sweep.SweepRequest(str(ssp), grids=GRIDS, overrides=OVERRIDES, stop_time=STOP_TIME,
                              settling_time=SETTLING_TIME, **changes)


def measures_of_simulate(ssp, point: dict, folder: Path) -> dict:
    """The row's measures as `simulate` makes them: its summary, and the settled std of the
    yaw rate on its columns (read back from its results.csv)."""
    done = api.simulate(ssp, overrides=[*OVERRIDES, *(f"{k}={v}" for k, v in point.items())],
                        stop_time=STOP_TIME, settling_time=SETTLING_TIME, make_plots=False,
                        output_dir=folder, log=lambda _m: None)
    summary = dict(done.summary)
    summary["r_std_settled_deg_s"] = measures.yaw_rate_std_deg_s(
        done.columns, measures.after_settling(SETTLING_TIME))
    return {name: summary.get(name) for name in sweep.MEASURES}


@pytest.mark.parametrize("workers", [1, 2])
def test_every_row_is_exactly_the_measures_of_simulate(built, tmp_path, workers):
    ssp = built["ssp"]["circle"]
    result = sweep.sweep(request(ssp), tmp_path / "sweep", plots=False, log=lambda _m: None,
                         cluster=campaign.Cluster(workers=workers))
    assert [row["status"] for row in result.rows] == ["completed"] * 6
    texts = [dict(zip(("guidance.Delta", "vehicle.current_direction"), (d, c)))
             for d in ("2", "3.5", "5") for c in ("0", "1.5708")]
    for i, (row, point) in enumerate(zip(result.rows, texts)):
        expected = measures_of_simulate(ssp, point, tmp_path / f"simulate-{i}")
        assert all(value is not None for value in expected.values()), expected
        assert {name: row[name] for name in sweep.MEASURES} == expected, point
    assert len({row["mae_y_e_settled_m"] for row in result.rows}) == 6


def test_kept_results_are_those_of_simulate(built, tmp_path):
    """With keep_results, each run's results.csv is the whole file `simulate` writes."""
    ssp = built["ssp"]["circle"]
    result = sweep.sweep(request(ssp, keep_results=True), tmp_path / "sweep", plots=False,
                         log=lambda _m: None, cluster=campaign.Cluster(workers=1))
    row = result.rows[3]
    kept = tmp_path / "sweep" / sweep.RUNS_FOLDER / row["key"] / "results.csv"
    api.simulate(ssp, overrides=[*OVERRIDES, "guidance.Delta=3.5",
                                 "vehicle.current_direction=1.5708"],
                 stop_time=STOP_TIME, settling_time=SETTLING_TIME, make_plots=False,
                 output_dir=tmp_path / "simulate", log=lambda _m: None)
    assert kept.read_bytes() == (tmp_path / "simulate" / "results.csv").read_bytes()
