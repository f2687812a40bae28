"""The benchmark: how fast the circle runs, by whom, what the master costs, and fleets.

    python tests/benchmarks/bench.py [--stop-time 150] [--repeats 3] [--json FILE] [--quick]
                                     [--scaling]

Every contender runs the same system (the circle, the recommended `ielos` set and the paper's
`case6`; h = 0.01 s) in a process of its own, started afresh each time; the contenders take
turns, round after round, and each figure is the median over the rounds. For each: the wall
time of the whole process (start-up included: Python, imports, unpacking, loading); the time
per step of the stepping alone (start-up excluded: from the first step's end to the last's,
told by the contender itself); the real-time factor of the stepping; the peak resident memory
of its largest process (wait4's ru_maxrss, which includes the few MB this small parent had
when it started the child); and both times as ratios to the plain models of the same round. The contenders:
  plain        the three plain-Python models stepped directly (no FMI): the cost of the
               physics and the guidance themselves, the baseline;
  c-loop       the three C models (vehicle_c, guidance_c, autopilot_c) stepped directly in
               one C loop without FMI (tests/benchmarks/c_loop/): the cost of the physics
               itself, the native baseline; c-loop-prepared the same with each model's
               parameter check (and the guidance's path parsing) before every step, as the
               FMI glue does;
  command      `orchestrator simulate ARCHIVE --no-plots`, the command line (its summary,
               its measures and the CSV of every column included);
  command-xy   the same recording vehicle.x and vehicle.y only (--output-variables), what
               the host runners below keep of each step;
  gs, gs-here  the orchestrator from a Python script (api.simulate), Gauss-Seidel,
               supervised (the default) and --in-process, stepped by its C loop
               (core/native_loop.py);
  gs-python, gs-here-python   the same, stepped by its Python loop (ORCHESTRATOR_STEP_LOOP=
               python), the loop that runs where the C loop cannot;
  gs-xy        the default run recording vehicle.x and vehicle.y only, what the host runners
               below keep of each step (the others write all 61 columns to the CSV);
  jacobi       the orchestrator, Jacobi;
  isolated     the orchestrator with every FMU in a process of its own (--isolate all);
  native       the orchestrator on circle_native (the C guidance, plant and autopilot);
  libcosim, ecos, omsimulator   the same archive in libcosimpy, ecospy and OMSimulator's
               command line (libpython preloaded, its result file on), where installed;
  *-1cpu       the same, its process and children held to one CPU: libcosim and Ecos step
               FMUs from threads of a pool, and pythonfmu FMUs in one interpreter make those
               threads wait for each other's hold on Python's GIL, so on this 2-CPU machine
               both run several times faster on one CPU. Each host is judged by its better
               figure; gs-1cpu is the orchestrator so held (its supervisor writes the CSV
               beside the run's process, on the other CPU when there is one).
Then the native circle against its baselines: the orchestrator's cost per step on
circle_native against the C loop's (goal: at most 1.5 times), and the command's whole-process
wall time on circle_native against the same on the pythonfmu circle, both for 1500 s simulated
with a row a second (goal: at most 0.1), with where the native run's time goes. Then where
the start-up goes, for the command and the script: the moments each process
reaches (core/timeline.py: the command's imports, the child's, the archive read and checked,
the FMUs instantiated, the results written...), from the process's start, medians; a
breakdown of the stepping's time (inside each FMU's calls, in result writing, in the
master's own code), as the run's child process does it and in one process; the fleets: N
AUHs in one system (tests/benchmarks/fleet.py), cost per vehicle and step for N = 1, 2, 4, 8,
16 (the sizes taking turns, medians); with --scaling, the default run for 10^4 and 10^6
steps (a row a simulated second): cost per step and peak memory against run length.

The project's modules are compiled to bytecode first (compile_project), as they are once
installed. Not a test: the figures depend on the machine and on what else it runs (the load
average is printed with them). --quick is the short form CI runs so that the benchmark keeps
working.
"""
import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import sysconfig
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
RUNNERS = ROOT / "tests" / "orchestrator"
STEP_S = 0.01
SETS = ("ielos", "case6")
FLEET_SIZES = (1, 2, 4, 8, 16)
HOST_VARIABLES = ["vehicle.x", "vehicle.y"]   # what the host runners keep of each step
SCALING_STEPS = (10 ** 4, 10 ** 6)   # the issue's two run lengths
SCALING_OUTPUT_INTERVAL_S = 1.0      # a row a simulated second: memory, not the disk
OMSIMULATOR = Path(os.environ.get("OMSIMULATOR", ROOT.parent / "shared" / "tools" / "omsimulator"))


# -- inside a contender's own process ------------------------------------------------------

