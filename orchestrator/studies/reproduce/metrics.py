"""The report's measures of one run, from its result columns (component.variable), computed
with the shared run measures (studies.measures) over the report's own window: the last 50 s
of the run (the steady phase; `simulate` and `compare` measure after a settling time instead).
"""
import numpy as np

from .. import measures

LAST_WINDOW_S = 50.0              # "the last 50 s": steady-phase measures (the first criteria)
MIN_SPEED_FOR_SIDESLIP_M_S = 0.05  # beta = atan2(v, u) is undefined at rest (vehicle README)


def _nan_if_none(value) -> float:
    return float("nan") if value is None else value


def run_metrics(columns: dict, last_window_s: float = LAST_WINDOW_S) -> dict:
    """The report's measures of one run, from its result columns (component.variable).

    - mae_x_e_m, mae_y_e_m: mean |x_e|, mean |y_e| over every sample (paper eq. 33);
    - mae_y_e_last_m: mean |y_e| over the last `last_window_s` [s] (the steady phase);
    - max_abs_y_e_last_m; min_y_e_m;
    - mean_abs_tau_N_Nm: mean |tau_N| (the realized yaw moment); tau_N_saturated_fraction: share
      of samples where the heading controller asked for more than the propellers gave (NaN for
      both without an autopilot);
    - max_sideslip_rate_deg_s: max |d beta/dt| of the true sideslip beta = atan2(v, u) (unwrapped,
      finite differences between samples), where U > 0.05 m/s at both samples;
    - r_std_last_deg_s: standard deviation of the yaw rate over the last window (sustained
      oscillation: 0 in a steady turn);
    - beta and beta_hat measures (`sideslip_metrics`), the along-track balance
      (`along_track_balance`); z_end_m (pool: depth reached); simulated_time_s.
    """
    t = columns.get("time")
    if t is None or len(t) < 2:
        return {"samples": 0 if t is None else int(len(t))}
    last = measures.last(last_window_s)
    out = {"samples": int(len(t)), "simulated_time_s": float(t[-1] - t[0])}
    out["mae_x_e_m"] = measures.mae_m(columns, measures.X_E)
    out["mae_y_e_m"] = measures.mae_m(columns, measures.Y_E)
    out["mae_y_e_last_m"] = measures.mae_m(columns, measures.Y_E, last)
    out["max_abs_y_e_last_m"] = measures.max_abs_y_e_m(columns, last)
    out["min_y_e_m"] = float(np.min(columns["guidance.y_e"]))
    out["mean_abs_tau_N_Nm"] = _nan_if_none(measures.mean_abs_tau_N_Nm(columns))
    out["tau_N_saturated_fraction"] = _nan_if_none(measures.tau_N_saturated_fraction(columns))
    out["max_sideslip_rate_deg_s"] = measures.max_rate_deg_s(
        t, columns["vehicle.beta"], columns["vehicle.U"] > MIN_SPEED_FOR_SIDESLIP_M_S)
    out["r_std_last_deg_s"] = measures.yaw_rate_std_deg_s(columns, last)
    out.update(sideslip_metrics(columns, last.mask(t)))
    out["z_end_m"] = float(columns["vehicle.z"][-1])
    out.update(along_track_balance(columns, last.mask(t)))
    return out


def sideslip_metrics(columns: dict, window) -> dict:
    """The true sideslip beta and the guidance's estimate beta_hat [deg]: mean beta over the
    window (a boolean mask of the samples), max |beta_hat|, mean and final beta_hat, and the RMS
    of beta_hat - beta over the run."""
    beta = columns["vehicle.beta"]
    beta_hat = columns["guidance.beta_hat"]
    return {
        "beta_last_deg": float(np.degrees(np.mean(beta[window]))),
        "max_abs_beta_hat_deg": float(np.degrees(np.max(np.abs(beta_hat)))),
        "beta_hat_mean_deg": float(np.degrees(np.mean(beta_hat))),
        "beta_hat_end_deg": float(np.degrees(beta_hat[-1])),
        "rms_beta_hat_error_deg": float(np.degrees(np.sqrt(np.mean((beta_hat - beta) ** 2)))),
    }


def along_track_balance(columns, window) -> dict:
    """Where the mean along-track error of a window (a boolean mask of the samples) comes from.

    With u_p = U cos(psi_d - alpha) + kappa x_e (eq. 14) and x_e_dot = U cos(chi - alpha)
    + alpha_dot y_e - u_p (eq. 6, chi = psi + beta the course), a window over which x_e does not
    drift has mean(x_e) = mean(U (cos(chi - alpha) - cos(psi_d - alpha)) + alpha_dot y_e) / kappa.
    Returned: the two sides' ingredients, kappa x_e's mean, and mean cos(psi_d - alpha) (1 when
    the desired heading lies along the path; small when psi_d swings far from it). alpha_dot is
    the path angle's rate, from the recorded alpha (unwrapped)."""
    t = columns["time"]
    alpha = np.unwrap(columns["guidance.alpha"])
    alpha_dot = np.gradient(alpha, t)
    speed = columns["vehicle.U"]
    chi = columns["vehicle.chi"]
    psi_d = columns["guidance.psi_d"]
    y_e, x_e = columns["guidance.y_e"], columns["guidance.x_e"]
    course_term = speed * np.cos(chi - alpha)
    desired_term = speed * np.cos(psi_d - alpha)
    return {
        "mean_x_e_last_m": float(np.mean(x_e[window])),
        "mean_cos_psi_d_alpha_last": float(np.mean(np.cos(psi_d - alpha)[window])),
        "x_e_balance_numerator_last_m_s": float(np.mean(
            (course_term - desired_term + alpha_dot * y_e)[window])),
    }
