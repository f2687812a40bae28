"""The report's numbers (report.json): assembled from the plan and the runs' outcomes, with the
paper's numbers beside ours, the criteria, the analyses and the claims."""
import math

import numpy as np

from ...core.inspection import describe
from .analysis import (alos_adaptation_time_s, los_steady_offset, plant_parameters,
                       pool_stability, sampling_offset_m, stability_analysis)
from .criteria import (evaluate_criteria, evaluate_new_criteria, mean_or_nan, paper_claims,
                       relative_error)
from .plan import STEP_CONVERGENCE_CASES, STEP_FACTORS_CONVERGENCE
from .paper import (ALOS_GAIN_CIRCLE, CASE_KAPPA, CASE_LAW, CASES, CIRCLE_DELTA_M,
                    CIRCLE_DURATION_S, CIRCLE_RADIUS_M, CIRCLE_SPEED_M_S, PAPER_MAE)

PAPER_APPROACH_S = 20.0   # the paper's approach to the circle, before its LOS and ELOS differ
POOL_MEASURES = ("mae_x_e_m", "mae_y_e_m", "mae_y_e_last_m", "mean_abs_tau_N_Nm", "z_end_m",
                 "max_abs_beta_hat_deg", "r_std_last_deg_s")


def build_report(items, outcomes, *, quick, step, wall_time_s, workers, build_dir,
                 pool, boundary) -> dict:
    """Assemble every number of the report (the JSON) from the plan and the run outcomes
    (by RunSpec.identity()); `step` [s] is the circle's communication step, `build_dir` where
    the FMUs are, `pool` the pool archive, `boundary` the stability study of the dynamic plant
    (boundary.boundary_study)."""
    report: dict = {"mode": "quick" if quick else "full", "step_size_s": step,
                    "halved_step_size_s": step / 2.0, "runs": len(outcomes),
                    "workers": workers, "wall_time_s": wall_time_s,
                    "cpu_time_of_runs_s": float(sum(o["wall_time_s"] for o in outcomes.values()))}
    for item, points in items.items():
        report[item] = {point: {k: v for k, v in outcomes[spec.identity()].items()
                                if k != "series"}
                        for point, spec in points.items()}
    for c in CASES:
        entry = report["cases"][str(c)]
        px, py = PAPER_MAE[c]
        entry.update(law=CASE_LAW[c], paper_mae_x_e_m=px, paper_mae_y_e_m=py,
                     ratio_x_e=entry["mae_x_e_m"] / px, ratio_y_e=entry["mae_y_e_m"] / py,
                     kappa=CASE_KAPPA[c])
    cases = {c: report["cases"][str(c)] for c in CASES}
    halved = {c: report["halved"][str(c)] for c in CASES}
    report["criteria"] = evaluate_criteria(cases, halved)
    report["x_e_convergence"] = x_e_convergence(report, step)
    report["boundary"] = boundary
    report["new_criteria"] = evaluate_new_criteria(report)
    report["halving"] = {str(c): halving_changes(cases[c], halved[c], step) for c in CASES}
    report["analysis"] = analyses(step, build_dir, pool)
    report["pool_summary"] = summarize_pool(report["pool"])
    report["currents_summary"] = summarize_currents(report["currents"])
    report["claims"] = paper_claims(report)
    return report


def x_e_convergence(report: dict, step: float) -> dict:
    """The x_e MAE of case 1 over the steps h * (2, 1, 1/2, 1/4, 1/8): the observed order over
    the finest three, p = log2((e(h/2) - e(h/4)) / (e(h/4) - e(h/8))), and the value at h -> 0
    by Richardson extrapolation at first order (the sampling offset's there,
    analysis.sampling_offset_m): e0 = 2 e(h/8) - e(h/4)."""
    case = STEP_CONVERGENCE_CASES[0]
    points = {step: report["cases"][str(case)]["mae_x_e_m"],
              step / 2.0: report["halved"][str(case)]["mae_x_e_m"]}
    for factor in STEP_FACTORS_CONVERGENCE:
        points[step * factor] = report["step_convergence"][f"{case}/{factor:g}"]["mae_x_e_m"]
    steps = sorted(points, reverse=True)
    coarse, middle, fine = (points[h] for h in steps[-3:])
    order = math.log2((coarse - middle) / (middle - fine)) if middle != fine else float("nan")
    return {"case": case, "steps_s": steps, "mae_x_e_m": [points[h] for h in steps],
            "observed_order": order, "extrapolated_m": 2.0 * fine - middle,
            "predicted_offset_m": [abs(sampling_offset_m(h)) for h in steps]}


