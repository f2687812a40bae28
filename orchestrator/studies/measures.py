"""The measures of one AUH run, in one place: what `simulate`, `compare` and `reproduce`
report (the core writes the time series; what they mean for path following is here).

Every measure takes the run's result columns (component.variable -> samples on the run's
uniform time grid) and a `Window` of those samples. Each study's window is part of its
definition: `simulate` and `compare` measure after a settling time from the start
(`after_settling`), the reproduction over the last 50 s (`last`). A measure whose column is
absent, or whose window holds no sample, is None.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

from ..core import lazy
from ..core.errors import ParameterError
from ..core.results import find_column

np = lazy.module("numpy")   # imported at first use (core/lazy.py)


@dataclass(frozen=True)
class Window:
    """The samples a measure is taken over: those at least `after_start_s` after the first
    sample, or those within `before_end_s` of the last one; neither given: every sample."""

    after_start_s: float | None = None
    before_end_s: float | None = None

    def mask(self, t: np.ndarray) -> np.ndarray | None:
        """Which samples of the time grid `t` [s] are in the window (None: all of them)."""
        if self.after_start_s is not None:
            return t >= t[0] + self.after_start_s
        if self.before_end_s is not None:
            return t >= t[-1] - self.before_end_s
        return None


WHOLE_RUN = Window()


def after_settling(settling_time_s: float) -> Window:
    """The samples from `settling_time_s` after the start of the run on."""
    return Window(after_start_s=settling_time_s)


def last(duration_s: float) -> Window:
    """The samples of the last `duration_s` of the run."""
    return Window(before_end_s=duration_s)


class Column(NamedTuple):
    """Where a measured variable is found: the output `variable`, preferably of `component`
    (results.find_column), so that another plant with the same connector names works too."""

    variable: str
    component: str


X_E = Column("x_e", "guidance")        # along-track error [m]
Y_E = Column("y_e", "guidance")        # cross-track error [m]
YAW_RATE = Column("r", "vehicle")      # [rad/s]
TAU_N = Column("tau_N", "autopilot")   # realized yaw moment [N.m]
TAU_N_DEMAND = Column("tau_N_demand", "autopilot")   # the heading controller's demand [N.m]


def samples(columns: dict, column: Column, window: Window = WHOLE_RUN) -> np.ndarray | None:
    """The column's samples in the window; None if the run has no such column or the window
    holds no sample."""
    t = columns.get("time")
    name = find_column(columns, column.variable, (column.component,))
    if t is None or len(t) == 0 or name is None:
        return None
    mask = window.mask(t)
    if mask is None:
        return columns[name]
    return columns[name][mask] if mask.any() else None


def mean_abs(columns: dict, column: Column, window: Window = WHOLE_RUN) -> float | None:
    """Mean of |value| over the window's samples (the paper's MAE, section 4.2 / eq. 33)."""
    values = samples(columns, column, window)
    return None if values is None else float(np.mean(np.abs(values)))


def max_abs(columns: dict, column: Column, window: Window = WHOLE_RUN) -> float | None:
    """Largest |value| over the window's samples."""
    values = samples(columns, column, window)
    return None if values is None else float(np.max(np.abs(values)))


def mae_m(columns: dict, error: Column, window: Window = WHOLE_RUN) -> float | None:
    """MAE [m] of a path-following error (X_E or Y_E) over the window."""
    return mean_abs(columns, error, window)


def max_abs_y_e_m(columns: dict, window: Window = WHOLE_RUN) -> float | None:
    """Largest |y_e| [m] over the window."""
    return max_abs(columns, Y_E, window)


def yaw_rate_std_deg_s(columns: dict, window: Window) -> float | None:
    """Standard deviation of the yaw rate r over the window [deg/s]: 0 in a steady turn,
    large when the heading keeps oscillating."""
    values = samples(columns, YAW_RATE, window)
    return None if values is None else float(np.degrees(np.std(values)))


