"""The master runs every Reference FMU, FMI 2.0 and 3.0, as fmpy does: co-simulation bit for
bit, Model Exchange within its solver's tolerance (Euler bit for bit), Dahlquist against its
analytic solution, and each model against its reference CSV. Each runs as the one-component
system of a bare FMU (core/bare_fmu.py), through master.run."""
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from orchestrator.core import bare_fmu, master
from orchestrator.core.system import ParameterValue, Solver

from support.reference_fmus import (FMI3_ONLY, MODELS, ListSink, fmpy_columns, fmu,
                                    needs_reference_fmus, reference_csv, without_interface)

pytestmark = needs_reference_fmus
fmpy = pytest.importorskip("fmpy")

# model -> (stop time, communication step) [s], as their reference outputs are sampled
EXPERIMENTS = {"BouncingBall": (3.0, 0.01), "Dahlquist": (10.0, 0.1), "Feedthrough": (2.0, 0.1),
               "Resource": (1.0, 0.1), "Stair": (10.0, 0.2), "VanDerPol": (20.0, 0.01),
               "StateSpace": (10.0, 1.0)}
CASES = [(version, model) for version in (2, 3) for model in MODELS] + \
    [(3, model) for model in FMI3_ONLY]


def run_master(path: Path, stop_s: float, step_s: float, *, interface=None, solver=None,
               values=()) -> tuple[ListSink, master.Outcome]:
    system = bare_fmu.fmu_system(path)
    name = next(iter(system.components))
    component = system.components[name]
    component.interface, component.solver = interface, solver
    sink = ListSink()
    values = [ParameterValue(name, variable, None, text, "--set") for variable, text in values]
    outcome = master.run(system, values, master.Settings(0.0, stop_s, step_s), sink)
    return sink, outcome


def by_time(columns: dict, times) -> dict:
    """fmpy's rows at `times` (the last row of each time: after its events)."""
    index = {t: i for i, t in enumerate(np.round(columns["time"], 12))}
    rows = [index[t] for t in np.round(times, 12)]
    return {name: values[rows] for name, values in columns.items()}


@pytest.mark.parametrize("version,model", CASES)
def test_co_simulation_equals_fmpy_bit_for_bit(version, model):
    stop, step = EXPERIMENTS[model]
    sink, outcome = run_master(fmu(version, model), stop, step)
    expected = fmpy_columns(fmpy.simulate_fmu(str(fmu(version, model)), stop_time=stop,
                                              step_size=step, output_interval=step))
    assert sink.column("time") == expected["time"].tolist()
    compared = 0
    for name, values in expected.items():
        if name == "time":
            continue
        ours = sink.column(f"{model}.{name}")
        assert ours == values.tolist(), name   # every value equal, Booleans as 0/1
        compared += 1
    assert compared == len([c for c in sink.columns if c != "time"]) - \
        sum(kind in (str, bytes) for kind in sink.kinds)   # fmpy records no texts
    assert (outcome.early_end is not None) == (model == "Stair")


@pytest.mark.parametrize("version", (2, 3))
def test_stair_ends_normally_where_it_asks(version):
    sink, outcome = run_master(fmu(version, "Stair"), 10.0, 0.2)
    assert outcome.early_end.component == "Stair"
    assert outcome.early_end.time_s == 9.0
    assert sink.rows[-1] == [9.0, 10]
    assert reference_csv("Stair")["counter"][-1] == "10"
    assert "asked to end the run at t = 9 s" in outcome.early_end.note()


@pytest.mark.parametrize("version,model", [c for c in CASES if c[1] != "Feedthrough"])
def test_co_simulation_matches_the_reference_csv(version, model):
    stop, step = EXPERIMENTS[model]
    sink, _ = run_master(fmu(version, model), stop, step)
    reference = reference_csv(model)
    times = [float(t) for t in reference["time"]]
    index = {round(t, 9): i for i, t in enumerate(sink.column("time"))}
    sink.rows = [sink.rows[index[round(t, 9)]] for t in times]   # ours at the CSV's times
    for name, texts in reference.items():
        if name == "time":
            continue
        if " " in texts[0]:   # an array, its elements in one cell
            expected = np.array([[float(x) for x in text.split()] for text in texts])
            ours = np.array([sink.column(f"{model}.{name}[{i + 1}]")
                             for i in range(expected.shape[1])]).T
        else:
            expected = np.array([float(text) for text in texts])
            ours = np.array(sink.column(f"{model}.{name}"), dtype=float)
        assert np.allclose(ours, expected, rtol=1e-7, atol=1e-8), name


