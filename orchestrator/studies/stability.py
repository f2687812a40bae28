"""`orchestrator stability`: a map of the closed loop's stability, computed through the FMUs.

For each point of a grid of parameter values (`--grid COMPONENT.VARIABLE=v1,v2,...`, one or two
axes) the system runs twice as the SSP wires it (its plant, its autopilot: any FMUs), the second
time with one parameter moved by a small amount (`--perturb`, default the plant's initial east
position `vehicle.y0` by 1e-7 m). While the two runs stay close, their difference in an observed
output (`--observe`, default the guidance's cross-track error `y_e`) is a sum of the modes of
the loop linearised about the first run; `mode_fit` fits them and reports the dominant one:
its growth rate [1/s] and period [s]. Nothing here knows the plant: the perturbed parameter and
the observed output are names.

Where it cannot decide, it says so: the difference leaves the linear range before enough of it
is seen; it is no sum of exponentials over the window (not linear); the first run itself is not
steady over the window (a limit cycle from the start: the difference then measures the cycle's
own Floquet modes, not the stability of path following); or the growth rate changes the
difference by less than 10 % over the window.

With `--demand-limit OUTPUT=EXPRESSION` and `--demand-start COMPONENT.VARIABLE=VALUE` each point
runs a third time, started with that known error, and the map says whether the actuators can make
the correction linearly: the peak |OUTPUT| over that run (a demand before saturation, e.g. the
autopilot's tau_N_demand) against a limit computed from the run's own parameters (EXPRESSION a
product of numbers and component.variable names, e.g. 2*autopilot.arm_y*autopilot.T_max_h). The
peak demand, not the share of time saturated, is the measure: it is a continuous number on both
sides of the limit (the share is 0 everywhere inside it, so it has no boundary to interpolate),
and below the limit no actuator saturates, so the linear map describes the whole correction.

Output folder: stability.json (every point), stability.md (the table) and stability.png (the
heat map of the growth rate, the boundary growth = 0 drawn, the demand limit drawn where it is
checked, the `--mark` parameter sets shown where their values put them). The per-point
computation is the plain function `measure_point(StabilityPoint) -> dict`, each point a run
of a campaign (core/campaign.py, the engine of `sweep`: local worker processes or a Dask
cluster, resumable from the output folder's `.campaign/`).
"""
import dataclasses
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..core import campaign, campaign_spec, parameters, results, ssp
from ..core.campaign_worker import TaskContext
from ..core.errors import OrchestratorError, ParameterError, RunInterrupted
from ..core.master import is_finite_number
from ..core.modeldescription import model_description
from ..core.run import experiment_settings, run_archive
from ..core.run_options import RunOptions
from ..core.scratch import scratch_folder
from .mode_fit import fit_dominant_mode
from .run import ensure_built
from .tables import aligned_text, markdown_table

DEFAULT_PERTURBATION = "vehicle.y0=1e-7"   # m: far below any nonlinearity of the loop
DEFAULT_OBSERVED = "y_e"                   # the guidance's cross-track error [m]
DEFAULT_FIT_FROM_S = 5.0    # s: the fast modes (heading loop, TD) have decayed by then
LINEAR_GROWTH = 1e4         # the difference is taken as linear up to this times its start
ROUNDING_FLOOR = 1e-7       # ... and as rounding below this times its start
STEADY_SHARE = 1.0          # the base run's std over the window, in units of the linear limit
MARGINAL_CHANGE = 0.1       # |growth| x window below this: the window cannot tell the sign


class GridAxis(NamedTuple):
    """One axis of the map: a parameter `component.variable` and its values."""
    name: str
    values: tuple


class DemandCheck(NamedTuple):
    """The check of a demand against its actuators' limit (module docstring): the peak |output|
    of a run started with `start` (overrides), against factor x the product of `parameters`."""
    output: str            # an output variable, e.g. tau_N_demand
    factor: float          # the numbers of the limit's expression, multiplied
    parameters: tuple      # its component.variable names
    expression: str        # as given, for the report
    start: tuple           # the third run's overrides: the known initial error


