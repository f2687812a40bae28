"""Run an SSP archive in OMSimulator (OpenModelica's SSP host) and print the trajectories as
JSON (for the tests), through its Python API.

OMSimulator reads an archive's other SSDs as variants named by their `name=`; a case is run
with `activateVariant`. Its fixed-step master ("oms-ma", from the archive's org.openmodelica
annotation) is Jacobi. The steps are taken one by one with doStep, because `stepUntil(k h)`
on OMSimulator's accumulated floating-point time sometimes takes no step (at t = 0.1 s with
h = 0.01 s). A Python process has libpython already: no LD_PRELOAD is needed for the
pythonfmu FMUs here, unlike in the OMSimulator command line.

OMSimulator is not a pip package: OMSIMULATOR names its folder (default
../shared/tools/omsimulator beside the checkout); the caller puts its
lib/x86_64-linux-gnu on PYTHONPATH and LD_LIBRARY_PATH (tests/conftest.py omsimulator_env).

usage: python omsimulator_run.py ARCHIVE CASE|- STOP STEP TEMPDIR component.variable ...
"""
import json
import sys
import zipfile
from pathlib import Path

from lxml import etree

from orchestrator.core import pythonfmu_exit
from orchestrator.core.ssp import NS_SSD

pythonfmu_exit.install()   # pythonfmu 0.7.0's exit-time fault (orchestrator/core/pythonfmu_exit.py)


def root_system_name(archive) -> str:
    """The name of the archive's root ssd:System (OMSimulator's names start with it)."""
    with zipfile.ZipFile(archive) as members:
        ssd = etree.fromstring(members.read("SystemStructure.ssd"))
    return ssd.find(f"{{{NS_SSD}}}System").get("name")


def trajectory(archive, case, stop_time, step_size, temp_dir, names):
    from OMSimulator import OMSimulator

    oms = OMSimulator()
    oms.setTempDirectory(temp_dir)
    oms.setLogFile(str(Path(temp_dir) / "omsimulator.log"))   # its messages: not on stdout
    oms.setLoggingLevel(0)
    model, status = oms.importFile(archive)
    assert status == 0, f"importFile: status {status}"
    if case:
        assert oms.activateVariant(model, case) == 0, f"no variant {case}"
        model = case
    root = root_system_name(archive)
    oms.setResultFile(model, "")
    assert oms.setFixedStepSize(f"{model}.{root}", step_size) == 0
    assert oms.setStopTime(model, stop_time) == 0
    assert oms.instantiate(model) == 0 and oms.initialize(model) == 0
    rows = []
    for _ in range(round(stop_time / step_size)):
        assert oms.doStep(model) == 0
        values = [oms.getReal(f"{model}.{root}.{name}") for name in names]
        assert all(status == 0 for _value, status in values), names
        rows.append([value for value, _status in values])
    oms.terminate(model)
    oms.delete(model)
    return rows


if __name__ == "__main__":
    archive, case, stop, step, temp_dir, *variables = sys.argv[1:]
    print(json.dumps(trajectory(archive, None if case == "-" else case, float(stop),
                                float(step), temp_dir, variables)))