def test_feedthrough_carries_every_fmi3_type_at_the_ends_of_its_range():
    extremes = {"Int8": (-128, 127), "UInt8": (0, 255), "Int16": (-32768, 32767),
                "UInt16": (0, 65535), "Int32": (-2**31, 2**31 - 1), "UInt32": (0, 2**32 - 1),
                "Int64": (-2**63, 2**63 - 1), "UInt64": (0, 2**64 - 1)}
    for end in (0, 1):
        values = [(f"{name}_input", str(bounds[end])) for name, bounds in extremes.items()]
        values += [("String_input", "a, \"quoted\" text"), ("Binary_input", "00ff10"),
                   ("Boolean_input", "true"), ("Enumeration_input", "2"),
                   ("Float32_continuous_input", "0.1")]
        sink, _ = run_master(fmu(3, "Feedthrough"), 1.0, 0.5, values=values)
        last = dict(zip(sink.columns, sink.rows[-1]))
        for name, bounds in extremes.items():
            assert last[f"Feedthrough.{name}_output"] == bounds[end], name
        assert last["Feedthrough.String_output"] == "a, \"quoted\" text"
        assert last["Feedthrough.Binary_output"] == bytes.fromhex("00ff10")
        assert last["Feedthrough.Boolean_output"] == 1
        assert last["Feedthrough.Enumeration_output"] == 2
        assert last["Feedthrough.Float32_continuous_output"] == float(np.float32(0.1))


@pytest.mark.parametrize("text,problem", [("128", "Int8"), ("-1", "UInt8"), ("1.5", "Int8"),
                                          ("x", "Int8")])
def test_a_value_outside_its_integer_type_is_refused_naming_it(text, problem):
    from orchestrator.core.errors import ParameterError
    variable = {"Int8": "Int8_input", "UInt8": "UInt8_input"}[problem]
    with pytest.raises(ParameterError) as raised:
        run_master(fmu(3, "Feedthrough"), 1.0, 0.5, values=[(variable, text)])
    assert variable in str(raised.value) and repr(text) in str(raised.value)


def test_a_string_is_refused_where_a_real_is_expected():
    from orchestrator.core.errors import ParameterError
    with pytest.raises(ParameterError, match="Float64_continuous_input.*does not convert"):
        run_master(fmu(2, "Feedthrough"), 1.0, 0.5,
                   values=[("Float64_continuous_input", "fast")])


# -- Model Exchange -------------------------------------------------------------------------

ME_MODELS = ("BouncingBall", "Dahlquist", "VanDerPol")


@pytest.mark.parametrize("version", (2, 3))
@pytest.mark.parametrize("model", ME_MODELS)
def test_model_exchange_euler_equals_fmpy_euler_bit_for_bit(version, model, tmp_path):
    stop, step = EXPERIMENTS[model]
    if model == "BouncingBall":
        stop = 0.4   # before its first bounce: fmpy's Euler finds events otherwise
    only_me = without_interface(fmu(version, model), tmp_path / f"{model}.fmu", "CoSimulation")
    sink, _ = run_master(only_me, stop, step, solver=Solver("euler"))
    expected = fmpy_columns(fmpy.simulate_fmu(str(fmu(version, model)), stop_time=stop,
                                              fmi_type="ModelExchange", solver="Euler",
                                              step_size=step, output_interval=step))
    for name, values in expected.items():
        ours = sink.column(name if name == "time" else f"{model}.{name}")
        assert ours == values.tolist(), name


@pytest.mark.parametrize("version", (2, 3))
@pytest.mark.parametrize("model", ME_MODELS)
def test_model_exchange_cvode_agrees_with_fmpy_within_tolerance(version, model):
    stop, step = EXPERIMENTS[model]
    tolerance = 1e-8
    sink, _ = run_master(fmu(version, model), stop, step, interface="ModelExchange",
                         solver=Solver("cvode", relative_tolerance=tolerance))
    expected = by_time(fmpy_columns(fmpy.simulate_fmu(
        str(fmu(version, model)), stop_time=stop, fmi_type="ModelExchange", solver="CVode",
        relative_tolerance=tolerance, output_interval=step)), sink.column("time"))
    for name, values in expected.items():
        if name == "time":
            continue
        ours = np.array(sink.column(f"{model}.{name}"))
        scale = max(1.0, float(np.max(np.abs(values))))
        # two CVODE runs of different step histories: each within ~1e3 tolerances of truth
        assert np.max(np.abs(ours - values)) < 1e-4 * scale, name


