"""AUH autopilot: heading, surge-speed and depth control plus allocation to six propellers.

Plain Python (math only), no FMI. The equations, the sign conventions, the allocation and the
derivation of every default are in fmus/autopilot/README.md; the defaults themselves live in
auh_autopilot_interface.VARIABLES (the single source of the FMU's interface).

Conventions (NED, body axes x forward, y starboard, z down):
  thrust_1 port horizontal propeller at y = -arm_y, thrust_2 starboard at y = +arm_y, both
  forward positive; a forward thrust T at lateral position y gives the yaw moment N = -y T, so
  tau_X = T1 + T2 and tau_N = arm_y (T1 - T2) (bow to starboard positive).
  thrust_3..thrust_6: vertical propellers placed symmetrically about both body axes, down
  positive; equal thrusts give tau_Z = T3 + T4 + T5 + T6 and no roll or pitch moment.
"""
import math
from typing import NamedTuple

import auh_autopilot_interface as _interface

# Names and defaults from the interface table, the single source (fmus/README.md).
DEFAULT_PARAMETERS = {v.name: v.start for v in _interface.VARIABLES if v.causality == "parameter"}
TUNABLE_PARAMETERS = tuple(v.name for v in _interface.VARIABLES
                           if v.causality == "parameter" and v.variability == "tunable")
STATE_NAMES = tuple(v.name for v in _interface.VARIABLES if v.causality == "local")
INPUT_NAMES = tuple(v.name for v in _interface.VARIABLES if v.causality == "input")
OUTPUT_NAMES = tuple(v.name for v in _interface.VARIABLES if v.causality == "output")
PARAMETER_TYPES = {v.name: v.type for v in _interface.VARIABLES if v.causality == "parameter"}

# Parameters that must be strictly positive (a zero limit, arm or step makes no sense); every
# other Real parameter (gains, damping coefficients) must be >= 0.
_STRICTLY_POSITIVE = ("arm_y", "T_max_h", "T_max_v", "dt")

# Relative tolerance of the sub-step count: h/dt that is an integer up to rounding (0.05/0.01
# = 5.000000000000001) must give that integer, not one sub-step more.
_SUBSTEP_ROUNDING = 1e-9

# Relative size of a demand-minus-realized difference that counts as saturation rather than
# rounding of realized_forces (which is exact to about 1e-16 relative).
_SATURATION_TOLERANCE = 1e-9

# Optional input: a host that leaves r_d unconnected gets no yaw-rate feed-forward.
_OPTIONAL_INPUT_DEFAULTS = {"r_d": 0.0}


def wrap_to_pi(angle_rad):
    """Angle wrapped to (-pi, pi] [rad].

    Used for the heading error psi_d - psi so that the controller always turns the short way:
    the smallest signed angle (Fossen 2021 Handbook, "ssa"), here on the half-open interval
    (-pi, pi] of the connector contract, so +pi is kept and -pi becomes +pi.
    """
    wrapped = math.remainder(angle_rad, 2.0 * math.pi)   # in [-pi, pi]
    if wrapped <= -math.pi:
        wrapped += 2.0 * math.pi
    return wrapped


def saturate(value, limit):
    """value clipped to [-limit, limit] (limit >= 0)."""
    return max(-limit, min(limit, value))


def substep_count(h, dt):
    """n = ceil(h/dt - 1e-9): the equal sub-steps of at most dt [s] in a step of h [s]. It is 0
    for h <= 1e-9 dt, and the autopilot then integrates nothing over the step."""
    return math.ceil(h / dt - _SUBSTEP_ROUNDING)


class HeadingGains(NamedTuple):
    """The heading PID's gains in use (README "Tuning", "Heading loop by bandwidth")."""

    Kp: float   # N.m/rad
    Ki: float   # N.m/(rad.s)
    Kd: float   # N.m.s/rad


_RAW_HEADING_GAINS = ("Kp_psi", "Ki_psi", "Kd_psi")
# Integral pole a decade below the bandwidth (Fossen 2021 Handbook, section 15.3).
_INTEGRAL_POLE_PER_BANDWIDTH = 0.1


