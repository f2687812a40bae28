"""Kinematic AUH plant: the paper's Assumption 1 (the autopilot tracks psi_d) made a plant.

It takes the guidance outputs psi_d and U_d directly (no autopilot, no forces) and adds the
disk's sideslip as a course that lags the heading (fmus/kinematic_vehicle/README.md):

    psi_dot = wrap(psi_d - psi) / T_psi,   r = psi_dot          heading lag, short way round
    chi_dot = wrap(psi - chi) / T_chi                           course through water lags psi
    U_dot   = (U_d - U) / T_U                                   speed through water
    z_dot   = (z_d - z) / T_z  if follow_z_d else 0             depth
    x_dot   = U cos chi + V_c cos beta_c,  y_dot = U sin chi + V_c sin beta_c

T_chi = 0 switches the sideslip off (chi = psi). In a steady turn at rate r the lag model
gives chi = psi - r T_chi, i.e. a water-relative sideslip beta_r = -r T_chi exactly, which is
the small-angle steady sideslip -m11 r / (d1 + d2 U) of the vehicle model (README "Sideslip").

The outputs match vehicle.fmu: x, y, z, psi, u, v, w, r, U, beta, with u, v the velocity over
ground in body axes, so that either plant can feed the guidance.

Integration, in n = ceil(h/dt_max - 1e-9) equal sub-steps with the inputs held: the lags are
linear with constant inputs inside a sub-step once the branches of the two wraps are fixed at
its start, so psi, chi, U and z advance by their exact solutions (stable for any time
constant, however small against dt_max); x and y, whose rates depend on U(t) and chi(t) only,
advance by Simpson's rule on those exact values (error O(dt^5) per sub-step, 4th order overall,
like RK4, to which RK4 reduces for a pure quadrature).

Standard library only (math).
"""
import math
from typing import NamedTuple

import auh_kinvehicle_interface as _interface

# Names and defaults from the interface table, the single source (fmus/README.md).
DEFAULT_PARAMETERS = {v.name: v.start for v in _interface.VARIABLES if v.causality == "parameter"}
TUNABLE_PARAMETERS = tuple(v.name for v in _interface.VARIABLES
                           if v.causality == "parameter" and v.variability == "tunable")
STATE_NAMES = tuple(v.name for v in _interface.VARIABLES if v.causality == "local")
INPUT_NAMES = tuple(v.name for v in _interface.VARIABLES if v.causality == "input")
OUTPUT_NAMES = tuple(v.name for v in _interface.VARIABLES if v.causality == "output")

_BOOLEAN = frozenset(("follow_z_d",))
_STRICTLY_POSITIVE = frozenset(("T_psi", "T_U", "T_z", "dt_max"))
_NON_NEGATIVE = frozenset(("T_chi", "current_speed"))
_SUBSTEP_ROUNDING = 1e-9   # h = n dt_max up to rounding gives n sub-steps, not n + 1
_OPTIONAL_INPUT_DEFAULTS = {"z_d": 0.0}   # only read when follow_z_d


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
        raise ValueError(f"parameter {name} = {value!r}: "
                         "unknown parameter of the kinematic vehicle")
    if name in _BOOLEAN:
        if not isinstance(value, (bool, int)) or value not in (0, 1):
            raise ValueError(f"parameter {name} = {value!r}: must be a Boolean")
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"parameter {name} = {value!r}: must be a real number")
    if not math.isfinite(value):
        raise ValueError(f"parameter {name} = {value!r}: must be finite")
    if name in _STRICTLY_POSITIVE and value <= 0.0:
        raise ValueError(f"parameter {name} = {value!r}: must be > 0")
    if name in _NON_NEGATIVE and value < 0.0:
        raise ValueError(f"parameter {name} = {value!r}: must be >= 0")


class HeldInputs(NamedTuple):
    """The inputs, held over a communication step."""

    psi_d: float   # desired heading [rad]
    U_d: float     # desired speed through water [m/s]
    z_d: float     # desired depth [m] (read only if follow_z_d)


class LagStates(NamedTuple):
    """Heading, course and speed through water, depth: the states the lags move."""

    psi: float     # heading [rad], not wrapped
    chi: float     # course through water [rad], not wrapped
    speed: float   # speed through water [m/s]
    z: float       # depth [m]


