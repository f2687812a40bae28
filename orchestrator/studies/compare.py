"""`orchestrator compare`: one system, several guidance laws, side by side.

Every law runs the same SSP archive with the same parameter set, overrides and experiment; only
the guidance's `law` parameter differs (each law reads its own gains, `l_alos`, `sigma_ilos`,
`k_eso`, `r_td`, `h_td`, from the set). The guidance component is the one whose FMU declares an
Integer parameter `law`; the laws and their codes are the ones that parameter's description
lists (guidance_laws.law_codes; for guidance.fmu: los, alos, ilos, elos, ielos).

Output folder: one sub-folder per law with that run's results.csv and summary.json (as
`simulate` writes them), then compare.md (table and figures), compare.json (every number) and
the figures compare_trajectories.png, compare_errors.png, compare_control.png, and
compare.html (the table and interactive charts on one self-contained page). A law whose run
fails is reported as such with what it computed, and the others still run.
"""
import json
from pathlib import Path
from typing import NamedTuple

from ..core import campaign, checks, parameters, results, ssp
from ..core.campaign_worker import TaskContext
from ..core.modeldescription import model_description
from ..core.run import experiment_settings
from ..core.run_options import RunOptions
from ..core.scratch import scratch_folder
from . import html_report, measures
from .guidance_laws import law_codes, law_parameter
from .run import DEFAULT_SETTLING_TIME, ensure_built, simulate
from .tables import aligned_text, markdown_table
from ..core.errors import (InitializationRefused, OrchestratorError, ParameterError, RunInterrupted,
                     SimulationError)

MAX_SERIES_POINTS = 3000   # per law, for the figures


class Guidance(NamedTuple):
    """The system's guidance component and the laws its FMU declares (name -> `law` code)."""
    component: str
    law_codes: dict[str, int]


def parse_laws(text: str) -> list[str]:
    """'los,ielos' -> ['los', 'ielos']; an empty or repeated name is refused (unknown names by
    `check_laws`, once the guidance FMU's laws are known)."""
    laws = [name.strip().lower() for name in text.split(",") if name.strip()]
    if not laws:
        raise ParameterError("no guidance law named", element="--laws", value=text)
    if len(set(laws)) != len(laws):
        raise ParameterError("a law is named twice", element="--laws", value=text)
    return laws


def check_laws(laws: list[str], codes: dict[str, int]) -> None:
    """Refuse the laws the guidance FMU does not declare."""
    unknown = [name for name in laws if name not in codes]
    if unknown:
        raise ParameterError(f"unknown guidance law(s) {', '.join(unknown)}: "
                             f"choose from {', '.join(codes)}", element="--laws",
                             value=",".join(laws))


def guidance_component(archive: Path, parameter_set, overrides, settings: dict,
                       log=print) -> Guidance:
    """The component whose FMU has an Integer parameter `law`, with its law codes. The set, the
    overrides, the system and the experiment settings are checked here, once, so that bad input
    stops before any run and the warnings are said once, not once per law."""
    with scratch_folder("ssp") as workdir:
        system = ssp.load_ssp(archive, Path(workdir), case=parameter_set)
        values = parameters.resolve_parameters(system, parameter_set, list(overrides))
        findings = checks.check_system(system, values)
        for warning in findings.warnings:
            log(f"warning: {warning}")
        for note in findings.notes:
            log(f"note: {note}")
        experiment_settings(system, **settings)
        found = [name for name, component in system.components.items()
                 if law_parameter(model_description(component.fmu_path)) is not None]
        if len(found) == 1:
            component = system.components[found[0]]
            codes = law_codes(component.fmu_path, label=f"{archive}: {component.source}")
    if len(found) != 1:
        what = "no component has" if not found else f"{len(found)} components have"
        raise OrchestratorError(f"{what} an Integer parameter 'law' (a guidance FMU): compare "
                                f"needs exactly one", file=archive, value=found or None)
    for override in overrides:
        if override.split("=", 1)[0].strip() == f"{found[0]}.law":
            raise ParameterError("compare sets the law itself: use --laws", element="--set",
                                 value=override)
    return Guidance(found[0], codes)


SERIES = {key: measures.Column(key, component) for key, component in (
    ("x", "vehicle"), ("y", "vehicle"), ("x_p", "guidance"), ("y_p", "guidance"),
    ("x_e", "guidance"), ("y_e", "guidance"), ("tau_N", "autopilot"))}