def parse_demand_check(limit: str, start) -> DemandCheck:
    """'tau_N_demand=2*autopilot.arm_y*autopilot.T_max_h' and ('vehicle.y0=1',) -> DemandCheck."""
    output, _, expression = limit.partition("=")
    output, factor, names = output.strip(), 1.0, []
    for term in (t.strip() for t in expression.split("*")):
        try:
            factor *= float(term)
        except ValueError:
            if "." not in term:
                raise ParameterError("must read OUTPUT=EXPRESSION, the expression a product of "
                                     "numbers and component.variable parameters",
                                     element="--demand-limit", value=limit) from None
            names.append(term)
    if not output or "." in output or not names or not math.isfinite(factor) or factor <= 0:
        raise ParameterError("must read OUTPUT=EXPRESSION (an output name, then a positive "
                             "product of numbers and at least one component.variable "
                             "parameter)", element="--demand-limit", value=limit)
    start = tuple(start or ())
    if not start:
        raise ParameterError("a demand check needs the known error its run starts with",
                             element="--demand-start", value="(none)")
    return DemandCheck(output, factor, tuple(names), expression.strip(), start)


@dataclass(frozen=True)
class StabilityPoint:
    """One point of the map: everything its two runs need (picklable)."""
    label: str
    archive: str
    parameter_set: str | None
    overrides: tuple           # the map's --set values, then this point's grid values
    perturbed: str             # component.variable moved in the second run
    perturbed_base: float      # its value in the first run
    perturbation: float        # how far it is moved
    observed: str              # the output variable whose difference is fitted
    stop_time: float | None
    step_size: float | None
    algorithm: str
    fit_from_s: float
    coordinates: tuple = ()    # the point's values of the map's axes
    demand_output: str | None = None   # the demand checked (None: no third run)
    demand_start: tuple = ()           # the third run's overrides (its known initial error)
    demand_limit: float | None = None  # the limit [the output's unit], from this point's values


def parse_grid(text: str) -> GridAxis:
    """An axis in the grammar of every campaign's --grid (core/campaign_spec.parse_grid:
    V1,V2,..., a:b:n or a:b:n:log), its values as numbers: 'guidance.k_eso=0.1,0.2' or
    'guidance.k_eso=0.1:0.2:2' -> GridAxis('guidance.k_eso', (0.1, 0.2))."""
    axis = campaign_spec.parse_grid(text)
    try:
        numbers = tuple(float(value) for value in axis.values)
    except ValueError:
        raise ParameterError("a map's values must be numbers", element="--grid",
                             value=text) from None
    if not all(math.isfinite(v) for v in numbers):
        raise ParameterError("a map's values must be finite", element="--grid", value=text)
    return GridAxis(axis.name, numbers)


def parse_perturbation(text: str) -> tuple[str, float]:
    """'vehicle.y0=1e-7' -> ('vehicle.y0', 1e-7)."""
    name, _, size = text.partition("=")
    try:
        delta = float(size)
    except ValueError:
        delta = math.nan
    if "." not in name or not math.isfinite(delta) or delta == 0.0:
        raise ParameterError("must read component.variable=size, size a finite non-zero number",
                             element="--perturb", value=text)
    return name.strip(), delta


def _numeric_parameter(system, name: str, what: str):
    """The FMU variable (a modeldescription.ModelVariable) of a Real or Integer parameter
    `component.variable`."""
    component = parameters.component_for(name, system.components)
    found = None
    if component is not None:
        variable = name[len(component) + 1:]
        found = next((v for v in model_description(system.components[component].fmu_path)
                      .modelVariables if v.name == variable and v.causality == "parameter"
                      and v.type in ("Real", "Integer")), None)
    if found is None:
        raise ParameterError("is no Real or Integer parameter of a component of the system",
                             element=what,
                             value=name, file=system.archive)
    return component, found