def plain_models(archive: str, case: str, stop_time: float) -> float:
    """Step the three plain-Python models of the archive's blocks, with the case's values."""
    for block in ("guidance", "vehicle", "autopilot"):
        sys.path.insert(0, str(ROOT / "fmus" / block))
    import auh_autopilot_model
    import auh_guidance_model
    import auh_vehicle_model
    params = case_parameters(archive, case)
    vehicle = auh_vehicle_model.VehicleModel(params["vehicle"])
    guidance = auh_guidance_model.GuidanceModel(params["guidance"])
    autopilot = auh_autopilot_model.AutopilotModel(params["autopilot"])
    vehicle.start({"tau_X": 0.0, "tau_Z": 0.0, "tau_N": 0.0})
    v, g = vehicle.outputs, guidance.outputs
    guidance.start({k: v[k] for k in ("x", "y", "psi", "u", "v")})

    def autopilot_inputs():
        return {"psi_d": g["psi_d"], "U_d": g["U_d"], "z_d": g["z_d"], "psi": v["psi"],
                "r": v["r"], "u": v["u"], "z": v["z"], "w": v["w"], "r_d": 0.0}
    autopilot.start(autopilot_inputs())
    a = autopilot.outputs
    started = time.perf_counter()
    for _ in range(round(stop_time / STEP_S)):   # Gauss-Seidel: vehicle, guidance, autopilot
        vehicle.step({"tau_X": a["tau_X"], "tau_Z": a["tau_Z"], "tau_N": a["tau_N"]}, STEP_S)
        guidance.step({k: v[k] for k in ("x", "y", "psi", "u", "v")}, STEP_S)
        autopilot.step(autopilot_inputs(), STEP_S)
    return time.perf_counter() - started


def case_parameters(archive: str, case: str) -> dict:
    """{component: {parameter: value}} of a case's parameters, as the orchestrator sets them."""
    from orchestrator.core import parameters, ssp
    from orchestrator.core.modeldescription import model_description
    with tempfile.TemporaryDirectory() as workdir:
        system = ssp.load_ssp(Path(archive), Path(workdir), case=case)
        values = parameters.resolve_parameters(system, case, [])
        found = {name: {} for name in system.components}
        for value in values:
            md = model_description(system.components[value.component].fmu_path)
            variable = next(v for v in md.modelVariables if v.name == value.variable)
            if variable.causality == "parameter":   # a set's input value (r_d) is the default
                found[value.component][value.variable] = parameters.coerce_value(value,
                                                                                 variable)
    return found


C_LOOP = Path(__file__).parent / "c_loop"
C_LOOP_BLOCKS = {"vehicle": "vehicle_c", "guidance": "guidance_c", "autopilot": "autopilot_c"}
# what the FMUs are compiled with (orchestrator/builder/cbuild.py), less what makes a library
C_LOOP_FLAGS = ("-std=c99", "-O2", "-ffp-contract=off")


def build_c_loop(fmus: Path, folder: Path) -> Path:
    """The C loop (c_loop/c_loop.c) linked with the three C models, each compiled from its
    FMU's own sources/ (the generated fmu_interface.h there) behind its block's names."""
    import zipfile
    from orchestrator.builder import cbuild
    objects = []
    for block, name in C_LOOP_BLOCKS.items():
        sources = folder / name
        with zipfile.ZipFile(fmus / f"{name}.fmu") as archive:
            for member in archive.namelist():
                if member.startswith("sources/"):
                    archive.extract(member, folder / f"{name}_fmu")
        sources = folder / f"{name}_fmu" / "sources"
        renamed = [f"-Dmodel_{f}={block}_model_{f}"
                   for f in ("workspace_size", "prepare", "start", "step")]
        own = cbuild.read_config(ROOT / "fmus" / name)["sources"]
        for source in [*(sources / file for file in own), C_LOOP / "block.c"]:
            target = folder / f"{block}_{source.stem}.o"
            subprocess.run(["gcc", *C_LOOP_FLAGS, f"-DBLOCK={block}", *renamed,
                            f"-I{sources}", "-c", str(source), "-o", str(target)], check=True)
            objects.append(target)
    binary = folder / "c_loop"
    subprocess.run(["gcc", *C_LOOP_FLAGS, str(C_LOOP / "c_loop.c"),
                    str(sources / "fmu_math.c"), *map(str, objects), "-o", str(binary), "-lm"],
                   check=True)
    return binary


def c_loop_command(binary: Path, archive: Path, case: str, stop_time: float,
                   prepared: bool) -> list[str]:
    """The C loop with the case's parameters (numbers only: the cases set no path)."""
    values = [f"{component}.{name}={float(value)!r}"
              for component, found in case_parameters(str(archive), case).items()
              for name, value in found.items() if not isinstance(value, str)]
    return [str(binary), str(round(stop_time / STEP_S)), repr(STEP_S),
            *(["--prepare-each-step"] if prepared else []), *values]


class StepClock:
    """A progress callback that keeps the first and the last (wall time, steps done) it is
    told: the stepping's own time per step, whatever came before (start-up, loading)."""

    def __init__(self):
        self.first = self.last = None

    def __call__(self, done: int, _total: int, _time_s: float) -> None:
        mark = (time.perf_counter(), done)
        self.first = self.first or mark
        self.last = mark

    def seconds_per_step(self) -> float | None:
        if self.first is None or self.last[1] == self.first[1]:
            return None
        return (self.last[0] - self.first[0]) / (self.last[1] - self.first[1])


def orchestrator_run(archive: str, case: str, stop_time: float, algorithm="gauss-seidel",
                     isolate="auto", supervise=True, output_interval=None,
                     output_variables=None) -> dict:
    from orchestrator import api
    clock = StepClock()
    with tempfile.TemporaryDirectory() as out:
        started = time.perf_counter()
        api.simulate(archive, case, stop_time=stop_time, algorithm=algorithm, output_dir=out,
                     make_plots=False, log=lambda _m: None, isolate=isolate,
                     supervise=supervise, progress=clock, output_interval=output_interval,
                     output_variables=output_variables)
        return {"run_s": time.perf_counter() - started, "step_s": clock.seconds_per_step()}


