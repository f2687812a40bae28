"""The `orchestrator` command: build, simulate, inspect, validate, compare, reproduce,
crosscheck (COMMANDS: one table, the run options declared once).

Exit codes: 0 success, 1 validation found problems, 2 bad input, 3 the run failed,
130 interrupted. Errors are one clear message on stderr, never a traceback.
"""
import argparse
import atexit
import json
import os
import signal
import sys
from pathlib import Path

from . import __version__, api
from .builder import build
from .core import master
from .core.errors import OrchestratorError
from .core.run import default_output_dir
from .core.watchdog import DEFAULT_STEP_TIMEOUT_S
from .studies import crosscheck, measures, sweep
from .studies.run import DEFAULT_SETTLING_TIME


class Progress:
    """A progress bar on a terminal; nothing in a pipe or on CI."""

    def __init__(self, stream=sys.stderr):
        self.stream = stream
        self.enabled = stream.isatty() and not os.environ.get("CI")
        self._last = -1

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled:
            return
        percent = int(100 * done / total)
        if percent == self._last:
            return
        self._last = percent
        bar = "#" * (percent // 4)
        self.stream.write(f"\r  [{bar:<25}] {percent:3d} % ({done}/{total} steps)")
        if done == total:
            self.stream.write("\n")
        self.stream.flush()


def _log(message: str) -> None:
    print(message, file=sys.stderr)


def _project(args):
    """The --project folder, or None: the project is then found from the SSP's location (or,
    for `build`, from the current folder)."""
    return build.Project.at(args.project) if getattr(args, "project", None) else None


def cmd_build(args) -> int:
    for path in build.build_all(_project(args), log=_log):
        print(path)
    return 0


def cmd_simulate(args) -> int:
    try:
        outcome = api.simulate(
            args.ssp, args.parameter_set, start_time=args.start_time,
            stop_time=args.stop_time, step_size=args.step_size,
            algorithm=args.algorithm, overrides=args.set or [], output_dir=args.output,
            make_plots=not args.no_plots, settling_time=args.settling_time,
            progress=Progress(), log=_log, stop_request=args.stop_request,
            project=_project(args), step_timeout=args.step_timeout)
    except OrchestratorError as error:
        if error.results is not None:   # the run failed: show what it computed
            print(measures.format_summary(error.results.summary))
            _log(f"results so far: {error.results.summary.get('results_csv')}")
        raise
    print(measures.format_summary(outcome.summary))
    print(f"  results: {outcome.csv_path}")
    for plot in outcome.summary.get("plots", []):
        print(f"  plot:    {plot}")
    return 0


def _print_fmu(info: dict) -> None:
    print(f"FMU {info['model_name']} (FMI {info['fmi_version']}, {info['generation_tool']}, "
          f"co-simulation: {info['co_simulation']})")
    if info["description"]:
        print(f"  {info['description']}")
    for causality in ("parameter", "input", "output"):
        rows = [v for v in info["variables"] if v["causality"] == causality]
        if rows:
            print(f"{causality.capitalize()}s:")
            _print_variables(rows)


def _print_variables(rows: list[dict]) -> None:
    for v in rows:
        unit = f" [{v['unit']}]" if v["unit"] else ""
        bounds = "" if v["min"] is None and v["max"] is None else \
            f" in [{v['min'] if v['min'] is not None else ''}, " \
            f"{v['max'] if v['max'] is not None else ''}]"
        start = "" if v["start"] is None else f" = {v['start']}"
        print(f"  {v['name']:<22} {v['type']:<8}{start}{unit}{bounds}  {v['description'] or ''}")


def cmd_inspect(args) -> int:
    info = api.inspect(args.ssp, log=_log)
    if args.json:
        print(json.dumps(info, indent=2, default=str))
        return 0
    if "model_name" in info:
        _print_fmu(info)
        return 0
    print(f"System {info['name']}")
    print("Components:")
    for name, source in info["components"].items():
        print(f"  {name:<12} {source}")
        for connector, kind in info["connectors"][name].items():
            print(f"      {connector:<14} {kind}")
    print("Connections:")
    for connection in info["connections"]:
        print(f"  {connection}")
    print("Parameter sets (a component's first set is its default):")
    for p in info["parameter_sets"]:
        values = ", ".join(f"{k}={v}" for k, v in p["values"].items())
        print(f"  {p['name']:<10} {p['component']:<12} {p['source']}: {values}")
    e = info["default_experiment"]
    print(f"Default experiment: start {e['start_time']} s, stop {e['stop_time']} s, "
          f"step {e['step_size']} s")
    print(f"Gauss-Seidel order: {' -> '.join(info['gauss_seidel_order'])}")
    print("Parameters (--set COMPONENT.NAME=VALUE):")
    for component, rows in info["parameters"].items():
        print(f"  {component}:")
        _print_variables(rows)
    return 0


def cmd_validate(args) -> int:
    status = 0
    for path in args.paths:
        lines = api.validate(path, log=_log)
        problems = [line for line in lines if not line.startswith(f"{path}: warning: ")]
        if problems:
            status = 1
            print(f"{path}: {len(problems)} problem(s)")
        else:
            print(f"{path}: no problems found")
        for line in lines:   # under the path's own heading: without the path again
            print(f"  {line.removeprefix(f'{path}: ')}")
    return status


def cmd_crosscheck(args) -> int:
    print(crosscheck.write(Path(args.output), log=_log, project=_project(args)))
    return 0


def cmd_compare(args) -> int:
    from .studies import compare
    laws = None if args.laws is None else compare.parse_laws(args.laws)
    folder = args.output or str(default_output_dir(Path(args.ssp), args.parameter_set)) \
        + "-compare"
    try:
        report = compare.compare(
            args.ssp, laws, parameter_set=args.parameter_set, overrides=args.set or [],
            output_dir=folder, stop_time=args.stop_time, step_size=args.step_size,
            algorithm=args.algorithm, settling_time=args.settling_time, workers=args.workers,
            plots=args.plots, log=_log, project=_project(args), scheduler=args.scheduler)
    except OrchestratorError as error:
        if getattr(error, "comparison", None) is not None:   # what the runs computed
            print(compare.format_table(error.comparison))
        raise
    print(compare.format_table(report))
    print(f"  comparison: {Path(folder) / 'compare.md'}")
    return 0


def _cluster(args):
    from .core.campaign import Cluster
    return Cluster(workers=args.workers, scheduler=args.scheduler)


def cmd_sweep(args) -> int:
    request = sweep.SweepRequest(
        args.ssp, tuple(args.grid or ()), tuple(args.random or ()), args.samples, args.seed,
        args.parameter_set, tuple(args.set or ()), args.stop_time, args.step_size,
        args.algorithm, args.settling_time, args.keep_results, args.yes)
    # the same command, the same folder: running it again resumes the campaign
    folder = Path(args.output) if args.output else Path(str(default_output_dir(
        Path(args.ssp), args.parameter_set,
        [*request.overrides, *request.grids, *request.randoms, f"samples={args.samples}",
         f"seed={args.seed}"], stop_time=args.stop_time, step_size=args.step_size,
        algorithm=args.algorithm)) + "-sweep")
    result = sweep.sweep(request, folder, cluster=_cluster(args), log=_log,
                         project=_project(args), plots=not args.no_plots)
    counts = {status: sum(row["status"] == status for row in result.rows)
              for status in ("completed", "failed", "interrupted")}
    print(f"{len(result.rows)} runs: " + ", ".join(f"{n} {s}" for s, n in counts.items())
          + (f" ({result.resumed} from an earlier run)" if result.resumed else ""))
    for path in [*result.tables, *result.figures]:
        print(f"  {path}")
    failure = sweep.failure(result, folder)
    if failure is not None:
        raise failure
    return 0


def cmd_reproduce(args) -> int:
    from .studies import reproduce
    report = reproduce.reproduce(args.output, quick=args.quick, workers=args.workers,
                                 log=_log, project=_project(args), scheduler=args.scheduler)
    met = sum(c["met"] for c in report["criteria"])
    print(f"report: {Path(args.output) / 'report.md'} ({report['wall_time_s']:.0f} s)")
    print(f"criteria met: {met} of {len(report['criteria'])}")
    for criterion in report["criteria"]:
        print(f"  [{'x' if criterion['met'] else ' '}] {criterion['criterion']}: "
              f"{criterion['value']}")
    return 0


# ------------------------------------------------------------------------------------------
# Options: the run options shared by simulate and compare are declared once
# ------------------------------------------------------------------------------------------

def _project_option(p, default_help: str) -> None:
    p.add_argument("--project", metavar="DIR", help=f"the project folder, holding fmus/ and "
                   f"ssp/ (default: {default_help}; never the installed package's)")


def _run_options(p, *, start_time: bool) -> None:
    """The SSP and the options of one run, for `simulate` and `compare`."""
    p.add_argument("ssp", help="the .ssp archive, or a project's SSP source folder (a "
                   "project's own archive is built first if missing or out of date)")
    p.add_argument("-p", "--parameter-set", help="named parameter set (default: each "
                   "component's first set, e.g. case6 for ssp/circle.ssp)")
    if start_time:
        p.add_argument("--start-time", type=float, help="start time [s] (default: the SSD's)")
    p.add_argument("--stop-time", type=float, help="stop time [s] (default: the SSD's)")
    p.add_argument("--step-size", type=float, help="communication step [s] (default: the "
                   "SSD's osp:FixedStepAlgorithm baseStepSize)")
    p.add_argument("--algorithm", choices=master.ALGORITHMS, default="gauss-seidel",
                   help="master algorithm (default: gauss-seidel)")
    p.add_argument("--set", action="append", metavar="COMPONENT.VARIABLE=VALUE",
                   help="override one parameter, applied last (repeatable), e.g. "
                   "--set guidance.Delta=3")
    p.add_argument("--settling-time", type=float, default=DEFAULT_SETTLING_TIME,
                   help="time [s] after which the settled measures are taken (default: 50)")
    _project_option(p, "the project the archive is in, if any")


def _simulate_options(p) -> None:
    _run_options(p, start_time=True)
    p.add_argument("-o", "--output", help="output folder (default: results/<ssp>[-<set>], "
                   "plus a digest of the --set values and options given)")
    p.add_argument("--no-plots", action="store_true", help="do not write PNG plots")
    p.add_argument("--step-timeout", type=float, default=DEFAULT_STEP_TIMEOUT_S, metavar="S",
                   help="the wall time one FMI call may take before the FMU is taken as hung "
                   f"and the run is stopped, keeping its results (default {DEFAULT_STEP_TIMEOUT_S:g}"
                   " s; 0: no limit, but a signal still stops a hung call after 2 s)")


def _compare_options(p) -> None:
    _run_options(p, start_time=False)
    p.add_argument("--laws", help="comma-separated laws, e.g. los,ielos (default: every law "
                   "the guidance FMU's `law` parameter lists)")
    p.add_argument("-o", "--output", help="output folder (default: "
                   "results/<ssp>[-<set>]-compare)")
    _cluster_options(p)
    p.add_argument("--plots", action="store_true", help="also write each run's own plots")


def _cluster_options(p) -> None:
    p.add_argument("--workers", type=int, default=2, help="worker processes of the local "
                   "Dask cluster, one thread each (default 2)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on the Dask cluster of this "
                   "scheduler (e.g. tcp://10.0.0.5:8786) instead of a local one; its workers "
                   "need the project installed, the archive is sent to them")


def _sweep_options(p) -> None:
    _run_options(p, start_time=False)
    p.add_argument("--grid", action="append", metavar="COMPONENT.VARIABLE=VALUES",
                   help="values V1,V2,... or a range a:b:n (n values, ends included) or "
                   "a:b:n:log (geometric); repeatable: the Cartesian product")
    p.add_argument("--random", action="append", metavar="COMPONENT.VARIABLE=DISTRIBUTION",
                   help="uniform(a,b) or normal(mu,sigma), drawn --samples times; repeatable")
    p.add_argument("--samples", type=int, help="random draws (with --random)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random draws (default 0)")
    p.add_argument("-o", "--output", help="output folder (default: "
                   "results/<ssp>[-<set>]-sweep-<digest of the options>)")
    p.add_argument("--keep-results", action="store_true", help="keep each run's results.csv "
                   "and summary.json in runs/<n>/")
    p.add_argument("--no-plots", action="store_true", help="do not write PNG plots")
    p.add_argument("--yes", action="store_true", help=f"allow more than "
                   f"{sweep.MAX_RUNS_WITHOUT_YES} runs")
    _cluster_options(p)


def _reproduce_options(p) -> None:
    p.add_argument("-o", "--output", default="results/reproduction",
                   help="output folder (default: results/reproduction)")
    p.add_argument("--quick", action="store_true", help="the CI version: the six cases and "
                   "their step halving in full, fewer sweep points, currents and pool starts")
    _cluster_options(p)
    _project_option(p, "the one the current folder is in")


def _inspect_options(p) -> None:
    p.add_argument("ssp", metavar="FMU|SSP", help="an FMU (its variables), an .ssp archive or "
                   "a project's SSP source folder (its components, connections, parameter "
                   "sets and the parameters each FMU takes)")
    p.add_argument("--json", action="store_true", help="print as JSON")


def _validate_options(p) -> None:
    p.add_argument("paths", nargs="+", metavar="FMU|SSP", help="FMUs (fmpy's validation) and "
                   "SSP archives or source folders (schema, connectors, connections, units and "
                   "every parameter set against the FMUs); every problem is listed")


def _crosscheck_options(p) -> None:
    p.add_argument("-o", "--output", default="build/cross-check",
                   help="root of the cross-check tree (default: build/cross-check)")
    _project_option(p, "the one the current folder is in")


# (name, help, options, handler): every command, registered the same way
COMMANDS = (
    ("build", "build every FMU and pack every SSP archive",
     lambda p: _project_option(p, "the one the current folder is in"), cmd_build),
    ("simulate", "run an SSP archive", _simulate_options, cmd_simulate),
    ("inspect", "show components, connections, parameter sets", _inspect_options, cmd_inspect),
    ("validate", "static checks of FMUs or SSP archives", _validate_options, cmd_validate),
    ("compare", "run one system under several guidance laws and compare them (table, "
     "figures)", _compare_options, cmd_compare),
    ("sweep", "run a campaign of one system over grids, ranges and random draws of its "
     "parameters (table, plots), on local worker processes or a Dask cluster",
     _sweep_options, cmd_sweep),
    ("reproduce", "run the paper's six cases and pool scenario and write a report "
     "(Markdown, PNG figures, JSON)", _reproduce_options, cmd_reproduce),
    ("crosscheck", "write guidance.fmu in the FMI cross-check layout", _crosscheck_options,
     cmd_crosscheck),
)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="orchestrator", description=(
        "Co-simulate SSP systems of FMI 2.0 co-simulation FMUs (AUH path following)."))
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    for name, text, options, handler in COMMANDS:
        command = sub.add_parser(name, help=text)
        options(command)
        command.set_defaults(func=handler)
    return p


