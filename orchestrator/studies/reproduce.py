"""`orchestrator reproduce`: the paper's six simulation cases and its pool scenario, as a report.

One command runs every simulation the report needs (in parallel worker processes), evaluates the
issue's criteria from the numbers, and writes into the output folder:

- `report.md`: the tables (ours beside the paper's, and their ratio), the figures, the criteria
  met and not met, every claim of the paper with our evidence, and the studies beyond the paper;
- `report.json`: every number the report shows (tests and CI check the criteria from it);
- `fig_*.png`: trajectories against the circle, y_e of all cases, beta_hat against the true
  beta and tau_N for cases 3 to 6, the pool scenario, the bandwidth sweep, the currents.

What runs (`plan`): the six cases of the paper (ssp/circle.ssp, sets case1..case6, 150 s) at the
SSD's step h and at h/2; ELOS/IELOS with the ESO fed the measured heading; a sweep of the ESO
bandwidth k for ELOS and IELOS; the laws (with ILOS) in ocean currents; the pool scenario
(ssp/pool.ssp) from several start points of its 3 m x 5 m start patch; and, in the full report
only, the start at rest, a heading loop of twice the bandwidth, and the guidance driving the
kinematic plant with a near-ideal heading (ssp/circle_kinematic.ssp, the paper's Assumption 1).
`--quick` keeps the six cases and their step halving unchanged (the criteria are about them) and
takes fewer sweep points, currents and pool start points: the CI version.

Every MAE is over the samples on the uniform time grid of the run (paper eq. 33): mean |x_e| and
mean |y_e| over the whole run, as `api.simulate` computes them.

Beside the simulations the report carries two analyses computed here from the FMUs' parameters:
the steady LOS offset on the circle from the plant's steady-turn sideslip, and the eigenvalues of
the guidance-autopilot-plant loop linearised on a straight path (`loop_matrix`), which explain the
limit cycle of ELOS and IELOS. docs/reproduction.md tells the findings.
"""
from __future__ import annotations

import json
import math
import shutil
import tempfile
import time as clock
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import api
from ..builder import build
from ..core.errors import OrchestratorError
from . import workers
from .workers import run_each

CIRCLE_SSP = build.SSP_DIR / "circle.ssp"
POOL_SSP = build.SSP_DIR / "pool.ssp"
KINEMATIC_SSP = build.SSP_DIR / "circle_kinematic.ssp"   # guidance + kinematic plant, no autopilot
ARCHIVES = {"circle": CIRCLE_SSP, "pool": POOL_SSP, "circle_kinematic": KINEMATIC_SSP}

# ----------------------------------------------------------------------------------------------
# The paper's numbers (SPEC section 5; paper Tables "MAE in simulation" and "MAE in experiment")
# ----------------------------------------------------------------------------------------------

CASES = (1, 2, 3, 4, 5, 6)
CASE_LAW = {1: "LOS", 2: "ALOS, l = 0.005", 3: "ELOS, k = 10", 4: "ELOS, k = 2, kappa = 0.3",
            5: "IELOS, k = 10", 6: "IELOS, k = 2"}
PAPER_MAE = {1: (0.0310, 1.4261), 2: (0.0192, 0.9265), 3: (0.0143, 0.7753),
             4: (0.3809, 0.8365), 5: (0.0143, 0.7656), 6: (0.0139, 0.7682)}  # (x_e, y_e) [m]
CASE_KAPPA = {1: 10.0, 2: 10.0, 3: 10.0, 4: 0.3, 5: 10.0, 6: 10.0}          # 1/s (paper Table 4)
PAPER_POOL_MAE = {"LOS": (0.9439, 0.7395), "ALOS": (0.0392, 0.2641), "IELOS": (0.0309, 0.2001)}

# The circle scenario (paper section 4.2) and the pool (section 4.3), as the SSPs hold them.
CIRCLE_RADIUS_M = 10.0
CIRCLE_SPEED_M_S = 0.5
CIRCLE_DELTA_M = 2.0
ALOS_GAIN_CIRCLE = 0.005          # l of case 2 [1/m^2]
POOL_SPEED_M_S = 0.3
POOL_DELTA_M = 10.0
POOL_ALOS_GAIN = 0.2
POOL_ESO_GAIN = 0.1
ILOS_SIGMA_M_S = 0.2              # the guidance default (fmus/guidance/README.md)
GUIDANCE_DT_INTERNAL_S = 0.005    # the guidance default: the x_e sampling offset depends on it

LAST_WINDOW_S = 50.0              # "the last 50 s": steady-phase measures (issue 5)
FIGURE_SAMPLE_S = 0.1             # time series kept for the figures
MIN_SPEED_FOR_SIDESLIP_M_S = 0.05  # beta = atan2(v, u) is undefined at rest (vehicle README)

# Issue 5's criteria, as relative tolerances.
TOL_CASES_YE = 0.20     # cases 3, 5, 6 within 20 % of the paper's y_e
TOL_LOS_YE = 0.25       # LOS within 25 % of 1.4261
TOL_CASE4_XE = 0.25     # case 4 x_e within 25 % of 0.3809
CASE4_XE_FACTOR = 5.0   # ... and more than 5 times every other case
TOL_HALVING = 0.02      # halving the step changes no MAE by more than 2 %

# Beyond the paper.
SWEEP_K_FULL = {"ELOS": (0.1, 0.2, 0.5, 1.0, 2.0, 10.0), "IELOS": (0.1, 0.2, 0.5, 1.0, 2.0, 10.0)}
SWEEP_K_QUICK = {"ELOS": (0.1, 2.0, 10.0), "IELOS": (2.0, 10.0)}   # IELOS: cases 6 and 5
SWEEP_K_MEASURED_FULL = (0.1, 0.5, 2.0, 10.0)
ESO_MEASURED_CASES_FULL = (3, 4, 5, 6)
ESO_MEASURED_CASES_QUICK = (3, 6)
CURRENT_SPEEDS_FULL = (0.1, 0.2)                   # m/s (0 is the cases themselves)
CURRENT_SPEEDS_QUICK = (0.2,)
CURRENT_DIRECTIONS_FULL_DEG = (0.0, 120.0, 240.0)  # towards, from north, clockwise
CURRENT_DIRECTIONS_QUICK_DEG = (90.0,)
# Laws under current: the paper's sets (ILOS: case 1's Delta and kappa with law 2).
# ALOS is left out: with l = 0.005 it adapts in about 200 s and stays within 5 % of LOS.
CURRENT_LAWS = {"LOS": ("case1", ()), "ILOS": ("case1", ("guidance.law=2",)),
                "ELOS k=10": ("case3", ()), "IELOS k=2": ("case6", ())}
CURRENT_LAWS_QUICK = ("LOS", "ILOS", "IELOS k=2")
# Pool start points: the patch (ssp/pool/resources/vehicle_pool.ssv) is 3 m across the path
# (north, x = 8.5 .. 11.5 m) by 5 m along it (east, y = -2.5 .. 2.5 m), centred on w(0) = 0.
POOL_STARTS_FULL = {"centre": (10.0, 0.0), "inner-west": (8.5, -2.5), "outer-east": (11.5, 2.5),
                    "inner-east": (8.5, 2.5), "outer-west": (11.5, -2.5)}
POOL_STARTS_QUICK = ("centre",)
POOL_STARTS_FULL_USED = ("centre", "inner-west", "outer-east")
POOL_LAWS = ("LOS", "ALOS", "ELOS", "IELOS")
# Near the paper's Assumption 1 (full mode): the guidance drives the kinematic plant
# (ssp/circle_kinematic.ssp) whose heading follows psi_d with a lag of 0.1 s instead of its
# default 2.5 s, while its course still lags the heading by the vehicle's 2.78 s
# (fmus/kinematic_vehicle/README.md); it starts at 0.5 m/s like the circle's vehicle.
NEAR_IDEAL_PLANT = ("vehicle.T_psi=0.1", "vehicle.U0=0.5")
KINEMATIC_CASES = {1: ("los", ()), 3: ("elos", ()),
                   4: ("elos", ("guidance.k_eso=2.0", "guidance.kappa=0.3")),
                   5: ("ielos", ("guidance.k_eso=10.0",)), 6: ("ielos", ())}
# A faster heading loop (full mode): the autopilot's own design rule (fmus/autopilot/README.md,
# "Tuning": poles (s^2 + 2 zeta wn s + wn^2)(s + wn/10), zeta = 1, on m66 = 334.125 kg.m2 and
# N_r = 30 N.m.s) at wn = 2 rad/s instead of 1: Kp = m66 (wn^2 + 2 zeta wn p), Ki = m66 wn^2 p,
# Kd = m66 (2 zeta wn + p) - N_r with p = wn/10.
HEADING_WN_FAST = 2.0
_M66, _N_R, _P = 334.125, 30.0, HEADING_WN_FAST / 10.0
_WN = HEADING_WN_FAST
FAST_HEADING_GAINS = (f"autopilot.Kp_psi={_M66 * (_WN ** 2 + 2 * _WN * _P)!r}",   # 1603.8
                      f"autopilot.Ki_psi={_M66 * _WN ** 2 * _P!r}",               # 267.3
                      f"autopilot.Kd_psi={_M66 * (2 * _WN + _P) - _N_R!r}")       # 1373.3


# ----------------------------------------------------------------------------------------------
# The plan: which simulations the report needs
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class RunSpec:
    """One simulation: an SSP, a parameter set, overrides, the step; hashable (runs are shared
    between report items: the sweep's k = 10 point of ELOS is case 3 itself)."""

    ssp: str                       # a key of ARCHIVES
    parameter_set: str
    overrides: tuple = ()
    step_size: float | None = None  # None: the SSD's
    series: bool = False           # keep downsampled time series for the figures

    @property
    def archive(self) -> Path:
        return ARCHIVES[self.ssp]

    def label(self) -> str:
        extra = " ".join(self.overrides)
        step = "" if self.step_size is None else f" h={self.step_size:g}"
        return f"{self.ssp}:{self.parameter_set}{step}{(' ' + extra) if extra else ''}"


