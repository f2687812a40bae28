"""core/campaign.py with tasks that need no FMU: keys, the store, failures, worker recycling,
a stop signal."""
import os
import signal
import threading
import time

import pytest

from support.campaign_tasks import pid_task

from orchestrator.core import campaign  # noqa: E402


@pytest.fixture
def archive(tmp_path):
    path = tmp_path / "system.ssp"
    path.write_bytes(b"not really an archive, only bytes to ship" * 100)
    return path


def plan(archive, kinds, marker=None):
    return [campaign.PlannedRun(f"run {i}", archive, {"kind": kind, "i": i, "marker": marker},
                                {"i": i}) for i, kind in enumerate(kinds)]


def run(archive, kinds, store=None, workers=1, marker=None):
    return campaign.run_campaign(plan(archive, kinds, marker), pid_task, store=store,
                                 cluster=campaign.Cluster(workers), log=lambda _m: None)


def test_a_key_changes_with_the_archive_content_and_the_settings():
    key = campaign.run_key("digest-a", {"x": 1, "y": [1, 2]})
    assert key == campaign.run_key("digest-a", {"y": [1, 2], "x": 1})   # order is no matter
    assert key != campaign.run_key("digest-b", {"x": 1, "y": [1, 2]})
    assert key != campaign.run_key("digest-a", {"x": 1.5, "y": [1, 2]})


@pytest.mark.slow
def test_failures_are_rows_and_only_finished_runs_are_stored(archive, tmp_path):
    store = campaign.Store(tmp_path / "store")
    result = run(archive, ["ok", "raise", "die", "ok"], store)
    statuses = [(row["status"], row.get("error")) for row in result.rows]
    assert statuses[0] == ("completed", None) and statuses[3] == ("completed", None)
    assert statuses[1] == ("failed", "internal error: ValueError: a defect")
    assert statuses[2] == ("failed", "its worker process died while running it")
    assert result.rows[0]["archive_bytes"] == archive.stat().st_size   # shipped whole
    stored = store.rows()
    assert set(stored) == {result.rows[i]["key"] for i in (0, 1, 3)}   # not the lost one
    again = run(archive, ["ok", "raise", "die", "ok"], store)
    assert again.resumed == 3 and again.rows[0] == result.rows[0]


@pytest.mark.slow
def test_local_workers_are_replaced_after_their_share_of_runs(archive, monkeypatch):
    monkeypatch.setattr(campaign, "RECYCLE_AFTER_RUNS", 2)
    result = run(archive, ["ok"] * 6)
    pids = [row["pid"] for row in result.rows]
    assert len(set(pids)) == 3 and pids[0] == pids[1] and pids[2] == pids[3] != pids[0]


@pytest.mark.slow
def test_a_signal_stops_the_running_runs_and_cancels_the_waiting_one(archive, tmp_path):
    store = campaign.Store(tmp_path / "store")
    marker = tmp_path / "running"
    done = threading.Event()

    def interrupt_when_both_run():
        started = time.monotonic()
        while not done.is_set() and time.monotonic() - started < 120:
            if len(list(tmp_path.glob("running.*"))) == 2:
                os.kill(os.getpid(), signal.SIGINT)
                return
            time.sleep(0.02)

    watcher = threading.Thread(target=interrupt_when_both_run)
    watcher.start()
    try:
        result = run(archive, ["long"] * 3, store, workers=2, marker=str(marker))
    finally:
        done.set()
        watcher.join()
    assert result.interrupted
    # two ran (one on each worker) and were stopped; the third was waiting: cancelled
    assert sorted(row["error"] for row in result.rows) == [
        "cancelled before it started", "stopped by SIGINT", "stopped by SIGINT"]
    assert {row["status"] for row in result.rows} == {"interrupted"}
    assert store.rows() == {}   # an interrupted run is run again next time
