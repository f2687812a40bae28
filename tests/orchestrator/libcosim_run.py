"""Run an SSP archive in libcosim and print the trajectories as JSON (used by the tests).

A separate process: libcosim loads the FMUs' pythonfmu binaries into the process that runs
it, and loading the same pythonfmu FMU again in that process after libcosim has unloaded it
can crash; a process of its own keeps each host's libraries apart.

A case other than the default is its own SSD in the archive (docs/ssp-reading.md, "Cases");
libcosim reads an SSD given by its path in an unpacked archive, so `--case NAME` unpacks the
archive and runs `<folder>/NAME.ssd`.

usage: python libcosim_run.py [--case NAME] ARCHIVE STOP STEP component.variable ...
"""
import json
import sys
import tempfile
import time
import zipfile
from pathlib import Path

from orchestrator.core import pythonfmu_exit

pythonfmu_exit.install()   # pythonfmu 0.7.0's exit-time fault (orchestrator/core/pythonfmu_exit.py)


def trajectory(archive, stop_time, step_size, variables):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_ssp_file(ssp_path=str(archive))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    index = {s.name.decode(): s.index for s in execution.slave_infos()}
    refs = []
    for name in variables:
        component, variable = name.split(".", 1)
        table = {v.name.decode(): v.reference for v in execution.slave_variables(index[component])}
        refs.append((index[component], table[variable]))
    rows = []
    started = time.perf_counter()
    for k in range(1, round(stop_time / step_size) + 1):
        execution.simulate_until(round(k * step_size * 1e9))  # libcosim counts nanoseconds
        rows.append([observer.last_real_values(i, [r])[0] for i, r in refs])
    # the wall time of the steps alone, on stderr, for tests/benchmarks/bench.py
    print(json.dumps({"stepping_s": time.perf_counter() - started, "steps": len(rows)}),
          file=sys.stderr)
    return rows


if __name__ == "__main__":
    arguments = sys.argv[1:]
    case = arguments[1] if arguments[0] == "--case" else None
    archive, stop, step, *names = arguments[2:] if case else arguments
    with tempfile.TemporaryDirectory() as folder:
        if case:
            zipfile.ZipFile(archive).extractall(folder)   # the project's own archive
            archive = Path(folder) / f"{case}.ssd"
        print(json.dumps(trajectory(archive, float(stop), float(step), names)))
