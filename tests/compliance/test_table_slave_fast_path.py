"""The shared pythonfmu glue answers get/set through plans made once per list of value
references (fmus/table_slave.py): every answer must equal pythonfmu's generic path
(`Fmi2Slave.get_real` and friends) for every variable, in and after initialization, and a
value reference of the wrong type must fail as pythonfmu fails."""
import importlib
import sys
from pathlib import Path

import pytest
from pythonfmu import Fmi2Slave

FMUS = Path(__file__).resolve().parents[2] / "fmus"
BLOCKS = {"guidance": ("auh_guidance_fmu", "Guidance"), "vehicle": ("auh_vehicle_fmu", "Vehicle"),
          "autopilot": ("auh_autopilot_fmu", "Autopilot")}
GETTERS = {"Real": "get_real", "Integer": "get_integer", "Boolean": "get_boolean"}
SETTERS = {"Real": "set_real", "Integer": "set_integer", "Boolean": "set_boolean"}


def slave_of(block: str):
    for folder in (FMUS, FMUS / block):
        if str(folder) not in sys.path:
            sys.path.insert(0, str(folder))
    module_name, class_name = BLOCKS[block]
    return getattr(importlib.import_module(module_name), class_name)(instance_name=block)


def references(slave, vtype: str, causalities=None) -> list[int]:
    return [vr for vr, row in slave._rows.items() if row.type == vtype and
            (causalities is None or row.causality in causalities)]


def assert_same_as_pythonfmu(slave) -> None:
    for vtype, getter in GETTERS.items():
        refs = references(slave, vtype)
        if refs:
            assert getattr(slave, getter)(refs) == getattr(Fmi2Slave, getter)(slave, refs)


def nudged_inputs(slave, vtype: str) -> tuple[list[int], list]:
    refs = references(slave, vtype, ("input",))
    values = getattr(slave, GETTERS[vtype])(refs)
    return refs, [v + 0.25 if vtype == "Real" else v for v in values]


@pytest.mark.parametrize("block", sorted(BLOCKS))
def test_every_value_read_the_fast_way_equals_pythonfmus_own_reading(block):
    slave = slave_of(block)
    assert_same_as_pythonfmu(slave)                 # before initialization: pythonfmu's path
    slave.enter_initialization_mode()
    slave.exit_initialization_mode()
    for _ in range(3):
        refs, values = nudged_inputs(slave, "Real")
        slave.set_real(refs, values)
        assert Fmi2Slave.get_real(slave, refs) == values
        assert slave.do_step(0.0, 0.01)
        assert_same_as_pythonfmu(slave)


@pytest.mark.parametrize("block", sorted(BLOCKS))
def test_inputs_set_the_fast_way_step_exactly_as_set_by_pythonfmu(block):
    fast, generic = slave_of(block), slave_of(block)
    for slave in (fast, generic):
        slave.enter_initialization_mode()
        slave.exit_initialization_mode()
    for k in range(5):
        refs, values = nudged_inputs(fast, "Real")
        fast.set_real(refs, values)
        Fmi2Slave.set_real(generic, refs, values)
        for slave in (fast, generic):
            assert slave.do_step(0.01 * k, 0.01)
        outputs = references(fast, "Real", ("output", "local"))
        assert fast.get_real(outputs) == Fmi2Slave.get_real(generic, outputs)


def test_a_reference_of_another_type_fails_as_pythonfmu_fails():
    slave = slave_of("guidance")
    slave.enter_initialization_mode()
    slave.exit_initialization_mode()
    integer = references(slave, "Integer")[0]
    with pytest.raises(TypeError, match=f"valueReference={integer} is not of type Real"):
        slave.get_real([integer])
    with pytest.raises(TypeError, match=f"valueReference={integer} is not of type Real"):
        slave.set_real([integer], [1.0])