def resolved_value(system, values, name: str, what: str) -> float:
    """The value `component.variable` gets in a run: the last of the resolved values that sets
    it, else the FMU's start value."""
    component, variable = _numeric_parameter(system, name, what)
    chosen = [v for v in values if v.component == component and v.variable == variable.name]
    if chosen:
        return float(parameters.coerce_value(chosen[-1], variable))
    return float(variable.start)


class MapPlan(NamedTuple):
    points: list          # StabilityPoint of the grid, in row-major order of the axes
    marks: list           # StabilityPoint of each --mark parameter set


def _check_output(system, name: str) -> None:
    """Refuse an output name no component of the system has."""
    for component in system.components.values():
        if any(v.name == name and v.causality == "output"
               for v in model_description(component.fmu_path).modelVariables):
            return
    raise ParameterError("no component of the system has this output",
                         element="--demand-limit", value=name, file=system.archive)


def _demand_fields(system, demand: DemandCheck | None, values) -> dict:
    """A point's demand check: its output, start and the limit its own values give."""
    if demand is None:
        return {}
    limit = demand.factor * math.prod(resolved_value(system, values, name, "--demand-limit")
                                      for name in demand.parameters)
    if not limit > 0.0:
        raise ParameterError(f"the limit {demand.expression} is {limit:g}: it must be > 0",
                             element="--demand-limit", value=demand.expression,
                             file=system.archive)
    return {"demand_output": demand.output, "demand_start": demand.start,
            "demand_limit": limit}


def plan(archive: Path, axes: list[GridAxis], *, parameter_set, overrides, marks,
         perturbation: str, observed: str, settings: dict, fit_from_s: float,
         demand: DemandCheck | None = None) -> MapPlan:
    """The points of the map and of the marked sets, every name and value checked first (bad
    input stops before any run)."""
    perturbed, delta = parse_perturbation(perturbation)
    with scratch_folder("ssp") as workdir:
        cases: dict = {}

        def system_of(case):
            """The system as a run of `case` reads it: the archive's `<case>.ssd` if it has
            one (one SSD per case holds that case's bindings only)."""
            if case not in cases:
                cases[case] = ssp.load_ssp(archive, Path(workdir) / f"case{len(cases)}",
                                           case=case)
            return cases[case]

        system = system_of(parameter_set)
        experiment_settings(system, **settings)
        texts = {}   # an axis value as an override's text: Integer axes take integers
        for axis in axes:
            integer = _numeric_parameter(system, axis.name, "--grid")[1].type == "Integer"
            if integer and any(v != int(v) for v in axis.values):
                raise ParameterError("an Integer parameter takes integer values",
                                     element="--grid", value=axis.name)
            texts[axis.name] = (lambda v: str(int(v))) if integer else repr
        base = dict(archive=str(archive), perturbed=perturbed, perturbation=delta,
                    observed=observed, fit_from_s=fit_from_s, **settings)
        if demand is not None:
            _check_output(system, demand.output)
            parameters.resolve_parameters(system, parameter_set, [*overrides, *demand.start])

        def point(label, set_name, extra, coordinates=None):
            own = system_of(set_name)
            run_overrides = (*overrides, *extra)
            values = parameters.resolve_parameters(own, set_name, list(run_overrides))
            if coordinates is None:
                coordinates = tuple(resolved_value(own, values, a.name, "--grid")
                                    for a in axes)
            if _numeric_parameter(own, perturbed, "--perturb")[1].type != "Real":
                raise ParameterError("must be a Real parameter (it is moved by a small amount)",
                                     element="--perturb", value=perturbed)
            demand_values = values if demand is None else parameters.resolve_parameters(
                own, set_name, [*run_overrides, *demand.start])
            return StabilityPoint(label=label, parameter_set=set_name, overrides=run_overrides,
                                  perturbed_base=resolved_value(own, values, perturbed,
                                                                "--perturb"),
                                  coordinates=coordinates, **base,
                                  **_demand_fields(own, demand, demand_values))

        grid = [point(" ".join(f"{a.name}={v:g}" for a, v in zip(axes, combo)), parameter_set,
                      tuple(f"{a.name}={texts[a.name](v)}" for a, v in zip(axes, combo)), combo)
                for combo in itertools.product(*(a.values for a in axes))]
        marked = [point(name, name, ()) for name in marks]
    return MapPlan(grid, marked)


