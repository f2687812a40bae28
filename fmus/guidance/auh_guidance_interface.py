"""The interface of guidance.fmu: the single source of its variables (see fmus/README.md).

Each row: name, type, causality, variability, start, unit, min, max, description.
Equation numbers refer to the IELOS paper (see README.md in this folder). The parameters' start
values are the model's defaults (auh_guidance_model reads them, the tunable parameters and the
variable names from here); the law codes come from auh_guidance_laws.GuidanceLaw.

The first contract named the outputs U_d and z_d and also listed "U_d, z_d" among the
parameters; FMI needs unique names, so the set-points are the parameters U_ref and z_ref and
the outputs U_d and z_d pass them through to the autopilot.
"""
import math
from typing import NamedTuple, Optional

from auh_guidance_laws import GuidanceLaw, law_description


class Variable(NamedTuple):
    """One row of the table (fmus/README.md, "The interface table"); still a tuple, so code that
    indexes rows keeps working. Each block defines its own (fmus/README.md, "Why small helpers
    repeat across blocks")."""

    name: str
    type: str                 # Real, Integer, Boolean or String
    causality: str            # parameter, input, output or local
    variability: str          # fixed or tunable (parameters); continuous (Real) or discrete
    start: object             # the start value; a parameter's default
    unit: Optional[str]       # SI symbol (fmus/README.md); None: dimensionless
    min: Optional[float]
    max: Optional[float]
    description: str


