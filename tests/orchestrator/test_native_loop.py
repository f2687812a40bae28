"""The master's step loop in C (core/native_loop.py, core/step_loop.c) against its Python loop
(core/master.py), the second implementation of the same sequence of FMI calls: every run gives
the same values bit for bit, every failure the same error and the same rows."""
import shutil
import signal
from pathlib import Path

import numpy as np
import pytest

from orchestrator.core import master, native_loop
from orchestrator.core.errors import RunInterrupted, SimulationError
from orchestrator.core.run import run_archive
from orchestrator.core.run_options import RunOptions

pytestmark = pytest.mark.skipif(shutil.which(native_loop.COMPILER) is None,
                                reason="no C compiler: the Python loop is the only one")


class LoopSpy:
    """Counts the runs of the C loop (so that a comparison cannot pass by running the
    Python loop twice)."""

    def __init__(self, monkeypatch):
        self.runs = 0
        run = native_loop.NativeLoop.run

        def counted(loop, *arguments, **keywords):
            self.runs += 1
            return run(loop, *arguments, **keywords)
        monkeypatch.setattr(native_loop.NativeLoop, "run", counted)


def both_loops(monkeypatch, archive, **options):
    """The Results of the Python loop and of the C loop, in this process."""
    spy = LoopSpy(monkeypatch)
    monkeypatch.setenv(native_loop.ENVIRONMENT, "python")
    options = RunOptions(supervise=False, **options)
    python = run_archive(archive, options, log=lambda _m: None)
    assert spy.runs == 0
    monkeypatch.delenv(native_loop.ENVIRONMENT)
    native = run_archive(archive, options, log=lambda _m: None)
    assert spy.runs == 1, "the C loop did not run"
    return python, native


def assert_same(python, native):
    assert list(python.columns) == list(native.columns)
    for name in python.columns:
        assert np.array_equal(python[name], native[name]), name


CONFIGURATIONS = {
    "circle, recommended, Gauss-Seidel": ("circle", {"parameter_set": "ielos"}),
    "circle, case 6, Jacobi": ("circle", {"parameter_set": "case6", "algorithm": "jacobi"}),
    "circle, a row every 0.5 s of some columns": (
        "circle", {"output_interval": 0.5, "output_variables": ["vehicle.*", "guidance.y_e"]}),
    "pool": ("pool", {}),
    "kinematic circle": ("circle_kinematic", {}),
    "C guidance and C plant": ("circle_native", {}),
    "FMI 3.0 blocks": ("circle_fmi3", {"algorithm": "jacobi"}),
    "a step that does not divide the span": ("circle", {"step_size": 0.03, "stop_time": 4.0}),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", CONFIGURATIONS)
def test_the_c_loop_gives_the_python_loops_values_bit_for_bit(built, monkeypatch, name):
    archive, options = CONFIGURATIONS[name]
    options = {"stop_time": 6.0, **options}
    python, native = both_loops(monkeypatch, built["ssp"][archive], **options)
    assert len(python["time"]) > 10
    assert_same(python, native)


def test_the_same_csv_bytes_in_a_supervised_run(built, monkeypatch, tmp_path):
    """The default run (the master in a child process, rows through the ring)."""
    texts = []
    for loop in ("python", "auto"):
        monkeypatch.setenv(native_loop.ENVIRONMENT, loop)
        run = run_archive(built["ssp"]["circle"], RunOptions(stop_time=8.0),
                          output_dir=tmp_path / loop, log=lambda _m: None)
        texts.append(run.csv_path.read_bytes())
    assert texts[0] == texts[1]
    assert texts[0].count(b"\n") == 1 + 801


def failure_of(monkeypatch, loop, run):
    monkeypatch.setenv(native_loop.ENVIRONMENT, loop)
    with pytest.raises(SimulationError) as failed:
        run()
    return failed.value


def replace_fmi_function(monkeypatch, component: str, name: str, signature, replacing):
    """Both loops call `replacing(original)` instead of `component`'s FMI function `name`:
    a C function made with ctypes (`signature`) around the FMU's own, given to the C loop as
    an address (FmuInstance.native_function) and to the Python loop as a ctypes function
    (FmuInstance._function), as a third-party FMU that misbehaves would be."""
    import ctypes
    from orchestrator.core import fmu
    kept = []   # the C functions live as long as the test
    native_function, function = fmu.FmuInstance.native_function, fmu.FmuInstance._function

    def replaced(instance):
        made = signature(replacing(signature(native_function(instance, name))))
        kept.append(made)
        return made

    def wrapped_native(self, called):
        if self.name == component and called == name:
            return ctypes.cast(replaced(self), ctypes.c_void_p).value
        return native_function(self, called)

    def wrapped_function(self, called):
        if self.name == component and called == name:
            return replaced(self)
        return function(self, called)
    monkeypatch.setattr(fmu.FmuInstance, "native_function", wrapped_native)
    monkeypatch.setattr(fmu.FmuInstance, "_function", wrapped_function)


def same_failure_in_both_loops(monkeypatch, run):
    """The SimulationError of `run()` in the Python loop, checked equal (message, file,
    element, rows) to the C loop's."""
    python, native = (failure_of(monkeypatch, loop, run) for loop in ("python", "auto"))
    assert (python.message, python.file, python.element) == \
        (native.message, native.file, native.element)
    assert_same(python.results, native.results)
    return python


def test_a_refused_step_stops_both_loops_with_the_same_error_and_rows(built, monkeypatch):
    """A plant whose step is refused at t = 2 s (its fmi2DoStep returns Error from then on,
    as a third-party FMU's might)."""
    import ctypes

    def refusing(step):
        def refused_from_2_s(instance, time, step_size, no_prior_state):
            if time >= 2.0 - 1e-12:
                return 3   # fmi2Error
            return step(instance, time, step_size, no_prior_state)
        return refused_from_2_s
    replace_fmi_function(monkeypatch, "vehicle", "fmi2DoStep",
                         ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double,
                                          ctypes.c_double, ctypes.c_int), refusing)

    def run():
        return run_archive(built["ssp"]["circle"], RunOptions(stop_time=5.0, supervise=False),
                           log=lambda _m: None)
    failure = same_failure_in_both_loops(monkeypatch, run)
    assert "at t = 2 s: fmi2DoStep returned Error" in failure.message
    assert failure.results["time"][-1] == pytest.approx(2.0)


