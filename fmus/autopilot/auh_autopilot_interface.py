"""Interface table of autopilot.fmu: the single source of its variables and parameter defaults.

The adapter registers the variables from VARIABLES, the build writes units, ranges and
descriptions from it, and auh_autopilot_model takes its parameter defaults and variable names
from it.
Every default is derived in fmus/autopilot/README.md ("Tuning"); the one-line derivation is
repeated next to each number below.

Design plant: the vehicle's defaults before its one-body coefficients, now its `mixed_bodies`
set (fmus/vehicle/README.md, "One body"; the first estimates). The default body (the
envelope) has m_u = 2043.6 kg and m_w = 2350.8 kg; the surge and depth gains below were not
re-derived for it (surge then has wn = 0.33 rad/s, zeta = 0.65: slower, still stable):
  yaw:   Iz_total = 303.75 + 30.375 = 334.1 kg.m2 (solid disk 0.5 m R^2 plus 10 % appendage
         added inertia), N_r = 30 N.m.s, N_rr = 0.5 rho (Cd A) R^3 = 119.556 N.m.s2
  surge: m_u = 750 + 125.67 = 875.7 kg, X_u = 20 N.s/m, X_uu = 0.5 rho Cd A = 590.4 kg/m
  heave: m_w = 750 + 1862.98 = 2613.0 kg, Z_w = 40 N.s/m (quadratic heave drag left out of the
         linear design: it only adds damping)
"""
import math
from typing import NamedTuple, Optional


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
    # --- heading PID: poles (s^2 + 2 zeta wn s + wn^2)(s + p) with wn = 1.0 rad/s, zeta = 1.0,
    #     p = wn/10 on Iz_total psi_ddot + N_r r = tau_N (README "Tuning", heading)
    Variable("Kp_psi", "Real", "parameter", "tunable", 401.0, "N.m/rad", 0.0, None,
             "Heading proportional gain: Iz (wn^2 + 2 zeta wn p) = 334.1 x 1.2"),
    Variable("Ki_psi", "Real", "parameter", "tunable", 33.41, "N.m/rad.s", 0.0, None,
             "Heading integral gain: Iz wn^2 p = 334.1 x 0.1"),
    Variable("Kd_psi", "Real", "parameter", "tunable", 671.7, "N.m.s/rad", 0.0, None,
             "Heading derivative gain on the measured yaw rate: Iz (2 zeta wn + p) - N_r = 334.1 "
             "x 2.1 - 30"),
    Variable("N_r", "Real", "parameter", "tunable", 30.0, "N.m.s", 0.0, None,
             "Linear yaw damping of the plant, for the yaw-rate feed-forward and the heading "
             "design by bandwidth (first estimate)"),
    Variable("N_rr", "Real", "parameter", "tunable", 119.556, "N.m.s2", 0.0, None,
             "Quadratic yaw damping of the plant, for the yaw-rate feed-forward (vehicle "
             "default)"),
    # --- surge-speed PI plus drag feed-forward: poles of m_u s^2 + (d_u + Kp) s + Ki at
    #     wn = 0.5 rad/s, zeta = 1.0, with d_u = X_u + 2 X_uu U linearised at U = 0.3 m/s
    Variable("Kp_u", "Real", "parameter", "tunable", 501.4, "N.s/m", 0.0, None,
             "Surge-speed proportional gain: 2 zeta wn m_u - d_u = 875.7 - 374.2"),
    Variable("Ki_u", "Real", "parameter", "tunable", 218.9, "N/m", 0.0, None,
             "Surge-speed integral gain: m_u wn^2 = 875.7 x 0.25"),
    Variable("X_u", "Real", "parameter", "tunable", 20.0, "N.s/m", 0.0, None,
             "Linear surge damping of the plant, for the drag feed-forward (first estimate)"),
    Variable("X_uu", "Real", "parameter", "tunable", 590.4, "kg/m", 0.0, None,
             "Quadratic surge damping of the plant, for the drag feed-forward (vehicle default)"),
    # --- depth PID: poles (s^2 + 2 zeta wn s + wn^2)(s + p) with wn = 0.4 rad/s, zeta = 1.0,
    #     p = wn/20 on m_w z_ddot + Z_w w = tau_Z (wn/20, not wn/10: less integral overshoot)
    Variable("Kp_z", "Real", "parameter", "tunable", 459.9, "N/m", 0.0, None,
             "Depth proportional gain: m_w (wn^2 + 2 zeta wn p) = 2613.0 x 0.176"),
    Variable("Ki_z", "Real", "parameter", "tunable", 8.362, "N/m.s", 0.0, None,
             "Depth integral gain: m_w wn^2 p = 2613.0 x 0.0032"),
    Variable("Kd_z", "Real", "parameter", "tunable", 2102.6, "N.s/m", 0.0, None,
             "Depth derivative gain on the measured heave rate: m_w (2 zeta wn + p) - Z_w = "
             "2613.0 x 0.82 - 40"),
    # --- propellers and allocation
    Variable("arm_y", "Real", "parameter", "tunable", 0.6, "m", 0.0, None,
             "Lateral arm of each horizontal propeller from the centre line (first estimate)"),
    Variable("T_max_h", "Real", "parameter", "tunable", 200.0, "N", 0.0, None,
             "Thrust limit of each horizontal propeller, forward and reverse (the contract: "
             "400 N for the pair)"),
    Variable("T_max_v", "Real", "parameter", "tunable", 200.0, "N", 0.0, None,
             "Thrust limit of each vertical propeller, up and down (assumed equal to a "
             "horizontal one)"),
    Variable("anti_windup", "Boolean", "parameter", "tunable", True, None, None, None,
             "Conditional integration: no integration that drives an axis further into "
             "saturation"),
    Variable("dt", "Real", "parameter", "fixed", 0.01, "s", 0.0, None,
             "Internal integration step (sub-steps n = ceil(h/dt) per communication step)"),
    # --- inputs
    Variable("psi_d", "Real", "input", "continuous", 0.0, "rad", None, None, "Desired heading"),
    Variable("U_d", "Real", "input", "continuous", 0.0, "m/s", None, None,
             "Desired speed, compared with the surge speed over ground u"),
    Variable("z_d", "Real", "input", "continuous", 0.0, "m", None, None,
             "Desired depth (NED, down)"),
    Variable("psi", "Real", "input", "continuous", 0.0, "rad", None, None, "Measured heading"),
    Variable("r", "Real", "input", "continuous", 0.0, "rad/s", None, None, "Measured yaw rate"),
    Variable("u", "Real", "input", "continuous", 0.0, "m/s", None, None,
             "Measured surge speed over ground"),
    Variable("z", "Real", "input", "continuous", 0.0, "m", None, None,
             "Measured depth (NED, down)"),
    Variable("w", "Real", "input", "continuous", 0.0, "m/s", None, None,
             "Measured heave speed (down)"),
    Variable("r_d", "Real", "input", "continuous", 0.0, "rad/s", None, None,
             "Optional desired yaw rate for the feed-forward (0 when unconnected)"),
    # --- outputs: realized generalized forces (computed from the saturated thrusts)
    Variable("tau_X", "Real", "output", "continuous", 0.0, "N", None, None,
             "Realized surge force T1 + T2"),
    Variable("tau_Z", "Real", "output", "continuous", 0.0, "N", None, None,
             "Realized heave force T3 + T4 + T5 + T6 (down positive)"),
    Variable("tau_N", "Real", "output", "continuous", 0.0, "N.m", None, None,
             "Realized yaw moment arm_y (T1 - T2) (bow to starboard positive)"),
    Variable("thrust_1", "Real", "output", "continuous", 0.0, "N", None, None,
             "Port horizontal propeller thrust (forward positive)"),
    Variable("thrust_2", "Real", "output", "continuous", 0.0, "N", None, None,
             "Starboard horizontal propeller thrust (forward positive)"),
    Variable("thrust_3", "Real", "output", "continuous", 0.0, "N", None, None,
             "Vertical propeller 3 (fore-port) thrust (down positive)"),
    Variable("thrust_4", "Real", "output", "continuous", 0.0, "N", None, None,
             "Vertical propeller 4 (fore-starboard) thrust (down positive)"),
    Variable("thrust_5", "Real", "output", "continuous", 0.0, "N", None, None,
             "Vertical propeller 5 (aft-starboard) thrust (down positive)"),
    Variable("thrust_6", "Real", "output", "continuous", 0.0, "N", None, None,
             "Vertical propeller 6 (aft-port) thrust (down positive)"),
    Variable("tau_X_demand", "Real", "output", "continuous", 0.0, "N", None, None,
             "Surge force demanded by the speed controller (before allocation)"),
    Variable("tau_Z_demand", "Real", "output", "continuous", 0.0, "N", None, None,
             "Heave force demanded by the depth controller (before allocation)"),
    Variable("tau_N_demand", "Real", "output", "continuous", 0.0, "N.m", None, None,
             "Yaw moment demanded by the heading controller (before allocation)"),
    Variable("heading_error", "Real", "output", "continuous", 0.0, "rad",
             -math.pi, math.pi, "psi_d - psi wrapped to (-pi, pi]"),
    Variable("speed_error", "Real", "output", "continuous", 0.0, "m/s", None, None, "U_d - u"),
    Variable("depth_error", "Real", "output", "continuous", 0.0, "m", None, None, "z_d - z"),
    # --- internal states (integral actions, in force units so that a retuned Ki is bumpless)
    Variable("heading_integral", "Real", "local", "continuous", 0.0, "N.m", None, None,
             "Heading integral action: integral of Ki_psi (psi_d - psi) dt"),
    Variable("speed_integral", "Real", "local", "continuous", 0.0, "N", None, None,
             "Surge-speed integral action: integral of Ki_u (U_d - u) dt"),
    Variable("depth_integral", "Real", "local", "continuous", 0.0, "N", None, None,
             "Depth integral action: integral of Ki_z (z_d - z) dt"),
    # --- parameters added later, placed last so that no earlier variable's value reference
    #     moves. The heading loop set by a bandwidth and a damping (README "Tuning", "Heading
    #     loop by bandwidth"): 0 keeps the raw gains Kp_psi, Ki_psi, Kd_psi, bit for bit
    Variable("heading_bandwidth", "Real", "parameter", "tunable", 0.0, "rad/s", 0.0, None,
             "Heading-loop natural frequency wn; > 0: Kp_psi, Ki_psi, Kd_psi follow from wn, "
             "heading_damping and heading_design_inertia (poles (s^2 + 2 zeta wn s + wn^2)(s + "
             "wn/10)) and the raw gains must stay at their defaults; 0: the raw gains are used "
             "(their defaults are the wn = 1, zeta = 1 design)"),
    Variable("heading_damping", "Real", "parameter", "tunable", 1.0, None, 0.0, None,
             "Heading-loop damping ratio zeta (used when heading_bandwidth > 0)"),
    Variable("heading_design_inertia", "Real", "parameter", "tunable", 334.125, "kg.m2", 0.0,
             None, "Yaw inertia the heading gains are placed on, Iz + added inertia = 303.75 + "
             "30.375 (used when heading_bandwidth > 0, with N_r as the plant's damping)"),
)