class SubstepStart(NamedTuple):
    """The lag states at the start of a sub-step and the two wrapped angles, whose branches
    stay fixed over the sub-step."""

    psi: float
    chi: float
    speed: float
    z: float
    heading_error: float   # wrap(psi_d - psi) [rad]
    heading_lead: float    # wrap(psi - chi) [rad]


def _exponential_difference(a, b, t):
    """phi(a, b, t) = (exp(-a t) - exp(-b t)) / (b - a) for rates a, b >= 0 [1/s], t >= 0 [s].

    Symmetric in a and b; evaluated as t exp(-lo t) (1 - exp(-x))/x with lo = min(a, b),
    x = |b - a| t >= 0 (expm1), so that neither a ~ b (cancellation) nor a very fast lag
    (overflow of exp(+x)) loses accuracy; phi = t exp(-a t) for a = b.
    """
    low, high = (a, b) if a <= b else (b, a)
    x = (high - low) * t
    factor = -math.expm1(-x) / x if x > 0.0 else 1.0
    return t * math.exp(-low * t) * factor


class KinematicVehicleModel:
    """First-order heading, course and speed lags with NED kinematics (module docstring).

    States (self.states): state_x, state_y, state_z [m]; state_psi_unwrapped [rad] (heading);
    state_chi_unwrapped [rad] (course through water; equal to the heading when T_chi = 0);
    state_U_r [m/s] (speed through water). Restoring self.states restores the model exactly.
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

    def set_parameter(self, name, value):
        """Change a tunable parameter (current_speed, current_direction) between steps."""
        check_parameter(name, value)
        if name not in TUNABLE_PARAMETERS:
            raise ValueError(f"parameter {name} = {value!r}: fixed after initialization "
                             f"(tunable: {', '.join(sorted(TUNABLE_PARAMETERS))})")
        self.params[name] = value

    def start(self, inputs):
        """Initial state from the parameters (course = heading: no initial sideslip); the
        outputs r and w use the inputs psi_d and z_d at the start time (INITIAL_DEPENDENCIES)."""
        for name, value in self.params.items():
            check_parameter(name, value)
        p = self.params
        self.states.update({
            "state_x": float(p["x0"]), "state_y": float(p["y0"]), "state_z": float(p["z0"]),
            "state_psi_unwrapped": float(p["psi0"]), "state_chi_unwrapped": float(p["psi0"]),
            "state_U_r": float(p["U0"]),
        })
        self._update_outputs(self._held_inputs(inputs))

    @staticmethod
    def _held_inputs(inputs):
        held = dict(_OPTIONAL_INPUT_DEFAULTS)
        held.update(inputs)
        return HeldInputs(float(held["psi_d"]), float(held["U_d"]), float(held["z_d"]))

    def _lag_states(self, t, start, held):
        """Exact psi, chi, U, z [rad, rad, m/s, m] a time t [s] into a sub-step.

        With e_psi = wrap(psi_d - psi0) and g = psi - chi (branch of the wrap fixed at the
        start: g0 = wrap(psi0 - chi0)), the lags psi_dot = e_psi / T_psi, chi_dot = g / T_chi
        give e_psi(t) = e_psi0 exp(-t/T_psi) and g_dot = -g/T_chi + (e_psi0/T_psi) exp(-t/T_psi):
            g(t) = g0 exp(-t/T_chi) + (e_psi0/T_psi) phi(1/T_psi, 1/T_chi, t),
            phi(a, b, t) = (exp(-a t) - exp(-b t)) / (b - a)   (= t exp(-a t) for a = b);
        U and z relax exponentially to U_d and z_d.
        """
        p = self.params
        psi0, chi0, heading_error0, heading_lead0 = (start.psi, start.chi, start.heading_error,
                                                     start.heading_lead)
        psi_decay = math.exp(-t / p["T_psi"])
        psi = psi0 + heading_error0 * (1.0 - psi_decay)
        if p["T_chi"] > 0.0:
            lead = (heading_lead0 * math.exp(-t / p["T_chi"]) + heading_error0 / p["T_psi"]
                    * _exponential_difference(1.0 / p["T_psi"], 1.0 / p["T_chi"], t))
            # chi = psi - g, continued from chi0 on the branch fixed at the start
            chi = chi0 + (psi - psi0) - (lead - heading_lead0)
        else:
            chi = psi                                  # no sideslip: course = heading
        speed = held.U_d + (start.speed - held.U_d) * math.exp(-t / p["T_U"])
        z = (held.z_d + (start.z - held.z_d) * math.exp(-t / p["T_z"]) if p["follow_z_d"]
             else start.z)
        return LagStates(psi, chi, speed, z)

    def step(self, inputs, h):
        """Advance h [s] with psi_d, U_d (and z_d) held, in n = ceil(h/dt_max - 1e-9) equal
        sub-steps: exact lags, Simpson's rule for x, y (module docstring)."""
        if not math.isfinite(h) or h < 0.0:
            raise ValueError(f"communication step h = {h!r}: must be finite and >= 0")
        held = self._held_inputs(inputs)
        p = self.params
        current_north = p["current_speed"] * math.cos(p["current_direction"])
        current_east = p["current_speed"] * math.sin(p["current_direction"])
        s = self.states
        x, y = s["state_x"], s["state_y"]
        lags = LagStates(s["state_psi_unwrapped"], s["state_chi_unwrapped"], s["state_U_r"],
                         s["state_z"])
        if h > 0.0:
            substeps = max(1, substep_count(h, p["dt_max"]))
            dt = h / substeps
            for _ in range(substeps):
                start = SubstepStart(lags.psi, lags.chi, lags.speed, lags.z,
                                     wrap_to_pi(held.psi_d - lags.psi),
                                     wrap_to_pi(lags.psi - lags.chi))
                middle = self._lag_states(0.5 * dt, start, held)
                lags = self._lag_states(dt, start, held)
                # Simpson: Int_0^dt U cos(chi) dt ~ dt/6 (f(0) + 4 f(dt/2) + f(dt))
                x += dt / 6.0 * (start.speed * math.cos(start.chi)
                                 + 4.0 * middle.speed * math.cos(middle.chi)
                                 + lags.speed * math.cos(lags.chi)) + dt * current_north
                y += dt / 6.0 * (start.speed * math.sin(start.chi)
                                 + 4.0 * middle.speed * math.sin(middle.chi)
                                 + lags.speed * math.sin(lags.chi)) + dt * current_east
        s["state_x"], s["state_y"], s["state_z"] = x, y, lags.z
        s["state_psi_unwrapped"], s["state_chi_unwrapped"] = lags.psi, lags.chi
        s["state_U_r"] = lags.speed
        self._update_outputs(held)

    def _update_outputs(self, held):
        """Outputs from the state and the held inputs: body-axis velocity over ground
        u = x_dot cos psi + y_dot sin psi, v = -x_dot sin psi + y_dot cos psi (inverse of paper
        eq. (1)); U, beta = atan2(v, u) (0 when U = 0); r = wrap(psi_d - psi)/T_psi;
        chi = wrap(psi + beta) the course over ground; beta_r = wrap(chi_r - psi)."""
        p = self.params
        s = self.states
        psi = s["state_psi_unwrapped"]
        chi_water = s["state_chi_unwrapped"] if p["T_chi"] > 0.0 else psi
        speed_water = s["state_U_r"]
        x_rate = speed_water * math.cos(chi_water) + p["current_speed"] * math.cos(
            p["current_direction"])
        y_rate = speed_water * math.sin(chi_water) + p["current_speed"] * math.sin(
            p["current_direction"])
        cos_psi = math.cos(psi)
        sin_psi = math.sin(psi)
        u = x_rate * cos_psi + y_rate * sin_psi
        v = -x_rate * sin_psi + y_rate * cos_psi
        speed = math.hypot(u, v)
        sideslip = wrap_to_pi(math.atan2(v, u)) if speed > 0.0 else 0.0  # atan2(-0.0, -1) = -pi
        o = self.outputs
        o["x"] = s["state_x"]
        o["y"] = s["state_y"]
        o["z"] = s["state_z"]
        o["psi"] = wrap_to_pi(psi)
        o["u"] = u
        o["v"] = v
        o["w"] = (held.z_d - s["state_z"]) / p["T_z"] if p["follow_z_d"] else 0.0
        o["r"] = wrap_to_pi(held.psi_d - psi) / p["T_psi"]
        o["U"] = speed
        o["beta"] = sideslip
        o["chi"] = wrap_to_pi(psi + sideslip)
        o["U_r"] = speed_water
        o["beta_r"] = wrap_to_pi(chi_water - psi)
