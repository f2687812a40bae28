"""The `orchestrator` command: build, simulate, inspect, validate, compare, stability,
reproduce, crosscheck, completion (COMMANDS: one table, the run options declared once).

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

from . import api
from .builder import build
from .cli_options import (compare_options, crosscheck_options, inspect_options, project_option,
                          reproduce_options, simulate_options, stability_options, sweep_options,
                          validate_options)
from .core import master
from .core.errors import OrchestratorError
from .core.run_options import RunOptions, default_output_dir
from .core.process import isolation
from .core.progress import StepProgress
from .studies import measures
from .studies.run import DEFAULT_SETTLING_TIME


def _log(message: str) -> None:
    print(message, file=sys.stderr)


def _project(args):
    """The --project folder, or None: the project is then found from the SSP's location (or,
    for `build`, from the current folder)."""
    return build.Project.at(args.project) if getattr(args, "project", None) else None


def _isolate(text: str):
    """--isolate auto|all|none, or comma-separated component names."""
    return text if text in isolation.ISOLATION_MODES else [n for n in text.split(",") if n]


def cmd_build(args) -> int:
    for path in build.build_all(_project(args), log=_log):
        print(path)
    return 0


def run_options(args) -> RunOptions:
    """The run's options as `simulate`'s command line gives them: made here once."""
    return RunOptions(
        parameter_set=args.parameter_set, start_time=args.start_time,
        stop_time=args.stop_time, step_size=args.step_size, algorithm=args.algorithm,
        overrides=tuple(args.set or ()), output_interval=args.output_interval,
        output_variables=args.output_variables, step_timeout=args.step_timeout,
        isolate=_isolate(args.isolate), supervise=not args.in_process,
        solvers=tuple(args.solver or ()))


def cmd_simulate(args) -> int:
    options = run_options(args)
    # the settling time changes the summary's measures: a run of another one is another run
    settling = None if args.settling_time == DEFAULT_SETTLING_TIME else args.settling_time
    output = args.output or options.default_output_dir(Path(args.ssp), settling_time=settling)
    try:
        outcome = api.simulate(
            args.ssp, options=options, output_dir=output, make_plots=not args.no_plots,
            html_report=False if args.no_report else None,
            settling_time=args.settling_time, progress=StepProgress(), log=_log,
            stop_request=args.stop_request, project=_project(args))
    except OrchestratorError as error:
        if error.results is not None:   # the run failed: show what it computed
            print(measures.format_summary(error.results.summary))
            _log(f"results so far: {error.results.summary.get('results_csv')}")
        raise
    print(measures.format_summary(outcome.summary))
    print(f"  results: {outcome.csv_path}")
    for plot in outcome.summary.get("plots", []):
        print(f"  plot:    {plot}")
    if outcome.summary.get("report"):
        print(f"  report:  {outcome.summary['report']}")
    return 0


def _print_fmu(info: dict) -> None:
    interfaces = ", ".join(f"{label}: {info.get(key)}" for key, label in (
        ("co_simulation", "co-simulation"), ("model_exchange", "model exchange"))
        if info.get(key)) or "no CoSimulation or ModelExchange interface"
    print(f"FMU {info['model_name']} (FMI {info['fmi_version']}, {info['generation_tool']}, "
          f"{interfaces})")
    experiment = info.get("default_experiment")
    if experiment:
        given = ", ".join(f"{key.removesuffix('_s').replace('_', ' ')} {value:g}"
                          for key, value in experiment.items() if value is not None)
        print(f"  default experiment: {given or 'none given'}")
    if info["description"]:
        print(f"  {info['description']}")
    for causality, heading in (("structuralParameter", "Structural parameters"),
                               ("parameter", "Parameters"), ("input", "Inputs"),
                               ("output", "Outputs")):
        rows = [v for v in info["variables"] if v["causality"] == causality]
        if rows:
            print(f"{heading}:")
            _print_variables(rows)


def _print_variables(rows: list[dict]) -> None:
    for v in rows:
        unit = f" [{v['unit']}]" if v["unit"] else ""
        bounds = "" if v["min"] is None and v["max"] is None else \
            f" in [{v['min'] if v['min'] is not None else ''}, " \
            f"{v['max'] if v['max'] is not None else ''}]"
        start = "" if v["start"] is None else f" = {v['start']}"
        kind = v.get("fmi_type") or v["type"]   # FMI 3.0's own type: Float32, Int8 ...
        if v.get("dimensions"):
            kind += "[" + ", ".join(map(str, v["dimensions"])) + "]"
        print(f"  {v['name']:<22} {kind:<8}{start}{unit}{bounds}  {v['description'] or ''}")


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
    print("Cases (-p NAME; the first line is the run without -p):")
    for case in info["cases"]:
        sets = ", ".join(f"{s['component']} {s['source']}" for s in case["sets"]) or "none"
        print(f"  {case['name'] or '(default)':<10} {case['ssd']:<20} {sets}")
    print("Parameter sets:")
    for p in info["parameter_sets"]:
        values = ", ".join(f"{k}={v}" for k, v in p["values"].items())
        print(f"  {p['name']:<10} {p['component']:<12} {p['source']}: {values}")
    e = info["default_experiment"]
    print(f"Default experiment: start {e['start_time']} s, stop {e['stop_time']} s, "
          f"step {e['step_size']} s")
    if e.get("output_interval") is not None or e.get("output_variables"):
        print(f"Default recording: every {e.get('output_interval') or e['step_size']} s, "
              f"{' '.join(e.get('output_variables') or ()) or 'every column'}")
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
        problems = [line for line in lines if not line.startswith(
            (f"{path}: warning: ", f"{path}: note: "))]
        if problems:
            status = 1
            print(f"{path}: {len(problems)} problem(s)")
        else:
            print(f"{path}: no problems found")
        for line in lines:   # under the path's own heading: without the path again
            print(f"  {line.removeprefix(f'{path}: ')}")
    return status


def cmd_crosscheck(args) -> int:
    from .studies import crosscheck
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


def cmd_completion(args) -> int:
    """A bash completion script: the commands, then each command's options, then files."""
    commands = {}
    for name, _text, options, _handler, _examples in COMMANDS:
        command = argparse.ArgumentParser(add_help=True)
        options(command)
        commands[name] = " ".join(o for a in command._actions for o in a.option_strings)
    cases = "\n".join(f'        {name}) words="{options}" ;;' for name, options in
                      commands.items())
    print(f"""# orchestrator bash completion: eval "$(orchestrator completion)"
_orchestrator() {{
    local current=${{COMP_WORDS[COMP_CWORD]}} words
    if [ "$COMP_CWORD" -eq 1 ]; then
        COMPREPLY=($(compgen -W "{' '.join(commands)} --help --version" -- "$current"))
        return
    fi
    case "${{COMP_WORDS[1]}}" in
{cases}
    esac
    if [[ "$current" == -* ]]; then
        COMPREPLY=($(compgen -W "$words" -- "$current"))
    else
        COMPREPLY=($(compgen -f -- "$current"))
    fi
}}
complete -o filenames -F _orchestrator orchestrator""")
    return 0