def halving_changes(case: dict, halved: dict, step: float) -> dict:
    """How halving the step moved a case's MAE, beside the predicted change of the x_e
    sampling offset [m]."""
    return {"predicted_x_e_offset_change_m": abs(sampling_offset_m(step / 2.0)
                                                 - sampling_offset_m(step)),
            **{f"change_{v}": relative_error(halved[f"mae_{v}_m"], case[f"mae_{v}_m"])
               for v in ("x_e", "y_e")},
            **{f"delta_mae_{v}_m": halved[f"mae_{v}_m"] - case[f"mae_{v}_m"]
               for v in ("x_e", "y_e")}}


def analyses(step: float, build_dir, pool) -> dict:
    """The analyses from the FMUs' parameters: the LOS offset (ours, and the one the paper's
    table implies), ALOS's adaptation time, the linearised loops, the sampling offsets."""
    plant = plant_parameters(build_dir)
    los = los_steady_offset(plant, CIRCLE_SPEED_M_S, CIRCLE_RADIUS_M, CIRCLE_DELTA_M)
    # if the paper's LOS and ELOS shared the approach and ELOS kept no steady error
    implied_offset = (PAPER_MAE[1][1] - PAPER_MAE[3][1]) * CIRCLE_DURATION_S / (
        CIRCLE_DURATION_S - PAPER_APPROACH_S)
    implied_tan_beta = implied_offset / CIRCLE_DELTA_M
    implied_rate = CIRCLE_SPEED_M_S / (CIRCLE_RADIUS_M + implied_offset)
    return {
        "plant": plant,
        "los_steady_offset": los,
        "paper_implied_los_offset_m": implied_offset,
        "paper_implied_sideslip_deg": math.degrees(math.atan(implied_tan_beta)),
        "paper_implied_course_lag_s": implied_tan_beta / implied_rate,
        "alos_adaptation_time_s": alos_adaptation_time_s(ALOS_GAIN_CIRCLE, CIRCLE_SPEED_M_S,
                                                         CIRCLE_DELTA_M),
        "stability": stability_analysis(plant),
        "pool": pool_stability(plant_parameters(build_dir, _pool_vehicle_values(pool))),
        "sampling_offset_m": {"h": sampling_offset_m(step), "h/2": sampling_offset_m(step / 2.0)},
    }


def _pool_vehicle_values(pool) -> dict:
    """The vehicle's values in the pool archive's parameter set."""
    for parameter_set in describe(pool)["parameter_sets"]:
        if parameter_set["component"] == "vehicle":
            return {k: float(v) for k, v in parameter_set["values"].items()}
    return {}


def summarize_pool(pool_runs: dict) -> dict:
    """Per law: mean, min and max over the start points of each measure."""
    by_law: dict[str, list[dict]] = {}
    for key, metrics in pool_runs.items():
        by_law.setdefault(key.split("/")[0], []).append(metrics)
    out = {}
    for law, runs in by_law.items():
        entry = {"starts": len(runs), "complete_all": all(r["complete"] for r in runs)}
        for name in POOL_MEASURES:
            values = [r[name] for r in runs if name in r]
            entry[name] = mean_or_nan(values)
            entry[f"{name}_min"] = float(np.min(values)) if values else float("nan")
            entry[f"{name}_max"] = float(np.max(values)) if values else float("nan")
        out[law] = entry
    return out


def summarize_currents(current_runs: dict) -> dict:
    """Per law and current speed: mean and max over directions of the y_e and x_e MAE."""
    out: dict[str, dict] = {}
    for key, metrics in current_runs.items():
        law, speed, _direction = key.split("/")
        cell = out.setdefault(law, {}).setdefault(speed, {"y_e": [], "x_e": [], "complete": True})
        cell["y_e"].append(metrics["mae_y_e_m"])
        cell["x_e"].append(metrics["mae_x_e_m"])
        cell["complete"] &= metrics["complete"]
    return {law: {speed: {"mae_y_e_mean_m": mean_or_nan(c["y_e"]), "mae_y_e_max_m": max(c["y_e"]),
                          "mae_x_e_mean_m": mean_or_nan(c["x_e"]), "directions": len(c["y_e"]),
                          "complete": c["complete"]}
                  for speed, c in speeds.items()} for law, speeds in out.items()}


def finite_or_none(value):
    """The report with every NaN or infinity replaced by None (JSON has no NaN)."""
    if isinstance(value, dict):
        return {k: finite_or_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_or_none(v) for v in value]
    if isinstance(value, (float, np.floating)) and not math.isfinite(value):
        return None
    return value


def json_default(value):
    """numpy scalars as Python numbers in report.json."""
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    raise TypeError(f"not JSON serializable: {type(value).__name__}")