def heading_gains(params):
    """The heading gains: the raw Kp_psi, Ki_psi, Kd_psi when heading_bandwidth = 0; otherwise
    placed on Iz r_dot + N_r r = tau_N (Iz = heading_design_inertia) at the poles
    (s^2 + 2 zeta wn s + wn^2)(s + p), p = wn/10, by matching
    Iz s^3 + (N_r + Kd) s^2 + Kp s + Ki:
      Kp = Iz (wn^2 + 2 zeta wn p),  Kd = Iz (2 zeta wn + p) - N_r,  Ki = Iz wn^2 p.
    Raises ValueError when the bandwidth is in use and a raw gain is not at its default (the
    two would contradict each other), or when the placed Kd would be negative."""
    bandwidth = params["heading_bandwidth"]
    if bandwidth == 0.0:
        return HeadingGains(params["Kp_psi"], params["Ki_psi"], params["Kd_psi"])
    for name in _RAW_HEADING_GAINS:
        if params[name] != DEFAULT_PARAMETERS[name]:
            raise ValueError(f"parameter {name} = {params[name]!r}: the heading gains follow "
                             f"from heading_bandwidth = {bandwidth!r}; set heading_bandwidth "
                             f"= 0 to use raw gains")
    zeta, inertia = params["heading_damping"], params["heading_design_inertia"]
    pole = _INTEGRAL_POLE_PER_BANDWIDTH * bandwidth
    derivative = inertia * (2.0 * zeta * bandwidth + pole) - params["N_r"]
    if derivative < 0.0:
        raise ValueError(f"parameter heading_bandwidth = {bandwidth!r}: the placed Kd_psi "
                         f"= {derivative:.4g} would be negative (the plant's N_r = "
                         f"{params['N_r']!r} alone damps more); raise it or heading_damping")
    return HeadingGains(inertia * (bandwidth ** 2 + 2.0 * zeta * bandwidth * pole),
                        inertia * bandwidth ** 2 * pole, derivative)


class IntegralRates(NamedTuple):
    """Rates of the integral actions (the states), conditional integration applied."""

    heading: float   # d(heading_integral)/dt [N.m/s]
    speed: float     # d(speed_integral)/dt [N/s]
    depth: float     # d(depth_integral)/dt [N/s]


class Evaluation(NamedTuple):
    """Everything the autopilot computes at one instant from its states and held inputs."""

    outputs: dict            # every output by name
    rates: IntegralRates


def allocate_horizontal(tau_X_demand, tau_N_demand, arm_y, T_max_h):
    """Thrusts (T1 port, T2 starboard) [N] for a surge demand [N] and a yaw demand [N.m].

    Yaw before surge (README "Allocation"): with T1 = T_c + T_d, T2 = T_c - T_d,
      tau_N = arm_y (T1 - T2) = 2 arm_y T_d  ->  T_d = sat(tau_N_demand / (2 arm_y), T_max_h)
      tau_X = T1 + T2 = 2 T_c                ->  T_c = sat(tau_X_demand / 2, T_max_h - |T_d|)
    so each |T_i| <= |T_c| + |T_d| <= T_max_h and the surge demand only gets the common-mode
    capacity the yaw moment leaves. The final clip only removes rounding (one ulp at most).
    """
    differential_thrust = saturate(tau_N_demand / (2.0 * arm_y), T_max_h)
    common_capacity = max(0.0, T_max_h - abs(differential_thrust))
    common_thrust = saturate(0.5 * tau_X_demand, common_capacity)
    thrust_port = saturate(common_thrust + differential_thrust, T_max_h)
    thrust_starboard = saturate(common_thrust - differential_thrust, T_max_h)
    return thrust_port, thrust_starboard


def allocate_vertical(tau_Z_demand, T_max_v):
    """Thrusts (T3, T4, T5, T6) [N] of the four symmetric vertical propellers.

    tau_Z shared equally, T_i = sat(tau_Z_demand / 4, T_max_v): equal thrusts at positions
    symmetric about both body axes give no roll or pitch moment.
    """
    share = saturate(0.25 * tau_Z_demand, T_max_v)
    return share, share, share, share