def cmd_stability(args) -> int:
    from .studies import stability
    axes = [stability.parse_grid(text) for text in args.grid or []]
    demand = None
    if args.demand_limit or args.demand_start:
        demand = stability.parse_demand_check(args.demand_limit or "", args.demand_start)
    marks = [name.strip() for name in (args.mark or "").split(",") if name.strip()]
    folder = args.output or str(default_output_dir(Path(args.ssp), args.parameter_set)) \
        + "-stability"
    report = stability.stability(
        args.ssp, axes, output_dir=folder, parameter_set=args.parameter_set,
        overrides=args.set or [], marks=marks, perturbation=args.perturb,
        observed=args.observe, stop_time=args.stop_time, step_size=args.step_size,
        algorithm=args.algorithm, fit_from_s=args.fit_from, workers=args.workers,
        scheduler=args.scheduler, log=_log, project=_project(args), demand=demand)
    print(stability.format_table(report))
    print(f"  map: {Path(folder) / 'stability.md'}")
    return 0


def _cluster(args):
    from .core.campaign import Cluster
    return Cluster(workers=args.workers, scheduler=args.scheduler)


def cmd_sweep(args) -> int:
    from .studies import sweep   # here: its campaign engine is for sweeps only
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
                                 log=_log, project=_project(args), scheduler=args.scheduler,
                                 document=args.document)
    print(f"report: {Path(args.output) / 'report.md'} ({report['wall_time_s']:.0f} s)")
    met = sum(c["met"] for c in report["new_criteria"])
    print(f"criteria met: {met} of {len(report['new_criteria'])}")
    for criterion in report["new_criteria"]:
        print(f"  [{'x' if criterion['met'] else ' '}] {criterion['criterion']}: "
              f"{criterion['value']}")
    old = report["criteria"]
    print(f"the first criteria (replaced where marked): {sum(c['met'] for c in old)} of "
          f"{len(old)} met")
    for criterion in old:
        print(f"  [{'x' if criterion['met'] else ' '}] {criterion['criterion']}: "
              f"{criterion['value']}" + (" (replaced)" if criterion["replaced"] else ""))
    return 0