def _circle(parameter_set, *overrides, step=None, series=False) -> RunSpec:
    return RunSpec("circle", parameter_set, tuple(overrides), step, series)


def circle_step_size() -> float:
    """The circle SSD's communication step (osp:FixedStepAlgorithm baseStepSize)."""
    return float(api.inspect(CIRCLE_SSP)["default_experiment"]["step_size"])


def plan(quick: bool, step: float) -> dict[str, dict[str, RunSpec]]:
    """Report item -> {point -> RunSpec}. Identical RunSpecs run once."""
    items: dict[str, dict[str, RunSpec]] = {}
    items["cases"] = {str(c): _circle(f"case{c}", series=True) for c in CASES}
    items["halved"] = {str(c): _circle(f"case{c}", step=step / 2.0) for c in CASES}
    items["eso_measured"] = {str(c): _circle(f"case{c}", "guidance.eso_heading=1")
                             for c in (ESO_MEASURED_CASES_QUICK if quick
                                       else ESO_MEASURED_CASES_FULL)}
    sweep = {}
    for law, ks in (SWEEP_K_QUICK if quick else SWEEP_K_FULL).items():
        for k in ks:
            sweep[f"{law}/psi_d/{k:g}"] = _k_point("case3" if law == "ELOS" else "case5", k, 0)
    if not quick:
        for k in SWEEP_K_MEASURED_FULL:
            sweep[f"ELOS/psi/{k:g}"] = _k_point("case3", k, 1)
            sweep[f"IELOS/psi/{k:g}"] = _k_point("case5", k, 1)
    items["sweep"] = sweep
    currents = {}
    speeds = CURRENT_SPEEDS_QUICK if quick else CURRENT_SPEEDS_FULL
    directions = CURRENT_DIRECTIONS_QUICK_DEG if quick else CURRENT_DIRECTIONS_FULL_DEG
    for law, (parameter_set, extra) in CURRENT_LAWS.items():
        if quick and law not in CURRENT_LAWS_QUICK:
            continue
        currents[f"{law}/0/0"] = _circle(parameter_set, *extra)
        for speed in speeds:
            for direction in directions:
                currents[f"{law}/{speed:g}/{direction:g}"] = _circle(
                    parameter_set, *extra, f"vehicle.current_speed={speed!r}",
                    f"vehicle.current_direction={math.radians(direction)!r}")
    items["currents"] = currents
    pool = {}
    starts = POOL_STARTS_QUICK if quick else POOL_STARTS_FULL_USED
    for law in POOL_LAWS:
        for start in starts:
            pool[f"{law}/{start}"] = _pool(law.lower(), start, series=start == "centre")
    if not quick:
        for start in starts:
            pool[f"ELOS-measured/{start}"] = _pool("elos", start, "guidance.eso_heading=1",
                                                   series=start == "centre")
        pool["ILOS/centre"] = _pool("ilos", "centre", series=True)
    items["pool"] = pool
    if not quick:
        items["start_at_rest"] = {str(c): _circle(f"case{c}", "vehicle.u0=0.0")
                                  for c in (1, 2, 3, 6)}
        items["fast_heading"] = {str(c): _circle(f"case{c}", *FAST_HEADING_GAINS)
                                 for c in (1, 3, 4, 5, 6)}
        items["near_ideal_heading"] = {
            str(c): RunSpec("circle_kinematic", law, (*NEAR_IDEAL_PLANT, *extra))
            for c, (law, extra) in KINEMATIC_CASES.items()}
    return items


def _k_point(parameter_set, k, eso_heading) -> RunSpec:
    """ELOS (case 3's set) or IELOS (case 5's) with Delta = 2, kappa = 10 and the ESO gain k.
    Written so that the paper's own points are the cases' RunSpecs (no second run)."""
    own_k = {"case3": 10.0, "case5": 10.0}[parameter_set]
    overrides = [] if k == own_k else [f"guidance.k_eso={k!r}"]
    if parameter_set == "case5" and k == 2.0:
        parameter_set, overrides = "case6", []        # case 6 is IELOS k = 2, kappa = 10
    if eso_heading:
        overrides.append("guidance.eso_heading=1")
    return _circle(parameter_set, *overrides, series=False)


def _pool(parameter_set, start, *overrides, series=False) -> RunSpec:
    x0, y0 = POOL_STARTS_FULL[start]
    position = () if start == "centre" else (f"vehicle.x0={x0!r}", f"vehicle.y0={y0!r}")
    return RunSpec("pool", parameter_set, tuple(position) + tuple(overrides), None, series)


def unique_runs(items) -> list[RunSpec]:
    """The distinct runs of a plan; a RunSpec asked for with and without series keeps them."""
    by_identity: dict[tuple, RunSpec] = {}
    for points in items.values():
        for spec in points.values():
            key = _identity(spec)
            known = by_identity.get(key)
            if known is None or (spec.series and not known.series):
                by_identity[key] = spec
    return list(by_identity.values())


def _identity(spec: RunSpec) -> tuple:
    return (spec.ssp, spec.parameter_set, spec.overrides, spec.step_size)


# ----------------------------------------------------------------------------------------------
# Running (worker processes)
# ----------------------------------------------------------------------------------------------

def execute(spec: RunSpec) -> dict:
    """Run one simulation in a scratch folder; return its metrics (and series if asked).

    Runs in a worker process: loading and unloading pythonfmu FMUs many times in one process is
    fragile, so every run gets a fresh process (max_tasks_per_child=1)."""
    from ..core import results as results_module
    from ..core.errors import SimulationError
    started = clock.monotonic()
    folder = Path(tempfile.mkdtemp(prefix="auh_reproduce_"))
    outcome = {"label": spec.label(), "complete": True}
    try:
        try:
            run = api.simulate(spec.archive, spec.parameter_set, step_size=spec.step_size,
                               overrides=list(spec.overrides), output_dir=folder,
                               make_plots=False, log=lambda _message: None,
                               stop_request=workers.stop_request())
            columns = run.columns
        except SimulationError as error:   # a run that fails is a result (the paper's "crash")
            outcome.update(complete=False, error=str(error))
            partial = folder / results_module.INCOMPLETE_NAME
            columns = results_module.read_csv(partial) if partial.exists() else {}
        outcome.update(run_metrics(columns))
        if spec.series and columns:
            outcome["series"] = downsampled_series(columns)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    outcome["wall_time_s"] = clock.monotonic() - started
    return outcome


def run_all(specs: list[RunSpec], workers: int, log=print) -> dict[tuple, dict]:
    """Run the specs in `workers` processes (workers.run_each), longest first."""
    ordered = sorted(specs, key=lambda s: (s.ssp != "pool", s.step_size or 1.0))
    results, interrupted = run_each(execute, ordered, workers, label=RunSpec.label,
                                    status=lambda o: f" ({o['wall_time_s']:.1f} s)", log=log)
    if interrupted:
        raise KeyboardInterrupt   # the report needs every run: the CLI says "interrupted"
    return {_identity(spec): outcome for spec, outcome in zip(ordered, results)}


# ----------------------------------------------------------------------------------------------
# Metrics of one run
# ----------------------------------------------------------------------------------------------

def _column(columns, name):
    return columns.get(name)


def run_metrics(columns: dict, last_window_s: float = LAST_WINDOW_S) -> dict:
    """The report's measures of one run, from its result columns (component.variable).

    - mae_x_e_m, mae_y_e_m: mean |x_e|, mean |y_e| over every sample (paper eq. 33);
    - mae_y_e_last_m: mean |y_e| over the last `last_window_s` (the steady phase);
    - max_abs_y_e_last_m;
    - mean_abs_tau_N_Nm: mean |tau_N| (the realized yaw moment); tau_N_saturated_fraction: share
      of samples where the heading controller asked for more than the propellers gave;
    - max_sideslip_rate_deg_s: max |d beta/dt| of the true sideslip beta = atan2(v, u) (unwrapped,
      finite differences between samples), where U > 0.05 m/s at both samples;
    - r_std_last_deg_s: standard deviation of the yaw rate over the last window (sustained
      oscillation: 0 in a steady turn);
    - beta_last_deg: mean true sideslip over the last window; max_abs_beta_hat_deg;
      beta_hat_mean_deg; rms_beta_hat_error_deg: RMS of beta_hat - beta over the run;
    - z_end_m (pool: depth reached); simulated_time_s.
    """
    t = _column(columns, "time")
    if t is None or len(t) < 2:
        return {"samples": 0 if t is None else int(len(t))}
    last = t >= t[-1] - last_window_s
    out = {"samples": int(len(t)), "simulated_time_s": float(t[-1] - t[0])}
    x_e, y_e = columns["guidance.x_e"], columns["guidance.y_e"]
    out["mae_x_e_m"] = float(np.mean(np.abs(x_e)))
    out["mae_y_e_m"] = float(np.mean(np.abs(y_e)))
    out["mae_y_e_last_m"] = float(np.mean(np.abs(y_e[last])))
    out["max_abs_y_e_last_m"] = float(np.max(np.abs(y_e[last])))
    out["min_y_e_m"] = float(np.min(y_e))
    tau_n = columns.get("autopilot.tau_N")          # absent with the kinematic plant
    demand = columns.get("autopilot.tau_N_demand")
    out["mean_abs_tau_N_Nm"] = float("nan") if tau_n is None else float(np.mean(np.abs(tau_n)))
    out["tau_N_saturated_fraction"] = float("nan") if tau_n is None else float(
        np.mean(np.abs(demand) > np.abs(tau_n) + 1e-6))
    beta = columns["vehicle.beta"]
    speed = columns["vehicle.U"]
    out["max_sideslip_rate_deg_s"] = max_rate_deg_s(t, beta, speed > MIN_SPEED_FOR_SIDESLIP_M_S)
    out["r_std_last_deg_s"] = float(np.degrees(np.std(columns["vehicle.r"][last])))
    out["beta_last_deg"] = float(np.degrees(np.mean(beta[last])))
    beta_hat = columns["guidance.beta_hat"]
    out["max_abs_beta_hat_deg"] = float(np.degrees(np.max(np.abs(beta_hat))))
    out["beta_hat_mean_deg"] = float(np.degrees(np.mean(beta_hat)))
    out["beta_hat_end_deg"] = float(np.degrees(beta_hat[-1]))
    out["rms_beta_hat_error_deg"] = float(np.degrees(np.sqrt(np.mean((beta_hat - beta) ** 2))))
    out["z_end_m"] = float(columns["vehicle.z"][-1])
    out.update(along_track_balance(columns, last))
    return out