class PartTimers:
    """Time spent in named parts of a run, by wrapping the functions that do them."""

    def __init__(self):
        self.spent: dict[str, float] = {}

    def timed(self, part: str, function):
        def timing(*arguments, **keywords):
            started = time.perf_counter()
            try:
                return function(*arguments, **keywords)
            finally:
                self.spent[part] = self.spent.get(part, 0.0) + time.perf_counter() - started
        return timing


def _timing_fmu_calls(timers: PartTimers):
    """Wrap every FMI function an FmuInstance calls from Python (its prepared calls and the
    others) in a timer of its component: the FMU's own work and the ctypes call, nothing of
    the master's. The C loop (core/native_loop.py) times its calls itself, with the clock
    (about 0.1 us a call); `sync_c_loop_timers` copies its sums into `timers`."""
    from orchestrator.core import fmu, native_loop
    function, call = fmu.FmuInstance._function, fmu.FmuInstance.call
    fmu.FmuInstance._function = lambda self, name: timers.timed(
        f"inside {self.name}'s FMI calls", function(self, name))
    fmu.FmuInstance.call = lambda self, what, f, time_s=None: call(
        self, what, timers.timed(f"inside {self.name}'s FMI calls", f), time_s)
    made = native_loop.NativeLoop.__init__

    def timing_loop(loop, *arguments, **keywords):
        made(loop, *arguments, **keywords)
        loop.time_fmu_calls()
        timers.c_loops.append(loop)
    native_loop.NativeLoop.__init__ = timing_loop
    timers.c_loops = []


def sync_c_loop_timers(timers: PartTimers) -> None:
    """Add the C loop's own sums (since the last sync) to the timers of the components."""
    for loop in getattr(timers, "c_loops", []):
        seen = getattr(loop, "synced_s", None)
        seen = [0.0] * len(loop.components) if seen is None else seen
        for index, component in enumerate(loop.components):
            part = f"inside {component}'s FMI calls"
            timers.spent[part] = timers.spent.get(part, 0.0) + loop.spent_s[index] - seen[index]
        loop.synced_s = list(loop.spent_s)


def _no_op_fmu_calls():
    """Every FMI function an FmuInstance calls returns OK at once (its outputs stay at their
    initial values): what is left of a run's time is the master's own. The C loop is given
    the no-op C functions of its own library."""
    import ctypes
    from orchestrator.core import fmu, native_loop
    fmu.FmuInstance._function = lambda self, name: (lambda *arguments: 0)
    compiled = native_loop.library()
    if compiled is None:
        return
    no_op = {kind: ctypes.cast(getattr(compiled, f"no_op_{kind}"), ctypes.c_void_p).value
             for kind in ("values", "step")}
    fmu.FmuInstance.native_function = lambda self, name: \
        no_op["step" if name.endswith("DoStep") else "values"]


def breakdown(archive: str, case: str, stop_time: float, supervised: bool,
              no_op_fmus: bool = False) -> dict:
    """Where the stepping goes: inside each FMU's FMI calls (the FMU's own work and fmpy's
    ctypes call), in result writing, and in the master's own code (the rest, watchdog record
    included), from the first step's end to the last's. `supervised`: as the run's child
    process does it by default (rows into the ring, the call record written at every call);
    the supervisor's share, taking the rows and writing the CSV in its own process, is timed
    apart and is not part of the child's time. Else in one process (--in-process), the CSV
    formatted and written there. The timers cost about a microsecond a call, counted in the
    FMUs' share. With `no_op_fmus`, every FMI function returns at once and is not timed: the
    master's own cost measured directly, without the timers' overhead. The C loop
    (core/native_loop.py) copies its rows into the ring itself, in the master's own share;
    "result writing" is then what Python does with rows (in process: the CSV text)."""
    from orchestrator.core import results
    timers = PartTimers()
    if no_op_fmus:
        _no_op_fmu_calls()
    else:
        _timing_fmu_calls(timers)
    results.Recorder.row = timers.timed("(result writing)", results.Recorder.row)
    results.Recorder.rows_selected = timers.timed("(result writing)",
                                                results.Recorder.rows_selected)
    marks = []   # (wall time, steps done, the timers then)

    def progress(done, _total, _time_s):
        sync_c_loop_timers(timers)
        marks[1:] = [(time.perf_counter(), done, dict(timers.spent))]
        if len(marks) == 1:
            marks.append(marks[0])
    with tempfile.TemporaryDirectory() as out:
        if supervised:
            child_form_run(archive, case, stop_time, Path(out), progress, timers)
        else:
            from orchestrator import api
            api.simulate(archive, case, stop_time=stop_time, output_dir=out,
                         make_plots=False, log=lambda _m: None, supervise=False,
                         progress=progress)
    (t0, k0, before), (t1, k1, after) = marks
    parts = {part: after[part] - before.get(part, 0.0) for part in after}
    aside = parts.pop(SUPERVISOR_PART, 0.0)
    parts["(the master's own code)"] = (t1 - t0) - aside - sum(parts.values())
    return {"breakdown_wall_s": t1 - t0 - aside, "breakdown_steps": k1 - k0, "parts_s": parts,
            "supervisor_s": aside}


