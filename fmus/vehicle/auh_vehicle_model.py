"""The AUH plant: a 4-DOF (surge, sway, heave, yaw) Fossen-form maneuvering model, plain Python.

Equations (derived in fmus/vehicle/README.md, "Equations"):

  kinetics, integrated in the velocity relative to the water nu_r = nu - nu_c
  (Fossen 2021 Handbook, Property 10.1: irrotational ocean current constant in NED, C_RB
  parametrized independently of the linear velocity, section 3.3.2):
      M nu_r_dot + C(nu_r) nu_r + D(nu_r) nu_r = tau,   nu_r = [u_r, v_r, w_r, r]
      M = diag(m11, m11, m33, m66),  m11 = m + A11 (surge = sway), m33 = m + A33, m66 = Iz + A66
      C(nu_r) nu_r = [-m11 r v_r, m11 r u_r, 0, 0]     (C_RB + C_A; zero Munk moment, A11 = A22)
      D(nu_r) nu_r = [(d1 + d2 U_r) u_r, (d1 + d2 U_r) v_r, (d1z + d2z |w_r|) w_r,
                      (d1r + d2r |r|) r],              U_r = sqrt(u_r^2 + v_r^2)
      tau = [tau_X, 0, tau_Z, tau_N]                    (no sway actuator: underactuated)

  kinematics (paper eq. (1), roll = pitch = 0), with the velocities over ground
  u = u_r + V_c cos(beta_c - psi), v = v_r + V_c sin(beta_c - psi) (Fossen 2021, section 10.3):
      x_dot = u cos psi - v sin psi = u_r cos psi - v_r sin psi + V_c cos beta_c
      y_dot = u sin psi + v cos psi = u_r sin psi + v_r cos psi + V_c sin beta_c
      z_dot = w = w_r,   psi_dot = r

Integration: classical RK4 with n = ceil(h/dt_max - 1e-9) equal sub-steps per communication
step h, inputs held over the step.

Standard library only (math): this module is loaded by the vehicle.fmu in any Python host.
"""
import math

import auh_vehicle_interface as _interface

# Names and defaults from the interface table, the single source (fmus/README.md); the
# coefficients among the defaults are derived in auh_vehicle_coefficients.
DEFAULT_PARAMETERS = {v.name: v.start for v in _interface.VARIABLES if v.causality == "parameter"}
TUNABLE_PARAMETERS = tuple(v.name for v in _interface.VARIABLES
                           if v.causality == "parameter" and v.variability == "tunable")
STATE_NAMES = tuple(v.name for v in _interface.VARIABLES if v.causality == "local")
INPUT_NAMES = tuple(v.name for v in _interface.VARIABLES if v.causality == "input")
OUTPUT_NAMES = tuple(v.name for v in _interface.VARIABLES if v.causality == "output")

# Parameter classes for the checks ("any finite" needs no entry).
_STRICTLY_POSITIVE = frozenset(("mass", "Iz", "dt_max"))
_NON_NEGATIVE = frozenset((
    "current_speed", "added_mass_surge_sway", "added_mass_heave", "added_inertia_yaw",
    "damping_surge_sway_linear", "damping_surge_sway_quadratic", "damping_heave_linear",
    "damping_heave_quadratic", "damping_yaw_linear", "damping_yaw_quadratic"))

_SUBSTEP_ROUNDING = 1e-9   # h = n dt_max up to rounding gives n sub-steps, not n + 1
# The order of the RK4 state vector (x, y, z, psi, u_r, v_r, w_r, r) of derivatives().
_STATE_VECTOR = ("state_x", "state_y", "state_z", "state_psi_unwrapped",
                 "state_u_r", "state_v_r", "state_w_r", "state_r")


def wrap_to_pi(angle_rad):
    """Angle wrapped to (-pi, pi] [rad] (Fossen 2021 Handbook, section 15.3, "ssa")."""
    wrapped = math.remainder(angle_rad, 2.0 * math.pi)   # in [-pi, pi]
    if wrapped <= -math.pi:
        wrapped += 2.0 * math.pi
    return wrapped


def substep_count(h, dt):
    """n = ceil(h/dt - 1e-9): the equal sub-steps of at most dt [s] in a step of h [s]. It is 0
    for h <= 1e-9 dt; the model takes at least one for h > 0."""
    return math.ceil(h / dt - _SUBSTEP_ROUNDING)