def max_rate_deg_s(t, angle_rad, valid) -> float:
    """Largest |d angle/dt| [deg/s] between consecutive samples where both are valid; the angle
    is unwrapped first (atan2 jumps by 2 pi are not rates)."""
    rate = np.diff(np.unwrap(angle_rad)) / np.diff(t)
    both = valid[1:] & valid[:-1]
    return float(np.degrees(np.max(np.abs(rate[both])))) if both.any() else 0.0


def along_track_balance(columns, window) -> dict:
    """Where the mean along-track error of a window comes from.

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


def downsampled_series(columns) -> dict:
    """The time series the figures need, every FIGURE_SAMPLE_S."""
    t = columns["time"]
    step = max(1, int(round(FIGURE_SAMPLE_S / float(t[1] - t[0])))) if len(t) > 1 else 1
    names = {"t": "time", "x": "vehicle.x", "y": "vehicle.y", "z": "vehicle.z",
             "x_e": "guidance.x_e", "y_e": "guidance.y_e", "beta": "vehicle.beta",
             "beta_hat": "guidance.beta_hat", "tau_N": "autopilot.tau_N", "r": "vehicle.r"}
    return {key: columns[name][::step].tolist() for key, name in names.items() if name in columns}


# ----------------------------------------------------------------------------------------------
# Analyses from the FMUs' parameters
# ----------------------------------------------------------------------------------------------

def fmu_parameter_defaults(fmu_path) -> dict[str, float]:
    """Start values of an FMU's Real parameters (its documented defaults)."""
    from fmpy import read_model_description
    values = {}
    for variable in read_model_description(str(fmu_path), validate=False).modelVariables:
        if variable.causality == "parameter" and variable.type == "Real":
            values[variable.name] = float(variable.start)
    return values


def plant_parameters(vehicle_overrides: dict | None = None) -> dict:
    """The vehicle's and the autopilot's defaults (from the FMUs as built), with overrides."""
    vehicle = fmu_parameter_defaults(build.BUILD_DIR / "vehicle.fmu")
    vehicle.update(vehicle_overrides or {})
    autopilot = fmu_parameter_defaults(build.BUILD_DIR / "autopilot.fmu")
    return {
        "m11": vehicle["mass"] + vehicle["added_mass_surge_sway"],                 # kg
        "m66": vehicle["Iz"] + vehicle["added_inertia_yaw"],                       # kg.m2
        "d1": vehicle["damping_surge_sway_linear"],                                # N.s/m
        "d2": vehicle["damping_surge_sway_quadratic"],                             # kg/m
        "d1r": vehicle["damping_yaw_linear"],                                      # N.m.s
        "Kp": autopilot["Kp_psi"], "Ki": autopilot["Ki_psi"], "Kd": autopilot["Kd_psi"],
        "tau_N_max": 2.0 * autopilot["arm_y"] * autopilot["T_max_h"],              # N.m
    }


def steady_turn_sideslip(plant, surge_speed, yaw_rate) -> float:
    """beta [rad] of the steady turn (vehicle README, "Sideslip in a turn"):
    tan(beta) = v/u = -m11 r / (d1 + d2 U), U = u sqrt(1 + tan^2 beta); by fixed point."""
    tan_beta = 0.0
    for _ in range(200):
        speed = surge_speed * math.sqrt(1.0 + tan_beta ** 2)
        tan_beta = -plant["m11"] * yaw_rate / (plant["d1"] + plant["d2"] * speed)
    return math.atan(tan_beta)


def los_steady_offset(plant, surge_speed, radius, lookahead) -> dict:
    """Plain LOS on a circle turning to starboard: the steady cross-track offset [m].

    In the steady turn the heading loop's integral makes psi = psi_d and the course is the path
    tangent, so psi_d - alpha = atan(-y_e/Delta) = -beta: y_e = Delta tan(beta) < 0, outside the
    circle, on the radius R - y_e, where the yaw rate is r = U/(R - y_e) (U = u/cos beta over
    ground, u held at U_d by the speed loop). Solved by fixed-point iteration."""
    offset, beta = 0.0, 0.0
    for _ in range(200):
        speed = surge_speed / math.cos(beta)
        beta = steady_turn_sideslip(plant, surge_speed, speed / (radius - offset))
        offset = lookahead * math.tan(beta)
    return {"y_e_m": offset, "beta_deg": math.degrees(beta),
            "course_lag_s": plant["m11"] / (plant["d1"] + plant["d2"] * surge_speed)}


def loop_matrix(plant, law: str, speed, lookahead, *, k_eso=0.0, eso_heading=0, l_alos=0.0,
                sigma_ilos=0.0, h_td=0.05) -> np.ndarray:
    """A of the guidance-autopilot-plant loop linearised on a straight path (alpha = 0, y_e, psi,
    r, v, beta_hat small; surge speed held at U by its own loop).

    States [y_e, psi, r, v, I, b, v1, v2]: cross-track error, heading, yaw rate, sway velocity,
    the heading PID's integral action, the law's estimate (ALOS beta_hat, ILOS y_int, ESO
    beta_hat), the TD states (IELOS).
        y_e_dot = U psi + v                                   (kinematics, eq. 1)
        m66 r_dot = Kp (psi_d - psi) + I - Kd r - d1r r        (PID, derivative on r; vehicle yaw)
        m11 v_dot = -m11 U r - (d1 + d2 U) v                   (sway: Coriolis and drag)
        I_dot = Ki (psi_d - psi)
    LOS psi_d = -y_e/Delta; ALOS psi_d = -y_e/Delta - b, b_dot = l U y_e (eq. 31 for small
    errors); ILOS psi_d = -(y_e + sigma b)/Delta, b_dot = y_e/Delta (Caharija 2016);
    ELOS psi_d = -y_e/Delta - b with the ESO (eq. 8) divided by U: b_dot = k (y_e_dot/U - psi_ref
    - b), psi_ref = psi_d (eso_heading 0, as printed) or psi (1); IELOS passes b through the TD,
    which in its linear zone (|v1 - b + 2 h0 v2| < r h0^2) is v1_ddot = -(v1 - b)/h0^2 - 2 v1_dot/h0
    (fhan = -r a/d, a = v1 - b + 2 h0 v2, d = r h0^2), and psi_d uses v1 (saturation inactive)."""
    n = 8
    Y, P, R, V, I, B, V1, V2 = range(n)
    a = np.zeros((n, n))
    psi_d = np.zeros(n)
    psi_d[Y] = -1.0 / lookahead
    if law in ("ALOS", "ELOS"):
        psi_d[B] = -1.0
    elif law == "IELOS":
        psi_d[V1] = -1.0
    elif law == "ILOS":
        psi_d[Y] = -1.0 / lookahead
        psi_d[B] = -sigma_ilos / lookahead
    a[Y, P], a[Y, V] = speed, 1.0
    a[P, R] = 1.0
    a[R, :] += plant["Kp"] * psi_d / plant["m66"]
    a[R, P] -= plant["Kp"] / plant["m66"]
    a[R, I] += 1.0 / plant["m66"]
    a[R, R] -= (plant["Kd"] + plant["d1r"]) / plant["m66"]
    a[V, R] = -speed
    a[V, V] = -(plant["d1"] + plant["d2"] * speed) / plant["m11"]
    a[I, :] += plant["Ki"] * psi_d
    a[I, P] -= plant["Ki"]
    if law == "ALOS":
        a[B, Y] = l_alos * speed
    elif law == "ILOS":
        a[B, Y] = 1.0 / lookahead
    elif law in ("ELOS", "IELOS"):
        a[B, :] += k_eso * a[Y, :] / speed
        a[B, B] -= k_eso
        if eso_heading == 0:
            a[B, :] -= k_eso * psi_d
        else:
            a[B, P] -= k_eso
    if law == "IELOS":
        a[V1, V2] = 1.0
        a[V2, V1] = -1.0 / h_td ** 2
        a[V2, B] = 1.0 / h_td ** 2
        a[V2, V2] = -2.0 / h_td
    used = {"LOS": [Y, P, R, V, I], "ALOS": [Y, P, R, V, I, B], "ILOS": [Y, P, R, V, I, B],
            "ELOS": [Y, P, R, V, I, B], "IELOS": list(range(n))}[law]
    return a[np.ix_(used, used)]


def dominant_mode(matrix) -> dict:
    """The eigenvalue of largest real part: growth rate [1/s] and period [s] (None if real)."""
    eigenvalues = np.linalg.eigvals(matrix)
    lead = eigenvalues[np.argmax(eigenvalues.real)]
    period = 2.0 * math.pi / abs(lead.imag) if abs(lead.imag) > 1e-9 else None
    return {"growth_rate_1_s": float(lead.real), "period_s": period}