SUPERVISOR_PART = "(the supervisor: taking rows, writing the CSV)"
CHILD_FORM_CHUNK_STEPS = 500   # the ring holds 2148 rows of the circle's 61 columns


def child_form_run(archive: str, case: str, stop_time: float, out: Path, progress,
                   timers: PartTimers) -> None:
    """The master as the run's child process runs it (core/process/worker.run_job): rows into a
    RowRing, the CallRecord told of every FMI call. This process also plays the supervisor,
    taking the rows every 100 steps (the C loop: at the end of each chunk of steps) and
    writing them, timed as SUPERVISOR_PART. The C loop waits for room in a full ring, which
    here only this same process can make: its chunks are kept to CHILD_FORM_CHUNK_STEPS, fewer
    than the ring's rows, so that a chunk never fills it."""
    from orchestrator.core import master, native_loop, parameters, results, ssp
    from orchestrator.core.run import experiment_settings
    from orchestrator.core.process.row_ring import RowRing
    from orchestrator.core.process.worker import RowPipe
    from orchestrator.core.process.watchdog import CallRecord
    system = ssp.load_ssp(Path(archive), out / "system", case=case)
    values = parameters.resolve_parameters(system, case, [])
    settings = experiment_settings(system, stop_time=stop_time)
    ring, record = RowRing(out / "rows", create=True), CallRecord(out / "call", create=True)
    csv = results.CsvWriter(out / "results")

    class Replies:   # what the child tells its supervisor: the layout, at the start
        @staticmethod
        def send(message):
            if message[0] == "start":
                csv.start(*message[1:])

    def supervise():
        for row in ring.take():
            csv.row(row[0], list(row[1:]))
    supervise = timers.timed(SUPERVISOR_PART, supervise)

    taken = [0]   # the steps done when the rows were last taken

    def progress_and_take(done, total, time_s):
        if done - taken[0] >= 100 or done == total:
            taken[0] = done
            supervise()
        progress(done, total, time_s)
    native_loop.MAX_CHUNK_STEPS = CHILD_FORM_CHUNK_STEPS
    writer = results.Recorder(RowPipe(Replies(), ring), results.Recording(),
                              settings.step_size, settings.step_count())
    master.run(system, values, settings, writer, progress=progress_and_take, watchdog=record)
    supervise()
    csv.close(complete=True)


def contender_main(name: str, archive: str, case: str, stop_time: float) -> None:
    """Run one contender in this process and print {"run_s": ...} (or the breakdown)."""
    if name == "plain":
        run_s = plain_models(archive, case, stop_time)
        print(json.dumps({"run_s": run_s, "step_s": run_s / round(stop_time / STEP_S)}))
    elif name in ("breakdown", "breakdown-here", "master-alone"):
        print(json.dumps(breakdown(archive, case, stop_time, supervised=name != "breakdown-here",
                                   no_op_fmus=name == "master-alone")))
    else:
        if name in ("gs-python", "gs-here-python"):   # the Python step loop (core/master.py)
            os.environ["ORCHESTRATOR_STEP_LOOP"] = "python"
        options = {"gs": {}, "gs-here": {"supervise": False}, "jacobi": {"algorithm": "jacobi"},
                   "gs-python": {}, "gs-here-python": {"supervise": False}, "gs-1cpu": {},
                   "gs-xy": {"output_variables": HOST_VARIABLES},
                   "gs-xy-1cpu": {"output_variables": HOST_VARIABLES},
                   "isolated": {"isolate": "all"}, "native": {}, "fleet": {},
                   "scaling": {"output_interval": SCALING_OUTPUT_INTERVAL_S}}[name]
        run = orchestrator_run(archive, case, stop_time, **options)
        if name == "scaling":   # the run's own process (the master's) apart from this one's
            import resource
            run["master_peak_mib"] = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
            run["command_peak_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(json.dumps(run))


# -- the parent: contenders in fresh processes, in turns --------------------------------------

def host_command(name: str, archive: Path, case: str, stop_time: float, tmp: Path):
    """The command and environment of a third-party host, or None if it is not here."""
    variables = HOST_VARIABLES
    if name == "libcosim":   # a case other than the default is its own SSD in the archive
        chosen = [] if case == SETS[0] else ["--case", case]
        return [sys.executable, str(RUNNERS / "libcosim_run.py"), *chosen, str(archive),
                str(stop_time), str(STEP_S), *variables], None
    if name == "ecos":
        return [sys.executable, str(RUNNERS / "ecospy_run.py"), str(archive), case,
                str(stop_time), str(STEP_S), *variables], None
    if name == "omsimulator" and case == SETS[0] and \
            (OMSIMULATOR / "bin" / "OMSimulator").is_file():   # its command line: the default
        libpython = Path(sysconfig.get_config_var("LIBDIR")) / \
            sysconfig.get_config_var("LDLIBRARY")
        return [str(OMSIMULATOR / "bin" / "OMSimulator"), str(archive),
                f"--stopTime={stop_time}", f"--stepSize={STEP_S}",
                f"--resultFile={tmp / 'oms.csv'}", f"--tempDir={tmp / 'oms'}"], \
            {**os.environ, "LD_PRELOAD": str(libpython)}
    return None


def measured(command: list[str], env=None, cwd=None, one_cpu=False) -> dict:
    """Run a command; its wall time, peak memory and (if it printed one) its own JSON.
    `one_cpu`: the command and its children run on one CPU (sched_setaffinity)."""
    # the output goes to files, not pipes: a host that prints its rows would fill a pipe and
    # wait for a reader while this process waits for it (wait4, for its memory)
    with tempfile.TemporaryFile("w+") as stdout, tempfile.TemporaryFile("w+") as stderr:
        started, started_at = time.perf_counter(), time.time()
        pin = (lambda: os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})) if one_cpu \
            else None
        process = subprocess.Popen(command, stdout=stdout, stderr=stderr, env=env, cwd=cwd,
                                   preexec_fn=pin)
        _pid, status, usage = os.wait4(process.pid, 0)
        wall = time.perf_counter() - started
        process.returncode = os.waitstatus_to_exitcode(status)
        stdout.seek(0)
        stderr.seek(0)
        out, err = stdout.read(), stderr.read()
    result = {"wall_s": wall, "peak_mib": usage.ru_maxrss / 1024, "ok": process.returncode == 0,
              "started_at": started_at}
    for line in (out + "\n" + err).splitlines():   # its own timing, if it printed one
        if line.startswith("{"):
            told = json.loads(line)
            if "stepping_s" in told:   # a host runner's: the steps' time and their count
                told = {"step_s": told["stepping_s"] / told["steps"]}
            result.update(told)
    if not result["ok"]:
        result["error"] = (err or out).strip().splitlines()[-1:] or ["no output"]
    return result