def check_parameter(name, value):
    """Raise ValueError naming the parameter and value unless the value is acceptable."""
    if name not in DEFAULT_PARAMETERS:
        raise ValueError(f"parameter {name} = {value!r}: unknown parameter of the vehicle")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"parameter {name} = {value!r}: must be a real number")
    if not math.isfinite(value):
        raise ValueError(f"parameter {name} = {value!r}: must be finite")
    if name in _STRICTLY_POSITIVE and value <= 0.0:
        raise ValueError(f"parameter {name} = {value!r}: must be > 0")
    if name in _NON_NEGATIVE and value < 0.0:
        raise ValueError(f"parameter {name} = {value!r}: must be >= 0")


def current_in_body(current_speed, current_direction, psi):
    """Body-frame current (u_c, v_c) [m/s] of a current constant in NED.

    v_c^b = R(psi)^T [V_c cos beta_c, V_c sin beta_c]^T, i.e.
    u_c = V_c cos(beta_c - psi), v_c = V_c sin(beta_c - psi) (Fossen 2021 Handbook, section 10.3).
    """
    relative_direction = current_direction - psi
    return (current_speed * math.cos(relative_direction),
            current_speed * math.sin(relative_direction))


def _advanced(state, rate, dt):
    """state + dt rate for the 8-element state tuple (an RK4 stage)."""
    x, y, z, psi, u_r, v_r, w_r, r = state
    dx, dy, dz, dpsi, du, dv, dw, dr = rate
    return (x + dt * dx, y + dt * dy, z + dt * dz, psi + dt * dpsi,
            u_r + dt * du, v_r + dt * dv, w_r + dt * dw, r + dt * dr)


def _rk4_combined(state, k1, k2, k3, k4, sixth):
    """Classical RK4 update: state + (dt/6)(k1 + 2 k2 + 2 k3 + k4), sixth = dt/6."""
    return tuple(q + sixth * (a + 2.0 * b + 2.0 * c + d)
                 for q, a, b, c, d in zip(state, k1, k2, k3, k4))


