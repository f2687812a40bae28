"""`orchestrator compare`: one system, several guidance laws, side by side.

Every law runs the same SSP archive with the same parameter set, overrides and experiment; only
the guidance's `law` parameter differs (guidance.fmu: 0 LOS, 1 ALOS, 2 ILOS, 3 ELOS, 4 IELOS;
each law reads its own gains, `l_alos`, `sigma_ilos`, `k_eso`, `r_td`, `h_td`, from the set).
The guidance component is the one whose FMU declares an Integer parameter `law`.

Output folder: one sub-folder per law with that run's results.csv and summary.json (as
`simulate` writes them), then compare.md (table and figures), compare.json (every number) and
the figures compare_trajectories.png, compare_errors.png, compare_control.png. A law whose run
fails is reported as such with what it computed, and the others still run.
"""
import json
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from fmpy import read_model_description

from .. import api
from ..core import master, parameters, results, ssp
from . import workers
from ..core.errors import (InitializationRefused, OrchestratorError, ParameterError, RunInterrupted,
                     SimulationError)
from .workers import run_each

LAW_CODES = {"los": 0, "alos": 1, "ilos": 2, "elos": 3, "ielos": 4}  # guidance.fmu's `law`
MAX_SERIES_POINTS = 3000   # per law, for the figures


@dataclass(frozen=True)
class LawRun:
    """One law's run: everything a worker process needs (picklable)."""
    law: str
    archive: str
    parameter_set: str | None
    overrides: tuple
    folder: str
    stop_time: float | None
    step_size: float | None
    algorithm: str
    settling_time: float
    plots: bool


def parse_laws(text: str) -> list[str]:
    """'los,ielos' -> ['los', 'ielos']; unknown or repeated names are refused."""
    laws = [name.strip().lower() for name in text.split(",") if name.strip()]
    unknown = [name for name in laws if name not in LAW_CODES]
    if unknown or not laws:
        raise ParameterError(f"unknown guidance law(s) {', '.join(unknown) or '(none)'}: "
                             f"choose from {', '.join(LAW_CODES)}", element="--laws", value=text)
    if len(set(laws)) != len(laws):
        raise ParameterError("a law is named twice", element="--laws", value=text)
    return laws


def guidance_component(archive: Path, parameter_set, overrides, settings: dict) -> str:
    """The component whose FMU has an Integer parameter `law`. The set, the overrides and the
    experiment settings are checked here, once, so that bad input stops before any run."""
    with tempfile.TemporaryDirectory(prefix="orchestrator_ssp_") as workdir:
        system = ssp.load_ssp(archive, Path(workdir))
        parameters.resolve_parameters(system, parameter_set, list(overrides))
        api.experiment_settings(system, **settings)
        found = []
        for name, component in system.components.items():
            description = read_model_description(str(component.fmu_path))
            if any(v.name == "law" and v.causality == "parameter" and v.type == "Integer"
                   for v in description.modelVariables):
                found.append(name)
    if len(found) != 1:
        what = "no component has" if not found else f"{len(found)} components have"
        raise OrchestratorError(f"{what} an Integer parameter 'law' (a guidance FMU): compare "
                                f"needs exactly one", file=archive, value=found or None)
    guidance = found[0]
    for override in overrides:
        if override.split("=", 1)[0].strip() == f"{guidance}.law":
            raise ParameterError("compare sets the law itself: use --laws", element="--set",
                                 value=override)
    return guidance


def downsampled(columns: dict, names: dict) -> dict:
    """A few thousand samples of the columns the figures use ({key: variable})."""
    t = columns.get("time")
    if t is None or len(t) == 0:
        return {}
    every = max(1, int(np.ceil(len(t) / MAX_SERIES_POINTS)))
    out = {"time": t[::every].tolist()}
    for key, (variable, preferred) in names.items():
        column = results.find_column(columns, variable, preferred)
        if column is not None:
            out[key] = columns[column][::every].tolist()
    return out


SERIES = {"x": ("x", ("vehicle",)), "y": ("y", ("vehicle",)), "x_p": ("x_p", ("guidance",)),
          "y_p": ("y_p", ("guidance",)), "x_e": ("x_e", ("guidance",)),
          "y_e": ("y_e", ("guidance",)), "tau_N": ("tau_N", ("autopilot",))}