def stability_analysis(plant) -> dict:
    """The linearised loop's dominant mode for the paper's laws and a range of ESO gains."""
    speed, lookahead = CIRCLE_SPEED_M_S, CIRCLE_DELTA_M
    out = {"LOS": dominant_mode(loop_matrix(plant, "LOS", speed, lookahead)),
           "ALOS": dominant_mode(loop_matrix(plant, "ALOS", speed, lookahead,
                                             l_alos=ALOS_GAIN_CIRCLE)),
           "ILOS": dominant_mode(loop_matrix(plant, "ILOS", speed, lookahead,
                                             sigma_ilos=ILOS_SIGMA_M_S)),
           "eso": []}
    for k in (0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0):
        row = {"k": k}
        for heading in (0, 1):
            for law in ("ELOS", "IELOS"):
                mode = dominant_mode(loop_matrix(plant, law, speed, lookahead, k_eso=k,
                                                 eso_heading=heading))
                row[f"{law}_{'psi_d' if heading == 0 else 'psi'}"] = mode
        out["eso"].append(row)
    # Heading lag alone (no sideslip dynamics): the sway drag made very large.
    stiff = dict(plant, d2=1e9)
    out["eso_without_sideslip"] = {
        f"k={k:g}": {h: dominant_mode(loop_matrix(stiff, "ELOS", speed, lookahead, k_eso=k,
                                                  eso_heading=i))["growth_rate_1_s"]
                     for i, h in enumerate(("psi_d", "psi"))} for k in (0.5, 2.0, 10.0)}
    return out


def pool_stability(plant) -> dict:
    """The pool's gains (U = 0.3, Delta = 10) in the linearised loop, and ALOS's own damping."""
    speed, lookahead = POOL_SPEED_M_S, POOL_DELTA_M
    out = {law: dominant_mode(loop_matrix(plant, law, speed, lookahead, k_eso=POOL_ESO_GAIN,
                                          l_alos=POOL_ALOS_GAIN, sigma_ilos=ILOS_SIGMA_M_S,
                                          h_td=0.1))
           for law in ("LOS", "ALOS", "ILOS", "ELOS", "IELOS")}
    out["ELOS_psi"] = dominant_mode(loop_matrix(plant, "ELOS", speed, lookahead,
                                                k_eso=POOL_ESO_GAIN, eso_heading=1))
    # ALOS with an ideal plant (course = psi_d): s^2 + (U/Delta) s + l U^2 = 0.
    out["alos_ideal_damping"] = 1.0 / (2.0 * lookahead * math.sqrt(POOL_ALOS_GAIN))
    out["ilos_ideal_damping"] = math.sqrt(speed / ILOS_SIGMA_M_S) / 2.0
    return out


def alos_adaptation_time_s(gain, speed, lookahead) -> float:
    """Slow root of s^2 + (U/Delta) s + l U^2 (ALOS with an ideal plant): about 1/(l U Delta)."""
    roots = np.roots([1.0, speed / lookahead, gain * speed ** 2])
    return float(1.0 / np.min(np.abs(roots.real)))


def sampling_offset_m(step, speed=CIRCLE_SPEED_M_S, dt_internal=GUIDANCE_DT_INTERNAL_S,
                      kappa=10.0) -> float:
    """The x_e the guidance reports at the communication points when the vehicle moves exactly
    along a straight path at `speed` (fmus/guidance/README.md, "Sampling offset").

    The master's Gauss-Seidel order hands the guidance the position at the end of the step; it
    holds it over n = ceil(h/dt_internal) explicit Euler sub-steps of dt = h/n, in which
    x_e <- (1 - kappa dt) x_e - U dt. The periodic solution (x_e jumps by U h when the next
    position arrives) is x_e* = U h a^n / (1 - a^n) - U/kappa with a = 1 - kappa dt; to first
    order in kappa dt this is the README's -U (h + dt)/2."""
    substeps = max(1, math.ceil(step / dt_internal - 1e-9))
    dt = step / substeps
    if kappa * dt < 1e-9:
        return -speed * (step + dt) / 2.0
    decay = (1.0 - kappa * dt) ** substeps
    return speed * step * decay / (1.0 - decay) - speed / kappa


# ----------------------------------------------------------------------------------------------
# Criteria and claims
# ----------------------------------------------------------------------------------------------

def relative_error(ours, paper) -> float:
    return (ours - paper) / paper


def evaluate_criteria(cases: dict, halved: dict) -> list[dict]:
    """Issue 5's criteria from the six cases' MAE (cases[c]["mae_y_e_m"] ...) and the halved-step
    runs. Each: id, text, value (what is compared), target, met."""
    ye = {c: cases[c]["mae_y_e_m"] for c in CASES}
    xe = {c: cases[c]["mae_x_e_m"] for c in CASES}
    out = []

    def add(ident, text, value, target, met):
        out.append({"id": ident, "criterion": text, "value": value, "target": target,
                    "met": bool(met)})

    add("ye_los_above_alos", "y_e: LOS above ALOS", f"LOS {ye[1]:.4f} m, ALOS {ye[2]:.4f} m",
        "LOS > ALOS", ye[1] > ye[2])
    best = min(ye[3], ye[5], ye[6])
    add("ye_alos_above_best_eso", "y_e: ALOS above the lowest of cases 3, 5 and 6",
        f"ALOS {ye[2]:.4f} m, lowest {best:.4f} m", "ALOS > min(3, 5, 6)", ye[2] > best)
    for c in (3, 5, 6):
        err = relative_error(ye[c], PAPER_MAE[c][1])
        add(f"ye_case{c}_within_20pct", f"y_e of case {c} within 20 % of the paper's "
            f"{PAPER_MAE[c][1]}", f"{ye[c]:.4f} m ({100 * err:+.1f} %)", "|error| <= 20 %",
            abs(err) <= TOL_CASES_YE)
    err = relative_error(ye[1], PAPER_MAE[1][1])
    add("ye_los_within_25pct", "y_e of LOS within 25 % of 1.4261",
        f"{ye[1]:.4f} m ({100 * err:+.1f} %)", "|error| <= 25 %", abs(err) <= TOL_LOS_YE)
    err = relative_error(xe[4], PAPER_MAE[4][0])
    add("xe_case4_within_25pct", "x_e of case 4 within 25 % of 0.3809",
        f"{xe[4]:.4f} m ({100 * err:+.1f} %)", "|error| <= 25 %", abs(err) <= TOL_CASE4_XE)
    others = max(xe[c] for c in CASES if c != 4)
    add("xe_case4_over_5x_others", "x_e of case 4 more than 5 times every other case",
        f"{xe[4]:.4f} m vs largest other {others:.4f} m ({xe[4] / others:.1f} x)", "> 5 x",
        xe[4] > CASE4_XE_FACTOR * others)
    for variable in ("y_e", "x_e"):
        changes = {c: relative_error(halved[c][f"mae_{variable}_m"], cases[c][f"mae_{variable}_m"])
                   for c in CASES}
        worst = max(changes, key=lambda c: abs(changes[c]))
        add(f"halving_{variable}_below_2pct", f"halving the step changes no MAE of {variable} "
            f"by more than 2 %", f"largest change {100 * changes[worst]:+.2f} % (case {worst})",
            "|change| <= 2 %", all(abs(v) <= TOL_HALVING for v in changes.values()))
    return out


def _mean(values):
    return float(np.mean(values)) if len(values) else float("nan")