@pytest.mark.parametrize("version", (2, 3))
@pytest.mark.parametrize("solver", [Solver("cvode", relative_tolerance=1e-9,
                                           absolute_tolerance=1e-14),
                                    Solver("rk4", step_s=0.01)], ids=("cvode", "rk4"))
def test_dahlquist_model_exchange_equals_its_analytic_solution(version, solver):
    sink, _ = run_master(fmu(version, "Dahlquist"), 10.0, 0.1, interface="ModelExchange",
                         solver=solver)
    times = np.array(sink.column("time"))
    exact = np.exp(-times)   # x' = -k x, k = 1, x(0) = 1
    relative = np.abs(np.array(sink.column("Dahlquist.x")) - exact) / exact
    assert relative.max() < 1e-4
    assert times[-1] == 10.0


@pytest.mark.parametrize("version", (2, 3))
def test_bouncing_ball_model_exchange_bounces_at_the_analytic_time(version):
    # h = 1 - g t^2 / 2 reaches 0 at t = sqrt(2 / g): the state event, found by CVODE's roots
    sink, _ = run_master(fmu(version, "BouncingBall"), 0.5, 0.001, interface="ModelExchange",
                         solver=Solver("cvode", relative_tolerance=1e-10))
    times, speeds = np.array(sink.column("time")), np.array(sink.column("BouncingBall.v"))
    bounce = math.sqrt(2 / 9.81)
    before, after = times < bounce - 0.001, times > bounce + 0.001
    assert np.all(speeds[before] <= 0) and np.all(speeds[after] > 0)
    assert speeds[after][0] == pytest.approx(0.7 * 9.81 * bounce, rel=1e-2)


@pytest.mark.parametrize("version", (2, 3))
def test_stair_model_exchange_ends_where_it_asks(version):
    sink, outcome = run_master(fmu(version, "Stair"), 10.0, 0.2, interface="ModelExchange")
    assert outcome.early_end is not None and outcome.early_end.time_s == pytest.approx(9.0)
    assert sink.rows[-1][1] == 10


def test_an_fmu_with_both_interfaces_runs_co_simulation_by_default(tmp_path):
    system = bare_fmu.fmu_system(fmu(2, "Dahlquist"))
    from orchestrator.core.model_exchange import runs_as_model_exchange
    from orchestrator.core.modeldescription import model_description
    component = system.components["Dahlquist"]
    assert not runs_as_model_exchange(component, model_description(component.fmu_path))
    only_me = without_interface(fmu(2, "Dahlquist"), tmp_path / "Dahlquist.fmu",
                                "CoSimulation")
    assert runs_as_model_exchange(replace(component, fmu_path=only_me),
                                  model_description(only_me))


def test_bare_fmu_experiment_is_its_default_experiment():
    system = bare_fmu.fmu_system(fmu(2, "VanDerPol"))
    assert (system.experiment.start_time, system.experiment.stop_time,
            system.experiment.step_size) == (0.0, 20.0, 0.01)
    resource = bare_fmu.fmu_system(fmu(3, "Resource")).experiment   # no stepSize: 1 s / 500
    assert (resource.stop_time, resource.step_size) == (1.0, 0.002)


# -- connections ------------------------------------------------------------------------------

def feedthrough_chain(version: int):
    """Two Feedthroughs, every output of the first connected to the input of its type on the
    second (connectors typed as SSP 1.0 types them)."""
    from orchestrator.core.modeldescription import model_description
    from orchestrator.core.system import Component, Connection, Connector, Experiment, System
    path = fmu(version, "Feedthrough")
    variables = model_description(path).modelVariables
    outputs = [v for v in variables if v.causality == "output"]
    pairs = [(v, next(i for i in variables if i.name == v.name.replace("_output", "_input")))
             for v in outputs]
    components = {
        "a": Component("a", path.name, path, {o.name: Connector(o.name, "output", o.type)
                                              for o, _ in pairs}),
        "b": Component("b", path.name, path, {i.name: Connector(i.name, "input", i.type)
                                              for _, i in pairs})}
    connections = [Connection("a", o.name, "b", i.name) for o, i in pairs]
    return System(Path("chain.ssp"), "chain", components, connections, [], Experiment()), pairs


