"""A campaign's runs fail alone: an FMU that crashes (a segmentation fault, `os._exit`, a
SIGKILL of its own process) or fails (Fatal, Discard) fails its own run, with the error a
`simulate` of it reports, and the runs after it in the same worker complete with the values
a fresh process gives (the worker's kept run process is never the one that crashed or failed:
core/process/warm.py keeps a run's process for the next run only after a run that completed)."""
from pathlib import Path

import pytest

from orchestrator import api
from orchestrator.core import campaign
from orchestrator.core.errors import SimulationError
from orchestrator.studies import sweep

pytestmark = pytest.mark.slow   # each runs the FMUs or a Dask cluster, 2 s or more

# plant.mode (tests/orchestrator/blocks/faulty): 2 never fails, 9 a segmentation fault at
# t = 1 s, 4 an error pythonfmu reports as fmi2Fatal, 8 os._exit(1), 1 Discard, 10 SIGKILL;
# each run with its own guidance.Delta, so that no two runs are the same
MODES = ("2", "9", "2", "4", "2", "8", "1", "10", "2")
POINTS = [{"plant.mode": mode, "guidance.Delta": str(2 + i)} for i, mode in enumerate(MODES)]


@pytest.fixture(scope="module")
def faulty_campaign(faulty_ssp, tmp_path_factory):
    """The points as a sweep plans them, on one local worker: one run after another."""
    request = sweep.SweepRequest(str(faulty_ssp), stop_time=2.0, settling_time=0.5)
    folder = tmp_path_factory.mktemp("faulty-campaign")
    return campaign.run_campaign(sweep.plan(Path(faulty_ssp), request, POINTS, folder),
                                 sweep.run_one, store=None,
                                 cluster=campaign.Cluster(workers=1), log=lambda _m: None)


def test_a_crashing_or_failing_fmu_fails_only_its_own_run(faulty_campaign):
    statuses = [row["status"] for row in faulty_campaign.rows]
    assert statuses == ["completed" if mode == "2" else "failed" for mode in MODES]
    errors = {mode: row.get("error") for mode, row in zip(MODES, faulty_campaign.rows)}
    assert "plant: fmi2DoStep at t = 1 s: the run's process ended (killed by SIGSEGV): " \
           "the FMU crashed" in errors["9"]
    assert "the run's process ended (exit code 1): the FMU crashed" in errors["8"]
    assert "the run's process ended (killed by SIGKILL): the FMU crashed" in errors["10"]
    assert "plant" in errors["4"] and "plant" in errors["1"]
    assert all(row["simulated_time_s"] == 2.0 for mode, row
               in zip(MODES, faulty_campaign.rows) if mode == "2")


@pytest.mark.parametrize("mode", ["9", "4"])
def test_a_failed_run_says_what_simulate_says(faulty_ssp, faulty_campaign, tmp_path, mode):
    point = POINTS[MODES.index(mode)]
    with pytest.raises(SimulationError) as raised:
        api.simulate(faulty_ssp, overrides=[f"{k}={v}" for k, v in point.items()],
                     stop_time=2.0, make_plots=False, output_dir=tmp_path,
                     log=lambda _m: None)
    assert faulty_campaign.rows[MODES.index(mode)]["error"] == str(raised.value)


def test_the_runs_after_a_crash_give_a_fresh_runs_values(faulty_ssp, faulty_campaign,
                                                        tmp_path):
    for point, row in zip(POINTS, faulty_campaign.rows):
        if point["plant.mode"] != "2":
            continue
        done = api.simulate(faulty_ssp, overrides=[f"{k}={v}" for k, v in point.items()],
                            stop_time=2.0, settling_time=0.5, make_plots=False,
                            output_dir=tmp_path / point["guidance.Delta"],
                            log=lambda _m: None)
        expected = {name: done.summary.get(name) for name in sweep.MEASURES
                    if name != "r_std_settled_deg_s"}
        assert expected["mae_y_e_m"] is not None and expected["simulated_time_s"] == 2.0
        assert {name: row[name] for name in expected} == expected


def test_a_run_that_leaves_a_thread_does_not_leave_its_process_for_the_next(faulty_ssp):
    """An FMU that starts a thread and leaves it running (plant.mode 5) completes its run,
    but the process it ran in is not kept (core/process/warm.py): a next run gets a fresh one."""
    from orchestrator.core.process.warm import WarmRuns
    warm = WarmRuns()
    try:
        for mode, kept in (("2", True), ("5", False), ("2", True)):
            done = api.simulate(faulty_ssp, overrides=[f"plant.mode={mode}"], stop_time=2.0,
                                make_plots=False, log=lambda _m: None, warm=warm)
            assert done.summary["complete"]
            assert (warm._child is not None) == kept, mode
    finally:
        warm.close()