_HEADING_INPUTS = ("psi_d", "psi", "r", "r_d")
# Yaw is served first, so the realized yaw moment depends on the heading loop only, while the
# surge force (and so each horizontal thrust) depends on what yaw leaves over.
_HORIZONTAL_INPUTS = _HEADING_INPUTS + ("U_d", "u")
_DEPTH_INPUTS = ("z_d", "z", "w")

# For each output: the inputs it depends on during initialization (InitialUnknowns).
INITIAL_DEPENDENCIES = {
    "tau_X": _HORIZONTAL_INPUTS,
    "tau_Z": _DEPTH_INPUTS,
    "tau_N": _HEADING_INPUTS,
    "thrust_1": _HORIZONTAL_INPUTS,
    "thrust_2": _HORIZONTAL_INPUTS,
    "thrust_3": _DEPTH_INPUTS,
    "thrust_4": _DEPTH_INPUTS,
    "thrust_5": _DEPTH_INPUTS,
    "thrust_6": _DEPTH_INPUTS,
    "tau_X_demand": ("U_d", "u"),
    "tau_Z_demand": _DEPTH_INPUTS,
    "tau_N_demand": _HEADING_INPUTS,
    "heading_error": ("psi_d", "psi"),
    "speed_error": ("U_d", "u"),
    "depth_error": ("z_d", "z"),
}