def realized_forces(thrusts, arm_y):
    """(tau_X [N], tau_Z [N], tau_N [N.m]) produced by the six thrusts (T1..T6) [N].

    tau_X = T1 + T2, tau_N = -(-arm_y) T1 - (+arm_y) T2 = arm_y (T1 - T2),
    tau_Z = T3 + T4 + T5 + T6 (Fossen 2021 Handbook, section 11.2: tau = T(alpha) K u).
    """
    thrust_1, thrust_2, thrust_3, thrust_4, thrust_5, thrust_6 = thrusts
    tau_X = thrust_1 + thrust_2
    tau_N = arm_y * (thrust_1 - thrust_2)
    tau_Z = thrust_3 + thrust_4 + thrust_5 + thrust_6
    return tau_X, tau_Z, tau_N


def check_parameter(name, value):
    """Raise ValueError naming the parameter and value unless value is acceptable."""
    if name not in PARAMETER_TYPES:
        raise ValueError(f"parameter {name} = {value!r}: unknown parameter of the autopilot")
    if PARAMETER_TYPES[name] == "Boolean":
        if not isinstance(value, (bool, int)) or value not in (0, 1):
            raise ValueError(f"parameter {name} = {value!r}: must be a Boolean")
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"parameter {name} = {value!r}: must be a real number")
    if not math.isfinite(value):
        raise ValueError(f"parameter {name} = {value!r}: must be finite")
    if name in _STRICTLY_POSITIVE:
        if value <= 0.0:
            raise ValueError(f"parameter {name} = {value!r}: must be > 0")
    elif value < 0.0:
        raise ValueError(f"parameter {name} = {value!r}: must be >= 0")