def yaw_rate_std_settled(columns: dict, settling_time: float) -> float | None:
    """Standard deviation of the yaw rate after the settling time [deg/s]: 0 in a steady turn,
    large when the heading keeps oscillating."""
    t, name = columns.get("time"), results.find_column(columns, "r", ("vehicle",))
    if t is None or len(t) == 0 or name is None:
        return None
    settled = t >= t[0] + settling_time
    return float(np.degrees(np.std(columns[name][settled]))) if settled.any() else None


def execute(run: LawRun) -> dict:
    """Run one law (in a worker process of its own); its summary, measures and series."""
    outcome = {"law": run.law, "folder": run.folder}
    folder = Path(run.folder)
    # Ctrl-C reaches the workers too: as in `simulate`, it asks the master to stop between
    # steps, never inside an FMU's code (in a pythonfmu FMU that would be a Fatal error)
    stop_request = workers.stop_request()
    try:
        done = api.simulate(run.archive, run.parameter_set, stop_time=run.stop_time,
                            step_size=run.step_size, algorithm=run.algorithm,
                            overrides=list(run.overrides), output_dir=folder,
                            make_plots=run.plots, settling_time=run.settling_time,
                            log=lambda _message: None, stop_request=stop_request)
        columns = done.columns
        outcome["summary"] = done.summary
    except (SimulationError, InitializationRefused) as error:
        outcome["error"] = str(error)
        outcome["exit_code"] = error.exit_code
        partial = folder / results.INCOMPLETE_NAME
        columns = results.read_csv(partial) if partial.exists() else {}
        summary_path = folder / "summary.json"   # the failed run's, written by simulate
        if summary_path.exists():
            outcome["summary"] = json.loads(summary_path.read_text())
    outcome["r_std_settled_deg_s"] = yaw_rate_std_settled(columns, run.settling_time)
    outcome["series"] = downsampled(columns, SERIES)
    return outcome


def run_in_workers(runs: list[LawRun], workers: int, log) -> tuple[dict[str, dict], bool]:
    """Each law's outcome (run_each), and whether Ctrl-C interrupted the runs; a law
    that did not report is marked interrupted."""
    def status(outcome):
        state = "FAILED" if "error" in outcome else "done"
        return f": {state} ({outcome.get('summary', {}).get('wall_time_s', float('nan')):.1f} s)"

    outcomes, interrupted = run_each(execute, runs, workers, label=lambda run: run.law,
                                     status=status, log=log)
    return {run.law: outcome if outcome is not None else
            {"law": run.law, "folder": run.folder, "exit_code": 130,
             "error": "interrupted before it reported", "series": {}}
            for run, outcome in zip(runs, outcomes)}, interrupted


def compare(ssp_path, laws, *, parameter_set=None, overrides=(), output_dir,
            stop_time=None, step_size=None, algorithm="gauss-seidel",
            settling_time=api.DEFAULT_SETTLING_TIME, workers=2, plots=False, log=print) -> dict:
    """Run `laws` on the archive; write the comparison into `output_dir`; return its numbers.
    If a law's run failed, raises after writing everything: SimulationError (exit 3),
    InitializationRefused (exit 2: the FMU refused the values) or RunInterrupted (exit 130)."""
    archive = api.ensure_built(Path(ssp_path), log=log)   # once, before the workers start
    guidance = guidance_component(archive, parameter_set, overrides, {
        "stop_time": stop_time, "step_size": step_size, "algorithm": algorithm})
    folder = Path(output_dir)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OrchestratorError(f"cannot create the output folder: {error}", file=folder) \
            from None
    runs = [LawRun(law, str(archive), parameter_set,
                   (*overrides, f"{guidance}.law={LAW_CODES[law]}"), str(folder / law),
                   stop_time, step_size, algorithm, settling_time, plots) for law in laws]
    outcomes, interrupted = run_in_workers(runs, workers, log)
    report = {"ssp": str(archive), "guidance": guidance, "parameter_set": parameter_set,
              "overrides": list(overrides), "algorithm": algorithm,
              "settling_time_s": settling_time,
              "laws": {law: {k: v for k, v in outcomes[law].items() if k != "series"}
                       for law in laws}}
    figures = write_figures({law: outcomes[law]["series"] for law in laws}, folder)
    (folder / "compare.json").write_text(json.dumps(report, indent=2) + "\n")
    (folder / "compare.md").write_text(markdown(report, figures))
    failed = [law for law in laws if "error" in outcomes[law]]
    codes = {outcomes[law]["exit_code"] for law in failed}
    text = "; ".join(f"{law}: {outcomes[law]['error']}" for law in failed)
    if interrupted or 130 in codes:
        raise RunInterrupted(f"interrupted: {len(laws) - len(failed)} of {len(laws)} runs "
                             f"complete, the comparison is written with what every run "
                             f"computed{': ' + text if text else ''}", file=folder / "compare.md")
    if failed:
        cls = InitializationRefused if codes == {2} else SimulationError
        raise cls(f"{len(failed)} of {len(laws)} runs failed (the comparison is written with "
                  f"what they computed): {text}", file=folder / "compare.md")
    return report


