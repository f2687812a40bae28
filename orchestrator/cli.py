"""The `orchestrator` command: build, simulate, inspect, validate.

Exit codes: 0 success, 1 validation found problems, 2 bad input, 3 the run failed,
130 interrupted. Errors are one clear message on stderr, never a traceback.
"""
import argparse
import json
import os
import signal
import sys
from pathlib import Path

from . import __version__, api
from .builder import build
from .studies import crosscheck
from .core import master
from .studies import measures
from .core.errors import OrchestratorError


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
            project=_project(args))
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


def cmd_inspect(args) -> int:
    info = api.inspect(args.ssp, log=_log)
    if args.json:
        print(json.dumps(info, indent=2, default=str))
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


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="orchestrator", description=(
        "Co-simulate SSP systems of FMI 2.0 co-simulation FMUs (AUH path following)."))
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    b = sub.add_parser("build", help="build every FMU and pack every SSP archive")
    b.add_argument("--project", metavar="DIR", help="the project folder (holding fmus/ and "
                   "ssp/; default: the one the current folder is in)")
    b.set_defaults(func=cmd_build)

    s = sub.add_parser("simulate", help="run an SSP archive")
    s.add_argument("ssp", help="the .ssp archive (built first if missing or out of date)")
    s.add_argument("-p", "--parameter-set", help="named parameter set (default: each "
                   "component's first set, e.g. case6 for ssp/circle.ssp)")
    s.add_argument("--start-time", type=float, help="start time [s] (default: the SSD's)")
    s.add_argument("--stop-time", type=float, help="stop time [s] (default: the SSD's)")
    s.add_argument("--step-size", type=float, help="communication step [s] (default: the "
                   "SSD's osp:FixedStepAlgorithm baseStepSize)")
    s.add_argument("--algorithm", choices=master.ALGORITHMS, default="gauss-seidel",
                   help="master algorithm (default: gauss-seidel)")
    s.add_argument("--set", action="append", metavar="COMPONENT.VARIABLE=VALUE",
                   help="override one parameter, applied last (repeatable)")
    s.add_argument("-o", "--output", help="output folder (default: results/<ssp>[-<set>])")
    s.add_argument("--no-plots", action="store_true", help="do not write PNG plots")
    s.add_argument("--settling-time", type=float, default=api.DEFAULT_SETTLING_TIME,
                   help="time [s] after which the settled MAE is measured (default: 50)")
    s.add_argument("--project", metavar="DIR", help="the project whose sources build the "
                   "archive (default: the project the archive is in, if any; an archive "
                   "outside a project runs as it is)")
    s.set_defaults(func=cmd_simulate)

    i = sub.add_parser("inspect", help="show components, connections, parameter sets")
    i.add_argument("ssp")
    i.add_argument("--json", action="store_true", help="print as JSON")
    i.set_defaults(func=cmd_inspect)

    c = sub.add_parser("crosscheck", help="write guidance.fmu in the FMI cross-check layout")
    c.add_argument("-o", "--output", default="build/cross-check",
                   help="root of the cross-check tree (default: build/cross-check)")
    c.add_argument("--project", metavar="DIR", help="the project folder (default: the one the "
                   "current folder is in)")
    c.set_defaults(func=cmd_crosscheck)

    v = sub.add_parser("validate", help="static checks of FMUs or SSP archives")
    v.add_argument("paths", nargs="+", metavar="FMU|SSP")
    v.set_defaults(func=cmd_validate)
    from .studies import compare, reproduce  # noqa: E402 (register `compare` and `reproduce`)
    compare.add_parser(sub)
    reproduce.add_parser(sub)
    return p


# A closed terminal (SIGHUP) is treated as SIGTERM: the run stops cleanly, nothing is lost.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    # Ctrl-C, SIGTERM and SIGHUP ask the master to stop between steps (see
    # master.StopRequest); outside a run (building, plotting) they end the command at once.
    args.stop_request = master.StopRequest()
    args.log = _log  # progress and messages go to stderr, results to stdout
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
