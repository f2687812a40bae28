"""The C builder and the shared glue with every variable type: a toy block (tests/c_blocks/
toy_block) with Boolean, Integer and String parameters and Boolean and Integer outputs, built
in FMI 2.0 and FMI 3.0, set and read through fmpy with each type's own calls."""
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu


class Toy:
    def __init__(self, fmu, folder):
        md = read_model_description(str(fmu))
        self.three = md.fmiVersion == "3.0"
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.types = {v.name: v.type for v in md.modelVariables}
        slave_class = FMU3Slave if self.three else FMU2Slave
        self.slave = slave_class(guid=md.instantiationToken or md.guid,
                                 unzipDirectory=extract(str(fmu), str(folder)),
                                 modelIdentifier="toy_c", instanceName="toy")
        self.slave.instantiate()

    def call(self, action, name, *values):
        kind = {"Real": "Float64", "Integer": "Int32"}.get(self.types[name], self.types[name]) \
            if self.three else {"Float64": "Real", "Int32": "Integer"}.get(self.types[name],
                                                                            self.types[name])
        return getattr(self.slave, f"{action}{kind}")([self.vr[name]], *values)

    def start(self):
        if self.three:
            self.slave.enterInitializationMode(startTime=0.0)
        else:
            self.slave.setupExperiment(startTime=0.0)
            self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()


@pytest.mark.slow
@pytest.mark.parametrize("version", ["2.0", "3.0"])
def test_every_type_is_declared_set_and_read(toy_fmus, version, tmp_path):
    fmu = toy_fmus[version]
    assert validate_fmu(str(fmu)) == []
    toy = Toy(fmu, tmp_path)
    toy.call("set", "label", ["seven c"])
    toy.call("set", "repeat", [4])
    toy.start()
    assert list(toy.call("get", "label")) in ([b"seven c"], ["seven c"])
    assert list(toy.call("get", "repeat")) == [4]
    assert list(toy.call("get", "enabled")) == [True]
    assert list(toy.call("get", "label_length")) == [7]
    toy.call("set", "u", [1.5])
    toy.slave.doStep(0.0, 0.1)
    assert list(toy.call("get", "y")) == [3.0]
    assert list(toy.call("get", "positive")) == [True]
    toy.call("set", "enabled", [False])  # a tunable Boolean between steps
    toy.slave.doStep(0.1, 0.1)
    assert list(toy.call("get", "y")) == [0.0]
    assert list(toy.call("get", "positive")) == [False]
    with pytest.raises(Exception):
        toy.call("set", "repeat", [5])  # fixed after initialization
    toy.slave.freeInstance()
