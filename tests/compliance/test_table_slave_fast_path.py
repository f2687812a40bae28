"""The shared pythonfmu glue answers get/set through plans made once per list of value
references (fmus/table_slave.py): every answer must equal pythonfmu's generic path
(`Fmi2Slave.get_real` and friends) for every variable, in and after initialization, and a
value reference of the wrong type must fail as pythonfmu fails."""
import importlib
import sys
from pathlib import Path

import pytest
from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Status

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


# -- the probe block: each kind of value the glue handles differently ------------------------
# tests/compliance/blocks/probe holds an int in a Real output and in a Real local, a float in
# an Integer output and an int in a Boolean output. Its slave class is made here, not
# imported from auh_probe_fmu.py: pythonfmu imports the built FMU's script by that module name
# into this same interpreter (test_through_pythonfmu_...), and the first import would win.
PROBE = Path(__file__).resolve().parent / "blocks" / "probe"
STEP_S = 0.1


def probe_class(extra_variables=(), model_class=None):
    for folder in (FMUS, PROBE):
        if str(folder) not in sys.path:
            sys.path.insert(0, str(folder))
    from auh_probe_interface import VARIABLES
    from auh_probe_model import ProbeModel
    from table_slave import TableSlave

    class Probe(TableSlave):
        pass
    Probe.model_class = model_class or ProbeModel
    Probe.variables = VARIABLES + tuple(extra_variables)
    return Probe


def refs_of(slave, *names) -> list[int]:
    by_name = {row.name: vr for vr, row in slave._rows.items()}
    return [by_name[name] for name in names]


def started_probe(a=1.5, b=-2.0, n=3, flag=True, steps=2, slave=None):
    slave = slave or probe_class()(instance_name="probe")
    slave.enter_initialization_mode()
    slave.set_real(refs_of(slave, "a", "b"), [a, b])
    slave.set_integer(refs_of(slave, "n"), [n])
    slave.set_boolean(refs_of(slave, "flag"), [flag])
    slave.exit_initialization_mode()
    for k in range(steps):
        assert slave.do_step(k * STEP_S, STEP_S)
    return slave


def logged_errors(slave) -> list[str]:
    return [m.msg for m in slave.log_queue if m.status == Fmi2Status.error]


def test_probe_values_come_back_in_their_interface_types():
    slave = started_probe(a=1.5, b=-2.0, n=3, flag=True, steps=2)
    outputs = refs_of(slave, "y", "z", "steps")
    # y = gain*a + offset (2*1.5 + 0.5), z = b, steps = 2, as the model holds them
    assert slave.get_real(outputs) == [3.5, -2.0, 2]
    assert [float(v) for v in slave.get_real(outputs)] == Fmi2Slave.get_real(slave, outputs)
    local, = slave.get_real(refs_of(slave, "k"))    # a local is converted: not checked by a step
    assert local == 2.0 and type(local) is float
    integer, = slave.get_integer(refs_of(slave, "n_out"))   # held as 5.0
    assert integer == 5 and type(integer) is int
    boolean, = slave.get_boolean(refs_of(slave, "flag_out"))   # held as 1
    assert boolean is True
    assert_same_as_pythonfmu(slave)


def test_previews_in_initialization_mode_follow_the_inputs_set_the_fast_way():
    slave = probe_class()(instance_name="probe")
    slave.enter_initialization_mode()
    y, a = refs_of(slave, "y"), refs_of(slave, "a")
    assert slave.get_real(y) == [0.5]            # gain*0 + offset
    for value in (1.0, 2.0, -1.0):               # the first set makes the plan, the others use it
        slave.set_real(a, [value])
        assert slave.get_real(y) == [2.0 * value + 0.5]