# A sustained oscillation in the last part of a run (the warning of `simulate` and `compare`):
# the yaw rate's deviation from the path's own turn rate, r - d(alpha)/dt, over the last
# OSCILLATION_WINDOW_S (or the last half of a shorter run), less its least-squares quadratic in
# time. A vehicle that settles on its path turns with the path (a circle: r = U/R; a line: 0);
# what is slow over the window is forced, not an oscillation, and the quadratic takes it out (a
# 0.2 m/s current on the 10 m circle swings the crab angle by +-24 deg over the 126 s lap: r -
# alpha' keeps a std of 0.9-1.1 deg/s, 0.15-0.45 after the quadratic); a limit cycle (periods of
# 6-30 s) swings r by tens of deg/s (case 6: 29 deg/s). 1 deg/s is the bar of a settled run
# (the recommended sets' measure).
OSCILLATION_WINDOW_S = 50.0
OSCILLATION_THRESHOLD_DEG_S = 1.0
PATH_ANGLE = Column("alpha", "guidance")   # path-tangential angle [rad]


def oscillation_window(columns: dict) -> Window:
    """The last OSCILLATION_WINDOW_S of the run, or its last half if it is shorter than twice
    that."""
    t = columns.get("time")
    duration = 0.0 if t is None or len(t) == 0 else float(t[-1] - t[0])
    return last(min(OSCILLATION_WINDOW_S, duration / 2.0))


def oscillation_deg_s(columns: dict) -> float | None:
    """Standard deviation [deg/s] of r - d(alpha)/dt over the oscillation window, less its
    least-squares quadratic in time (alpha unwrapped; without an alpha column, r alone)."""
    window = oscillation_window(columns)
    rate = samples(columns, YAW_RATE, window)
    if rate is None or len(rate) < 3:
        return None
    t = columns["time"][window.mask(columns["time"])]
    alpha = samples(columns, PATH_ANGLE, window)
    if alpha is not None:
        rate = rate - np.gradient(np.unwrap(alpha), t)
    centred = t - np.mean(t)
    slow = np.polyval(np.polyfit(centred, rate, 2), centred)
    return float(np.degrees(np.std(rate - slow)))


def mean_abs_tau_N_Nm(columns: dict, window: Window = WHOLE_RUN) -> float | None:
    """Mean |tau_N| [N.m], the realized yaw moment: the control effort."""
    return mean_abs(columns, TAU_N, window)


def tau_N_saturated_fraction(columns: dict, window: Window = WHOLE_RUN,
                             tolerance_Nm: float = 1e-6) -> float | None:
    """Share of the samples where the heading controller asked for more yaw moment than the
    propellers gave (|demand| > |realized| + tolerance)."""
    realized = samples(columns, TAU_N, window)
    demand = samples(columns, TAU_N_DEMAND, window)
    if realized is None or demand is None:
        return None
    return float(np.mean(np.abs(demand) > np.abs(realized) + tolerance_Nm))


def max_rate_deg_s(t, angle_rad, valid) -> float:
    """Largest |d angle/dt| [deg/s] between consecutive samples (times `t` [s]) where both are
    valid; the angle is unwrapped first (atan2 jumps by 2 pi are not rates)."""
    rate = np.diff(np.unwrap(angle_rad)) / np.diff(t)
    both = valid[1:] & valid[:-1]
    return float(np.degrees(np.max(np.abs(rate[both])))) if both.any() else 0.0


# ----------------------------------------------------------------------------------------------
# Series for figures
# ----------------------------------------------------------------------------------------------

def stride_for_points(columns: dict, max_points: int) -> int:
    """Every how many samples to keep so that at most `max_points` remain."""
    t = columns.get("time")
    return 1 if t is None else max(1, int(np.ceil(len(t) / max_points)))


def stride_for_period(columns: dict, period_s: float) -> int:
    """Every how many samples to keep for one sample every `period_s` [s] (the run's grid is
    uniform: its first interval is its step)."""
    t = columns.get("time")
    if t is None or len(t) < 2:
        return 1
    return max(1, int(round(period_s / float(t[1] - t[0]))))


def downsampled(columns: dict, series: dict[str, Column], stride: int) -> dict:
    """Every `stride`-th sample of the time ("time") and of each column found ({key: Column}),
    as lists for the figures; empty if the run has no sample."""
    t = columns.get("time")
    if t is None or len(t) == 0:
        return {}
    out = {"time": t[::stride].tolist()}
    for key, column in series.items():
        name = find_column(columns, column.variable, (column.component,))
        if name is not None:
            out[key] = columns[name][::stride].tolist()
    return out


