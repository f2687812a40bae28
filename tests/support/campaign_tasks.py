"""Tasks for test_campaign_engine, imported by name in the Dask worker processes."""
import os
import time


def pid_task(context) -> dict:
    """The worker process's id; 'raise' raises, 'die' ends the process, 'long' runs until the
    campaign's stop request is set (having touched `marker`.i, if given)."""
    kind = context.settings["kind"]
    if kind == "raise":
        raise ValueError("a defect")
    if kind == "die":
        os._exit(7)
    if kind == "long":
        marker = context.settings.get("marker")
        if marker:   # tells the test that it runs
            open(f"{marker}.{context.settings['i']}", "w").close()
        started = time.monotonic()
        while not context.stop_request.signal_name and time.monotonic() - started < 60:
            time.sleep(0.01)
        return {"status": "interrupted", "error": f"stopped by {context.stop_request.signal_name}"}
    return {"pid": os.getpid(), "archive_bytes": len(open(context.archive, "rb").read())}
