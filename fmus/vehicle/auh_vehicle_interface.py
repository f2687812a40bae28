"""Interface table of vehicle.fmu: the single source of its variables (fmus/README.md format).

The parameters' start values are the model's defaults (auh_vehicle_model reads them, the
tunable parameters and the variable names from here); the coefficients among them are derived
in auh_vehicle_coefficients (README "Coefficients").
"""
import math
from typing import NamedTuple, Optional

import auh_vehicle_coefficients as _coefficients

_PI = math.pi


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


def _parameter(name, start, unit, minimum, description, variability="fixed"):
    return Variable(name, "Real", "parameter", variability, start, unit, minimum, None,
                    description)


_C = _coefficients

# name, type, causality, variability, start, unit, min, max, description
VARIABLES = (
    # --- initial state (velocities over ground, body axes)
    _parameter("x0", 0.0, "m", None, "Initial north position"),
    _parameter("y0", 0.0, "m", None, "Initial east position"),
    _parameter("z0", 0.0, "m", None, "Initial depth (NED, down)"),
    _parameter("psi0", 0.0, "rad", None, "Initial heading"),
    _parameter("u0", 0.0, "m/s", None, "Initial surge velocity over ground"),
    _parameter("v0", 0.0, "m/s", None, "Initial sway velocity over ground"),
    _parameter("w0", 0.0, "m/s", None, "Initial heave velocity over ground (down)"),
    _parameter("r0", 0.0, "rad/s", None, "Initial yaw rate"),
    # --- ocean current (constant, irrotational, horizontal, in NED)
    # The current can change between steps (a changing environment); every other parameter is
    # a property of the vehicle or an initial value, fixed after initialization.
    _parameter("current_speed", 0.0, "m/s", 0.0, "Ocean current speed V_c", "tunable"),
    _parameter("current_direction", 0.0, "rad", None,
               "Direction the current flows towards, from north, clockwise (beta_c)", "tunable"),
    # --- rigid body and added mass
    _parameter("mass", _C.AUH_MASS_KG, "kg", 0.0,
               "Rigid-body mass m (paper Table Specification)"),
    _parameter("Iz", _C.IZ_KG_M2, "kg.m2", 0.0,
               "Rigid-body yaw inertia about the CG: 0.5 m R^2"),
    _parameter("added_mass_surge_sway", _C.ADDED_MASS_HORIZONTAL_KG, "kg", 0.0,
               "Added mass in surge = sway, -X_udot = -Y_vdot (the envelope's spheroid, Lamb; "
               "plus entrained water if flooded)"),
    _parameter("added_mass_heave", _C.ADDED_MASS_HEAVE_KG, "kg", 0.0,
               "Added mass in heave, -Z_wdot (the envelope's spheroid, Lamb)"),
    _parameter("added_inertia_yaw", _C.ADDED_INERTIA_YAW_KG_M2, "kg.m2", 0.0,
               "Added yaw inertia -N_rdot (appendages; 0 for the body of revolution)"),
    # --- damping (positive magnitudes)
    _parameter("damping_surge_sway_linear", _C.DAMPING_SURGE_SWAY_LINEAR_N_S_M, "N.s/m", 0.0,
               "Linear horizontal damping d1 (-X_u = -Y_v), along the relative velocity"),
    _parameter("damping_surge_sway_quadratic", _C.DAMPING_SURGE_SWAY_QUADRATIC_KG_M, "kg/m",
               0.0,
               "Quadratic horizontal damping d2 = 0.5 rho Cd A (force d2 U_r^2 along U_r)"),
    _parameter("damping_heave_linear", _C.DAMPING_HEAVE_LINEAR_N_S_M, "N.s/m", 0.0,
               "Linear heave damping -Z_w"),
    _parameter("damping_heave_quadratic", _C.DAMPING_HEAVE_QUADRATIC_KG_M, "kg/m", 0.0,
               "Quadratic heave damping -Z_|w|w"),
    _parameter("damping_yaw_linear", _C.DAMPING_YAW_LINEAR_N_M_S, "N.m.s", 0.0,
               "Linear yaw damping -N_r"),
    _parameter("damping_yaw_quadratic", _C.DAMPING_YAW_QUADRATIC_KG_M2, "kg.m2", 0.0,
               "Quadratic yaw damping -N_|r|r [N.m.s2]"),
    # --- integration
    _parameter("dt_max", _C.DT_MAX_S, "s", 0.0,
               "Largest RK4 sub-step: n = ceil(h/dt_max - 1e-9) per step"),
    # --- inputs
    Variable("tau_X", "Real", "input", "continuous", 0.0, "N", None, None, "Surge force"),
    Variable("tau_Z", "Real", "input", "continuous", 0.0, "N", None, None,
             "Heave force (down positive)"),
    Variable("tau_N", "Real", "input", "continuous", 0.0, "N.m", None, None,
             "Yaw moment (bow to starboard positive)"),
    # --- outputs (the connector contract first, then extras)
    Variable("x", "Real", "output", "continuous", 0.0, "m", None, None, "North position"),
    Variable("y", "Real", "output", "continuous", 0.0, "m", None, None, "East position"),
    Variable("z", "Real", "output", "continuous", 0.0, "m", None, None, "Depth (NED, down)"),
    Variable("psi", "Real", "output", "continuous", 0.0, "rad", -_PI, _PI,
             "Heading, wrapped to (-pi, pi]"),
    Variable("u", "Real", "output", "continuous", 0.0, "m/s", None, None,
             "Surge velocity over ground"),
    Variable("v", "Real", "output", "continuous", 0.0, "m/s", None, None,
             "Sway velocity over ground"),
    Variable("w", "Real", "output", "continuous", 0.0, "m/s", None, None,
             "Heave velocity over ground"),
    Variable("r", "Real", "output", "continuous", 0.0, "rad/s", None, None, "Yaw rate"),
    Variable("U", "Real", "output", "continuous", 0.0, "m/s", 0.0, None,
             "Horizontal speed over ground sqrt(u^2 + v^2)"),
    Variable("beta", "Real", "output", "continuous", 0.0, "rad", -_PI, _PI,
             "Sideslip over ground atan2(v, u) (0 when U = 0)"),
    Variable("u_r", "Real", "output", "continuous", 0.0, "m/s", None, None,
             "Surge velocity through water"),
    Variable("v_r", "Real", "output", "continuous", 0.0, "m/s", None, None,
             "Sway velocity through water"),
    Variable("w_r", "Real", "output", "continuous", 0.0, "m/s", None, None,
             "Heave velocity through water"),
    Variable("U_r", "Real", "output", "continuous", 0.0, "m/s", 0.0, None,
             "Horizontal speed through water sqrt(u_r^2 + v_r^2)"),
    Variable("chi", "Real", "output", "continuous", 0.0, "rad", -_PI, _PI,
             "Course over ground psi + beta, wrapped to (-pi, pi]"),
    # --- internal states (for FMU state get/set and serialization)
    Variable("state_x", "Real", "local", "continuous", 0.0, "m", None, None,
             "State: north position"),
    Variable("state_y", "Real", "local", "continuous", 0.0, "m", None, None,
             "State: east position"),
    Variable("state_z", "Real", "local", "continuous", 0.0, "m", None, None, "State: depth"),
    Variable("state_psi_unwrapped", "Real", "local", "continuous", 0.0, "rad", None, None,
             "State: heading, not wrapped"),
    Variable("state_u_r", "Real", "local", "continuous", 0.0, "m/s", None, None,
             "State: surge velocity through water"),
    Variable("state_v_r", "Real", "local", "continuous", 0.0, "m/s", None, None,
             "State: sway velocity through water"),
    Variable("state_w_r", "Real", "local", "continuous", 0.0, "m/s", None, None,
             "State: heave velocity through water"),
    Variable("state_r", "Real", "local", "continuous", 0.0, "rad/s", None, None,
             "State: yaw rate"),
)

# Outputs at initialization come from the parameters only (initial state, current).
INITIAL_DEPENDENCIES = {v.name: () for v in VARIABLES if v.causality == "output"}