def _observed(columns: dict, variable: str) -> np.ndarray:
    name = results.find_column(columns, variable, ("guidance",))
    if name is None:
        raise OrchestratorError("no component has this output", element="--observe",
                                value=variable)
    return columns[name]


def _run(point: StabilityPoint, overrides: tuple, folder: Path, stop_request) -> dict:
    options = RunOptions(parameter_set=point.parameter_set, stop_time=point.stop_time,
                         step_size=point.step_size, algorithm=point.algorithm,
                         overrides=overrides)
    return run_archive(point.archive, options, output_dir=folder, log=lambda _m: None,
                       stop_request=stop_request).columns


def execute(context: TaskContext) -> dict:
    """One point of the map (a task of the campaign, in a worker process)."""
    fields = dict(context.settings, archive=context.archive)
    fields["overrides"] = tuple(fields["overrides"])
    fields["coordinates"] = tuple(fields["coordinates"])
    fields["demand_start"] = tuple(fields["demand_start"])
    return measure_point(StabilityPoint(**fields), context.stop_request)


def measure_point(point: StabilityPoint, stop_request=None) -> dict:
    """The two runs of one point (in a scratch folder) and the dominant mode of their
    difference; a dict for stability.json."""
    outcome = {"label": point.label, "coordinates": list(point.coordinates),
               "parameter_set": point.parameter_set}
    moved = f"{point.perturbed}={point.perturbed_base + point.perturbation!r}"
    try:
        with scratch_folder("stability") as folder:
            first = _run(point, point.overrides, Path(folder) / "base", stop_request)
            second = _run(point, (*point.overrides, moved), Path(folder) / "perturbed",
                          stop_request)
            if point.demand_output is not None:
                third = _run(point, (*point.overrides, *point.demand_start),
                             Path(folder) / "demand", stop_request)
                outcome["demand"] = demand_measure(third, point)
    except OrchestratorError as error:
        if error.results is None:
            raise   # bad input: the whole map stops
        stopped = isinstance(error, RunInterrupted)
        return dict(outcome, verdict="interrupted" if stopped else "failed", note=str(error))
    return dict(outcome, **judge(first["time"], _observed(first, point.observed),
                                 _observed(second, point.observed), point.fit_from_s))


def demand_measure(columns: dict, point: StabilityPoint) -> dict:
    """The peak |demand| of the third run against the point's limit, when it peaks, and the
    share of the run's samples beyond the limit."""
    name = results.find_column(columns, point.demand_output)
    if name is None:
        raise OrchestratorError("the run recorded no such output", element="--demand-limit",
                                value=point.demand_output)
    magnitude = np.abs(columns[name])
    peak = int(np.argmax(magnitude))
    ratio = float(magnitude[peak]) / point.demand_limit
    return {"peak": float(magnitude[peak]), "at_s": float(columns["time"][peak]),
            "limit": point.demand_limit, "ratio": ratio, "within_limit": ratio <= 1.0,
            "share_beyond_limit": float(np.mean(magnitude > point.demand_limit))}


