"""Interface table of kinematic_vehicle.fmu: the single source of its variables (fmus/README.md).

The parameters' start values are the model's defaults (auh_kinvehicle_model reads them, the
tunable parameters and the variable names from here), derived below and in
fmus/kinematic_vehicle/README.md.
"""
import math
from typing import NamedTuple, Optional

_PI = math.pi

# Vehicle coefficients (fmus/vehicle/README.md "Coefficients") behind the default time
# constants; repeated here because each FMU ships only its own modules.
_VEHICLE_M11_KG = 2043.5999              # m + A11 = 750 + 1293.60 (surge = sway)
_VEHICLE_D1_N_S_M = 20.0                 # linear horizontal damping
_VEHICLE_D2_KG_M = 590.4                 # quadratic horizontal damping 0.5 rho Cd A
_VEHICLE_M33_KG = 2350.7885              # m + A33 = 750 + 1600.79
_VEHICLE_D1Z_N_S_M = 40.0                # linear heave damping
_VEHICLE_D2Z_KG_M = 1173.74              # quadratic heave damping
_DESIGN_SPEED_M_S = 0.5                  # paper: desired speed of the simulation cases
_DESIGN_HEAVE_SPEED_M_S = 0.1            # a depth change of 1 m in about 10 s

# Heading: about the smallest T_psi for which the commanded rate |wrap(.)|/T_psi <= pi/T_psi
# never exceeds the vehicle's steady yaw rate at full torque 2 x 200 N x 0.6 m = 240 N.m
# (119.56 r^2 + 30 r = 240 -> r = 1.297 rad/s): pi / 1.297 = 2.42 s, rounded up to 2.5 s.
_T_PSI_S = 2.5
# Course: the sway relaxation time of the disk m11 / (d1 + d2 U) at U = 0.5 m/s
# = 2043.6 / (20 + 295.2) = 6.483 s (README "Sideslip").
_T_CHI_S = _VEHICLE_M11_KG / (_VEHICLE_D1_N_S_M + _VEHICLE_D2_KG_M * _DESIGN_SPEED_M_S)
# Speed: the linearized surge time constant m11 / (d1 + 2 d2 U) at U = 0.5 m/s = 3.35 s.
_T_U_S = _VEHICLE_M11_KG / (_VEHICLE_D1_N_S_M + 2.0 * _VEHICLE_D2_KG_M * _DESIGN_SPEED_M_S)
# Depth: the linearized heave time constant m33 / (d1z + 2 d2z w) at w = 0.1 m/s = 8.6 s.
_T_Z_S = _VEHICLE_M33_KG / (_VEHICLE_D1Z_N_S_M
                           + 2.0 * _VEHICLE_D2Z_KG_M * _DESIGN_HEAVE_SPEED_M_S)
_DT_MAX_S = 0.01                         # the plant's sub-step bound (vehicle README)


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


def _parameter(name, start, unit, minimum, description, variability="fixed", kind="Real"):
    return Variable(name, kind, "parameter", variability, start, unit, minimum, None, description)