def execute(context: TaskContext) -> dict:
    """Run one law (a task of the campaign, in a worker process): its summary, measures and
    series; its results.csv and summary.json in the law's folder."""
    run = context.settings
    outcome = {"law": run["law"], "folder": context.outputs["folder"]}
    try:
        with context.output_folder(context.outputs["folder"]) as folder:
            done = simulate(context.archive, options=RunOptions.from_settings(run),
                            output_dir=folder,
                            make_plots=run["plots"], settling_time=run["settling_time"],
                            log=lambda _message: None, stop_request=context.stop_request)
    except (SimulationError, InitializationRefused) as error:   # RunInterrupted included
        outcome["error"] = str(error)
        outcome["exit_code"] = error.exit_code
        outcome["status"] = campaign.INTERRUPTED if error.exit_code == 130 else campaign.FAILED
        done = error.results   # what the run computed up to the failure (None: no run)
    columns = {} if done is None else done.columns
    if done is not None:
        outcome["summary"] = done.summary
    outcome["r_std_settled_deg_s"] = measures.yaw_rate_std_deg_s(
        columns, measures.after_settling(run["settling_time"]))
    outcome["series"] = measures.downsampled(
        columns, SERIES, measures.stride_for_points(columns, MAX_SERIES_POINTS))
    return outcome


def outcomes_of(rows: list[dict], plan: list[campaign.PlannedRun]) -> dict[str, dict]:
    """Each law's outcome from its campaign row; a law that did not report is marked
    interrupted (exit code 130: cancelled, or stopped before it reported) or failed (exit code
    3: its worker process died)."""
    outcomes = {}
    for row, run in zip(rows, plan):
        outcome = {key: value for key, value in row.items() if key not in ("key", "status")}
        if "law" not in outcome:   # never reported: the engine's row only
            outcome.update(law=run.settings["law"], folder=run.outputs["folder"], series={},
                           exit_code=130 if row["status"] == campaign.INTERRUPTED else
                           SimulationError.exit_code)
        outcomes[run.settings["law"]] = outcome
    return outcomes


def law_plan(archive: Path, laws, guidance: Guidance, folder: Path, *, parameter_set, overrides,
             stop_time, step_size, algorithm, settling_time, plots) -> list:
    """One campaign run per law: only the law differs."""
    return [campaign.PlannedRun(law, archive, {
        "law": law, "parameter_set": parameter_set,
        "overrides": [*overrides, f"{guidance.component}.law={guidance.law_codes[law]}"],
        "stop_time": stop_time, "step_size": step_size, "algorithm": algorithm,
        "settling_time": settling_time, "plots": plots}, outputs={"folder": str(folder / law)},
        outputs_present=lambda _key, law=law: (folder / law / results.SUMMARY_NAME).is_file())
        for law in laws]


def compare(ssp_path, laws=None, *, parameter_set=None, overrides=(), output_dir,
            stop_time=None, step_size=None, algorithm="gauss-seidel",
            settling_time=DEFAULT_SETTLING_TIME, workers=2, plots=False, log=print,
            project=None, scheduler=None) -> dict:
    """Run `laws` (names; None: every law the guidance FMU declares) on the archive; write the
    comparison into `output_dir`; return its numbers.
    If a law's run failed, raises after writing everything: SimulationError (exit 3),
    InitializationRefused (exit 2: the FMU refused the values) or RunInterrupted (exit 130)."""
    cluster = campaign.Cluster(workers, scheduler)
    cluster.check()
    measures.check_settling_time(settling_time)
    archive = ensure_built(Path(ssp_path), project, log=log)   # once, before the workers
    guidance = guidance_component(archive, parameter_set, overrides, {
        "stop_time": stop_time, "step_size": step_size, "algorithm": algorithm}, log=log)
    laws = list(guidance.law_codes) if laws is None else list(laws)
    check_laws(laws, guidance.law_codes)
    folder = results.make_output_folder(output_dir)
    log(f"comparing {', '.join(laws)} on {ssp_path} "
        f"({scheduler or f'{workers} local worker processes'})")
    runs = law_plan(archive, laws, guidance, folder, parameter_set=parameter_set,
                    overrides=overrides, stop_time=stop_time, step_size=step_size,
                    algorithm=algorithm, settling_time=settling_time, plots=plots)
    with campaign.campaign_folder(folder):
        result = campaign.run_campaign(runs, execute, cluster=cluster, log=log,
                                       store=campaign.Store.of_campaign(folder))
        campaign.remove_stale_runs(folder, laws)   # an earlier comparison's other laws
        return _written(result, runs, folder, ssp_path, archive, guidance, laws, {
            "parameter_set": parameter_set, "overrides": list(overrides),
            "algorithm": algorithm, "settling_time_s": settling_time})


