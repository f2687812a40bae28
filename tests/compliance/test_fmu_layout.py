"""Static compliance of every FMU the project builds: the archive layout, and the FMI calls
a host makes, logged through fmpy's call logger, in the order FMI 2.0 prescribes."""
import zipfile

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


def test_every_fmu_has_the_fmi_layout(built):
    for name, path in built["fmus"].items():
        md = read_model_description(str(path))
        with zipfile.ZipFile(path) as archive:
            names = archive.namelist()
        assert "modelDescription.xml" in names, name
        platform = "x86_64-linux" if md.fmiVersion == "3.0" else "linux64"  # FMI 3.0, 2.5.1.2
        assert f"binaries/{platform}/{md.coSimulation.modelIdentifier}.so" in names, name
        assert not any("\\" in n or n.startswith("/") or ".." in n.split("/") for n in names)
        assert all(n == "modelDescription.xml" or n.split("/")[0] in
                   ("binaries", "resources", "sources", "documentation") for n in names), name


@pytest.mark.parametrize("name", ["guidance.fmu", "vehicle.fmu", "kinematic_vehicle.fmu",
                                  "autopilot.fmu", "vehicle_c.fmu", "guidance_c.fmu"])
def test_a_logged_life_cycle_answers_every_call_with_ok(built, name, tmp_path):
    path = built["fmus"][name]
    md = read_model_description(str(path))
    calls = []
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path), str(tmp_path)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name,
                      fmiCallLogger=calls.append)
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    for k in range(5):
        slave.doStep(currentCommunicationPoint=0.1 * k, communicationStepSize=0.1)
        slave.getReal(outputs)
    slave.terminate()
    slave.freeInstance()
    sequence = [c.split("(")[0] for c in calls]
    expected = ["fmi2Instantiate", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
                "fmi2ExitInitializationMode"] + ["fmi2DoStep", "fmi2GetReal"] * 5 + \
        ["fmi2Terminate", "fmi2FreeInstance"]
    assert sequence == expected
    statuses = [c.rsplit("-> ", 1)[-1] for c in calls
                if not c.startswith(("fmi2Instantiate", "fmi2FreeInstance"))]
    assert statuses == ["OK"] * len(statuses), calls
