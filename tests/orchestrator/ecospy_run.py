"""Run an SSP archive in ecospy (Vico/Ecos) and print the trajectories as JSON (for the tests).

In a process of its own, like libcosim_run.py. ecospy needs libtbb: pip's tbb package puts it
in <venv>/lib, which is preloaded here (or put that folder on LD_LIBRARY_PATH).
Ecos applies only the parameter set it is given by name (init(parameter_set=...)), to the
components that have one of that name; its fixed-step master is Jacobi, and it accumulates
time in floating point, so the steps are counted here rather than stepping until a time.

Ecos reads only an archive's SystemStructure.ssd: a case that is an SSD of its own
(`SET.ssd`, docs/ssp-reading.md, "Cases") is run from the unpacked archive with that SSD in
SystemStructure.ssd's place.

usage: python ecospy_run.py ARCHIVE SET STOP STEP component.variable ...
"""
import ctypes
import json
import shutil
import sys
import tempfile
import time
import zipfile
from pathlib import Path

from orchestrator.core import pythonfmu_exit

pythonfmu_exit.install()   # pythonfmu 0.7.0's exit-time fault (orchestrator/core/pythonfmu_exit.py)


def preload_tbb():
    for folder in (Path(sys.prefix) / "lib", Path(sys.base_prefix) / "lib"):
        for lib in sorted(folder.glob("libtbb.so*")):
            ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)
            return


def report_stepping(seconds: float, steps: int) -> None:
    """The wall time of the steps alone, on stderr, for tests/benchmarks/bench.py."""
    print(json.dumps({"stepping_s": seconds, "steps": steps}), file=sys.stderr)


def trajectory(archive, set_name, stop_time, step_size, names):
    preload_tbb()
    from ecospy import EcosSimulation

    simulation = EcosSimulation(ssp_path=str(archive), step_size=step_size)
    simulation.init(parameter_set=set_name or None)
    rows = []
    started = time.perf_counter()
    for _ in range(round(stop_time / step_size)):
        simulation.step(1)
        rows.append([simulation.get_real(name.replace(".", "::", 1)) for name in names])
    report_stepping(time.perf_counter() - started, len(rows))
    simulation.terminate()
    simulation.free()
    return rows


if __name__ == "__main__":
    archive, set_name, stop, step, *variables = sys.argv[1:]
    with tempfile.TemporaryDirectory() as folder:
        with zipfile.ZipFile(archive) as members:
            if f"{set_name}.ssd" in members.namelist():
                members.extractall(folder)   # the project's own archive
                shutil.copy(Path(folder) / f"{set_name}.ssd",
                            Path(folder) / "SystemStructure.ssd")
                archive = folder
        print(json.dumps(trajectory(archive, set_name, float(stop), float(step), variables)))