def paper_claims(report: dict) -> list[dict]:
    """Each result claimed by the paper (sections 4.2, 4.3, 5), our evidence, and a verdict."""
    cases, sweep, pool = report["cases"], report["sweep"], report["pool_summary"]
    ye = {c: cases[str(c)]["mae_y_e_m"] for c in CASES}
    xe = {c: cases[str(c)]["mae_x_e_m"] for c in CASES}
    tau = {c: cases[str(c)]["mean_abs_tau_N_Nm"] for c in CASES}
    rstd = {c: cases[str(c)]["r_std_last_deg_s"] for c in CASES}
    claims = []

    def add(claim, evidence, verdict):
        claims.append({"claim": claim, "evidence": evidence, "verdict": verdict})

    ranking_ok = ye[1] > ye[2] > ye[4] and ye[4] >= max(ye[3], ye[5], ye[6]) * 0.95
    add("y_e ranking: case 1 > case 2 > case 4 ~ cases 3/5/6 (Table 5)",
        "y_e MAE " + ", ".join(f"case {c} {ye[c]:.3f}" for c in CASES),
        "reproduced" if ranking_ok else "not reproduced")
    x_rank_ok = xe[4] > xe[1] > xe[2] and xe[2] >= 0.8 * max(xe[3], xe[5], xe[6])
    add("x_e ranking: case 4 > case 1 > case 2 ~ cases 3/5/6 (Table 5)",
        "x_e MAE " + ", ".join(f"case {c} {xe[c]:.4f}" for c in CASES) + "; the x_e of cases "
        "1 and 2 is mostly the sampling offset of the zero-order hold (see step halving)",
        "partly: case 4 is far the largest, but LOS and ALOS have the smallest x_e"
        if xe[4] > 5 * max(xe[c] for c in CASES if c != 4) and not x_rank_ok
        else ("reproduced" if x_rank_ok else "not reproduced"))
    overshoot = all(cases[str(c)]["min_y_e_m"] < 1.5 * cases[str(c)]["max_abs_y_e_last_m"] * -1
                    for c in (1, 2))
    eso_settle = max(cases[str(c)]["max_abs_y_e_last_m"] for c in (3, 4, 5, 6))
    add("LOS and ALOS overshoot the path; ELOS and IELOS converge without overshoot",
        "most negative y_e (beyond the path, outside the circle): " + ", ".join(
            f"case {c} {cases[str(c)]['min_y_e_m']:.2f} m" for c in CASES) + "; largest |y_e| "
        "in the last 50 s: " + ", ".join(
            f"case {c} {cases[str(c)]['max_abs_y_e_last_m']:.2f} m" for c in CASES),
        ("LOS and ALOS overshoot beyond their steady offset, as in the paper; " if overshoot
         else "LOS and ALOS do not overshoot; ")
        + ("but ELOS and IELOS do not converge: they keep oscillating about the path (limit "
           "cycle, see the stability analysis)" if eso_settle > 0.1
           else "ELOS and IELOS converge"))
    alos_time = report["analysis"]["alos_adaptation_time_s"]
    alos = cases["2"]
    wrong_way = alos["beta_hat_mean_deg"] * alos["beta_last_deg"] < 0.0
    add("ALOS converges towards the path over time, LOS keeps a deviation",
        f"y_e MAE in the last 50 s: LOS {cases['1']['mae_y_e_last_m']:.3f} m, ALOS "
        f"{alos['mae_y_e_last_m']:.3f} m; ALOS with l = 0.005 adapts with a time constant "
        f"of {alos_time:.0f} s (slow root of s^2 + (U/Delta) s + l U^2), longer than the 150 s "
        f"run; its estimate averages {alos['beta_hat_mean_deg']:+.1f} deg against a sideslip of "
        f"{alos['beta_last_deg']:+.1f} deg to cancel"
        + ("; the approach from the circle's centre (y_e > 0) drives it the wrong way first"
           if wrong_way else ""),
        "not reproduced: ALOS is slightly worse than LOS over 150 s"
        if ye[2] >= ye[1] else "partly")
    crash = sweep.get("ELOS/psi_d/2")
    if crash is not None:
        status = "complete" if crash["complete"] else "FAILED"
        add("ELOS with k = 2 and kappa = 10 fails ('the simulation code crashes'), hence "
            "kappa = 0.3 for case 4",
            f"ELOS k = 2, kappa = 10: the run is {status}; y_e MAE "
            f"{crash['mae_y_e_m']:.3f} m, x_e {crash['mae_x_e_m']:.4f} m, max |beta_hat| "
            f"{crash['max_abs_beta_hat_deg']:.0f} deg",
            "not reproduced: no failure" if crash["complete"] else "reproduced: the run fails")
    add("IELOS lowers the autopilot torque against ELOS, whatever k",
        f"mean |tau_N|: case 3 (ELOS k = 10) {tau[3]:.1f}, case 5 (IELOS k = 10) {tau[5]:.1f}; "
        f"case 4 (ELOS k = 2, kappa = 0.3) {tau[4]:.1f}, case 6 (IELOS k = 2) {tau[6]:.1f} N.m"
        + _sweep_torque_text(sweep),
        "reproduced (ESO on psi_d, as printed): lower, though the limit cycle remains"
        if tau[5] < tau[3] and tau[6] < tau[4] else "not reproduced")
    add("IELOS's tracking differentiator removes the buffeting of beta_hat and tracks beta "
        "(cases 5, 6; the text swaps the labels)",
        "RMS(beta_hat - beta): " + ", ".join(
            f"case {c} {cases[str(c)]['rms_beta_hat_error_deg']:.0f} deg" for c in (3, 4, 5, 6))
        + "; max |beta_hat|: " + ", ".join(
            f"case {c} {cases[str(c)]['max_abs_beta_hat_deg']:.0f} deg" for c in (3, 4, 5, 6))
        + "; the TD's linear zone is a critically damped filter of 1/h = 20 rad/s, far faster "
        "than the ~0.6 rad/s oscillation, so it smooths little; the saturation at pi bounds it",
        "not reproduced: beta_hat of IELOS is bounded at +-180 deg but does not track beta")
    add("the true sideslip changes at up to 103 deg/s (case 5) and about 74 deg/s (cases 4, 6)",
        "max |d beta/dt|: " + ", ".join(
            f"case {c} {cases[str(c)]['max_sideslip_rate_deg_s']:.0f}" for c in CASES) + " deg/s",
        "same order (tens of deg/s with ELOS and IELOS, a few with LOS and ALOS)")
    add("IELOS performs well whatever the bandwidth; ELOS varies strongly with it; the larger k, "
        "the better the ESO (section 5)",
        _sweep_text(sweep),
        "not reproduced: in this plant both laws are best at the lowest k and degrade above about "
        "0.2 1/s, where the loop loses stability")
    add("sustained oscillation (std of r in the last 50 s)",
        ", ".join(f"case {c} {rstd[c]:.1f} deg/s" for c in CASES),
        "ELOS and IELOS oscillate without end (limit cycle); LOS and ALOS settle")
    if pool:
        elos = pool.get("ELOS")
        ielos = pool.get("IELOS")
        if elos and ielos:
            add("pool: ELOS fails at k = 0.1 (chaotic trajectory) while IELOS converges",
                f"ELOS y_e MAE {elos['mae_y_e_m']:.3f} m (last 50 s {elos['mae_y_e_last_m']:.3f}),"
                f" IELOS {ielos['mae_y_e_m']:.3f} m; ELOS with the ESO on the measured heading "
                f"{pool.get('ELOS-measured', {}).get('mae_y_e_m', float('nan')):.3f} m; the "
                "linearised loop is stable at k = 0.1",
                "not reproduced: ELOS converges like IELOS"
                if elos["complete_all"] and elos["mae_y_e_last_m"] < 0.1 else "reproduced")
        alos = pool.get("ALOS")
        if alos:
            add("pool: ALOS (l = 0.2) converges (y_e MAE 0.2641 m)",
                f"ALOS y_e MAE {alos['mae_y_e_m']:.3f} m, last 50 s {alos['mae_y_e_last_m']:.3f} "
                f"m; with Delta = 10 and U = 0.3 the law's own linearisation s^2 + (U/Delta) s + "
                f"l U^2 has damping {report['analysis']['pool']['alos_ideal_damping']:.2f}, and "
                f"the full loop's dominant mode grows at "
                f"{report['analysis']['pool']['ALOS']['growth_rate_1_s']:+.3f} 1/s",
                "not reproduced: ALOS oscillates" if alos["mae_y_e_last_m"] > 0.5 else "reproduced")
        los = pool.get("LOS")
        if los and ielos:
            add("pool: IELOS has the lowest MAE; LOS keeps a steady deviation",
                f"y_e MAE: LOS {los['mae_y_e_m']:.3f}, IELOS {ielos['mae_y_e_m']:.3f} m; LOS x_e "
                f"{los['mae_x_e_m']:.4f} m (paper 0.9439)",
                "reproduced for y_e" if ielos["mae_y_e_m"] < los["mae_y_e_m"] else "not reproduced")
    return claims


def _sweep_torque_text(sweep) -> str:
    pairs = []
    for key, value in sweep.items():
        law, heading, k = key.split("/")
        if law == "ELOS" and heading == "psi_d":
            other = sweep.get(f"IELOS/{heading}/{k}")
            if other:
                pairs.append(f"k = {k}: ELOS {value['mean_abs_tau_N_Nm']:.0f} / IELOS "
                             f"{other['mean_abs_tau_N_Nm']:.0f}")
    return ("; at kappa = 10: " + ", ".join(pairs) + " N.m") if pairs else ""


def _sweep_text(sweep) -> str:
    parts = []
    for law in ("ELOS", "IELOS"):
        points = sorted(((float(k.split("/")[2]), v) for k, v in sweep.items()
                         if k.startswith(f"{law}/psi_d/")), key=lambda p: p[0])
        parts.append(f"{law} y_e MAE by k: " + ", ".join(f"{k:g}: {v['mae_y_e_m']:.3f}"
                                                        for k, v in points))
    return "; ".join(parts)


# ----------------------------------------------------------------------------------------------
# The report
# ----------------------------------------------------------------------------------------------

def summarize_pool(pool_runs: dict) -> dict:
    """Per law: mean, min and max over the start points of each measure."""
    by_law: dict[str, list[dict]] = {}
    for key, metrics in pool_runs.items():
        by_law.setdefault(key.split("/")[0], []).append(metrics)
    out = {}
    for law, runs in by_law.items():
        entry = {"starts": len(runs), "complete_all": all(r["complete"] for r in runs)}
        for name in ("mae_x_e_m", "mae_y_e_m", "mae_y_e_last_m", "mean_abs_tau_N_Nm", "z_end_m",
                     "max_abs_beta_hat_deg", "r_std_last_deg_s"):
            values = [r[name] for r in runs if name in r]
            entry[name] = _mean(values)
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
    return {law: {speed: {"mae_y_e_mean_m": _mean(c["y_e"]), "mae_y_e_max_m": max(c["y_e"]),
                          "mae_x_e_mean_m": _mean(c["x_e"]), "directions": len(c["y_e"]),
                          "complete": c["complete"]}
                  for speed, c in speeds.items()} for law, speeds in out.items()}