# ----------------------------------------------------------------------------------------------
# The summary of `simulate`
# ----------------------------------------------------------------------------------------------

# The variables summarize reads: a run keeps their columns (of any component: find_column may
# take another component's) as its rows are written, and does not read its file back.
SUMMARIZED = (X_E, Y_E, YAW_RATE, TAU_N, TAU_N_DEMAND, PATH_ANGLE)
_SUMMARIZED_VARIABLES = frozenset(column.variable for column in SUMMARIZED)


def summarized_column(name: str) -> bool:
    """Whether summarize may read the column `name` (component.variable)."""
    return name.split(".", 1)[-1] in _SUMMARIZED_VARIABLES


def check_settling_time(settling_time_s) -> float:
    """The settling time [s], a finite number >= 0; else a ParameterError naming it (before
    any run: the measures would otherwise fail on it after the run)."""
    from ..core.master import is_finite_number
    if not (is_finite_number(settling_time_s) and settling_time_s >= 0):
        raise ParameterError("the settling time must be a finite number of seconds >= 0",
                             file="command line", element="--settling-time",
                             value=settling_time_s)
    return settling_time_s


def summarize(columns: dict, settling_time: float) -> dict:
    """MAE of x_e and y_e over the run and after `settling_time` [s], max |y_e| after settling,
    mean |tau_N| (paper section 4.2: MAE = mean of |e| over samples on a uniform time grid) and
    the share of the run the yaw demand was beyond what the propellers gave."""
    t = columns.get("time")
    out: dict = {"samples": 0 if t is None else int(len(t))}
    if t is None or len(t) == 0:
        return out
    settled = after_settling(settling_time)
    out["settling_time_s"] = settling_time
    for variable, error in (("x_e", X_E), ("y_e", Y_E)):
        whole = mae_m(columns, error)
        if whole is None:
            continue
        out[f"mae_{variable}_m"] = whole
        settled_mae = mae_m(columns, error, settled)
        if settled_mae is not None:
            out[f"mae_{variable}_settled_m"] = settled_mae
            if error is Y_E:
                out["max_abs_y_e_settled_m"] = max_abs_y_e_m(columns, settled)
    tau = mean_abs_tau_N_Nm(columns)
    if tau is not None:
        out["mean_abs_tau_N_Nm"] = tau
    saturated = tau_N_saturated_fraction(columns)
    if saturated is not None:
        out["tau_N_saturated_fraction"] = saturated
    oscillation = oscillation_deg_s(columns)
    if oscillation is not None:
        out["oscillation_deg_s"] = oscillation
        out["oscillating"] = oscillation > OSCILLATION_THRESHOLD_DEG_S
    return out


def oscillation_warning(summary: dict) -> str | None:
    """The warning line for a run whose last part is a sustained oscillation, else None."""
    if not summary.get("oscillating"):
        return None
    return (f"WARNING: the run does not settle: r - d(alpha)/dt, less its slow trend, keeps a "
            f"standard deviation of {summary['oscillation_deg_s']:.1f} deg/s over its last "
            f"part (threshold "
            f"{OSCILLATION_THRESHOLD_DEG_S:g} deg/s): a sustained oscillation the MAE hides. The "
            f"gains may be unstable in this loop: see `orchestrator stability` (README, "
            f"\"Stability map\")")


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
        ("tau_N saturated (share)", summary.get("tau_N_saturated_fraction"), ""),
        ("oscillation (std r - alpha')", summary.get("oscillation_deg_s"), "deg/s"),
        ("simulated time", summary.get("simulated_time_s"), "s"),
        ("wall time", summary.get("wall_time_s"), "s"),
    ]
    lines = [f"  {label:<28} {value:>12.4f} {unit}" for label, value, unit in rows
             if value is not None]
    status = "complete" if summary.get("complete") else "INCOMPLETE"
    early = summary.get("ended_early")
    if early and summary.get("complete"):
        status = f"complete, ended early at {early['time_s']:g} s (asked by {early['component']})"
    warning = oscillation_warning(summary)
    return "\n".join([f"Run {status}: {summary.get('ssp', '')} "
                      f"[{summary.get('parameter_set') or 'default set'}, "
                      f"{summary.get('algorithm', '')}]", *lines,
                      *([f"  {warning}"] if warning else [])])