def one_round(archives: dict, case: str, stop_time: float, tmp: Path, contenders,
              c_loop: Path | None = None) -> dict:
    found = {}
    for name in contenders:
        archive = archives["circle_native" if name == "native" else "circle"]
        if name.startswith("c-loop"):
            if c_loop is not None:
                found[name] = measured(c_loop_command(c_loop, archive, case, stop_time,
                                                      name == "c-loop-prepared"))
            continue
        one_cpu = name.endswith("-1cpu")
        host_name = name.removesuffix("-1cpu")
        if host_name in ("libcosim", "ecos", "omsimulator"):
            host = host_command(host_name, archive, case, stop_time, tmp)
            if host is None:
                continue
            found[name] = measured(host[0], env=host[1], cwd=tmp, one_cpu=one_cpu)
        else:
            timeline = tmp / f"timeline-{name}.txt"
            timeline.unlink(missing_ok=True)
            command = command_line(archive, case, stop_time, tmp, name == "command-xy") \
                if name.startswith("command") else \
                [sys.executable, __file__, "--contender", name, str(archive), case,
                 str(stop_time)]
            found[name] = measured(command, env={**os.environ,
                                                 "ORCHESTRATOR_TIMELINE": str(timeline)},
                                   cwd=tmp, one_cpu=one_cpu)
            found[name].update(moments_of(timeline, found[name]["started_at"], stop_time))
    return found


def command_line(archive: Path, case: str, stop_time: float, tmp: Path,
                 hosts_variables: bool = False, output_interval: float | None = None
                 ) -> list[str]:
    """`orchestrator simulate` as its console script runs it (orchestrator/launch.py);
    `hosts_variables`: recording only what the host runners keep (HOST_VARIABLES);
    `output_interval`: a row every so many seconds [s]."""
    chosen = [] if case == SETS[0] else ["-p", case]
    recorded = ["--output-variables", *HOST_VARIABLES] if hosts_variables else []
    if output_interval is not None:
        recorded += ["--output-interval", repr(output_interval)]
    return [sys.executable, "-c", "from orchestrator.launch import command; command()",
            "simulate", str(archive), *chosen, "--stop-time", str(stop_time), *recorded,
            "--no-plots", "-o", str(tmp / "command")]


LONG_RUN_S = 1500.0          # the native circle's goals: 1500 s simulated,
LONG_RUN_INTERVAL_S = 1.0    # a row a second
NATIVE_STEP_GOAL = 1.5       # the orchestrator on circle_native: at most 1.5 C loops a step
NATIVE_WALL_GOAL = 0.1       # and at most 0.1 of the pythonfmu circle's whole-process wall


def long_runs(archives: dict, stop_time: float, tmp: Path, repeats: int,
              c_loop: Path) -> dict:
    """The C loop, then the command on circle_native and on circle (pythonfmu), a row a
    second, taking turns round after round: the medians of the whole process's wall time and
    of the stepping's cost per step, and of each round's ratios (the goals)."""
    runs = {"c-loop": [], "circle_native": [], "circle": []}
    ratios = {"x_c_loop_per_step": [], "x_wall": []}
    for _ in range(repeats):
        found = {"c-loop": measured(c_loop_command(c_loop, archives["circle_native"], SETS[0],
                                                   stop_time, False))}
        for name in ("circle_native", "circle"):
            timeline = tmp / f"timeline-long-{name}.txt"
            timeline.unlink(missing_ok=True)
            found[name] = measured(command_line(archives[name], SETS[0], stop_time, tmp,
                                                output_interval=LONG_RUN_INTERVAL_S),
                                   env={**os.environ, "ORCHESTRATOR_TIMELINE": str(timeline)},
                                   cwd=tmp)
            found[name].update(moments_of(timeline, found[name]["started_at"], stop_time))
            found[name]["step_s"] = found[name].get("timeline_step_s")
        if all(run["ok"] and run.get("step_s") for run in found.values()):
            for name, run in found.items():
                runs[name].append(run)
            ratios["x_c_loop_per_step"].append(found["circle_native"]["step_s"] /
                                               found["c-loop"]["step_s"])
            ratios["x_wall"].append(found["circle_native"]["wall_s"] / found["circle"]["wall_s"])
    if not ratios["x_wall"]:
        return {}
    summary = {name: {"wall_s": statistics.median(r["wall_s"] for r in done),
                      "us_per_step": 1e6 * statistics.median(r["step_s"] for r in done)}
               for name, done in runs.items()}
    summary.update({key: statistics.median(values) for key, values in ratios.items()})
    return summary