def test_a_parameter_among_the_references_takes_pythonfmus_path():
    slave = started_probe(a=1.5, steps=1)
    mixed = refs_of(slave, "y", "gain", "a", "k")
    values = slave.get_real(mixed)
    assert values == Fmi2Slave.get_real(slave, mixed) == [3.5, 2.0, 1.5, 1.0]
    assert all(type(v) is float for v in values)
    slave.set_real(refs_of(slave, "a", "gain"), [1.0, 3.0])    # gain is tunable
    assert slave.do_step(STEP_S, STEP_S)
    assert slave.get_real(refs_of(slave, "y")) == [3.0 * 1.0 + 0.5]
    slave.set_real(refs_of(slave, "a", "offset"), [2.0, 9.0])  # offset is fixed: ignored, logged
    assert any("parameter offset is fixed" in m for m in logged_errors(slave))
    assert slave.do_step(2 * STEP_S, STEP_S)
    assert slave.get_real(refs_of(slave, "y")) == [3.0 * 2.0 + 0.5]
    before = probe_class()(instance_name="probe")      # before initialization it is taken
    before.set_real(refs_of(before, "a", "offset"), [1.0, 1.25])
    assert started_probe(a=1.0, steps=1, slave=before).get_real(refs_of(before, "y")) == [3.25]


def test_a_reference_list_that_changes_between_calls_is_answered_in_its_own_order():
    slave = started_probe(a=1.5, b=-2.0, steps=1)
    value = {"y": 3.5, "z": -2.0, "steps": 1}
    for names in (("y", "z"), ("z", "y"), ("y",), ("y", "steps", "z"), ("y", "z"), ("z",)):
        assert slave.get_real(refs_of(slave, *names)) == [value[n] for n in names]
    for names, values in ((("a", "b"), [1.0, 2.0]), (("b", "a"), [3.0, 4.0]), (("a",), [5.0]),
                          (("a", "b"), [6.0, 7.0])):
        slave.set_real(refs_of(slave, *names), values)
        expected = dict(zip(names, values))
        assert slave.get_real(refs_of(slave, *names)) == [expected[n] for n in names]
    assert slave.do_step(STEP_S, STEP_S)
    assert slave.get_real(refs_of(slave, "y", "z")) == [2.0 * 6.0 + 0.5, 7.0]


def test_references_of_another_type_or_unknown_fail_as_pythonfmu_fails():
    slave = started_probe()
    real, integer, string = refs_of(slave, "y")[0], refs_of(slave, "n_out")[0], 10 ** 6
    with pytest.raises(TypeError, match=f"valueReference={real} is not of type Integer"):
        slave.get_integer([integer, real])
    with pytest.raises(TypeError, match=f"valueReference={integer} is not of type Real"):
        slave.set_real(refs_of(slave, "a") + [integer], [1.0, 2.0])
    for call in (lambda s: s.get_real([string]), lambda s: s.set_real([string], [1.0])):
        with pytest.raises(KeyError):
            call(slave)


@pytest.mark.parametrize("name, value, problem", [
    ("a", float("nan"), "input a = nan is not finite"),
    ("a", 1e308, "output y = inf is not finite"),             # 2 * 1e308 overflows
    ("b", "text", "input b = 'text' is not a number a float can hold"),
    ("b", 2 ** 1100, f"input b = {2 ** 1100} is not a number a float can hold"),
])
def test_a_step_that_leaves_a_bad_value_is_refused_and_logged(name, value, problem):
    slave = started_probe(steps=1)
    slave.set_real(refs_of(slave, name), [value])   # no value pythonfmu sends, but a caller's
    assert slave.do_step(STEP_S, STEP_S) is False
    assert logged_errors(slave) == [f"probe: t = {2 * STEP_S:.9g} s: {problem}"]


def test_the_common_step_is_checked_by_the_sum_alone_and_an_overflowing_sum_looks_closer():
    slave = started_probe(steps=0)
    looked = []
    first_bad_value = slave._first_bad_value
    slave._first_bad_value = lambda: looked.append(first_bad_value()) or looked[-1]
    assert slave.do_step(0.0, STEP_S)
    assert looked == []                              # every value finite: the sum decides
    slave.set_real(refs_of(slave, "gain", "a", "b"), [0.25, 1e308, 1.5e308])
    assert slave.do_step(STEP_S, STEP_S)              # y + z = 1.75e308 + 0.5 overflows...
    assert looked == [None]                          # ...but every value is finite
    assert slave.get_real(refs_of(slave, "y", "z")) == [0.25 * 1e308 + 0.5, 1.5e308]