def build_report(items, outcomes, *, quick, step, wall_time_s, workers) -> dict:
    """Assemble every number of the report (the JSON) from the plan and the run outcomes."""
    def metrics(spec):
        return outcomes[_identity(spec)]

    report: dict = {"mode": "quick" if quick else "full", "step_size_s": step,
                    "halved_step_size_s": step / 2.0, "runs": len(outcomes),
                    "workers": workers, "wall_time_s": wall_time_s,
                    "cpu_time_of_runs_s": float(sum(o["wall_time_s"] for o in outcomes.values()))}
    for item, points in items.items():
        report[item] = {point: {k: v for k, v in metrics(spec).items() if k != "series"}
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
    report["halving"] = {
        str(c): {"predicted_x_e_offset_change_m": abs(sampling_offset_m(step / 2.0)
                                                      - sampling_offset_m(step)),
                 **{f"change_{v}": relative_error(halved[c][f"mae_{v}_m"], cases[c][f"mae_{v}_m"])
                    for v in ("x_e", "y_e")},
                 **{f"delta_mae_{v}_m": halved[c][f"mae_{v}_m"] - cases[c][f"mae_{v}_m"]
                    for v in ("x_e", "y_e")}} for c in CASES}
    plant = plant_parameters()
    los = los_steady_offset(plant, CIRCLE_SPEED_M_S, CIRCLE_RADIUS_M, CIRCLE_DELTA_M)
    implied_offset = (PAPER_MAE[1][1] - PAPER_MAE[3][1]) * 150.0 / (150.0 - 20.0)
    implied_tan_beta = implied_offset / CIRCLE_DELTA_M
    implied_rate = CIRCLE_SPEED_M_S / (CIRCLE_RADIUS_M + implied_offset)
    pool_plant = plant_parameters(_pool_vehicle_values())
    report["analysis"] = {
        "plant": plant,
        "los_steady_offset": los,
        "paper_implied_los_offset_m": implied_offset,
        "paper_implied_sideslip_deg": math.degrees(math.atan(implied_tan_beta)),
        "paper_implied_course_lag_s": implied_tan_beta / implied_rate,
        "alos_adaptation_time_s": alos_adaptation_time_s(ALOS_GAIN_CIRCLE, CIRCLE_SPEED_M_S,
                                                         CIRCLE_DELTA_M),
        "stability": stability_analysis(plant),
        "pool": pool_stability(pool_plant),
        "sampling_offset_m": {"h": sampling_offset_m(step), "h/2": sampling_offset_m(step / 2.0)},
    }
    report["pool_summary"] = summarize_pool(report["pool"])
    report["currents_summary"] = summarize_currents(report["currents"])
    report["claims"] = paper_claims(report)
    return report


def _pool_vehicle_values() -> dict:
    for parameter_set in api.inspect(POOL_SSP)["parameter_sets"]:
        if parameter_set["component"] == "vehicle":
            return {k: float(v) for k, v in parameter_set["values"].items()}
    return {}


def series_of(items, outcomes, item) -> dict:
    return {point: outcomes[_identity(spec)].get("series")
            for point, spec in items[item].items() if spec.series}


# ----------------------------------------------------------------------------------------------
# Figures
# ----------------------------------------------------------------------------------------------

def write_figures(items, outcomes, report, folder: Path) -> list[str]:
    """The PNG figures; returns their file names."""
    from . import plots  # matplotlib only when plotting (plots sets the Agg backend)
    plt = plots.plt

    cases = series_of(items, outcomes, "cases")
    names = []
    theta = np.linspace(0.0, 2.0 * math.pi, 361)

    def save(fig, name):
        fig.tight_layout()
        fig.savefig(folder / name, dpi=110)
        plt.close(fig)
        names.append(name)

    def circle(ax, radius=CIRCLE_RADIUS_M):
        ax.plot(radius * np.sin(theta), radius * np.cos(theta), "k--", lw=1, label="path")

    fig, axes = plt.subplots(2, 3, figsize=(13, 8.5))
    for ax, c in zip(axes.flat, CASES):
        s = cases[str(c)]
        circle(ax)
        ax.plot(s["y"], s["x"], lw=1.2, label="vehicle")
        ax.plot(s["y"][:1], s["x"][:1], "go", ms=4, label="start")
        ax.set_title(f"case {c}: {CASE_LAW[c]}", fontsize=10)
        plots.plan_view(ax)
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=8, loc="lower left")
    fig.suptitle("Trajectories against the R = 10 m circle (NED seen from above)")
    save(fig, "fig_trajectories.png")

    fig, axes = plt.subplots(2, 1, figsize=(11, 8), sharex=True)
    for c in CASES:
        s = cases[str(c)]
        for ax in axes:
            ax.plot(s["t"], s["y_e"], lw=1, label=f"case {c}: {CASE_LAW[c]}")
    axes[0].set_ylabel("y_e [m]")
    axes[1].set_ylim(-2.0, 2.0)
    axes[1].set_ylabel("y_e [m] (zoom)")
    axes[1].set_xlabel("t [s]")
    axes[0].legend(fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].set_title("Cross-track error of the six cases")
    save(fig, "fig_cross_track.png")

    fig, axes = plt.subplots(2, 2, figsize=(13, 8), sharex=True)
    for ax, c in zip(axes.flat, (3, 4, 5, 6)):
        s = cases[str(c)]
        ax.plot(s["t"], np.degrees(s["beta"]), lw=1, label="true beta (vehicle)")
        ax.plot(s["t"], np.degrees(s["beta_hat"]), lw=1, label="beta_hat (guidance)")
        ax.set_ylim(-250, 250)
        ax.set_title(f"case {c}: {CASE_LAW[c]} (max |beta_hat| "
                     f"{report['cases'][str(c)]['max_abs_beta_hat_deg']:.0f} deg)", fontsize=10)
        ax.set_ylabel("[deg] (clipped at +-250)")
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("t [s]")
    axes.flat[0].legend(fontsize=8)
    save(fig, "fig_sideslip.png")

    fig, axes = plt.subplots(2, 1, figsize=(12, 7), sharex=True)
    for ax, pair in zip(axes, ((3, 5), (4, 6))):
        for c in pair:
            s = cases[str(c)]
            ax.plot(s["t"], s["tau_N"], lw=0.8, label=f"case {c}: {CASE_LAW[c]} (mean |tau_N| "
                    f"{report['cases'][str(c)]['mean_abs_tau_N_Nm']:.0f} N.m)")
        ax.axhline(report["analysis"]["plant"]["tau_N_max"], color="k", lw=0.6, ls=":")
        ax.axhline(-report["analysis"]["plant"]["tau_N_max"], color="k", lw=0.6, ls=":")
        ax.set_ylabel("tau_N [N.m]")
        ax.legend(fontsize=8, loc="upper right")
        ax.grid(alpha=0.3)
    axes[1].set_xlabel("t [s]")
    axes[0].set_title("Realized yaw moment (dotted: the propellers' limit)")
    save(fig, "fig_torque.png")

    pool = series_of(items, outcomes, "pool")
    if pool:
        fig, axes = plt.subplots(1, 3, figsize=(16, 5))
        circle(axes[0])
        for key, s in sorted(pool.items()):
            if s is None:
                continue
            law = key.split("/")[0]
            axes[0].plot(s["y"], s["x"], lw=1, label=law)
            axes[1].plot(s["t"], s["y_e"], lw=1, label=law)
            axes[2].plot(s["t"], s["z"], lw=1, label=law)
        plots.plan_view(axes[0])
        axes[0].set_title("Pool: trajectories from the patch centre")
        axes[1].set_xlabel("t [s]")
        axes[1].set_ylabel("y_e [m]")
        axes[1].set_title("Pool: cross-track error")
        axes[2].set_xlabel("t [s]")
        axes[2].set_ylabel("z [m] (down)")
        axes[2].invert_yaxis()
        axes[2].set_title("Pool: depth, 3 m to 4 m")
        for ax in axes:
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
        save(fig, "fig_pool.png")

    sweep = report["sweep"]
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8))
    for law, marker in (("ELOS", "o"), ("IELOS", "s")):
        for heading, style in (("psi_d", "-"), ("psi", "--")):
            points = sorted(((float(k.split("/")[2]), v) for k, v in sweep.items()
                             if k.startswith(f"{law}/{heading}/")), key=lambda p: p[0])
            if not points:
                continue
            ks = [p[0] for p in points]
            label = f"{law}, ESO on {heading}"
            axes[0].plot(ks, [p[1]["mae_y_e_m"] for p in points], style, marker=marker,
                         label=label)
            axes[1].plot(ks, [p[1]["mean_abs_tau_N_Nm"] for p in points], style, marker=marker,
                         label=label)
    for ax, ylabel in zip(axes, ("MAE y_e [m]", "mean |tau_N| [N.m]")):
        ax.set_xscale("log")
        ax.set_xlabel("ESO bandwidth k [1/s] (Delta = 2, kappa = 10)")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    axes[0].set_title("Bandwidth sweep on the circle, 150 s")
    save(fig, "fig_sweep.png")

    currents = report["currents_summary"]
    fig, ax = plt.subplots(figsize=(8, 4.8))
    for law, speeds in currents.items():
        points = sorted((float(s), v) for s, v in speeds.items())
        ax.plot([p[0] for p in points], [p[1]["mae_y_e_mean_m"] for p in points], marker="o",
                label=law)
    ax.set_xlabel("current speed [m/s]")
    ax.set_ylabel("MAE y_e [m] (mean over directions)")
    ax.set_title("The laws in a constant ocean current (circle, 150 s)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, "fig_currents.png")
    return names


# ----------------------------------------------------------------------------------------------
# Markdown
# ----------------------------------------------------------------------------------------------

def _f(value, digits=4):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value:.{digits}f}"


def _table(header, rows) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(cell).replace("|", "\\|") for cell in row) + " |"
              for row in rows]
    return lines + [""]