def print_native_baselines(table: dict, long: dict, breakdown_native: dict,
                           stop_time: float) -> None:
    """The native circle against the C loop and against the pythonfmu circle (the goals)."""
    print("\nthe all-native circle against its baselines (us per step of the stepping; the "
          "table's runs, then the long runs, taking turns):")

    def line(label, row, baseline):
        if row.get("us_per_step") and baseline.get("us_per_step"):
            print(f"  {label:<58} {row['us_per_step']:8.2f} "
                  f"{row['us_per_step'] / baseline['us_per_step']:7.2f} x the C loop")
    c_loop = table.get("c-loop", {})
    line("the physics alone (the C loop)", c_loop, c_loop)
    line("the C loop with the glue's checks before every step", table.get("c-loop-prepared",
                                                                           {}), c_loop)
    line("the orchestrator on circle_native, every row recorded", table.get("native", {}),
         c_loop)
    if long:
        line(f"the C loop, {stop_time:g} s", long["c-loop"], long["c-loop"])
        line(f"the command on circle_native, {stop_time:g} s, a row a second",
             long["circle_native"], long["c-loop"])
        print(f"  median of the rounds' ratios: {long['x_c_loop_per_step']:.2f} x the C loop "
              f"(goal <= {NATIVE_STEP_GOAL:g})")
        print(f"  the command, {stop_time:g} s simulated, a row a second, whole process: "
              f"circle_native {long['circle_native']['wall_s']:.3f} s, circle (pythonfmu) "
              f"{long['circle']['wall_s']:.3f} s: {long['x_wall']:.3f} of it, median of the "
              f"rounds (goal <= {NATIVE_WALL_GOAL:g})")
    print_breakdown(breakdown_native, "the orchestrator on circle_native")


def moments_of(timeline: Path, started_at: float, stop_time: float) -> dict:
    """The moments a run's processes wrote to `timeline` (core/timeline.py), in seconds from
    the start of the measured process (the first time each was reached), and the stepping's
    time per step (from initialized to stepped) when the contender did not tell it."""
    if not timeline.is_file():
        return {}
    moments = {}
    for line in timeline.read_text().splitlines():
        at, _pid, moment = line.split(" ", 2)
        moments.setdefault(moment, float(at) - started_at)
    found = {"moments_s": moments}
    if "initialized" in moments and "stepped" in moments:
        found["timeline_step_s"] = (moments["stepped"] - moments["initialized"]) / \
            round(stop_time / STEP_S)
    return found


def _median_ratio(rounds: list[dict], name: str, key: str) -> float | None:
    def value(run: dict):
        return run.get(key) or (run.get("timeline_step_s") if key == "step_s" else None)
    ratios = [value(r[name]) / value(r["plain"]) for r in rounds
              if name in r and "plain" in r and value(r[name]) and value(r["plain"])]
    return statistics.median(ratios) if ratios else None


def summarize(rounds: list[dict], stop_time: float) -> dict:
    """Medians over rounds, with ratios to the plain models of the same round."""
    table = {}
    for name in rounds[0]:
        runs = [r[name] for r in rounds if name in r and r[name]["ok"]]
        if not runs:
            table[name] = {"error": rounds[0][name].get("error")}
            continue
        steps = [r.get("step_s") or r.get("timeline_step_s") for r in runs]
        steps = [s for s in steps if s]
        step_s = statistics.median(steps) if steps else None
        table[name] = {"wall_s": statistics.median(r["wall_s"] for r in runs),
                       "us_per_step": None if step_s is None else 1e6 * step_s,
                       "real_time_factor": None if step_s is None else STEP_S / step_s,
                       "peak_mib": max(r["peak_mib"] for r in runs),
                       "x_plain_per_step": _median_ratio(rounds, name, "step_s"),
                       "x_plain_wall": _median_ratio(rounds, name, "wall_s")}
        if all("moments_s" in r for r in runs):
            table[name]["moments_s"] = _median_moments([r["moments_s"] for r in runs])
    return table


def _median_moments(runs: list[dict]) -> dict:
    """Each moment's median over the runs that reached it, in the order of the first run."""
    return {moment: statistics.median(r[moment] for r in runs if moment in r)
            for moment in runs[0]}