def judge(t, base, perturbed, fit_from_s) -> dict:
    """Verdict, growth rate, period and window of a base run's and a perturbed run's observed
    output (see the module docstring)."""
    deviation = perturbed - base
    start = float(np.max(np.abs(deviation[t <= fit_from_s])))
    if start == 0.0:
        return {"verdict": "undecided", "note": "the perturbation does not reach the observed "
                "output before the fit window"}
    limit = LINEAR_GROWTH * start
    fit = fit_dominant_mode(t, deviation, fit_from_s=fit_from_s, linear_limit=limit,
                            noise_floor=ROUNDING_FLOOR * start)
    out = {"growth_rate_1_s": fit.growth_rate_1_s, "period_s": fit.period_s,
           "window_s": fit.window_s, "modes": fit.modes,
           "relative_residual": fit.relative_residual}
    if fit.window_s is not None:
        inside = (t >= fit.window_s[0]) & (t <= fit.window_s[1])
        spread = float(np.std(base[inside]))
        if spread > STEADY_SHARE * limit:
            return dict(out, verdict="undecided", note=f"the base run is not steady over the "
                        f"window (std {spread:.3g} of the observed output): a limit cycle or "
                        f"transient from the start")
    if fit.undecided:
        return dict(out, verdict="undecided", note=fit.undecided)
    length = fit.window_s[1] - fit.window_s[0]
    if abs(fit.growth_rate_1_s) * length < MARGINAL_CHANGE:
        return dict(out, verdict="undecided", note=f"marginal: the mode changes by less than "
                    f"{MARGINAL_CHANGE:.0%} over the {length:.0f} s window")
    return dict(out, verdict="stable" if fit.growth_rate_1_s < 0.0 else "unstable", note="")


def _settings_of(point: StabilityPoint) -> dict:
    """The point as a campaign run's settings (JSON-able; the archive travels apart)."""
    fields = dataclasses.asdict(point)
    del fields["archive"]
    fields["overrides"], fields["coordinates"] = list(point.overrides), list(point.coordinates)
    return fields


def _outcome_of(row: dict, point: StabilityPoint) -> dict:
    """A campaign row as a point of stability.json: its own outcome, or why there is none."""
    if row.get("status") == campaign.COMPLETED and "verdict" in row:
        return {k: v for k, v in row.items() if k not in ("key", "status", "wall_time_s")}
    verdict = "interrupted" if row.get("status") == campaign.INTERRUPTED else "failed"
    return {"label": point.label, "coordinates": list(point.coordinates), "verdict": verdict,
            "note": row.get("error") or row.get("note") or "did not report"}


def _status(outcome: dict) -> str:
    rate = outcome.get("growth_rate_1_s")
    return f": {outcome['verdict']}" + ("" if rate is None else f" ({rate:+.4f} 1/s)")


def stability(ssp_path, axes: list[GridAxis], *, output_dir, parameter_set=None, overrides=(),
              marks=(), perturbation=DEFAULT_PERTURBATION, observed=DEFAULT_OBSERVED,
              stop_time=None, step_size=None, algorithm="gauss-seidel",
              fit_from_s=DEFAULT_FIT_FROM_S, workers=2, plots=True, log=print,
              project=None, scheduler=None, demand: DemandCheck | None = None) -> dict:
    """Compute the map; write stability.json, stability.md and (plots) stability.png into
    `output_dir`; return the report. The points run as a campaign on `workers` local
    processes or the Dask cluster at `scheduler`; with `demand` each point also checks a
    demand against its limit (a third run, module docstring)."""
    cluster = campaign.Cluster(workers, scheduler)
    cluster.check()
    if not (is_finite_number(fit_from_s) and fit_from_s >= 0):   # else every point fails
        raise ParameterError("the fit window's start must be a finite number of seconds "
                             ">= 0", element="--fit-from", value=fit_from_s)
    if not 1 <= len(axes) <= 2:
        raise ParameterError("the map takes one or two --grid axes", element="--grid",
                             value=len(axes))
    archive = ensure_built(Path(ssp_path), project, log=log)
    settings = {"stop_time": stop_time, "step_size": step_size, "algorithm": algorithm}
    layout = plan(archive, axes, parameter_set=parameter_set, overrides=tuple(overrides),
                  marks=tuple(marks), perturbation=perturbation, observed=observed,
                  settings=settings, fit_from_s=fit_from_s, demand=demand)
    folder = results.make_output_folder(output_dir)
    everything = layout.points + layout.marks
    log(f"stability map of {ssp_path}: {len(layout.points)} points and {len(layout.marks)} "
        f"marked sets, {'two' if demand is None else 'three'} runs each "
        f"({scheduler or f'{workers} local worker processes'})")
    plan_runs = [campaign.PlannedRun(point.label, archive, _settings_of(point))
                 for point in everything]
    with campaign.campaign_folder(folder):   # one campaign in it at a time
        result = campaign.run_campaign(plan_runs, execute, cluster=cluster, log=log,
                                       store=campaign.Store.of_campaign(folder))
        interrupted = result.interrupted
        outcomes = [_outcome_of(row, point) for row, point in zip(result.rows, everything)]
        for outcome in outcomes:
            log(f"  {outcome['label']}{_status(outcome)}")
        report = {"ssp": str(archive), "parameter_set": parameter_set,
                  "overrides": list(overrides), "perturbation": perturbation,
                  "observed": observed, "fit_from_s": fit_from_s, "algorithm": algorithm,
                  "axes": [{"name": a.name, "values": list(a.values)} for a in axes],
                  "points": outcomes[:len(layout.points)],
                  "marks": outcomes[len(layout.points):], "complete": not interrupted,
                  "demand_check": None if demand is None else {
                      "output": demand.output, "limit": demand.expression,
                      "start": list(demand.start),
                      "measure": "peak |output| over a run started with `start`, divided by the "
                                 "limit computed from the point's parameters; within the limit "
                                 "where the ratio is <= 1"}}
        results.write_text_whole(folder / "stability.json", json.dumps(report, indent=2) + "\n")
        figure = None
        if plots:
            from .stability_figure import write_map
            figure = write_map(report, folder)
        results.write_text_whole(folder / "stability.md", markdown(report, figure))
        lost = result.lost_error(folder / "stability.json")
        if lost is not None:
            raise lost
        if interrupted:
            raise RunInterrupted("interrupted: the map is written with the points computed",
                                 file=folder / "stability.json")
        return report


