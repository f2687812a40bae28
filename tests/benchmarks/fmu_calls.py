"""What each FMI call of a step costs in the project's pythonfmu FMUs, and how much of it is the
shared glue (fmus/table_slave.py).

    python tests/benchmarks/fmu_calls.py [--fmus build/fmus] [--calls 20000] [--repeats 5]
                                         [--json FILE]

For guidance, vehicle and autopilot: the FMU is loaded through orchestrator.core.fmu.FmuInstance
(as the master loads it) and initialised with its defaults, then the calls a master makes every
step are timed, each figure the best of `repeats` rounds of `calls` calls, in us per call:
  through ctypes and pythonfmu's C++ (FmuInstance's getter, setter and stepper): fmi2GetReal of
    all the FMU's Real outputs, fmi2SetReal of all its Real inputs, fmi2DoStep, and fmi2DoStep
    with the model's own step made a no-op (what is left: pythonfmu's layers and the glue);
  the same calls of the slave object in Python (get_real, set_real, do_step), each given fresh
    lists as pythonfmu's C++ builds them: the glue's own share. pythonfmu runs the slave in this
    process's interpreter, so the object is found among the live objects.
The last row sums the nine calls of a step (three per FMU) without the models' own steps.

Two builds of the glue are compared by pointing --fmus at each in turn, in separate processes
(pythonfmu imports an FMU's modules by name: a second build in one process would run the
first one's code). Not a test: the figures depend on the machine and its load.
"""
import argparse
import gc
import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BLOCKS = ("guidance", "vehicle", "autopilot")
STEP_S = 0.01
ROWS = ("fmi2GetReal", "fmi2SetReal", "fmi2DoStep", "fmi2DoStep, no model",
        "get_real", "set_real", "do_step", "do_step, no model")


def best_time_us(call, calls: int, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        started = time.perf_counter()
        for _ in range(calls):
            call()
        best = min(best, (time.perf_counter() - started) / calls)
    return best * 1e6


def the_slave(instance_name: str, class_name: str):
    """The pythonfmu slave object of the FMU instance `instance_name`, in this interpreter."""
    found = [o for o in gc.get_objects() if type(o).__name__ == class_name
             and getattr(o, "instance_name", None) == instance_name]
    if len(found) != 1:
        raise SystemExit(f"found {len(found)} slave objects named {instance_name}")
    return found[0]


def time_block(block: str, fmu_dir: Path, calls: int, repeats: int) -> dict:
    from orchestrator.core.fmu import FmuInstance

    instance = FmuInstance(block, fmu_dir / f"{block}.fmu", Path(tempfile.mkdtemp()))
    instance.instantiate()
    instance.enter_initialization(0.0, None)
    instance.exit_initialization(0.0)
    variables = instance.description.modelVariables
    (outputs, _), = instance.batches([v.name for v in variables
                                      if v.causality == "output" and v.type == "Real"])
    (inputs, _), = instance.batches([v.name for v in variables
                                     if v.causality == "input" and v.type == "Real"])
    get, put, step = instance.getter(outputs), instance.setter(inputs), instance.stepper()
    slave = the_slave(block, instance.description.coSimulation.modelIdentifier)
    out_refs, in_refs = list(outputs.refs), list(inputs.refs)
    in_values = slave.get_real(in_refs)
    few = max(calls // 10, 1)   # a step of the model itself takes about ten calls' time
    times = {
        "fmi2GetReal": best_time_us(lambda: get(0.0), calls, repeats),
        "fmi2SetReal": best_time_us(lambda: put(0.0), calls, repeats),
        "fmi2DoStep": best_time_us(lambda: step(0.0, STEP_S), few, repeats),
        "get_real": best_time_us(lambda: slave.get_real(list(out_refs)), calls, repeats),
        "set_real": best_time_us(lambda: slave.set_real(list(in_refs), list(in_values)),
                                 calls, repeats),
        "do_step": best_time_us(lambda: slave.do_step(0.0, STEP_S), few, repeats),
    }
    slave._model.step = lambda inputs, h: None   # the model's own step out of the way
    times["fmi2DoStep, no model"] = best_time_us(lambda: step(0.0, STEP_S), calls, repeats)
    times["do_step, no model"] = best_time_us(lambda: slave.do_step(0.0, STEP_S), calls, repeats)
    return {"outputs": len(out_refs), "inputs": len(in_refs), "us_per_call": times}


def print_table(report: dict) -> None:
    blocks = report["blocks"]
    print(f"us per call ({report['fmus']}; best of {report['repeats']} x {report['calls']})")
    print(f"{'':24s}" + "".join(f"{b:>12s}" for b in blocks))
    print(f"{'(Real outputs / inputs)':24s}" +
          "".join(f"{str(r['outputs']) + ' / ' + str(r['inputs']):>12s}" for r in blocks.values()))
    for row in ROWS:
        print(f"{row:24s}" + "".join(f"{r['us_per_call'][row]:12.2f}" for r in blocks.values()))
    for label, key in (("FMI calls", "fmi"), ("Python glue", "python")):
        print(f"a step's nine calls without the models, {label}: "
              f"{report['step_without_models_us'][key]:.2f} us")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--fmus", type=Path, default=ROOT / "build" / "fmus")
    parser.add_argument("--calls", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    sys.path.insert(0, str(ROOT))
    from orchestrator.core import pythonfmu_exit
    pythonfmu_exit.install()   # pythonfmu 0.7.0 frees its interpreter state twice at exit
    blocks = {b: time_block(b, args.fmus, args.calls, args.repeats) for b in BLOCKS}
    sums = {key: sum(r["us_per_call"][row] for r in blocks.values() for row in rows)
            for key, rows in (("fmi", ROWS[:2] + ROWS[3:4]), ("python", ROWS[4:6] + ROWS[7:]))}
    report = {"fmus": str(args.fmus), "calls": args.calls, "repeats": args.repeats,
              "blocks": blocks, "step_without_models_us": sums}
    print_table(report)
    if args.json:
        args.json.write_text(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