def test_a_string_output_is_no_number_to_check():
    from auh_probe_interface import Variable
    from auh_probe_model import ProbeModel

    class Labelled(ProbeModel):
        def _evaluate(self, inputs):
            super()._evaluate(inputs)
            self.outputs["label"] = f"step {self.states['k']}"
    label = Variable("label", "String", "output", "discrete", "", None, None, None, "label")
    slave = started_probe(steps=2, slave=probe_class([label], Labelled)(instance_name="probe"))
    assert slave.get_string(refs_of(slave, "label")) == ["step 2"]
    slave.set_real(refs_of(slave, "a"), [float("inf")])
    assert slave.do_step(2 * STEP_S, STEP_S) is False
    assert logged_errors(slave) == [f"probe: t = {3 * STEP_S:.9g} s: input a = inf is not finite"]


def test_initialization_refuses_a_value_that_is_no_number():
    slave = probe_class()(instance_name="probe")
    slave.enter_initialization_mode()
    slave.set_real(refs_of(slave, "b"), [None])
    expected = "probe: at initialization: input b = None is not a number a float can hold"
    with pytest.raises(ValueError, match=expected):
        slave.exit_initialization_mode()
    assert logged_errors(slave) == [expected]


def test_a_restored_state_continues_exactly_and_holds_numbers_of_its_interface_types():
    slave = started_probe(a=1.5, b=-2.0, steps=2)
    saved = Fmi2Slave._fmu_state_from_bytes(Fmi2Slave._fmu_state_to_bytes(slave._get_fmu_state()))
    names = ("y", "z", "steps", "k")
    before = slave.get_real(refs_of(slave, *names))
    for k in range(2, 5):
        assert slave.do_step(k * STEP_S, STEP_S)
    slave._set_fmu_state(saved)
    assert slave.get_real(refs_of(slave, *names)) == before
    assert type(slave._model.outputs["steps"]) is float    # restored through its Real setter
    assert slave.do_step(2 * STEP_S, STEP_S)
    assert slave.get_real(refs_of(slave, "steps", "k")) == [3.0, 3.0]
    with pytest.raises(ValueError):
        slave._set_fmu_state({**saved, "z": "no number"})


@pytest.fixture(scope="module")
def probe_fmu(tmp_path_factory):
    from orchestrator.builder import fmubuild
    return fmubuild.build_fmu(PROBE, tmp_path_factory.mktemp("probe") / "probe.fmu",
                              slave_base=FMUS / "table_slave.py")


def test_through_pythonfmu_every_value_reaches_the_host_as_its_type(probe_fmu):
    """pythonfmu's C++ reads a Real with PyFloat_AsDouble, an Integer with PyLong_AsLong and a
    Boolean with PyObject_IsTrue: the int the model holds in `wide` must arrive as float()
    rounds it, the float in `n_out` as the int."""
    from auh_probe_model import WIDE_FACTOR
    from support.fmi_driver import Instance

    n, steps = 2 ** 22 + 1, 3
    wide = n * WIDE_FACTOR + steps
    assert float(wide) != wide                        # beyond 2**53: float() rounds it
    instance = Instance(probe_fmu, name="probe")
    fmu, vr = instance.slave, instance.vr
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    for a in (1.0, 1.5):                             # previews follow the inputs
        fmu.setReal([vr["a"], vr["b"]], [a, -2.0])
        assert fmu.getReal([vr["y"]]) == [2.0 * a + 0.5]
    fmu.setInteger([vr["n"]], [n])
    fmu.setBoolean([vr["flag"]], [True])
    fmu.exitInitializationMode()
    for k in range(steps):
        fmu.doStep(currentCommunicationPoint=k * STEP_S, communicationStepSize=STEP_S)
    reals = fmu.getReal([vr[name] for name in ("y", "z", "steps", "wide", "k")])
    assert reals == [3.5, -2.0, float(steps), float(wide), float(steps)]
    assert fmu.getInteger([vr["n_out"]]) == [n + steps]
    assert fmu.getBoolean([vr["flag_out"]]) == [True]
    fmu.terminate()
    fmu.freeInstance()