def test_a_non_finite_output_stops_both_loops_with_the_same_error_and_rows(built, monkeypatch):
    """The master's own check: a getter whose value turns to NaN at t = 1.5 s, the FMU saying
    OK (as a third-party FMU without a check of its own might)."""
    import ctypes
    calls = {"n": 0}

    def spoiling(get):
        def nan_after_150_steps(instance, refs, count, values):
            status = get(instance, refs, count, values)
            calls["n"] += 1
            if calls["n"] > 151:   # the initial gets, then one a step: the 150th step's on
                values[2] = float("nan")
            return status
        return nan_after_150_steps
    replace_fmi_function(monkeypatch, "guidance", "fmi2GetReal",
                         ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p,
                                          ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t,
                                          ctypes.POINTER(ctypes.c_double)), spoiling)

    def run():
        calls["n"] = 0
        return run_archive(built["ssp"]["circle"], RunOptions(stop_time=5.0, supervise=False),
                           log=lambda _m: None)
    failure = same_failure_in_both_loops(monkeypatch, run)
    assert "is not finite (nan)" in failure.message and failure.element.startswith("guidance.")
    assert 1.0 < failure.results["time"][-1] < 2.0


def test_a_stop_request_ends_the_c_loop_within_a_chunk(built, monkeypatch):
    """A signal's request, set during the run, is acted on at the end of the chunk under way
    (some milliseconds of steps), with every row up to there kept."""
    stop = master.StopRequest()

    def progress(done, _total, _time_s):
        if done >= 200 and stop.signal_name is None:
            stop(signal.SIGTERM)
    spy = LoopSpy(monkeypatch)
    with pytest.raises(RunInterrupted) as stopped:
        run_archive(built["ssp"]["circle"], RunOptions(stop_time=100.0, supervise=False),
                    log=lambda _m: None, stop_request=stop, progress=progress)
    assert spy.runs == 1
    assert "interrupted by SIGTERM after" in stopped.value.message
    rows = stopped.value.results["time"]
    steps = round(rows[-1] / 0.01)
    assert 200 <= steps < 200 + native_loop.MAX_CHUNK_STEPS
    assert steps < 10000 - 1   # far from the end: it did stop


def test_without_a_compiler_the_python_loop_runs(built, monkeypatch, tmp_path):
    monkeypatch.setattr(native_loop, "_library", None)
    monkeypatch.setattr(native_loop, "COMPILER", str(tmp_path / "no-such-compiler"))
    monkeypatch.setattr(native_loop, "_cache_folders", lambda: [tmp_path / "cache"])
    spy = LoopSpy(monkeypatch)
    run = run_archive(built["ssp"]["circle"], RunOptions(stop_time=1.0, supervise=False),
                      log=lambda _m: None)
    assert spy.runs == 0 and native_loop.library() is None
    assert len(run["time"]) == 101
    monkeypatch.setattr(native_loop, "_library", None)   # for the tests after this one