# ----------------------------------------------------------------------------------------------
# Table and figures
# ----------------------------------------------------------------------------------------------

COLUMNS = (("MAE x_e [m]", "mae_x_e_m", 4), ("MAE y_e [m]", "mae_y_e_m", 4),
           ("MAE y_e settled [m]", "mae_y_e_settled_m", 4),
           ("max abs(y_e) settled [m]", "max_abs_y_e_settled_m", 3),
           ("mean abs(tau_N) [N.m]", "mean_abs_tau_N_Nm", 1))


def table_rows(report: dict) -> list[list[str]]:
    rows = []
    for law, entry in report["laws"].items():
        summary = entry.get("summary", {})
        cells = [law.upper(), "yes" if "error" not in entry else "NO"]
        for _title, key, digits in COLUMNS:
            value = summary.get(key)
            cells.append("-" if value is None else f"{value:.{digits}f}")
        r_std = entry.get("r_std_settled_deg_s")
        cells.append("-" if r_std is None else f"{r_std:.2f}")
        cells.append(f"{summary.get('simulated_time_s', 0.0):g}")
        rows.append(cells)
    return rows


def header(report: dict) -> list[str]:
    return ["law", "complete", *(title for title, _k, _d in COLUMNS),
            "std r settled [deg/s]", "simulated [s]"]


def format_table(report: dict) -> str:
    """The comparison as aligned text for the terminal."""
    rows = [header(report), *table_rows(report)]
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    return "\n".join("  " + "  ".join(cell.rjust(width) for cell, width in zip(row, widths))
                     for row in rows)


def markdown(report: dict, figures: list[str]) -> str:
    parameter_set = report["parameter_set"] or "(each component's first)"
    lines = ["# Guidance laws compared", "",
             f"`{report['ssp']}`, parameter set {parameter_set}, "
             f"overrides {', '.join(report['overrides']) or '(none)'}, {report['algorithm']}; "
             f"the guidance component is `{report['guidance']}`. Settled = after "
             f"{report['settling_time_s']:g} s. MAE = mean of the absolute error over all "
             "samples (the paper's measure).", ""]
    head = header(report)
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(row) + " |" for row in table_rows(report)]
    for law, entry in report["laws"].items():
        if "error" in entry:
            lines += ["", f"**{law.upper()} failed:** {entry['error']}"]
    lines += [""] + [f"![{name}]({name})" for name in figures] + [""]
    return "\n".join(lines)