# ----------------------------------------------------------------------------------------------
# The table
# ----------------------------------------------------------------------------------------------

def table_rows(report: dict) -> list[list[str]]:
    rows = []
    for kind, entries in (("", report["points"]), ("mark ", report["marks"])):
        for entry in entries:
            rate, period = entry.get("growth_rate_1_s"), entry.get("period_s")
            cells = [kind + entry["label"] if kind else "",
                     *(f"{v:g}" for v in entry["coordinates"]),
                     "-" if rate is None else f"{rate:+.4f}",
                     "-" if period is None else f"{period:.2f}", entry["verdict"]]
            if report.get("demand_check"):
                cells.append(_demand_cell(entry.get("demand")))
            rows.append([*cells, entry.get("note", "")])
    return rows


def _demand_cell(demand: dict | None) -> str:
    if demand is None:
        return "-"
    return f"{demand['ratio']:.2f} ({'within' if demand['within_limit'] else 'beyond'})"


def header(report: dict) -> list[str]:
    check = report.get("demand_check")
    demand = [f"peak {check['output']} / limit"] if check else []
    return ["set", *(a["name"] for a in report["axes"]), "growth [1/s]", "period [s]",
            "verdict", *demand, "note"]


def format_table(report: dict) -> str:
    return aligned_text([header(report), *table_rows(report)], free_last=True)


def markdown(report: dict, figure: str | None) -> str:
    lines = ["# Stability map", "",
             f"`{report['ssp']}`, parameter set {report['parameter_set'] or '(first)'}, "
             f"overrides {', '.join(report['overrides']) or '(none)'}; perturbation "
             f"{report['perturbation']}, observed `{report['observed']}`, fitted from "
             f"{report['fit_from_s']:g} s. Growth rate and period of the dominant mode of the "
             "difference of two runs (orchestrator/studies/stability.py).", ""]
    check = report.get("demand_check")
    if check:
        lines += [f"Demand check: the peak |{check['output']}| of a run started with "
                  f"{', '.join(check['start'])}, divided by the limit {check['limit']} "
                  "(computed from each point's parameters); within the limit at 1 or less.",
                  ""]
    lines += markdown_table(header(report), table_rows(report))
    if figure:
        lines += ["", f"![stability map]({figure})"]
    return "\n".join(lines) + "\n"