def exit_after(code: int) -> None:
    """End the process with `code` now that the command's work is done, whatever an FMU left
    running: a thread that is not a daemon would keep the interpreter waiting forever at
    shutdown. Python's exit hooks run first (they release pythonfmu's state, see
    core/pythonfmu_exit.py) and the output is flushed; the C-level exit handlers are skipped,
    which the guard makes unnecessary anyway."""
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):   # a closed pipe or stream: nothing more to say
            pass
    os._exit(code)


# A closed terminal (SIGHUP) is treated as SIGTERM: the run stops cleanly, nothing is lost.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    # Ctrl-C, SIGTERM and SIGHUP ask the master to stop between steps (see
    # master.StopRequest); outside a run (building, plotting) they end the command at once.
    args.stop_request = master.StopRequest()
    handler = args.stop_request if args.func is cmd_simulate else signal.default_int_handler
    for signum in STOP_SIGNALS:
        signal.signal(signum, handler)
    try:
        return args.func(args)
    except OrchestratorError as error:
        print(f"error: {error}", file=sys.stderr)
        return error.exit_code
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:   # `orchestrator inspect ... | head`: the reader had enough
        sys.stderr.close()
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except Exception as error:   # noqa: BLE001 - a defect of ours: one line, never a traceback
        print(f"error: internal error, please report it: {type(error).__name__}: {error}",
              file=sys.stderr)
        return 4


if __name__ == "__main__":
    sys.exit(main())
