"""Run an SSP archive in ecospy (Vico/Ecos) and print the trajectories as JSON (used by the
tests). A process of its own, like tests/orchestrator/libcosim_run.py: each host keeps its
libraries apart. ecospy needs libtbb: the caller puts <venv>/lib on LD_LIBRARY_PATH.

usage: python ecospy_circle_run.py ARCHIVE STOP STEP component.variable ...
prints {"time": final time of ecos, "rows": one row per step, after the step}
"""
import json
import sys

from orchestrator.core import pythonfmu_exit

pythonfmu_exit.install()   # pythonfmu 0.7.0's exit-time fault (orchestrator/core/pythonfmu_exit.py)


def trajectory(archive, stop_time, step_size, variables):
    import ecospy

    ecospy.EcosLib.set_log_level("warn")
    simulation = ecospy.EcosSimulation(ssp_path=str(archive), step_size=step_size)
    try:
        if not simulation.init():
            raise RuntimeError(f"ecospy: initialization failed: {ecospy.EcosLib.get_last_error()}")
        keys = [name.replace(".", "::", 1) for name in variables]  # ecos: instance::variable
        rows = []
        for _ in range(round(stop_time / step_size)):
            simulation.step(1)
            rows.append([simulation.get_real(key) for key in keys])
        final_time = simulation.get_time()
        simulation.terminate()
    finally:
        simulation.free()
    return {"time": final_time, "rows": rows}


if __name__ == "__main__":
    archive, stop, step, *names = sys.argv[1:]
    print(json.dumps(trajectory(archive, float(stop), float(step), names)))
