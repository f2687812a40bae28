"""The measures of one AUH run, in one place: what `simulate`, `compare` and `reproduce`
report (the core writes the time series; what they mean for path following is here)."""
import numpy as np

from ..core.results import find_column


def summarize(columns: dict, settling_time: float) -> dict:
    """MAE of x_e and y_e over the run and after `settling_time`, max |y_e| after settling,
    mean |tau_N| (paper section 4.2: MAE = mean of |e| over samples on a uniform time grid)."""
    t = columns.get("time")
    out: dict = {"samples": 0 if t is None else int(len(t))}
    if t is None or len(t) == 0:
        return out
    settled = t >= t[0] + settling_time
    out["settling_time_s"] = settling_time
    for variable in ("x_e", "y_e"):
        name = find_column(columns, variable, ("guidance",))
        if name is None:
            continue
        magnitude = np.abs(columns[name])
        out[f"mae_{variable}_m"] = float(np.mean(magnitude))
        if settled.any():
            out[f"mae_{variable}_settled_m"] = float(np.mean(magnitude[settled]))
            if variable == "y_e":
                out["max_abs_y_e_settled_m"] = float(np.max(magnitude[settled]))
    name = find_column(columns, "tau_N", ("autopilot",))
    if name is not None:
        out["mean_abs_tau_N_Nm"] = float(np.mean(np.abs(columns[name])))
    return out



def format_summary(summary: dict) -> str:
    """The summary as a short table for the terminal."""
    rows = [
        ("MAE x_e (whole run)", summary.get("mae_x_e_m"), "m"),
        ("MAE y_e (whole run)", summary.get("mae_y_e_m"), "m"),
        (f"MAE x_e (after {summary.get('settling_time_s', 0):g} s)",
         summary.get("mae_x_e_settled_m"), "m"),
        (f"MAE y_e (after {summary.get('settling_time_s', 0):g} s)",
         summary.get("mae_y_e_settled_m"), "m"),
        ("max |y_e| after settling", summary.get("max_abs_y_e_settled_m"), "m"),
        ("mean |tau_N|", summary.get("mean_abs_tau_N_Nm"), "N.m"),
        ("simulated time", summary.get("simulated_time_s"), "s"),
        ("wall time", summary.get("wall_time_s"), "s"),
    ]
    lines = [f"  {label:<28} {value:>12.4f} {unit}" for label, value, unit in rows
             if value is not None]
    status = "complete" if summary.get("complete") else "INCOMPLETE"
    return "\n".join([f"Run {status}: {summary.get('ssp', '')} "
                      f"[{summary.get('parameter_set') or 'default set'}, "
                      f"{summary.get('algorithm', '')}]", *lines])