# name, type, causality, variability, start, unit, min, max, description
VARIABLES = (
    # --- initial state
    _parameter("x0", 0.0, "m", None, "Initial north position"),
    _parameter("y0", 0.0, "m", None, "Initial east position"),
    _parameter("z0", 0.0, "m", None, "Initial depth (NED, down)"),
    _parameter("psi0", 0.0, "rad", None,
               "Initial heading (= initial course: no initial sideslip)"),
    _parameter("U0", 0.0, "m/s", None, "Initial speed through water"),
    # --- lags
    _parameter("T_psi", _T_PSI_S, "s", 0.0,
               "Heading time constant: psi_dot = wrap(psi_d - psi)/T_psi"),
    _parameter("T_chi", _T_CHI_S, "s", 0.0,
               "Course time constant: chi_dot = wrap(psi - chi)/T_chi; 0: no sideslip"),
    _parameter("T_U", _T_U_S, "s", 0.0, "Speed time constant: U_dot = (U_d - U)/T_U"),
    _parameter("T_z", _T_Z_S, "s", 0.0,
               "Depth time constant: z_dot = (z_d - z)/T_z (if follow_z_d)"),
    # False: z stays z0 and the input z_d is ignored
    _parameter("follow_z_d", False, None, None, "Depth follows the input z_d; false: z stays z0",
               kind="Boolean"),
    # --- ocean current (constant in NED)
    # Tunable as in vehicle.fmu (a changing environment); the rest is fixed after initialization.
    _parameter("current_speed", 0.0, "m/s", 0.0, "Ocean current speed V_c", "tunable"),
    _parameter("current_direction", 0.0, "rad", None,
               "Direction the current flows towards, from north, clockwise (beta_c)", "tunable"),
    # --- integration
    _parameter("dt_max", _DT_MAX_S, "s", 0.0,
               "Largest sub-step: n = ceil(h/dt_max - 1e-9) per step"),
    # --- inputs
    Variable("psi_d", "Real", "input", "continuous", 0.0, "rad", None, None, "Desired heading"),
    Variable("U_d", "Real", "input", "continuous", 0.0, "m/s", None, None,
             "Desired speed through water"),
    Variable("z_d", "Real", "input", "continuous", 0.0, "m", None, None,
             "Desired depth (used only if follow_z_d)"),
    # --- outputs (same contract as vehicle.fmu, then extras)
    Variable("x", "Real", "output", "continuous", 0.0, "m", None, None, "North position"),
    Variable("y", "Real", "output", "continuous", 0.0, "m", None, None, "East position"),
    Variable("z", "Real", "output", "continuous", 0.0, "m", None, None, "Depth (NED, down)"),
    Variable("psi", "Real", "output", "continuous", 0.0, "rad", -_PI, _PI,
             "Heading, wrapped to (-pi, pi]"),
    Variable("u", "Real", "output", "continuous", 0.0, "m/s", None, None,
             "Surge velocity over ground"),
    Variable("v", "Real", "output", "continuous", 0.0, "m/s", None, None,
             "Sway velocity over ground"),
    Variable("w", "Real", "output", "continuous", 0.0, "m/s", None, None, "Heave velocity (down)"),
    Variable("r", "Real", "output", "continuous", 0.0, "rad/s", None, None,
             "Yaw rate wrap(psi_d - psi)/T_psi"),
    Variable("U", "Real", "output", "continuous", 0.0, "m/s", 0.0, None,
             "Horizontal speed over ground sqrt(u^2 + v^2)"),
    Variable("beta", "Real", "output", "continuous", 0.0, "rad", -_PI, _PI,
             "Sideslip over ground atan2(v, u) (0 when U = 0)"),
    Variable("chi", "Real", "output", "continuous", 0.0, "rad", -_PI, _PI,
             "Course over ground psi + beta, wrapped to (-pi, pi]"),
    Variable("U_r", "Real", "output", "continuous", 0.0, "m/s", None, None, "Speed through water"),
    Variable("beta_r", "Real", "output", "continuous", 0.0, "rad", -_PI, _PI,
             "Sideslip through water wrap(chi_r - psi)"),
    # --- internal states (for FMU state get/set and serialization)
    Variable("state_x", "Real", "local", "continuous", 0.0, "m", None, None,
             "State: north position"),
    Variable("state_y", "Real", "local", "continuous", 0.0, "m", None, None,
             "State: east position"),
    Variable("state_z", "Real", "local", "continuous", 0.0, "m", None, None, "State: depth"),
    Variable("state_psi_unwrapped", "Real", "local", "continuous", 0.0, "rad", None, None,
             "State: heading, not wrapped"),
    Variable("state_chi_unwrapped", "Real", "local", "continuous", 0.0, "rad", None, None,
             "State: course through water, not wrapped"),
    Variable("state_U_r", "Real", "local", "continuous", 0.0, "m/s", None, None,
             "State: speed through water"),
)

# At initialization r depends on psi_d and w on z_d; every other output on parameters only.
INITIAL_DEPENDENCIES = {v.name: () for v in VARIABLES if v.causality == "output"}
INITIAL_DEPENDENCIES["r"] = ("psi_d",)
INITIAL_DEPENDENCIES["w"] = ("z_d",)