class VehicleModel:
    """AUH 4-DOF maneuvering model (module docstring; fmus/vehicle/README.md).

    States (self.states): state_x, state_y, state_z [m] (NED position), state_psi_unwrapped
    [rad] (heading, not wrapped, so that x and y stay continuous through +-pi), state_u_r,
    state_v_r, state_w_r [m/s] (velocity relative to the water, body axes), state_r [rad/s].
    Restoring self.states (and self.outputs) restores the model exactly.
    """

    def __init__(self, params):
        """Check every parameter (missing ones take their documented default)."""
        for name, default in DEFAULT_PARAMETERS.items():
            params.setdefault(name, default)
        for name, value in params.items():
            check_parameter(name, value)
        self.params = params
        self.states = {name: 0.0 for name in STATE_NAMES}
        self.outputs = {name: 0.0 for name in OUTPUT_NAMES}
        self._load_coefficients()

    def _load_coefficients(self):
        p = self.params
        self._m11 = p["mass"] + p["added_mass_surge_sway"]     # surge = sway (symmetric disk)
        self._m33 = p["mass"] + p["added_mass_heave"]
        self._m66 = p["Iz"] + p["added_inertia_yaw"]
        self._d1 = p["damping_surge_sway_linear"]
        self._d2 = p["damping_surge_sway_quadratic"]
        self._d1z = p["damping_heave_linear"]
        self._d2z = p["damping_heave_quadratic"]
        self._d1r = p["damping_yaw_linear"]
        self._d2r = p["damping_yaw_quadratic"]
        self._dt_max = p["dt_max"]

    def set_parameter(self, name, value):
        """Change a tunable parameter (current_speed, current_direction) between steps.

        The state is the velocity relative to the water, which a change of current does not
        change; the velocity over ground takes the new current from the next step on.
        """
        check_parameter(name, value)
        if name not in TUNABLE_PARAMETERS:
            raise ValueError(f"parameter {name} = {value!r}: fixed after initialization "
                             f"(tunable: {', '.join(sorted(TUNABLE_PARAMETERS))})")
        self.params[name] = value

    def start(self, inputs):
        """Initial state from the parameters; the velocities over ground u0, v0, w0 become
        relative velocities u_r = u0 - u_c, v_r = v0 - v_c, w_r = w0 (no vertical current).
        The outputs depend on no input at initialization."""
        for name, value in self.params.items():
            check_parameter(name, value)
        self._load_coefficients()
        p = self.params
        u_c, v_c = current_in_body(p["current_speed"], p["current_direction"], p["psi0"])
        self.states.update({
            "state_x": float(p["x0"]), "state_y": float(p["y0"]), "state_z": float(p["z0"]),
            "state_psi_unwrapped": float(p["psi0"]),
            "state_u_r": p["u0"] - u_c, "state_v_r": p["v0"] - v_c,
            "state_w_r": float(p["w0"]), "state_r": float(p["r0"]),
        })
        self._update_outputs()

    def derivatives(self, state, tau_X, tau_Z, tau_N, current_north, current_east):
        """Time derivative of (x, y, z, psi, u_r, v_r, w_r, r) (module docstring equations).

        Kinetics: Fossen 2021 Handbook, Property 10.1 (M nu_r_dot + C(nu_r) nu_r + D(nu_r) nu_r
        = tau). The surge-sway Coriolis terms m11 r v_r and -m11 r u_r rotate the velocity
        vector against the hull: in a turn the heading leads the course (sideslip). The
        horizontal drag acts along the relative velocity vector with magnitude d1 U_r + d2 U_r^2,
        the same for every flow direction (the disk has no preferred horizontal axis).
        Kinematics: paper eq. (1) with u = u_r + u_c, v = v_r + v_c.
        current_north, current_east [m/s]: V_c cos(beta_c), V_c sin(beta_c).
        """
        _, _, _, psi, u_r, v_r, w_r, r = state
        m11 = self._m11
        cos_psi = math.cos(psi)
        sin_psi = math.sin(psi)
        horizontal_damping = self._d1 + self._d2 * math.sqrt(u_r * u_r + v_r * v_r)
        return (
            u_r * cos_psi - v_r * sin_psi + current_north,
            u_r * sin_psi + v_r * cos_psi + current_east,
            w_r,
            r,
            (tau_X + m11 * r * v_r - horizontal_damping * u_r) / m11,
            (-m11 * r * u_r - horizontal_damping * v_r) / m11,
            (tau_Z - (self._d1z + self._d2z * abs(w_r)) * w_r) / self._m33,
            (tau_N - (self._d1r + self._d2r * abs(r)) * r) / self._m66,
        )

    def step(self, inputs, h):
        """Advance h [s] with tau_X, tau_Z, tau_N held, in n = ceil(h/dt_max - 1e-9) equal
        classical RK4 sub-steps (Runge-Kutta 4th order; local error O(dt^5))."""
        if not math.isfinite(h) or h < 0.0:
            raise ValueError(f"communication step h = {h!r}: must be finite and >= 0")
        tau_X = float(inputs["tau_X"])
        tau_Z = float(inputs["tau_Z"])
        tau_N = float(inputs["tau_N"])
        p = self.params
        current_north = p["current_speed"] * math.cos(p["current_direction"])
        current_east = p["current_speed"] * math.sin(p["current_direction"])
        s = self.states
        state = tuple(s[name] for name in _STATE_VECTOR)
        if h > 0.0:
            substeps = max(1, substep_count(h, self._dt_max))
            dt = h / substeps
            half = 0.5 * dt
            sixth = dt / 6.0
            f = self.derivatives
            forcing = (tau_X, tau_Z, tau_N, current_north, current_east)
            for _ in range(substeps):
                k1 = f(state, *forcing)
                k2 = f(_advanced(state, k1, half), *forcing)
                k3 = f(_advanced(state, k2, half), *forcing)
                k4 = f(_advanced(state, k3, dt), *forcing)
                state = _rk4_combined(state, k1, k2, k3, k4, sixth)
        for name, value in zip(_STATE_VECTOR, state):
            s[name] = value
        self._update_outputs()

    def _update_outputs(self):
        """Outputs from the state: velocities over ground in body axes, U, beta, chi.

        u = u_r + u_c, v = v_r + v_c, w = w_r; U = sqrt(u^2 + v^2); beta = atan2(v, u), 0 when
        U = 0 (paper section 2.2); chi = wrap(psi + beta), the course over ground.
        """
        s = self.states
        p = self.params
        psi_unwrapped = s["state_psi_unwrapped"]
        u_c, v_c = current_in_body(p["current_speed"], p["current_direction"], psi_unwrapped)
        u = s["state_u_r"] + u_c
        v = s["state_v_r"] + v_c
        speed = math.hypot(u, v)
        sideslip = wrap_to_pi(math.atan2(v, u)) if speed > 0.0 else 0.0  # atan2(-0.0, -1) = -pi
        o = self.outputs
        o["x"] = s["state_x"]
        o["y"] = s["state_y"]
        o["z"] = s["state_z"]
        o["psi"] = wrap_to_pi(psi_unwrapped)
        o["u"] = u
        o["v"] = v
        o["w"] = s["state_w_r"]
        o["r"] = s["state_r"]
        o["U"] = speed
        o["beta"] = sideslip
        o["u_r"] = s["state_u_r"]
        o["v_r"] = s["state_v_r"]
        o["w_r"] = s["state_w_r"]
        o["U_r"] = math.hypot(s["state_u_r"], s["state_v_r"])
        o["chi"] = wrap_to_pi(psi_unwrapped + sideslip)