def test_the_compiled_loop_is_kept_and_reused(monkeypatch, tmp_path):
    monkeypatch.setattr(native_loop, "_library", None)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert native_loop.library() is not None
    made = list((tmp_path / "orchestrator").glob("step_loop-*.so"))
    assert len(made) == 1 and not list((tmp_path / "orchestrator").glob(".*"))
    stamp = made[0].stat().st_mtime_ns
    monkeypatch.setattr(native_loop, "_library", None)
    assert native_loop.library() is not None
    assert made[0].stat().st_mtime_ns == stamp   # loaded, not compiled again
    monkeypatch.setattr(native_loop, "_library", None)


COUNTER_BLOCK = Path(__file__).parent / "blocks" / "counter"
COUNTER_CONNECTORS = """
        <ssd:Connectors>
          <ssd:Connector name="count_in" kind="input"><ssc:Integer/></ssd:Connector>
          <ssd:Connector name="odd_in" kind="input"><ssc:Boolean/></ssd:Connector>
          <ssd:Connector name="level_in" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="count" kind="output"><ssc:Integer/></ssd:Connector>
          <ssd:Connector name="odd" kind="output"><ssc:Boolean/></ssd:Connector>
          <ssd:Connector name="level" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>"""
COUNTER_SSD = f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations" name="counters" version="1.0">
  <ssd:System name="counters">
    <ssd:Elements>
      <ssd:Component name="a" source="resources/counter.fmu">{COUNTER_CONNECTORS}
      </ssd:Component>
      <ssd:Component name="b" source="resources/counter.fmu">{COUNTER_CONNECTORS}
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
""" + "".join(
    f'      <ssd:Connection startElement="{s}" startConnector="{c}" endElement="{e}" '
    f'endConnector="{c}_in"/>\n'
    for s, e in (("a", "b"), ("b", "a")) for c in ("count", "odd", "level")) + \
    """    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="1">
    <ssd:Annotations>
      <ssc:Annotation type="com.opensimulationplatform">
        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="0.125"/></osp:Algorithm>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""


@pytest.fixture(scope="module")
def counters_ssp(built, project, tmp_path_factory):
    """Two counters in a loop (a -> b -> a), Integer, Boolean and Real connections."""
    import zipfile
    from orchestrator.builder import fmubuild
    folder = tmp_path_factory.mktemp("counters")
    fmu = fmubuild.build_fmu(COUNTER_BLOCK, folder / "counter.fmu",
                             slave_base=fmubuild.slave_base_of(project.fmus_dir / "guidance"))
    archive = folder / "counters.ssp"
    with zipfile.ZipFile(archive, "w") as members:
        members.writestr("SystemStructure.ssd", COUNTER_SSD)
        members.write(fmu, "resources/counter.fmu")
    return archive


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_integer_and_boolean_values_through_both_loops(counters_ssp, monkeypatch, algorithm):
    """The truth by hand, step k = 1..8 (h = 0.125 s), every output 0 at the start.
    Gauss-Seidel (order a, b; the loop's delay on b -> a): a.count = b.count(k-1) + 1 and
    b.count = a.count(k) + 1, so a.count = 2k - 1, b.count = 2k; Jacobi: both k. odd follows
    count; odd_seen is the other's odd of the step before (Gauss-Seidel: b sees a's new one);
    level is count h, as count is, with h for 1."""
    python, native = both_loops(monkeypatch, counters_ssp, algorithm=algorithm)
    assert_same(python, native)
    k = np.arange(9)
    if algorithm == "gauss-seidel":
        a, b = np.maximum(2 * k - 1, 0), 2 * k
    else:
        a = b = k
    assert np.array_equal(native["a.count"], a) and np.array_equal(native["b.count"], b)
    assert np.array_equal(native["a.odd"], a % 2) and np.array_equal(native["b.odd"], b % 2)
    seen_by_b = native["a.odd"] if algorithm == "gauss-seidel" else \
        np.concatenate(([0], native["a.odd"][:-1]))
    assert np.array_equal(native["b.odd_seen"][1:], seen_by_b[1:])
    assert np.array_equal(native["a.level"], a * 0.125)
    assert native.units["a.count"] is None and python["b.count_in"][-1] == a[-1]


def test_a_cache_folder_others_can_write_to_is_not_used(monkeypatch, tmp_path):
    """A library there could be anyone's code: the loop is compiled elsewhere, or not at all."""
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o777)
    own = tmp_path / "own"
    monkeypatch.setattr(native_loop, "_library", None)
    monkeypatch.setattr(native_loop, "_cache_folders", lambda: [shared, own])
    assert native_loop.library() is not None
    assert not list(shared.iterdir()) and len(list(own.glob("step_loop-*.so"))) == 1
    assert own.stat().st_mode & 0o777 == 0o700
    monkeypatch.setattr(native_loop, "_library", None)
