"""The options of each command of `orchestrator`, declared for argparse: the run options shared
by simulate, compare, stability and sweep are declared once (`run_options`), and so is the
grammar of --grid (GRID_HELP). orchestrator/cli.py registers them with their commands."""
from .core import master
from .core.process.watchdog import DEFAULT_STEP_TIMEOUT_S
from .studies.run import DEFAULT_SETTLING_TIME


def project_option(p, default_help: str) -> None:
    p.add_argument("--project", metavar="DIR", help=f"the project folder, holding fmus/ and "
                   f"ssp/ (default: {default_help}; never the installed package's)")


def run_options(p, *, start_time: bool, settling_time: bool = True) -> None:
    """The SSP and the options of one run, for `simulate`, `compare` and `stability` (which
    measures no settled error: no --settling-time)."""
    p.add_argument("ssp", help="the .ssp archive, or a project's SSP source folder (a "
                   "project's own archive is built first if missing or out of date), or an "
                   ".fmu run alone with its default experiment")
    p.add_argument("-p", "--parameter-set", metavar="NAME", help="a case: the archive's "
                   "NAME.ssd, or its sets named NAME (default: SystemStructure.ssd, whose first "
                   "sets are the default: colos, the recommended COLOS, for ssp/circle.ssp; "
                   "`orchestrator inspect` lists the cases)")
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
    if settling_time:
        p.add_argument("--settling-time", type=float, default=DEFAULT_SETTLING_TIME,
                       help="time [s] after which the settled measures are taken (default: 50)")
    project_option(p, "the project the archive is in, if any")


def simulate_options(p) -> None:
    run_options(p, start_time=True)
    p.add_argument("-o", "--output", help="output folder (default: results/<ssp>[-<set>], "
                   "plus a digest of the --set values and options given)")
    p.add_argument("--no-plots", action="store_true", help="do not write the PNG plots nor "
                   "report.html")
    p.add_argument("--no-report", action="store_true", help="do not write report.html (the "
                   "interactive report), only the PNG plots")
    p.add_argument("--output-interval", type=float, metavar="S", help="record a row every S "
                   "seconds, a whole number of communication steps (default: the SSD's output "
                   "annotation, else every step); the stop time is always recorded")
    p.add_argument("--output-variables", nargs="+", metavar="PATTERN", help="record only the "
                   "columns matching these shell-style patterns of component.variable, e.g. "
                   "'vehicle.*' guidance.y_e (time is always recorded; default: the SSD's "
                   "output annotation, else every output and connected input)")
    p.add_argument("--step-timeout", type=float, default=DEFAULT_STEP_TIMEOUT_S, metavar="S",
                   help="the wall time one FMI call may take before the FMU is taken as hung "
                   "and the run is stopped, keeping its results (default "
                   f"{DEFAULT_STEP_TIMEOUT_S:g} s; 0: no limit, but a signal still stops a hung "
                   "call after 2 s)")
    p.add_argument("--isolate", default="auto", metavar="auto|all|none|NAMES",
                   help="run FMUs in child processes, so that one that crashes is reported "
                   "and the results so far kept: auto (default) isolates the FMUs that cannot "
                   "share the master's process (pythonfmu FMUs of another version or with a "
                   "module of the same name), all, none, or comma-separated component names")
    p.add_argument("--solver", action="append", metavar="[NAME=]METHOD[,step=S][,rtol=R]",
                   help="how Model Exchange components are integrated: cvode (default), euler "
                   "or rk4, with a fixed step, relative and absolute tolerances (,atol=A); "
                   "NAME= runs that component as Model Exchange even when its FMU has "
                   "co-simulation too (default: each component's SSD annotation, else "
                   "cvode,rtol=1e-5); may be repeated")
    p.add_argument("--in-process", action="store_true", help="run the master in this process, "
                   "not in a supervised child (for profilers and debuggers): an FMU that "
                   "crashes then ends the command without a summary")


def compare_options(p) -> None:
    run_options(p, start_time=False)
    p.add_argument("--laws", help="comma-separated laws, e.g. los,ielos (default: every law "
                   "the guidance FMU's `law` parameter lists)")
    p.add_argument("-o", "--output", help="output folder (default: "
                   "results/<ssp>[-<set>]-compare)")
    cluster_options(p)
    p.add_argument("--plots", action="store_true", help="also write each run's own plots")


def cluster_options(p) -> None:
    p.add_argument("--workers", type=int, default=2, help="worker processes of the local "
                   "Dask cluster, one thread each (default 2)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on the Dask cluster of this "
                   "scheduler (e.g. tcp://10.0.0.5:8786) instead of a local one; its workers "
                   "need the project installed, the archive is sent to them")


# one --grid grammar for every campaign (core/campaign_spec.parse_grid)
GRID_METAVAR = "COMPONENT.VARIABLE=VALUES"
GRID_HELP = ("values V1,V2,... or a range a:b:n (n values, ends included) or a:b:n:log "
             "(geometric)")