# (name, help, options, handler, examples): every command, registered the same way
COMMANDS = (
    ("build", "build every FMU and pack every SSP archive",
     lambda p: project_option(p, "the one the current folder is in"), cmd_build,
     ["orchestrator build"]),
    ("simulate", "run an SSP archive", simulate_options, cmd_simulate, [
        "orchestrator simulate ssp/circle.ssp",
        "orchestrator simulate ssp/circle.ssp -p case1 --set guidance.Delta=3",
        "orchestrator simulate ssp/circle.ssp --stop-time 300 --output-interval 0.1 "
        "--output-variables 'vehicle.*' guidance.y_e"]),
    ("inspect", "show an FMU's variables, or an SSP's components, connections, parameter "
     "sets and the parameters --set can set", inspect_options, cmd_inspect, [
         "orchestrator inspect ssp/circle.ssp",
         "orchestrator inspect build/fmus/guidance.fmu",
         "orchestrator inspect --json ssp/circle.ssp | python -m json.tool | head"]),
    ("validate", "static checks of FMUs or SSP archives (exit code 1 if problems are found)",
     validate_options, cmd_validate, [
         "orchestrator validate ssp/circle.ssp",
         "orchestrator validate build/fmus/*.fmu"]),
    ("compare", "run one system under several guidance laws and compare them (table, "
     "figures)", compare_options, cmd_compare, [
         "orchestrator compare ssp/circle.ssp --laws los,ilos,ielos --stop-time 300"]),
    ("stability", "map the growth rate of the closed loop's dominant mode over one or two "
     "parameters (two runs per point; table, heat map, JSON)", stability_options,
     cmd_stability, [
         "orchestrator stability ssp/circle.ssp -p ielos --grid guidance.k_eso=0.05,0.1,0.2,0.4"]),
    ("sweep", "run a campaign of one system over grids, ranges and random draws of its "
     "parameters (table, plots), on local worker processes or a Dask cluster",
     sweep_options, cmd_sweep, [
         "orchestrator sweep ssp/circle.ssp --grid guidance.k_eso=0.05:0.4:8 --stop-time 100",
         "orchestrator sweep ssp/circle.ssp --random vehicle.current_speed=uniform(0,0.3) "
         "--samples 50"]),
    ("reproduce", "run the paper's six cases and pool scenario and write a report "
     "(Markdown, PNG figures, JSON)", reproduce_options, cmd_reproduce,
     ["orchestrator reproduce --quick -o results/quick"]),
    ("crosscheck", "write guidance.fmu in the FMI cross-check layout", crosscheck_options,
     cmd_crosscheck, ["orchestrator crosscheck -o build/cross-check"]),
    ("completion", "print a bash completion script (commands, options, files)",
     lambda _p: None, cmd_completion, ['eval "$(orchestrator completion)"   # in ~/.bashrc']),
)


def _examples(lines: list[str]) -> str:
    return "examples:\n" + "\n".join(f"  {line}" for line in lines)


class _Version(argparse.Action):
    """--version, as argparse's own but looked up only when asked for (importlib.metadata
    costs some 25 ms, which every command would pay)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, help="show the version and exit"):
        super().__init__(option_strings, dest=dest, default=argparse.SUPPRESS, nargs=0,
                         help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        from . import __version__
        print(f"{parser.prog} {__version__}")
        parser.exit()


def parser(only: str | None = None) -> argparse.ArgumentParser:
    """The command line. With `only`, a command's name, only that command's options are
    declared (the others keep their name and help): a command then does not import what
    the others' defaults come from (the stability study's, some 20 ms)."""
    p = argparse.ArgumentParser(
        prog="orchestrator", formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Co-simulate SSP systems of FMI 2.0 and 3.0 FMUs, co-simulation and "
                    "Model Exchange (AUH path following).",
        epilog=_examples([examples[0] for *_rest, examples in COMMANDS[1:4]])
        + "\n\n'orchestrator COMMAND --help' explains a command's options. Exit codes: 0 "
          "success, 1 validation problems, 2 bad input,\n3 the run failed, 4 an internal "
          "error, 130 interrupted.")
    p.add_argument("--version", action=_Version)
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, text, options, handler, examples in COMMANDS:
        command = sub.add_parser(name, help=text, description=text, epilog=_examples(examples),
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
        if only is None or only == name:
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
            if stream is not None:   # None: closed when the command started
                stream.flush()
        except (OSError, ValueError):   # a closed pipe or stream: nothing more to say
            pass
    os._exit(code)


# A closed terminal (SIGHUP) is treated as SIGTERM: the run stops cleanly, nothing is lost.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    named = argv[0] if argv and argv[0] in {entry[0] for entry in COMMANDS} else None
    args = parser(only=named).parse_args(argv)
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