def print_table(title: str, table: dict) -> None:
    print(f"\n{title}")
    print(f"{'contender':<15} {'wall [s]':>9} {'us/step':>9} {'RTF':>8} {'peak MiB':>9} "
          f"{'x plain':>9} {'x plain':>9}")
    print(f"{'':<15} {'(all)':>9} {'(steps)':>9} {'(steps)':>8} {'':>9} {'(steps)':>9} "
          f"{'(wall)':>9}")

    def cell(value, width, form):
        return f"{value:{width}{form}}" if value is not None else f"{'-':>{width}}"
    for name, row in table.items():
        if "error" in row:
            print(f"{name:<15} failed: {row['error']}")
            continue
        print(f"{name:<15} {row['wall_s']:9.3f} {cell(row['us_per_step'], 9, '.1f')} "
              f"{cell(row['real_time_factor'], 8, '.1f')} {row['peak_mib']:9.1f} "
              f"{cell(row['x_plain_per_step'], 9, '.2f')} {cell(row['x_plain_wall'], 9, '.2f')}")


def fleets(circle: Path, sizes, stop_time: float, tmp: Path, repeats: int = 1) -> dict:
    """Each fleet size run `repeats` times, the sizes taking turns round after round; the
    medians (one run of each is too much at the mercy of the machine for a ratio)."""
    sys.path.insert(0, str(Path(__file__).parent))
    from fleet import make_fleet
    archives = {size: make_fleet(circle, size, tmp / f"fleet{size}.ssp") for size in sizes}
    runs = {size: [] for size in sizes}
    for _ in range(repeats):
        for size, archive in archives.items():
            run = measured([sys.executable, __file__, "--contender", "fleet", str(archive),
                            "-", str(stop_time)])
            if run["ok"] and run.get("step_s"):
                runs[size].append(run)
    found = {}
    for size, done in runs.items():
        if done:
            step_s = statistics.median(run["step_s"] for run in done)
            found[size] = {"wall_s": statistics.median(run["wall_s"] for run in done),
                           "us_per_step": 1e6 * step_s,
                           "us_per_vehicle_step": 1e6 * step_s / size,
                           "peak_mib": max(run["peak_mib"] for run in done)}
    if 1 in found:
        for size, row in found.items():
            row["x_one_vehicle"] = row["us_per_step"] / found[1]["us_per_step"]
    return found


def scaling(circle: Path, steps_list=SCALING_STEPS) -> dict:
    """The default run (Gauss-Seidel, supervised) for each number of steps: its stepping cost
    and its peak memory, against the shortest (cost linear in simulated time, memory flat)."""
    found = {}
    for steps in steps_list:
        run = measured([sys.executable, __file__, "--contender", "scaling", str(circle),
                        SETS[0], repr(steps * STEP_S)])
        if run["ok"] and run.get("step_s"):
            found[steps] = {"wall_s": run["wall_s"], "us_per_step": 1e6 * run["step_s"],
                            "master_peak_mib": run["master_peak_mib"],
                            "command_peak_mib": run["command_peak_mib"]}
    first = found.get(steps_list[0])
    for row in found.values():
        if first:
            row["x_step_cost"] = row["us_per_step"] / first["us_per_step"]
            row["x_master_memory"] = row["master_peak_mib"] / first["master_peak_mib"]
            row["x_command_memory"] = row["command_peak_mib"] / first["command_peak_mib"]
    return found


