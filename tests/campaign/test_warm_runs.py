"""What a campaign's worker keeps from one run to the next (core/process/warm.py): the run process
serves the next run of the same archive and case, and only that; it is replaced after a run
that did not complete and after its share of runs; the runs it makes give a fresh process's
values; recording only the measured columns leaves the measures as they are."""
import shutil

import pytest

from orchestrator.core.process import warm as warm_module
from orchestrator.core.errors import ParameterError
from orchestrator.core.process.warm import WarmRuns
from orchestrator.studies import measures
from orchestrator.studies.run import simulate

pytestmark = pytest.mark.slow   # each runs the FMUs or a Dask cluster, 2 s or more

STOP_TIME = 3.0


def run(ssp, warm, *overrides, parameter_set=None, **options):
    return simulate(ssp, parameter_set, stop_time=STOP_TIME, overrides=list(overrides),
                    make_plots=False, settling_time=1.0, log=lambda _m: None, warm=warm,
                    **options)


def kept_pid(warm: WarmRuns) -> int | None:
    child = warm._child
    return None if child is None else child.process.pid


@pytest.fixture
def warm():
    kept = WarmRuns()
    yield kept
    kept.close()


def test_the_kept_process_serves_the_runs_of_its_archive_and_case(built, warm, tmp_path):
    circle = built["ssp"]["circle"]
    run(circle, warm, "guidance.Delta=3")
    first = kept_pid(warm)
    run(circle, warm, "guidance.Delta=4")
    assert first is not None and kept_pid(warm) == first
    run(circle, warm, "guidance.Delta=4", parameter_set="ielos")   # another case
    assert kept_pid(warm) not in (None, first)
    copy = shutil.copy2(circle, tmp_path / "copy.ssp")   # another archive, the same bytes
    second = kept_pid(warm)
    run(copy, warm, "guidance.Delta=4")
    assert kept_pid(warm) not in (None, first, second)


def test_bad_input_and_a_failed_run_leave_no_kept_process(built, warm):
    circle = built["ssp"]["circle"]
    run(circle, warm)
    assert kept_pid(warm) is not None
    with pytest.raises(ParameterError):
        run(circle, warm, "guidance.no_such_parameter=1")
    assert kept_pid(warm) is None


def test_a_process_makes_at_most_its_share_of_runs(built, warm, monkeypatch):
    monkeypatch.setattr(warm_module, "RUNS_PER_PROCESS", 2)
    circle = built["ssp"]["circle"]
    pids = []
    for delta in (2, 3, 4, 5):
        run(circle, warm, f"guidance.Delta={delta}")
        pids.append(kept_pid(warm))
    assert pids[0] == pids[1] != pids[2] == pids[3]


def test_runs_in_a_kept_process_give_a_fresh_processs_values(built, warm):
    circle = built["ssp"]["circle"]
    for delta in (2, 5, 2):
        kept = run(circle, warm, f"guidance.Delta={delta}", measured_only=True)
        fresh = run(circle, None, f"guidance.Delta={delta}")
        measured = measures.summarize(fresh.columns, 1.0)
        assert measured["mae_y_e_settled_m"] is not None
        assert {name: kept.summary[name] for name in measured} == measured
        for name, column in kept.columns.items():   # every column kept, bit for bit
            assert column.tobytes() == fresh.columns[name].tobytes(), name
        assert set(kept.columns) < set(fresh.columns)
        assert all(name == "time" or measures.summarized_column(name) for name in kept.columns)