class AutopilotModel:
    """Heading PID, surge-speed PI with drag feed-forward, depth PID, yaw-first allocation.

    States (integral actions in force units, README "Control laws"):
      heading_integral [N.m], speed_integral [N], depth_integral [N].
    """

    def __init__(self, params):
        """Check every parameter (missing ones take their documented default)."""
        for name, default in DEFAULT_PARAMETERS.items():
            params.setdefault(name, default)
        for name, value in params.items():
            check_parameter(name, value)
        self.params = params
        heading_gains(params)   # refuses contradicting heading parameters
        self.states = {name: 0.0 for name in STATE_NAMES}
        self.outputs = {name: 0.0 for name in OUTPUT_NAMES}

    def set_parameter(self, name, value):
        """Change a tunable parameter between steps (same checks as __init__).

        The integral actions are stored in force units, so a new Ki changes no output until the
        error is integrated again (bumpless retuning).
        """
        check_parameter(name, value)
        heading_gains(dict(self.params, **{name: value}))   # refused: nothing changes
        self.params[name] = value

    def start(self, inputs):
        """Integral actions 0; outputs from them and the inputs at the start time.

        The parameters are checked again: a host may have written them into self.params
        between construction and initialization.
        """
        for name, value in self.params.items():
            check_parameter(name, value)
        heading_gains(self.params)
        for name in STATE_NAMES:
            self.states[name] = 0.0
        self.outputs.update(self._evaluate(self._held_inputs(inputs)).outputs)

    def step(self, inputs, h):
        """Advance h [s] with the inputs held, in n = ceil(h/dt - 1e-9) equal sub-steps.

        With the inputs held the errors are constant over the step, so explicit Euler on the
        integrals is exact except where conditional integration switches; the sub-steps resolve
        those switches at the resolution dt. Outputs are computed at the end of the step from
        the final states and the held inputs.
        """
        if not math.isfinite(h) or h < 0.0:
            raise ValueError(f"communication step h = {h!r}: must be finite and >= 0")
        held = self._held_inputs(inputs)
        substeps = substep_count(h, self.params["dt"]) if h > 0.0 else 0
        dt = h / substeps if substeps else 0.0
        states = self.states
        for _ in range(substeps):
            rates = self._evaluate(held).rates
            states["heading_integral"] += dt * rates.heading
            states["speed_integral"] += dt * rates.speed
            states["depth_integral"] += dt * rates.depth
        self.outputs.update(self._evaluate(held).outputs)

    @staticmethod
    def _held_inputs(inputs):
        held = dict(_OPTIONAL_INPUT_DEFAULTS)
        held.update(inputs)
        return held

    def _integral_rate(self, gain, error, demand, realized):
        """Integral-action rate Ki e [force/s], with conditional integration (anti-windup).

        Clamping (Astrom and Hagglund 2006, Advanced PID Control, section 3.5): while the axis
        is saturated (realized != demand), integration that would push the demand further past
        the realized value is stopped; integration that brings it back is kept.
        """
        rate = gain * error
        if self.params["anti_windup"]:
            excess = demand - realized
            # Recomputing the realized force from the thrusts rounds (a few ulp): only a
            # difference beyond that is saturation.
            if abs(excess) > _SATURATION_TOLERANCE * (1.0 + abs(demand)) and excess * rate > 0.0:
                return 0.0
        return rate

    def _evaluate(self, held):
        """Outputs and integral rates for the current states and the held inputs.

        Control laws (README "Control laws"):
          e_psi = wrap(psi_d - psi),
          tau_N_d = Kp_psi e_psi + I_psi + Kd_psi (r_d - r) + N_r r_d + N_rr |r_d| r_d
            (the heading gains of heading_gains: raw, or placed by bandwidth),
          tau_X_d = X_u U_d + X_uu |U_d| U_d + Kp_u (U_d - u) + I_u,
          tau_Z_d = Kp_z (z_d - z) + I_z - Kd_z w,
        with dI/dt = Ki e (conditional integration against the realized force).
        """
        p = self.params
        states = self.states
        heading_error = wrap_to_pi(held["psi_d"] - held["psi"])
        speed_error = held["U_d"] - held["u"]
        depth_error = held["z_d"] - held["z"]
        desired_rate = held["r_d"]

        # Yaw: PID with the derivative on the measured rate (no kick on set-point steps) and the
        # steady-turn damping feed-forward for an optional desired rate.
        # computed here, not cached: a restored FMU state may bring other heading parameters
        gains = heading_gains(p)
        tau_N_demand = (gains.Kp * heading_error + states["heading_integral"]
                        + gains.Kd * (desired_rate - held["r"])
                        + (p["N_r"] + p["N_rr"] * abs(desired_rate)) * desired_rate)
        # Surge: the drag of the plant at U_d (exact steady force balance for a matching model)
        # plus PI on the surge speed over ground.
        desired_speed = held["U_d"]
        tau_X_demand = ((p["X_u"] + p["X_uu"] * abs(desired_speed)) * desired_speed
                        + p["Kp_u"] * speed_error + states["speed_integral"])
        # Heave: PID with the derivative on the measured heave rate (desired heave rate 0).
        tau_Z_demand = (p["Kp_z"] * depth_error + states["depth_integral"]
                        - p["Kd_z"] * held["w"])

        arm_y = p["arm_y"]
        thrusts = (allocate_horizontal(tau_X_demand, tau_N_demand, arm_y, p["T_max_h"])
                   + allocate_vertical(tau_Z_demand, p["T_max_v"]))
        tau_X, tau_Z, tau_N = realized_forces(thrusts, arm_y)

        outputs = {
            "tau_X": tau_X, "tau_Z": tau_Z, "tau_N": tau_N,
            "thrust_1": thrusts[0], "thrust_2": thrusts[1], "thrust_3": thrusts[2],
            "thrust_4": thrusts[3], "thrust_5": thrusts[4], "thrust_6": thrusts[5],
            "tau_X_demand": tau_X_demand, "tau_Z_demand": tau_Z_demand,
            "tau_N_demand": tau_N_demand,
            "heading_error": heading_error, "speed_error": speed_error,
            "depth_error": depth_error,
        }
        rates = IntegralRates(
            heading=self._integral_rate(gains.Ki, heading_error, tau_N_demand, tau_N),
            speed=self._integral_rate(p["Ki_u"], speed_error, tau_X_demand, tau_X),
            depth=self._integral_rate(p["Ki_z"], depth_error, tau_Z_demand, tau_Z),
        )
        return Evaluation(outputs, rates)