@pytest.mark.parametrize("interface", (None, "ModelExchange"), ids=("cs", "me"))
@pytest.mark.parametrize("version", (2, 3))
def test_two_feedthroughs_carry_every_type_through_connections(version, interface):
    from orchestrator.core.checks import check_system
    system, pairs = feedthrough_chain(version)
    system.components["b"].interface = interface   # ME: its discrete inputs set at events
    inputs = {"Float64_continuous_input": "2.5", "Int32_input": "-7", "Boolean_input": "true",
              "String_input": "caf\u00e9, \"x\"", "Enumeration_input": "2"}
    if version == 3:
        inputs |= {"Float32_continuous_input": "0.1", "Int8_input": "-128",
                   "UInt64_input": str(2**64 - 1), "Int64_input": str(-2**63),
                   "Binary_input": "deadbeef"}
    values = [ParameterValue("a", name, None, text, "--set") for name, text in inputs.items()]
    findings = check_system(system, values)
    assert not [w for w in findings.warnings if "input b." in w]   # every b input is fed
    sink = ListSink()
    master.run(system, values, master.Settings(0.0, 1.0, 0.5), sink)
    last = dict(zip(sink.columns, sink.rows[-1]))
    carried = 0
    for output, _input in pairs:
        assert last[f"b.{output.name}"] == last[f"a.{output.name}"], output.name
        carried += 1
    assert last["b.String_output"] == "caf\u00e9, \"x\""
    assert last["b.Enumeration_output"] == 2 and last["b.Boolean_output"] == 1
    if version == 3:
        assert last["b.UInt64_output"] == 2**64 - 1
        assert last["b.Binary_output"] == bytes.fromhex("deadbeef")
        assert last["b.Float32_continuous_output"] == float(np.float32(0.1))
    assert carried == (6 if version == 2 else 16)   # every output of the FMU


def test_a_float32_takes_an_ssc_real_connector_and_int8_an_ssc_integer():
    from orchestrator.core.checks import check_system
    system, _ = feedthrough_chain(3)
    connectors = system.components["b"].connectors
    assert connectors["Float32_continuous_input"].type == "Real"
    assert connectors["Int8_input"].type == "Integer"
    check_system(system, [])   # raises on a type mismatch


@pytest.mark.parametrize("version", (2, 3))
def test_an_enumeration_is_set_by_its_value_or_its_item_name(version):
    from orchestrator.core.errors import ParameterError
    for text in ("2", "Option 2"):
        sink, _ = run_master(fmu(version, "Feedthrough"), 1.0, 0.5,
                             values=[("Enumeration_input", text)])
        assert sink.column("Feedthrough.Enumeration_output")[-1] == 2
    with pytest.raises(ParameterError, match="'Option 1', 'Option 2'"):
        run_master(fmu(version, "Feedthrough"), 1.0, 0.5, values=[("Enumeration_input", "3rd")])


# -- arrays -----------------------------------------------------------------------------------

def test_an_array_input_set_as_one_text_equals_fmpy_start_values():
    sink, _ = run_master(fmu(3, "StateSpace"), 10.0, 1.0, values=[("u", "1 2 4")])
    expected = fmpy_columns(fmpy.simulate_fmu(str(fmu(3, "StateSpace")), step_size=1.0,
                                              output_interval=1.0, start_values={"u": [1, 2, 4]}))
    for i in (1, 2, 3):
        assert sink.column(f"StateSpace.y[{i}]") == expected[f"y[{i}]"].tolist()
    assert sink.rows[0][1:] == [1.0, 2.0, 4.0]   # y = C x + D u, x0 = 0, C = D = I


def test_an_array_of_the_wrong_length_is_refused_by_the_checks():
    from orchestrator.core.checks import check_system
    from orchestrator.core.errors import ParameterError
    system = bare_fmu.fmu_system(fmu(3, "StateSpace"))
    with pytest.raises(ParameterError, match=r"2 values for an array of 3 \(Float64\[3\]\)"):
        check_system(system, [ParameterValue("StateSpace", "u", None, "1 2", "--set")])
    # a structural parameter set sizes the arrays it names: C is r x n
    with pytest.raises(ParameterError, match=r"9 values for an array of 6 \(Float64\[2, 3\]\)"):
        check_system(system, [ParameterValue("StateSpace", "r", None, "2", "--set"),
                              ParameterValue("StateSpace", "C", None, "1 0 0 0 1 0 0 0 1",
                                             "--set")])