def stability_options(p) -> None:
    from .studies import stability
    run_options(p, start_time=False, settling_time=False)
    p.add_argument("--grid", action="append", required=True, metavar=GRID_METAVAR,
                   help=f"an axis of the map (one or two): {GRID_HELP}, e.g. --grid "
                   "guidance.k_eso=0.05,0.1,0.2 or guidance.k_eso=0.05:0.4:8")
    p.add_argument("--mark", metavar="SET,SET,...", help="parameter sets to compute and mark "
                   "on the map where their values put them, e.g. case3,case4,case5,case6")
    p.add_argument("--perturb", default=stability.DEFAULT_PERTURBATION,
                   metavar="COMPONENT.VARIABLE=SIZE", help="the parameter the second run "
                   f"moves, and by how much (default {stability.DEFAULT_PERTURBATION})")
    p.add_argument("--observe", default=stability.DEFAULT_OBSERVED, metavar="VARIABLE",
                   help="the output whose difference is fitted (default y_e, the guidance's "
                   "if several components have it)")
    p.add_argument("--fit-from", type=float, default=stability.DEFAULT_FIT_FROM_S,
                   metavar="S", help="the fit window's start [s] (default "
                   f"{stability.DEFAULT_FIT_FROM_S:g})")
    p.add_argument("--demand-limit", metavar="OUTPUT=EXPRESSION", help="also check a demand "
                   "against its actuators' limit: the peak |OUTPUT| of a third run per point "
                   "(started with --demand-start) against EXPRESSION, a product of numbers and "
                   "component.variable parameters read from the point, e.g. "
                   "tau_N_demand=2*autopilot.arm_y*autopilot.T_max_h")
    p.add_argument("--demand-start", action="append", metavar="COMPONENT.VARIABLE=VALUE",
                   help="the known initial error of the demand check's run (repeatable), "
                   "e.g. vehicle.y0=1")
    p.add_argument("-o", "--output", help="output folder (default: "
                   "results/<ssp>[-<set>]-stability)")
    cluster_options(p)


def sweep_options(p) -> None:
    from .studies import sweep
    run_options(p, start_time=False)
    p.add_argument("--grid", action="append", metavar=GRID_METAVAR,
                   help=f"{GRID_HELP}; repeatable: the Cartesian product")
    p.add_argument("--random", action="append", metavar="COMPONENT.VARIABLE=DISTRIBUTION",
                   help="uniform(a,b) or normal(mu,sigma), drawn --samples times; repeatable")
    p.add_argument("--samples", type=int, help="random draws (with --random)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random draws (default 0)")
    p.add_argument("-o", "--output", help="output folder (default: "
                   "results/<ssp>[-<set>]-sweep-<digest of the options>)")
    p.add_argument("--keep-results", action="store_true", help="keep each run's results.csv "
                   "and summary.json in runs/<key>/, the key the table's last column")
    p.add_argument("--no-plots", action="store_true", help="do not write PNG plots")
    p.add_argument("--yes", action="store_true", help=f"allow more than "
                   f"{sweep.MAX_RUNS_WITHOUT_YES} runs")
    cluster_options(p)


def reproduce_options(p) -> None:
    p.add_argument("-o", "--output", default="results/reproduction",
                   help="output folder (default: results/reproduction)")
    p.add_argument("--quick", action="store_true", help="the CI version: the six cases and "
                   "their step halving in full, fewer sweep points, currents and pool starts")
    p.add_argument("--document", metavar="PATH", default=None,
                   help="also rewrite the generated blocks of this Markdown document "
                   "(<!-- BEGIN reproduce:NAME --> ... <!-- END reproduce:NAME -->) and copy "
                   "the figures they show beside it, e.g. docs/reproduction.md")
    cluster_options(p)
    project_option(p, "the one the current folder is in")


def inspect_options(p) -> None:
    p.add_argument("ssp", metavar="FMU|SSP", help="an FMU (.fmu: its identity and every "
                   "parameter, input and output with type, start, unit and range), an .ssp "
                   "archive or a project's SSP source folder (its components and connectors, "
                   "connections, parameter sets with their values, default experiment, "
                   "Gauss-Seidel order, and the parameters of each FMU that --set "
                   "COMPONENT.NAME=VALUE can set, with default, unit and range)")
    p.add_argument("--json", action="store_true", help="print the same as one JSON object "
                   "(for scripts)")


def validate_options(p) -> None:
    p.add_argument("paths", nargs="+", metavar="FMU|SSP", help="one or more FMUs (checked with "
                   "fmpy's validation of the modelDescription) and SSP archives or source "
                   "folders (the SSD against the SSP schema; every connector, connection and "
                   "unit, and every value of every parameter set, against the FMUs' "
                   "modelDescriptions; each FMU as above); every problem is listed, one per "
                   "line, and warnings after them")


def crosscheck_options(p) -> None:
    p.add_argument("-o", "--output", default="build/cross-check",
                   help="root of the cross-check tree (default: build/cross-check)")
    project_option(p, "the one the current folder is in")