def markdown(report: dict, figures: list[str]) -> str:
    """The report as Markdown (every number from `report`)."""
    cases, analysis = report["cases"], report["analysis"]
    command = "orchestrator reproduce" + (" --quick" if report["mode"] == "quick" else "")
    lines = ["# Reproduction of the IELOS paper: six simulation cases and the pool scenario", "",
             f"Generated by `{command}`"
             f" ({report['mode']} mode): {report['runs']} simulations, communication step "
             f"{report['step_size_s']:g} s (Gauss-Seidel), {report['wall_time_s']:.0f} s wall time "
             f"on {report['workers']} worker processes. The findings are told in "
             "docs/reproduction.md; every number here is in report.json.", "",
             "Model choices that shape the numbers (each documented in its block's README): the "
             "plant's coefficients are engineering estimates (added mass of the equivalent oblate "
             "spheroid, Cd = 0.4 on the 1.8 m x 1.6 m silhouette), the heading PID is designed for "
             "1 rad/s, the ESO is fed the desired heading psi_d as printed in the paper's eq. (8), "
             "the vehicle starts at the circle's centre heading north at 0.5 m/s, and the runs "
             "last 150 s.", ""]

    lines += ["## 1. The six simulation cases (paper Tables 4 and 5)", ""]
    rows = []
    for c in CASES:
        e = cases[str(c)]
        rows.append([c, e["law"], _f(e["paper_mae_x_e_m"]), _f(e["mae_x_e_m"]),
                     _f(e["ratio_x_e"], 2), _f(e["paper_mae_y_e_m"]), _f(e["mae_y_e_m"]),
                     _f(e["ratio_y_e"], 2), _f(e["mae_y_e_last_m"], 3)])
    lines += _table(["case", "law", "paper x_e [m]", "ours x_e [m]", "ratio", "paper y_e [m]",
                     "ours y_e [m]", "ratio", "ours y_e, last 50 s [m]"], rows)
    rows = []
    for c in CASES:
        e = cases[str(c)]
        rows.append([c, e["law"], _f(e["mean_abs_tau_N_Nm"], 1),
                     _f(100 * e["tau_N_saturated_fraction"], 1),
                     _f(e["max_sideslip_rate_deg_s"], 1), _f(e["r_std_last_deg_s"], 2),
                     _f(e["max_abs_beta_hat_deg"], 0), _f(e["rms_beta_hat_error_deg"], 1),
                     "yes" if e["complete"] else "NO"])
    lines += _table(["case", "law", "mean abs(tau_N) [N.m]", "tau_N saturated [% of time]",
                     "max abs(d beta/dt) [deg/s]", "std r, last 50 s [deg/s]",
                     "max abs(beta_hat) [deg]", "RMS(beta_hat - beta) [deg]", "complete"], rows)
    for name, caption in (("fig_trajectories.png", "Trajectories"),
                          ("fig_cross_track.png", "y_e over time, all cases"),
                          ("fig_sideslip.png", "beta_hat against the true beta, cases 3 to 6"),
                          ("fig_torque.png", "tau_N, cases 3 and 5, cases 4 and 6")):
        if name in figures:
            lines += [f"![{caption}]({name})", ""]

    lines += ["## 2. The criteria of the issue", ""]
    lines += _table(["criterion", "value", "target", "met"],
                    [[c["criterion"], c["value"], c["target"], "yes" if c["met"] else "**NO**"]
                     for c in report["criteria"]])
    unmet = [c for c in report["criteria"] if not c["met"]]
    lines += [f"{len(report['criteria']) - len(unmet)} of {len(report['criteria'])} criteria are "
              "met." + (" Not met: " + "; ".join(f"{c['criterion']} ({c['value']})" for c in unmet)
                        + ". Sections 3 and 4 give the evidence." if unmet else ""), ""]

    lines += ["## 3. Step halving", "",
              f"The six cases again at h/2 = {report['halved_step_size_s']:g} s. The guidance "
              "holds its inputs over a step (zero-order hold), so the sampled x_e carries an "
              "offset of about -U (h + dt)/2 (`sampling_offset_m`): "
              f"{_f(analysis['sampling_offset_m']['h'], 5)} m at h and "
              f"{_f(analysis['sampling_offset_m']['h/2'], 5)} m at h/2. Where the along-track "
              "tracking is good (kappa = 10) the x_e MAE is of that size, so it moves by about "
              "the change of the offset (column 'offset change'): a first-order discretisation "
              "effect of the co-simulation, not a property of the laws. The guidance integrates "
              "with its own 0.005 s sub-step at both steps; the plant and the autopilot sub-step "
              "at h.", ""]
    rows = []
    for c in CASES:
        h = report["halving"][str(c)]
        rows.append([c, _f(cases[str(c)]["mae_x_e_m"]), _f(report["halved"][str(c)]["mae_x_e_m"]),
                     _f(100 * h["change_x_e"], 2), _f(h["predicted_x_e_offset_change_m"], 5),
                     _f(cases[str(c)]["mae_y_e_m"]), _f(report["halved"][str(c)]["mae_y_e_m"]),
                     _f(100 * h["change_y_e"], 2)])
    lines += _table(["case", "x_e at h [m]", "x_e at h/2 [m]", "change [%]",
                     "offset change [m]", "y_e at h [m]", "y_e at h/2 [m]", "change [%]"], rows)

    lines += ["## 4. The paper's claims and our evidence", ""]
    lines += _table(["claim of the paper", "our evidence", "verdict"],
                    [[c["claim"], c["evidence"], c["verdict"]] for c in report["claims"]])

    los = analysis["los_steady_offset"]
    lines += ["### Why LOS stays below the paper's 1.4261 m", "",
              f"Plain LOS keeps the steady offset y_e = Delta tan(beta) of the turn's sideslip. "
              f"Our plant turns the 10 m circle at 0.5 m/s with beta = {los['beta_deg']:.1f} deg "
              f"(tan beta = -m11 r/(d1 + d2 U), course lag m11/(d1 + d2 U) = "
              f"{los['course_lag_s']:.2f} s), so y_e = {los['y_e_m']:.3f} m; the simulated LOS "
              f"keeps {cases['1']['mae_y_e_last_m']:.3f} m in the last 50 s. If the paper's LOS "
              "and ELOS shared the approach (the first ~20 s) and ELOS kept no steady error, the "
              f"paper's LOS would keep {analysis['paper_implied_los_offset_m']:.2f} m, i.e. a "
              f"sideslip of {analysis['paper_implied_sideslip_deg']:.1f} deg and a course lag of "
              f"{analysis['paper_implied_course_lag_s']:.1f} s: about "
              f"{analysis['paper_implied_course_lag_s'] / los['course_lag_s']:.1f} times ours. "
              "That needs a much larger sway mass or much less drag than the AUH's geometry "
              "gives (docs/reproduction.md, 'Plant'); the coefficients were not changed to get it.",
              ""]

    stab = analysis["stability"]
    lines += ["### Why ELOS and IELOS oscillate: the linearised loop", "",
              "Growth rate [1/s] of the dominant mode of the guidance-autopilot-plant loop "
              "linearised on a straight path at 0.5 m/s, Delta = 2 (`loop_matrix`; > 0: "
              "unstable, the simulation then settles in a limit cycle bounded by the "
              "propellers' torque, the atan of the LOS law and, for IELOS, the saturation). "
              f"LOS {stab['LOS']['growth_rate_1_s']:+.3f}, ALOS (l = 0.005) "
              f"{stab['ALOS']['growth_rate_1_s']:+.4f}, ILOS (sigma = 0.2) "
              f"{stab['ILOS']['growth_rate_1_s']:+.3f}.", ""]
    rows = []
    for row in stab["eso"]:
        cells = [f"{row['k']:g}"]
        for key in ("ELOS_psi_d", "IELOS_psi_d", "ELOS_psi", "IELOS_psi"):
            mode = row[key]
            period = "" if mode["period_s"] is None else f" ({mode['period_s']:.1f} s)"
            cells.append(f"{mode['growth_rate_1_s']:+.3f}{period}")
        rows.append(cells)
    lines += _table(["k [1/s]", "ELOS, ESO on psi_d", "IELOS, ESO on psi_d", "ELOS, ESO on psi",
                     "IELOS, ESO on psi"], rows)
    lines += ["With the ESO on psi_d (as printed) its estimate obeys, linearised, "
              "beta_hat_dot = k (chi - psi_LOS): the observer's own decay cancels, and the ESO "
              "becomes an integrator of the course error with gain k around a heading loop of "
              "about 1 rad/s. Even with no sideslip dynamics at all (sway drag made infinite) it "
              "is unstable: " + ", ".join(f"{k}: {v['psi_d']:+.3f}" for k, v in
                                          stab["eso_without_sideslip"].items())
              + " (ESO on psi: " + ", ".join(f"{k}: {v['psi']:+.3f}" for k, v in
                                             stab["eso_without_sideslip"].items())
              + "). With the ESO on the measured psi it does estimate beta, but compensating the "
              "hull's sideslip at a bandwidth above the course lag (1/2.8 s) makes the heading "
              "loop steer the lagging course directly, which is unstable too, more slowly. "
              "Only k of about 0.2 1/s or less keeps the loop stable with this heading "
              "controller, and no heading bandwidth the 240 N.m of the propellers can give "
              "moves that bound to k = 2 or 10.", ""]

    lines += ["## 5. The pool scenario (paper section 4.3, Table 7)", "",
              "ssp/pool.ssp: fresh water, circle R = 10 m at 0.3 m/s, depth from 3 m to 4 m, "
              "Delta = 10, kappa = 0.9, l = 0.2, k = 0.1, r = 30, h = 0.1, start at rest with "
              "psi = 0 from points of the 3 m x 5 m patch placed on the path's start "
              "(ssp/pool/resources/vehicle_pool.ssv says why), 300 s. The paper's numbers are "
              "measurements in a pond; ours are the model's.", ""]
    rows = []
    for law, e in report["pool_summary"].items():
        paper = PAPER_POOL_MAE.get(law)
        if law == "ELOS":
            paper_text = ("fails", "fails")
        elif paper:
            paper_text = (_f(paper[0]), _f(paper[1]))
        else:
            paper_text = ("-", "-")
        rows.append([law, e["starts"], paper_text[0],
                     f"{_f(e['mae_x_e_m'])} ({_f(e['mae_x_e_m_min'])}-{_f(e['mae_x_e_m_max'])})",
                     paper_text[1],
                     f"{_f(e['mae_y_e_m'])} ({_f(e['mae_y_e_m_min'])}-{_f(e['mae_y_e_m_max'])})",
                     _f(e["mae_y_e_last_m"], 3), _f(e["z_end_m"], 3),
                     _f(e["mean_abs_tau_N_Nm"], 1), "yes" if e["complete_all"] else "NO"])
    lines += _table(["law", "starts", "paper x_e [m]", "ours x_e [m] (min-max)", "paper y_e [m]",
                     "ours y_e [m] (min-max)", "y_e last 50 s [m]", "final depth [m]",
                     "mean abs(tau_N) [N.m]", "complete"], rows)
    pool = analysis["pool"]
    lines += [f"Linearised pool loop (U = 0.3, Delta = 10): dominant growth rates LOS "
              f"{pool['LOS']['growth_rate_1_s']:+.4f}, ALOS {pool['ALOS']['growth_rate_1_s']:+.4f},"
              f" ILOS {pool['ILOS']['growth_rate_1_s']:+.4f}, ELOS "
              f"{pool['ELOS']['growth_rate_1_s']:+.4f} (ESO on psi: "
              f"{pool['ELOS_psi']['growth_rate_1_s']:+.4f}), IELOS "
              f"{pool['IELOS']['growth_rate_1_s']:+.4f} 1/s. ALOS with l = 0.2 has damping "
              f"{pool['alos_ideal_damping']:.2f} even on an ideal plant.", ""]
    if "fig_pool.png" in figures:
        lines += ["![Pool scenario](fig_pool.png)", ""]

    lines += ["## 6. Beyond the paper", "", "### ESO on the desired heading (as printed) and on "
              "the measured heading", ""]
    rows = []
    for c in sorted(int(key) for key in report["eso_measured"]):
        a, b = cases[str(c)], report["eso_measured"][str(c)]
        rows.append([c, CASE_LAW[c], _f(a["mae_y_e_m"], 3), _f(b["mae_y_e_m"], 3),
                     _f(a["mae_x_e_m"]), _f(b["mae_x_e_m"]), _f(a["mean_abs_tau_N_Nm"], 1),
                     _f(b["mean_abs_tau_N_Nm"], 1), _f(a["r_std_last_deg_s"], 1),
                     _f(b["r_std_last_deg_s"], 1), _f(a["rms_beta_hat_error_deg"], 0),
                     _f(b["rms_beta_hat_error_deg"], 0)])
    lines += _table(["case", "law", "y_e psi_d", "y_e psi", "x_e psi_d", "x_e psi",
                     "abs(tau_N) psi_d", "abs(tau_N) psi", "std r psi_d [deg/s]",
                     "std r psi [deg/s]", "RMS beta err psi_d [deg]", "RMS beta err psi [deg]"],
                    rows)
    lines += ["### Bandwidth sweep of k (Delta = 2, kappa = 10)", ""]
    rows = []
    for key, e in sorted(report["sweep"].items(), key=lambda kv: (kv[0].split("/")[0],
                                                                  kv[0].split("/")[1] != "psi_d",
                                                                  float(kv[0].split("/")[2]))):
        law, heading, k = key.split("/")
        rows.append([law, heading, k, _f(e["mae_y_e_m"], 3), _f(e["mae_x_e_m"]),
                     _f(e["mean_abs_tau_N_Nm"], 1), _f(100 * e["tau_N_saturated_fraction"], 1),
                     _f(e["r_std_last_deg_s"], 1), _f(e["max_abs_beta_hat_deg"], 0),
                     "yes" if e["complete"] else "NO"])
    lines += _table(["law", "ESO heading", "k [1/s]", "y_e [m]", "x_e [m]",
                     "mean abs(tau_N) [N.m]", "saturated [%]", "std r last 50 s [deg/s]",
                     "max abs(beta_hat) [deg]", "complete"], rows)
    if "fig_sweep.png" in figures:
        lines += ["![Bandwidth sweep](fig_sweep.png)", ""]
    lines += ["### Ocean currents", "", "MAE of y_e [m], mean over the current directions "
              "(in brackets the worst direction); the current is constant in NED, 'direction' is "
              "where it flows towards. ILOS uses case 1's Delta and kappa with sigma = 0.2 m/s.",
              ""]
    speeds = sorted({float(s) for v in report["currents_summary"].values() for s in v})
    rows = []
    for law, by_speed in report["currents_summary"].items():
        row = [law]
        for speed in speeds:
            cell = by_speed.get(f"{speed:g}")
            row.append("-" if cell is None else f"{_f(cell['mae_y_e_mean_m'], 3)} "
                       f"({_f(cell['mae_y_e_max_m'], 3)}, {cell['directions']} dir.)"
                       + ("" if cell["complete"] else " FAILED"))
        rows.append(row)
    lines += _table(["law"] + [f"{s:g} m/s" for s in speeds], rows)
    if "fig_currents.png" in figures:
        lines += ["![Currents](fig_currents.png)", ""]
    if "start_at_rest" in report:
        lines += ["### Start at rest instead of at 0.5 m/s", ""]
        rows = [[c, CASE_LAW[int(c)], _f(cases[c]["mae_y_e_m"], 3), _f(e["mae_y_e_m"], 3),
                 _f(cases[c]["mae_x_e_m"]), _f(e["mae_x_e_m"])]
                for c, e in report["start_at_rest"].items()]
        lines += _table(["case", "law", "y_e, u0 = 0.5", "y_e, u0 = 0", "x_e, u0 = 0.5",
                         "x_e, u0 = 0"], rows)
    if "fast_heading" in report:
        lines += [f"### A faster heading loop (wn = {HEADING_WN_FAST:g} rad/s instead of 1)", "",
                  "The autopilot's own design rule at twice the bandwidth (gains "
                  + ", ".join(g.split(".", 1)[1] for g in FAST_HEADING_GAINS) + "). Not the "
                  "project's default: it buys the paper's ELOS/IELOS numbers with a torque "
                  "saturated much of the time, and the loop stays in its limit cycle.", ""]
        rows = []
        for c, e in report["fast_heading"].items():
            base = cases[c]
            rows.append([c, CASE_LAW[int(c)], _f(PAPER_MAE[int(c)][1], 4),
                         _f(base["mae_y_e_m"], 3), _f(e["mae_y_e_m"], 3), _f(base["mae_x_e_m"]),
                         _f(e["mae_x_e_m"]), _f(base["mean_abs_tau_N_Nm"], 1),
                         _f(e["mean_abs_tau_N_Nm"], 1), _f(100 * e["tau_N_saturated_fraction"], 1),
                         _f(e["r_std_last_deg_s"], 1)])
        lines += _table(["case", "law", "paper y_e", "y_e, wn = 1", "y_e, wn = 2", "x_e, wn = 1",
                         "x_e, wn = 2", "abs(tau_N), wn = 1", "abs(tau_N), wn = 2",
                         "saturated, wn = 2 [%]", "std r, wn = 2 [deg/s]"], rows)
    if "near_ideal_heading" in report:
        lines += ["### Close to the paper's Assumption 1: a heading that follows psi_d in 0.1 s",
                  "", "ssp/circle_kinematic.ssp (guidance driving the kinematic plant, no "
                  "autopilot) with the heading lag T_psi = 0.1 s instead of 2.5 s; the course "
                  "still lags the heading by 2.78 s as the vehicle's does. The paper's sets "
                  "(case 4: k = 2, kappa = 0.3; case 5: k = 10).", ""]
        rows = []
        for c, e in report["near_ideal_heading"].items():
            rows.append([c, CASE_LAW[int(c)], _f(PAPER_MAE[int(c)][1], 4), _f(e["mae_y_e_m"], 3),
                         _f(cases[c]["mae_y_e_m"], 3), _f(PAPER_MAE[int(c)][0], 4),
                         _f(e["mae_x_e_m"]), _f(e["r_std_last_deg_s"], 2),
                         "yes" if e["complete"] else "NO"])
        lines += _table(["case", "law", "paper y_e", "y_e, T_psi = 0.1 s", "y_e, vehicle",
                         "paper x_e", "x_e, T_psi = 0.1 s", "std r last 50 s [deg/s]",
                         "complete"], rows)
    lines += ["## 7. Run times", "",
              f"{report['runs']} simulations, {report['cpu_time_of_runs_s']:.0f} s of run time "
              f"in total, {report['wall_time_s']:.0f} s wall time with {report['workers']} "
              "workers.", ""]
    return "\n".join(lines)