def print_scaling(found: dict) -> None:
    print(f"\nrun length (Gauss-Seidel, supervised, a row every {SCALING_OUTPUT_INTERVAL_S:g} s; "
          f"peak memory of the run's process, the master's, and of the command's, which keeps "
          f"the summarized columns as the rows are written):")
    print(f"  {'steps':>9} {'wall s':>8} {'us/step':>9} {'x cost':>7} {'master MiB':>11} "
          f"{'x':>6} {'command MiB':>12} {'x':>6}")
    nan = float("nan")
    for steps, row in found.items():
        print(f"  {steps:>9} {row['wall_s']:8.1f} {row['us_per_step']:9.1f} "
              f"{row.get('x_step_cost', nan):7.2f} {row['master_peak_mib']:11.1f} "
              f"{row.get('x_master_memory', nan):6.3f} {row['command_peak_mib']:12.1f} "
              f"{row.get('x_command_memory', nan):6.3f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop-time", type=float, default=150.0)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", type=Path, default=ROOT / "build" / "benchmark.json")
    parser.add_argument("--quick", action="store_true",
                        help="the short form: 3 s, one round, fleets of 1 and 2, no hosts")
    parser.add_argument("--scaling", action="store_true",
                        help="also run the circle for 10^4 and 10^6 steps: cost per step and "
                             "peak memory against run length (about 4 minutes more)")
    parser.add_argument("--only", nargs="+", metavar="NAME",
                        help="the contenders to run (of the list above), e.g. plain c-loop "
                             "native; the sections after the table still run")
    parser.add_argument("--contender", nargs=4, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.contender:
        name, archive, case, stop = args.contender
        contender_main(name, archive, None if case == "-" else case, float(stop))
        return
    sys.path.insert(0, str(ROOT))
    compile_project()
    from orchestrator import api
    stop = 3.0 if args.quick else args.stop_time
    repeats = 1 if args.quick else args.repeats
    contenders = ["plain", "c-loop", "c-loop-prepared", "command", "command-xy", "gs", "gs-1cpu",
                  "gs-xy", "gs-xy-1cpu", "gs-python", "gs-here", "gs-here-python", "jacobi",
                  "isolated", "native"] + \
        ([] if args.quick else ["libcosim", "libcosim-1cpu", "ecos", "ecos-1cpu", "omsimulator"])
    if args.only:
        contenders = [name for name in contenders if name in args.only]
    archives = {n: api.ensure_built(ROOT / "ssp" / f"{n}.ssp", log=lambda _m: None)
                for n in ("circle", "circle_native")}
    report = {"date": time.strftime("%Y-%m-%d %H:%M"), "machine": machine(),
              "stop_time_s": stop, "step_s": STEP_S, "repeats": repeats, "sets": {}}
    with tempfile.TemporaryDirectory() as tmp:
        c_loop = build_c_loop(ROOT / "build" / "fmus", Path(tmp))
        for case in SETS[:1] if args.quick else SETS:
            rounds = [one_round(archives, case, stop, Path(tmp), contenders, c_loop)
                      for _ in range(repeats)]
            report["sets"][case] = summarize(rounds, stop)
            print_table(f"circle, set {case}, {stop:g} s, {round(stop / STEP_S)} steps, "
                        f"median of {repeats}", report["sets"][case])
            print_moments(report["sets"][case], ("command", "gs"))
        for form, title in (("breakdown", "the run's child process (the default, supervised)"),
                            ("breakdown-here", "an in-process run (--in-process)"),
                            ("master-alone", "the child with every FMI function a no-op "
                                             "(the master alone)")):
            report[form] = measured([sys.executable, __file__, "--contender", form,
                                     str(archives["circle"]), SETS[0], str(stop)])
            print_breakdown(report[form], title)
        long_stop = stop if args.quick else LONG_RUN_S
        report["long_runs"] = long_runs(archives, long_stop, Path(tmp), repeats, c_loop)
        report["breakdown_native"] = measured([sys.executable, __file__, "--contender",
                                               "breakdown", str(archives["circle_native"]),
                                               SETS[0], str(stop)])
        print_native_baselines(report["sets"][SETS[0]], report["long_runs"],
                               report["breakdown_native"], long_stop)
        report["fleets"] = fleets(archives["circle"], FLEET_SIZES[:2] if args.quick else
                                  FLEET_SIZES, min(stop, 20.0), Path(tmp), repeats)
        print_fleets(report["fleets"])
        if args.scaling:
            report["scaling"] = scaling(archives["circle"])
            print_scaling(report["scaling"])
    report["load_average_after"] = os.getloadavg()
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(report, indent=2))
    print(f"\nload average {os.getloadavg()[0]:.2f}; written {args.json}")


def compile_project() -> None:
    """The project's modules compiled to bytecode, as an installed package has them (pip
    compiles at install; a checkout's Python writes them at first import, unless
    PYTHONDONTWRITEBYTECODE is set, as it is on some machines): the contenders' start-up is
    then that of an installation, not that of compiling ten thousand lines at each start."""
    import compileall
    for package in ("orchestrator", "tests/benchmarks"):
        compileall.compile_dir(str(ROOT / package), quiet=1)


def machine() -> dict:
    return {"platform": platform.platform(), "python": platform.python_version(),
            "cpus": os.cpu_count(), "load_average_before": os.getloadavg()}


def print_breakdown(result: dict, title: str) -> None:
    if not result.get("ok"):
        print(f"\nbreakdown ({title}) failed: {result.get('error')}")
        return
    total, steps = result["breakdown_wall_s"], result["breakdown_steps"]
    print(f"\nwhere the {steps} steps of {title} go ({total:.2f} s, "
          f"{1e6 * total / steps:.1f} us/step):")
    for part, seconds in sorted(result["parts_s"].items(), key=lambda item: -item[1]):
        print(f"  {part:<40} {1e6 * seconds / steps:8.1f} us/step {100 * seconds / total:5.1f} %")
    if result.get("supervisor_s"):
        print(f"  and in the supervisor's process, beside: "
              f"{1e6 * result['supervisor_s'] / steps:.1f} us/step")


def print_moments(table: dict, names) -> None:
    """Where the start-up and the end go: each moment's time from the process's start."""
    rows = {name: table[name]["moments_s"] for name in names if "moments_s" in table.get(name, {})}
    if not rows:
        return
    print("\nthe moments of a run, seconds from the process's start (median):")
    print(f"  {'moment':<20}" + "".join(f"{name:>10}" for name in rows))
    for moment in next(iter(rows.values())):
        print(f"  {moment:<20}" + "".join(
            f"{row[moment]:10.3f}" if moment in row else f"{'-':>10}" for row in rows.values()))
    print(f"  {'process ended':<20}" + "".join(f"{table[name]['wall_s']:10.3f}" for name in rows))


def print_fleets(found: dict) -> None:
    print("\nfleets (Gauss-Seidel, supervised; the stepping's cost, median):")
    print(f"  {'AUHs':>5} {'us/step':>9} {'us/(vehicle step)':>18} {'x one AUH':>10} "
          f"{'peak MiB':>9}")
    for size, row in found.items():
        print(f"  {size:>5} {row['us_per_step']:9.1f} {row['us_per_vehicle_step']:18.1f} "
              f"{row.get('x_one_vehicle', float('nan')):10.2f} {row['peak_mib']:9.1f}")


if __name__ == "__main__":
    main()