def test_a_structural_parameter_is_set_in_configuration_mode():
    # the Reference StateSpace's own setter then refuses r (its log says why; fmpy, which sets
    # it outside configuration mode, is refused too): the refusal is the FMU's, named
    from orchestrator.core.errors import InitializationRefused
    with pytest.raises(InitializationRefused, match="Expected nValues >= 2 but was 1") as error:
        run_master(fmu(3, "StateSpace"), 1.0, 0.5, values=[("r", "3")])
    assert "Structural variables can only be set" not in str(error.value)


@pytest.mark.parametrize("version", (2, 3))
@pytest.mark.parametrize("model", ("Dahlquist", "VanDerPol", "Stair", "Resource"))
def test_model_exchange_euler_matches_the_reference_csv(version, model):
    # the reference outputs come from the FMUs' own forward Euler at the communication step:
    # Model Exchange integrated by Euler at that step gives them to the CSV's digits
    stop, step = EXPERIMENTS[model]
    sink, _ = run_master(fmu(version, model), stop, step, interface="ModelExchange",
                         solver=Solver("euler"))
    reference = reference_csv(model)
    index = {round(t, 9): i for i, t in enumerate(sink.column("time"))}
    rows = [sink.rows[index[round(float(t), 9)]] for t in reference["time"]]
    for name, texts in reference.items():
        if name == "time":
            continue
        ours = np.array([row[sink.columns.index(f"{model}.{name}")] for row in rows])
        assert np.allclose(ours, [float(text) for text in texts], rtol=1e-7, atol=1e-8), name


def test_state_space_model_exchange_sizes_its_states_from_the_arrays():
    # x is an array of n = 3 states: y = u e^t exactly (A = B = C = D = I, x0 = 0)
    sink, _ = run_master(fmu(3, "StateSpace"), 2.0, 0.5, interface="ModelExchange",
                         solver=Solver("cvode", relative_tolerance=1e-10,
                                       absolute_tolerance=1e-12))
    times = np.array(sink.column("time"))
    for i, u in enumerate((1.0, 2.0, 3.0)):
        ours = np.array(sink.column(f"StateSpace.y[{i + 1}]"))
        assert np.max(np.abs(ours - u * np.exp(times)) / (u * np.exp(times))) < 1e-6


@pytest.mark.parametrize("version,model", [(v, m) for v in (2, 3)
                                           for m in ("Feedthrough", "Resource", "Stair")] +
                         [(3, "StateSpace")])
def test_model_exchange_of_the_other_models_agrees_with_fmpy(version, model):
    # no states (Feedthrough, Resource, Stair: time events only) or linear ones (StateSpace)
    stop, step = EXPERIMENTS[model]
    sink, _ = run_master(fmu(version, model), stop, step, interface="ModelExchange",
                         solver=Solver("cvode", relative_tolerance=1e-8))
    expected = by_time(fmpy_columns(fmpy.simulate_fmu(
        str(fmu(version, model)), stop_time=stop, fmi_type="ModelExchange",
        relative_tolerance=1e-8, output_interval=step)), sink.column("time"))
    # Stair asks to end at its time event at 9 s: fmpy's ME loop records that row before
    # the event (counter 9), the master after it (10, as the co-simulation and its CSV do)
    last = -1 if model == "Stair" else None
    for name, values in expected.items():
        ours = np.array(sink.column(name if name == "time" else f"{model}.{name}"),
                        dtype=float)
        assert np.allclose(ours[:last], values.astype(float)[:last], rtol=1e-5, atol=1e-9), \
            name
    if model == "Stair":
        assert sink.rows[-1] == [9.0, 10.0] and reference_csv("Stair")["counter"][-1] == "10"


def test_roberts_stiff_model_exchange_reaches_the_known_solution_at_40_s():
    # Robertson's stiff chemical kinetics, from y = (1, 0, 0): at t = 40 s the solution is
    # y1 = 0.7158271, y2 = 9.185535e-6, y3 = 0.2841637 (the problem's published values)
    sink, _ = run_master(fmu(3, "Roberts"), 40.0, 0.4, interface="ModelExchange",
                         solver=Solver("cvode", relative_tolerance=1e-8,
                                       absolute_tolerance=1e-12))
    last = dict(zip(sink.columns, sink.rows[-1]))
    assert last["time"] == 40.0
    assert last["Roberts.y1"] == pytest.approx(0.7158271, rel=1e-6)
    assert last["Roberts.y2"] == pytest.approx(9.185535e-6, rel=1e-5)
    assert last["Roberts.y3"] == pytest.approx(0.2841637, rel=1e-6)