# ----------------------------------------------------------------------------------------------
# Command
# ----------------------------------------------------------------------------------------------

def reproduce(output_dir, *, quick=False, workers=2, log=print) -> dict:
    """Run the plan, write report.md, report.json and the figures into output_dir; return the
    report dictionary."""
    started = clock.monotonic()
    folder = Path(output_dir)
    folder.mkdir(parents=True, exist_ok=True)
    for archive in ARCHIVES.values():
        api.ensure_built(archive, log=log)
    step = circle_step_size()
    items = plan(quick, step)
    specs = unique_runs(items)
    log(f"reproduce ({'quick' if quick else 'full'}): {len(specs)} simulations on {workers} "
        "worker processes")
    outcomes = run_all(specs, workers, log=log)
    report = build_report(items, outcomes, quick=quick, step=step,
                          wall_time_s=clock.monotonic() - started, workers=workers)
    figures = write_figures(items, outcomes, report, folder)
    report["figures"] = figures
    report["wall_time_s"] = clock.monotonic() - started
    (folder / "report.json").write_text(
        json.dumps(_finite_or_none(report), indent=1, default=_json_default) + "\n")
    (folder / "report.md").write_text(markdown(report, figures))
    return report


def _finite_or_none(value):
    """The report with every NaN or infinity replaced by None (JSON has no NaN)."""
    if isinstance(value, dict):
        return {k: _finite_or_none(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite_or_none(v) for v in value]
    if isinstance(value, (float, np.floating)) and not math.isfinite(value):
        return None
    return value


def _json_default(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    raise TypeError(f"not JSON serializable: {type(value).__name__}")


def cmd_reproduce(args) -> int:
    if args.workers < 1:
        raise OrchestratorError("must be >= 1", element="--workers", value=args.workers)
    report = reproduce(args.output, quick=args.quick, workers=args.workers, log=args.log)
    met = sum(c["met"] for c in report["criteria"])
    print(f"report: {Path(args.output) / 'report.md'} ({report['wall_time_s']:.0f} s)")
    print(f"criteria met: {met} of {len(report['criteria'])}")
    for criterion in report["criteria"]:
        print(f"  [{'x' if criterion['met'] else ' '}] {criterion['criterion']}: "
              f"{criterion['value']}")
    return 0


def add_parser(subparsers) -> None:
    """Register `orchestrator reproduce` on the CLI's subparsers."""
    p = subparsers.add_parser("reproduce", help="run the paper's six cases and pool scenario "
                              "and write a report (Markdown, PNG figures, JSON)")
    p.add_argument("-o", "--output", default="results/reproduction",
                   help="output folder (default: results/reproduction)")
    p.add_argument("--quick", action="store_true", help="the CI version: the six cases and "
                   "their step halving in full, fewer sweep points, currents and pool starts")
    p.add_argument("--workers", type=int, default=2, help="parallel worker processes (default 2)")
    p.set_defaults(func=cmd_reproduce)