# name, type, causality, variability, start, unit, min, max, description
VARIABLES = (
    # ---- parameters
    Variable("law", "Integer", "parameter", "fixed", int(GuidanceLaw.IELOS), None,
             int(min(GuidanceLaw)), int(max(GuidanceLaw)), law_description()),
    Variable("path", "String", "parameter", "fixed", "circle(cx=0, cy=0, R=10, dir=ccw)", None,
             None, None,
             "Desired path: circle(cx, cy, R, dir), line(x0, y0, x1, y1), waypoints((x, y), ...), "
             "lemniscate(cx, cy, a); grammar in README.md"),
    # 5 m: the project's recommendation with k_eso below (docs/stability-and-gains.md,
    # "Recommended gains")
    Variable("Delta", "Real", "parameter", "tunable", 5.0, "m", 0.0, None,
             "Lookahead distance, > 0 (recommended 5 m; paper cases 1-6: 2 m, pool: 10 m)"),
    Variable("kappa", "Real", "parameter", "tunable", 10.0, "1/s", 0.0, None,
             "Along-track gain of the path-point speed u_p (eq. 14), >= 0 (paper cases: 10, case "
             "4: 0.3)"),
    Variable("l_alos", "Real", "parameter", "tunable", 0.005, "1/m2", 0.0, None,
             "ALOS adaptation gain l (eq. 31), >= 0 (paper case 2: 0.005)"),
    Variable("sigma_ilos", "Real", "parameter", "tunable", 0.2, "m/s", 0.0, None,
             "ILOS integral gain sigma (Caharija 2016), >= 0; 0.2 gives damping 0.79 at U = 0.5 "
             "m/s"),
    # 0.05 1/s with the measured heading and Delta = 5 m: the project's recommendation (README
    # "Recommended gains"; with the one-body vehicle and the autopilot the loop's dominant mode
    # decays at 0.036 1/s here, and the map finds it unstable from k = 0.2); the paper's cases
    # use 2 and 10 on psi_d with Delta = 2 m.
    Variable("k_eso", "Real", "parameter", "tunable", 0.05, "1/s", 0.0, None,
             "ESO bandwidth k (eq. 8), > 0 and k_eso*dt_internal < 2 (recommended 0.05; paper "
             "cases 4 and 6: 2, cases 3 and 5: 10, pool: 0.1)"),
    Variable("r_td", "Real", "parameter", "tunable", 30.0, "rad/s2", 0.0, None,
             "Tracking-differentiator speed factor r (eq. 10), > 0 (paper cases 5-6: 30)"),
    Variable("h_td", "Real", "parameter", "tunable", 0.05, "s", 0.0, None,
             "Tracking-differentiator filter factor h0 (the paper's h in eq. 10), > 0 (paper "
             "cases 5-6: 0.05)"),
    Variable("beta_max", "Real", "parameter", "tunable", math.pi, "rad", 0.0, None,
             "Saturation limit beta_m of the sideslip estimate (eq. 12), > 0 (paper: pi)"),
    Variable("U_ref", "Real", "parameter", "tunable", 0.5, "m/s", 0.0, None,
             "Desired speed, passed through to output U_d, >= 0 (paper: 0.5 m/s)"),
    Variable("z_ref", "Real", "parameter", "tunable", 0.0, "m", None, None,
             "Desired depth (NED, down positive), passed through to output z_d"),
    Variable("w0", "Real", "parameter", "fixed", 0.0, None, None, None,
             "Initial path variable w(0) (rad for circle and lemniscate, m for line and "
             "waypoints)"),
    # 0.005 s: k_eso dt = 0.05 for the paper's largest k = 10 (0.1 at 0.01 s made the y_e MAE of
    # case 3, ELOS k = 10, change 2.7 % when the step was halved; at 0.005 s it is within 1.3 %
    # of the dt -> 0 value); it divides the SSPs' 0.01 s step and its half, so halving the
    # communication step leaves the guidance's integration unchanged (README "Choices").
    Variable("dt_internal", "Real", "parameter", "fixed", 0.005, "s", 0.0, None,
             "Fixed internal (explicit Euler) step, > 0; a communication step h uses "
             "ceil(h/dt_internal - 1e-9) equal sub-steps"),
    Variable("eso_heading", "Integer", "parameter", "fixed", 1, None, 0, 1,
             "Heading used by the ESO (eq. 8) and its division: 0 desired psi_d (as printed in "
             "the paper), 1 measured psi (recommended: then the ESO is an observer of the "
             "sideslip; on psi_d it is an integrator of the course error)"),
    Variable("eso_min_denominator", "Real", "parameter", "tunable", 0.05, "m/s", 0.0, None,
             "Guard on D = U cos(psi_ref - alpha) in beta_hat = g_hat/D: a smaller magnitude of "
             "D is raised to this, sign kept, > 0"),
    Variable("td_step", "Real", "parameter", "fixed", 0.0, "s", 0.0, None,
             "Integration step of the tracking differentiator, 0 = the internal step; else 0 < "
             "td_step <= dt_internal (the TD then sub-steps each internal step)"),
    # ---- inputs
    Variable("x", "Real", "input", "continuous", 0.0, "m", None, None,
             "North position of the vehicle"),
    Variable("y", "Real", "input", "continuous", 0.0, "m", None, None,
             "East position of the vehicle"),
    Variable("psi", "Real", "input", "continuous", 0.0, "rad", None, None,
             "Heading (yaw) of the vehicle"),
    Variable("u", "Real", "input", "continuous", 0.0, "m/s", None, None,
             "Surge velocity over ground"),
    Variable("v", "Real", "input", "continuous", 0.0, "m/s", None, None,
             "Sway velocity over ground"),
    # ---- outputs (the connector contract first, then diagnostics)
    Variable("psi_d", "Real", "output", "continuous", 0.0, "rad", -math.pi, math.pi,
             "Desired heading, wrapped to (-pi, pi]"),
    Variable("U_d", "Real", "output", "continuous", 0.5, "m/s", None, None,
             "Desired speed (= U_ref)"),
    Variable("z_d", "Real", "output", "continuous", 0.0, "m", None, None,
             "Desired depth (= z_ref)"),
    Variable("x_e", "Real", "output", "continuous", 0.0, "m", None, None,
             "Along-track error (eq. 2)"),
    Variable("y_e", "Real", "output", "continuous", 0.0, "m", None, None,
             "Cross-track error (eq. 2), > 0 right of the path direction"),
    Variable("beta_hat", "Real", "output", "continuous", 0.0, "rad", None, None,
             "Sideslip estimate used in psi_d: LOS 0, ALOS beta_alos, ILOS "
             "sigma_ilos*y_int/Delta, ELOS ESO estimate, IELOS beta_sat, COLOS chi_d - psi_d "
             "wrapped to (-pi, pi]"),
    Variable("alpha", "Real", "output", "continuous", 0.0, "rad", -math.pi, math.pi,
             "Path-tangential angle atan2(y_k', x_k'), wrapped to (-pi, pi]"),
    Variable("w_path", "Real", "output", "continuous", 0.0, None, None, None, "Path variable w"),
    Variable("x_p", "Real", "output", "continuous", 0.0, "m", None, None,
             "North coordinate of the path point"),
    Variable("y_p", "Real", "output", "continuous", 0.0, "m", None, None,
             "East coordinate of the path point"),
    Variable("beta_eso", "Real", "output", "continuous", 0.0, "rad", None, None,
             "Raw ESO sideslip estimate g_hat/D (ELOS and IELOS; 0 for the other laws)"),
    Variable("beta_td", "Real", "output", "continuous", 0.0, "rad", None, None,
             "Tracking-differentiator output beta* before saturation (IELOS; 0 for the other "
             "laws)"),
    Variable("g_hat", "Real", "output", "continuous", 0.0, "m/s", None, None,
             "ESO estimate of g = U cos(psi - alpha) beta (eq. 8; ELOS and IELOS, 0 otherwise)"),
    Variable("u_p", "Real", "output", "continuous", 0.0, "m/s", None, None,
             "Speed of the path point u_p = U cos(psi_d - alpha) + kappa x_e (eq. 14; COLOS: "
             "max(0, V.t + kappa x_e) with the velocity over ground V)"),
    # ---- internal states (restoring these and the outputs restores the model exactly)
    Variable("w", "Real", "local", "continuous", 0.0, None, None, None, "Path variable (state)"),
    Variable("beta_alos", "Real", "local", "continuous", 0.0, "rad", None, None,
             "ALOS sideslip estimate (state)"),
    Variable("y_int", "Real", "local", "continuous", 0.0, "s", None, None,
             "ILOS integral of the cross-track error (state)"),
    Variable("p_eso", "Real", "local", "continuous", 0.0, "m/s", None, None,
             "ESO auxiliary state p (eq. 8)"),
    Variable("td_v1", "Real", "local", "continuous", 0.0, "rad", None, None,
             "TD state v1 = beta* (eq. 9)"),
    Variable("td_v2", "Real", "local", "continuous", 0.0, "rad/s", None, None,
             "TD state v2 = d(beta*)/dt (eq. 9)"),
    Variable("los_angle_prev", "Real", "local", "continuous", 0.0, "rad", None, None,
             "psi_d - alpha of the previous internal step (ELOS with eso_heading = 0 divides by "
             "U cos of it)"),
    # ---- COLOS (law 5), after the paper's laws' variables so that their value references
    # stay as they were: its parameters, its input, its outputs, its states
    # The vehicle model of its observer and heading, C4-C6.
    # The defaults are the one-body AUH of fmus/vehicle (README "One body"): m = 750 kg plus
    # the added mass 1293.6 kg of the oblate spheroid a = 0.9 m, c = 0.8 m in sea water
    # (Lamb's k times rho V), d1 = 20 N.s/m, d2 = 0.5 rho Cd A = 0.5 x 1025 x 0.4 x (1.8 x
    # 1.6) = 590.4 kg/m.
    Variable("model_mass", "Real", "parameter", "tunable", 2043.6, "kg", 0.0, None,
             "COLOS: the vehicle's inertia in surge and sway, rigid body plus added mass, >= 0 "
             "(the one-body AUH: 750 + 1293.6 kg; 0: a plant without inertia, no turning lead, "
             "needs current_observer = 0)"),
    Variable("model_drag_linear", "Real", "parameter", "tunable", 20.0, "N.s/m", 0.0, None,
             "COLOS: linear horizontal drag d1 of D(s) = d1 + d2 s, > 0 (the AUH: 20)"),
    Variable("model_drag_quadratic", "Real", "parameter", "tunable", 590.4, "kg/m", 0.0, None,
             "COLOS: quadratic horizontal drag d2 of D(s) = d1 + d2 s, >= 0 (the AUH: 590.4)"),
    # 0.5 rad/s: five times the LOS loop's U/Delta at 0.5 m/s and 3 m, ten times the circle's
    # turn rate U/R, far below the autopilot's heading bandwidth (1 rad/s) times 1/dt.
    Variable("observer_bandwidth", "Real", "parameter", "tunable", 0.5, "rad/s", 0.0, None,
             "COLOS: bandwidth w_o of the current observer (both error poles at -w_o), > 0 and "
             "2 w_o dt_internal < 2"),
    Variable("current_observer", "Integer", "parameter", "fixed", 1, None, 0, 1,
             "COLOS: 1 estimate the current from the velocity over ground and the input tau_X "
             "(connect it to the surge force), 0 assume no current"),
    Variable("current_max", "Real", "parameter", "tunable", 1.0, "m/s", 0.0, None,
             "COLOS: bound of the current estimate's magnitude, > 0"),
    # 0.1 1/s and 0.3 m: the recommended set (docs/currents.md). The trim takes up what the
    # vehicle model misses (+-20 % mass or drag); on a line with Delta = 3 m and U = 0.5 m/s the
    # loop s^2 + (U/Delta) s + (U/Delta) k_trim has damping 0.65, and the trim forgets a wind-up
    # of the approach with the time constant 1/k_trim = 10 s; its rate is largest at |y_e| =
    # trim_gate, so that an approach from metres away hardly winds it up.
    Variable("k_trim", "Real", "parameter", "tunable", 0.1, "1/s", 0.0, None,
             "COLOS: gain of the integral trim of the course LOS (C2), >= 0 (0: no trim)"),
    Variable("trim_gate", "Real", "parameter", "tunable", 0.3, "m", 0.0, None,
             "COLOS: cross-track error at which the trim integrates fastest (C2), > 0"),
    Variable("r_d_max", "Real", "parameter", "tunable", 0.2, "rad/s", 0.0, None,
             "COLOS: bound of the yaw-rate feed-forward r_d (C7), >= 0"),
    # 1 s: twice the observer's time constant, a hundred communication steps; without it the
    # along-track acceleration term chatters (auh_guidance_colos, C6a), with 3 s the settled
    # error in a current doubles (0.003-0.006 m against 0.006-0.010 m on the circle).
    Variable("acceleration_filter", "Real", "parameter", "tunable", 1.0, "s", 0.0, None,
             "COLOS: time constant T_a of the low-pass on the along-track acceleration (C6a), "
             "> 0 and dt_internal / T_a < 2"),
    Variable("tau_X", "Real", "input", "continuous", 0.0, "N", None, None,
             "Surge force on the vehicle (the autopilot's tau_X): COLOS's current observer; "
             "unused by the other laws"),
    Variable("r_d", "Real", "output", "continuous", 0.0, "rad/s", None, None,
             "Desired yaw rate, the feed-forward of the autopilot (COLOS, C7; 0 for the other "
             "laws)"),
    Variable("current_north", "Real", "output", "continuous", 0.0, "m/s", None, None,
             "Estimated current, north component (COLOS; 0 for the other laws)"),
    Variable("current_east", "Real", "output", "continuous", 0.0, "m/s", None, None,
             "Estimated current, east component (COLOS; 0 for the other laws)"),
    Variable("observer_north", "Real", "local", "continuous", 0.0, "m/s", None, None,
             "COLOS observer's velocity over ground, north (state, C5)"),
    Variable("observer_east", "Real", "local", "continuous", 0.0, "m/s", None, None,
             "COLOS observer's velocity over ground, east (state, C5)"),
    Variable("current_north_state", "Real", "local", "continuous", 0.0, "m/s", None, None,
             "COLOS current estimate, north (state, C5)"),
    Variable("current_east_state", "Real", "local", "continuous", 0.0, "m/s", None, None,
             "COLOS current estimate, east (state, C5)"),
    Variable("y_trim", "Real", "local", "continuous", 0.0, "m", None, None,
             "COLOS integral trim of the course LOS (state, C2)"),
    Variable("psi_d_prev", "Real", "local", "continuous", 0.0, "rad", None, None,
             "COLOS desired heading at the end of the previous step, for r_d (state, C7)"),
    Variable("along_acceleration", "Real", "local", "continuous", 0.0, "m/s2", None, None,
             "COLOS filtered along-track acceleration a_t_f (state, C6a)"),
)

# For each output: the inputs its value at initialization depends on (InitialUnknowns). At the
# start every sideslip estimate is zero (ALOS/ILOS/TD states 0, p(0) = -k y_e(0) so g_hat(0) = 0),
# so the paper's laws' psi_d(0) = alpha(w0) + atan(-y_e(0)/Delta) uses only the position; the
# current estimate starts at 0 and r_d(0) = 0.
# COLOS's psi_d(0) depends on the velocity too (its course rate and ground speed, C3 and C6).
INITIAL_DEPENDENCIES = {
    "psi_d": ("x", "y", "psi", "u", "v"),
    "U_d": (),
    "z_d": (),
    "x_e": ("x", "y"),
    "y_e": ("x", "y"),
    "beta_hat": ("x", "y", "psi", "u", "v"),   # COLOS: chi_d - psi_d
    "alpha": (),
    "w_path": (),
    "x_p": (),
    "y_p": (),
    "beta_eso": (),
    "beta_td": (),
    "g_hat": (),
    "u_p": ("x", "y", "psi", "u", "v"),
    "r_d": (),
    "current_north": (),
    "current_east": (),
}