def _written(result, runs, folder: Path, ssp_path, archive: Path, guidance, laws,
             options: dict) -> dict:
    """The comparison of the campaign's `result` written into `folder` (its report, with
    `options`, the comparison's settings); the error it ends with raised after writing
    everything (see compare)."""
    outcomes, interrupted = outcomes_of(result.rows, runs), result.interrupted
    report = {"ssp": str(archive), "guidance": guidance.component, **options,
              "laws": {law: {k: v for k, v in outcomes[law].items() if k != "series"}
                       for law in laws}}
    series = {law: outcomes[law]["series"] for law in laws}
    figures = write_figures(series, folder)
    campaign.remove_stale_files(folder, "compare_*.png", figures)
    results.write_text_whole(folder / "compare.json", json.dumps(report, indent=2) + "\n")
    results.write_text_whole(folder / "compare.md", markdown(report, figures))
    html_report.write_page(folder, "compare.html", html_report.render_comparison(
        header(report), table_rows(report), series, f"Guidance laws compared: {ssp_path}"))
    failed = [law for law in laws if "error" in outcomes[law]]
    codes = {outcomes[law]["exit_code"] for law in failed}
    text = "; ".join(f"{law}: {outcomes[law]['error']}" for law in failed)
    failure = result.lost_error(folder / "compare.md")
    if failure is not None:
        pass
    elif interrupted or 130 in codes:
        failure = RunInterrupted(f"interrupted: {len(laws) - len(failed)} of {len(laws)} runs "
                                 f"complete, the comparison is written with what every run "
                                 f"computed{': ' + text if text else ''}",
                                 file=folder / "compare.md")
    elif failed:
        cls = InitializationRefused if codes == {2} else SimulationError
        failure = cls(f"{len(failed)} of {len(laws)} runs failed (the comparison is written "
                      f"with what they computed): {text}", file=folder / "compare.md")
    if failure is not None:
        failure.comparison = report   # what the runs computed, for the caller's table
        raise failure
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
        oscillating = summary.get("oscillating")
        cells.append("-" if oscillating is None else
                     f"{'YES' if oscillating else 'no'} ({summary['oscillation_deg_s']:.2f})")
        cells.append(f"{summary.get('simulated_time_s', 0.0):g}")
        rows.append(cells)
    return rows


def header(report: dict) -> list[str]:
    return ["law", "complete", *(title for title, _k, _d in COLUMNS),
            "std r settled [deg/s]", "oscillating (std r - alpha', detrended [deg/s])",
            "simulated [s]"]


def format_table(report: dict) -> str:
    """The comparison as aligned text for the terminal."""
    return aligned_text([header(report), *table_rows(report)])


def markdown(report: dict, figures: list[str]) -> str:
    parameter_set = report["parameter_set"] or "(each component's first)"
    lines = ["# Guidance laws compared", "",
             f"`{report['ssp']}`, parameter set {parameter_set}, "
             f"overrides {', '.join(report['overrides']) or '(none)'}, {report['algorithm']}; "
             f"the guidance component is `{report['guidance']}`. Settled = after "
             f"{report['settling_time_s']:g} s. MAE = mean of the absolute error over all "
             "samples (the paper's measure). Oscillating: the standard deviation of r - "
             f"d(alpha)/dt over the last {measures.OSCILLATION_WINDOW_S:g} s, less its "
             f"quadratic trend, is above "
             f"{measures.OSCILLATION_THRESHOLD_DEG_S:g} deg/s, a sustained oscillation (see "
             "`orchestrator stability`).", ""]
    lines += markdown_table(header(report), table_rows(report))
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
    with results.replaced_whole(folder / name) as partial:
        fig.savefig(partial, dpi=110)
    plt.close(fig)
    return name