def write_figures(series: dict, folder: Path) -> list[str]:
    from . import plots  # matplotlib only when plotting (plots sets the Agg backend)
    plt = plots.plt
    written = []
    drawn = {law: s for law, s in series.items() if s.get("time")}
    if not drawn:
        return written

    fig, ax = plt.subplots(figsize=(7, 6.5))
    first = next(iter(drawn.values()))
    if "x_p" in first and "y_p" in first:
        ax.plot(first["y_p"], first["x_p"], "k--", lw=1, label=f"path ({next(iter(drawn))})")
    for law, s in drawn.items():
        if "x" in s and "y" in s:
            ax.plot(s["y"], s["x"], lw=1.2, label=law.upper())
    plots.plan_view(ax)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title("Trajectories (NED, seen from above)")
    written.append(_save(fig, folder, "compare_trajectories.png", plt))

    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for law, s in drawn.items():
        for ax, key in zip(axes, ("y_e", "x_e")):
            if key in s:
                ax.plot(s["time"], s[key], lw=1, label=law.upper())
    for ax, key in zip(axes, ("cross-track y_e [m]", "along-track x_e [m]")):
        ax.set_ylabel(key)
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="best", fontsize=8, ncol=len(drawn))
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title("Path-following errors")
    written.append(_save(fig, folder, "compare_errors.png", plt))

    if any("tau_N" in s for s in drawn.values()):
        fig, ax = plt.subplots(figsize=(9, 3.8))
        for law, s in drawn.items():
            if "tau_N" in s:
                ax.plot(s["time"], s["tau_N"], lw=0.8, label=law.upper())
        ax.set_xlabel("time [s]")
        ax.set_ylabel("tau_N [N.m]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8, ncol=len(drawn))
        ax.set_title("Yaw moment")
        written.append(_save(fig, folder, "compare_control.png", plt))
    return written


def _save(fig, folder: Path, name: str, plt) -> str:
    fig.tight_layout()
    fig.savefig(folder / name, dpi=110)
    plt.close(fig)
    return name


# ----------------------------------------------------------------------------------------------
# Command line
# ----------------------------------------------------------------------------------------------

def cmd_compare(args) -> int:
    log = args.log
    if args.workers < 1:
        raise ParameterError("must be >= 1", element="--workers", value=args.workers)
    laws = parse_laws(args.laws)
    folder = args.output or str(api.default_output_dir(Path(args.ssp), args.parameter_set)) \
        + "-compare"
    log(f"comparing {', '.join(laws)} on {args.ssp} ({args.workers} worker processes)")
    try:
        report = compare(args.ssp, laws, parameter_set=args.parameter_set,
                         overrides=args.set or [], output_dir=folder,
                         stop_time=args.stop_time, step_size=args.step_size,
                         algorithm=args.algorithm, settling_time=args.settling_time,
                         workers=args.workers, plots=args.plots, log=log)
    except (SimulationError, InitializationRefused):   # RunInterrupted included
        report_path = Path(folder) / "compare.json"
        if report_path.exists():
            print(format_table(json.loads(report_path.read_text())))
        raise
    print(format_table(report))
    print(f"  comparison: {Path(folder) / 'compare.md'}")
    return 0


def add_parser(subparsers) -> None:
    """Register `orchestrator compare` on the CLI's subparsers."""
    p = subparsers.add_parser("compare", help="run one system under several guidance laws "
                              "and compare them (table, figures)")
    p.add_argument("ssp", help="the .ssp archive (built first if missing or out of date)")
    p.add_argument("--laws", default=",".join(LAW_CODES),
                   help=f"comma-separated laws (default: {','.join(LAW_CODES)})")
    p.add_argument("-p", "--parameter-set", help="named parameter set, the same for every law "
                   "(default: each component's first set)")
    p.add_argument("--set", action="append", metavar="COMPONENT.VARIABLE=VALUE",
                   help="override one parameter for every law (repeatable), e.g. a path or a "
                   "current: --set vehicle.current_speed=0.2")
    p.add_argument("--stop-time", type=float, help="stop time [s] (default: the SSD's)")
    p.add_argument("--step-size", type=float, help="communication step [s] (default: the SSD's)")
    p.add_argument("--algorithm", choices=master.ALGORITHMS, default="gauss-seidel",
                   help="master algorithm (default: gauss-seidel)")
    p.add_argument("--settling-time", type=float, default=api.DEFAULT_SETTLING_TIME,
                   help="time [s] after which the settled MAE is measured (default: 50)")
    p.add_argument("-o", "--output", help="output folder (default: results/<ssp>[-<set>]-compare)")
    p.add_argument("--workers", type=int, default=2, help="parallel worker processes (default 2)")
    p.add_argument("--plots", action="store_true", help="also write each run's own plots")
    p.set_defaults(func=cmd_compare)
