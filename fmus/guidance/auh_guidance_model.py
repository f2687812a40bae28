"""Path-following guidance of the AUH: LOS, ALOS, ILOS, ELOS, IELOS and COLOS (plain Python).

The model API is the one of fmus/README.md: GuidanceModel(params), start(inputs),
step(inputs, h), set_parameter(name, value), and the dicts ``states`` and ``outputs``.
Equations and their paper numbers are in auh_guidance_laws, auh_guidance_td,
auh_guidance_colos and auh_guidance_paths; README.md in this folder describes the interface and
every choice.

Integration: explicit Euler with a fixed internal step. A communication step h is split into
n = ceil(h / dt_internal - 1e-9) equal sub-steps of h / n (at least one when h > 0), so an
integer multiple of dt_internal uses exactly dt_internal. The inputs are held constant over the
communication step (zero-order hold); every sub-step recomputes the path point, alpha, x_e and
y_e from the held position and the current w, evaluates the law, then advances all states
simultaneously from their values at the start of the sub-step. The outputs after step() are
evaluated from the final states and the held inputs; COLOS's r_d is the rate of psi_d over the
step (auh_guidance_colos, C7).
"""
import math
import operator
from typing import NamedTuple

import auh_guidance_colos as _colos
import auh_guidance_interface as _interface
import auh_guidance_laws as _laws
import auh_guidance_td as _td
from auh_guidance_laws import GuidanceLaw
from auh_guidance_paths import parse_path

# The law codes by name, defined in auh_guidance_laws.GuidanceLaw.
LOS = GuidanceLaw.LOS
ALOS = GuidanceLaw.ALOS
ILOS = GuidanceLaw.ILOS
ELOS = GuidanceLaw.ELOS
IELOS = GuidanceLaw.IELOS
COLOS = GuidanceLaw.COLOS

# Names and defaults from the interface table, the single source (fmus/README.md).
DEFAULT_PARAMETERS = {v.name: v.start for v in _interface.VARIABLES if v.causality == "parameter"}
TUNABLE_PARAMETERS = tuple(v.name for v in _interface.VARIABLES
                           if v.causality == "parameter" and v.variability == "tunable")
STATE_NAMES = tuple(v.name for v in _interface.VARIABLES if v.causality == "local")
INPUT_NAMES = tuple(v.name for v in _interface.VARIABLES if v.causality == "input")
OUTPUT_NAMES = tuple(v.name for v in _interface.VARIABLES if v.causality == "output")
_get_tunables = operator.itemgetter(*TUNABLE_PARAMETERS)

# Lower bounds of the Real parameters: (bound, strict). None: any finite value.
_REAL_LOWER_BOUNDS = {
    "Delta": (0.0, True), "kappa": (0.0, False), "l_alos": (0.0, False),
    "sigma_ilos": (0.0, False), "k_eso": (0.0, True), "r_td": (0.0, True), "h_td": (0.0, True),
    "beta_max": (0.0, True), "U_ref": (0.0, False), "z_ref": None, "w0": None,
    "dt_internal": (0.0, True), "eso_min_denominator": (0.0, True), "td_step": (0.0, False),
    "model_mass": (0.0, False), "model_drag_linear": (0.0, True),
    "model_drag_quadratic": (0.0, False), "observer_bandwidth": (0.0, True),
    "current_max": (0.0, True), "k_trim": (0.0, False), "trim_gate": (0.0, True),
    "r_d_max": (0.0, False), "acceleration_filter": (0.0, True),
}
_INTEGER_CHOICES = {"law": tuple(int(law) for law in GuidanceLaw), "eso_heading": (0, 1),
                    "current_observer": (0, 1)}
# Explicit Euler on z_dot = -c z is stable only for c dt < 2 (|1 - c dt| < 1): the ESO error
# decays as g_hat_dot = -k_eso (g_hat - g), the along-track error as x_e_dot = -kappa x_e (eq. 16).
_EULER_STABILITY_LIMIT = 2.0
_SUBSTEP_ROUNDING = 1e-9   # h = n dt_internal up to rounding gives n sub-steps, not n + 1


def substep_count(h, dt):
    """n = ceil(h/dt - 1e-9): the equal sub-steps of at most dt [s] in a step of h [s]. It is 0
    for h <= 1e-9 dt; the model takes at least one for h > 0."""
    return math.ceil(h / dt - _SUBSTEP_ROUNDING)


class HeldInputs(NamedTuple):
    """The inputs, held over a communication step."""

    x: float       # north position [m]
    y: float       # east position [m]
    psi: float     # heading [rad]
    U: float       # speed over ground sqrt(u^2 + v^2) [m/s]
    u: float       # surge velocity over ground [m/s]
    v: float       # sway velocity over ground [m/s]
    tau_X: float   # surge force [N] (COLOS's observer)


class ColosStates(NamedTuple):
    """COLOS's states (auh_guidance_colos, C2 and C5), earth frame (north, east)."""

    observer_north: float   # V_hat [m/s]
    observer_east: float
    current_north: float    # V_c_hat [m/s]
    current_east: float
    y_trim: float               # [m]
    along_acceleration: float   # a_t_f [m/s^2] (C6a)


class ColosRates(NamedTuple):
    """The rates of ColosStates at one instant."""

    observer: _colos.ObserverRates   # zero rates when the observer is off
    y_trim: float                    # [m/s]
    along_acceleration: float        # [m/s^3]


_NO_CURRENT_RATES = _colos.ObserverRates(0.0, 0.0, 0.0, 0.0)


class Evaluation(NamedTuple):
    """Everything the states' rates and the outputs need at one instant (see _evaluate)."""

    x_k: float         # path point, north [m]
    y_k: float         # path point, east [m]
    alpha: float       # path-tangential angle [rad], not wrapped
    x_e: float         # along-track error [m]
    y_e: float         # cross-track error [m]
    los_angle: float   # psi_d - alpha [rad]
    beta_used: float   # the sideslip estimate in psi_d (output beta_hat) [rad]
    beta_eso: float    # raw ESO estimate g_hat/D [rad] (ELOS, IELOS; else 0)
    g_hat: float       # ESO estimate of g [m/s] (ELOS, IELOS; else 0)
    u_p: float         # path-point speed (eq. 14) [m/s]
    w_dot: float       # rate of the path variable [unit of w / s]
    alpha_dot: float   # rate of alpha [rad/s]
    colos: ColosRates = None   # COLOS's state rates; None for the other laws


def _velocity_over_ground(held):
    """(north, east) [m/s]: the velocity over ground of the held inputs in the earth frame,
    R(psi) (u, v)."""
    cos_psi, sin_psi = math.cos(held.psi), math.sin(held.psi)
    return held.u * cos_psi - held.v * sin_psi, held.u * sin_psi + held.v * cos_psi


def check_parameter(name, value):
    """Return the checked value of one parameter or raise ValueError naming it and its value."""
    if name in _INTEGER_CHOICES:
        choices = _INTEGER_CHOICES[name]
        is_integral = (isinstance(value, int) and not isinstance(value, bool)) or (
            isinstance(value, float) and value.is_integer())
        if not is_integral or int(value) not in choices:
            raise ValueError(f"parameter {name} = {value!r}: must be one of "
                             f"{', '.join(str(c) for c in choices)}")
        return int(value)
    if name == "path":
        return parse_path(value)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"parameter {name} = {value!r}: must be a real number")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"parameter {name} = {value!r}: must be finite")
    bound = _REAL_LOWER_BOUNDS[name]
    if bound is not None:
        lower, strict = bound
        if strict and value <= lower:
            raise ValueError(f"parameter {name} = {value!r}: must be > {lower!r}")
        if not strict and value < lower:
            raise ValueError(f"parameter {name} = {value!r}: must be >= {lower!r}")
    return value


def _check_combination(values):
    """Checks that involve several parameters (raise ValueError naming the first one)."""
    dt_internal = values["dt_internal"]
    if values["td_step"] > dt_internal:
        raise ValueError(f"parameter td_step = {values['td_step']!r}: must be 0 or "
                         f"<= dt_internal = {dt_internal!r}")
    if values["current_observer"] == 1 and values["model_mass"] == 0.0:
        raise ValueError("parameter model_mass = 0.0: the current observer (current_observer = "
                         "1) needs the vehicle's inertia, > 0; a vehicle without inertia runs "
                         "with current_observer = 0")
    if dt_internal / values["acceleration_filter"] >= _EULER_STABILITY_LIMIT:
        raise ValueError(f"parameter acceleration_filter = {values['acceleration_filter']!r}: "
                         f"dt_internal / acceleration_filter must be < "
                         f"{_EULER_STABILITY_LIMIT!r} (explicit Euler stability; dt_internal "
                         f"= {dt_internal!r})")
    # The rate each gain sets: k_eso and kappa their own, the observer's velocity gain 2 w_o.
    for name, label, factor in (("k_eso", "k_eso", 1.0), ("kappa", "kappa", 1.0),
                                ("observer_bandwidth", "2 observer_bandwidth", 2.0)):
        if factor * values[name] * dt_internal >= _EULER_STABILITY_LIMIT:
            raise ValueError(f"parameter {name} = {values[name]!r}: {label} * dt_internal must "
                             f"be < {_EULER_STABILITY_LIMIT!r} (explicit Euler stability; "
                             f"dt_internal = {dt_internal!r})")


class GuidanceModel:
    """LOS-family path-following guidance (paper section 3, corrected: fmus/guidance/README.md).

    Inputs: x, y [m], psi [rad], u, v [m/s]. Outputs and states: see auh_guidance_interface.
    """

    def __init__(self, params):
        """Check every parameter (ValueError naming parameter and value on the first bad one).
        Missing parameters take their defaults; unknown names are refused. Keeps a reference to
        `params`: a tunable value written into it later is checked and used from the next
        start() or step() on (set_parameter does the same at once)."""
        self.params = params
        for name in params:
            if name not in DEFAULT_PARAMETERS:
                raise ValueError(f"parameter {name} = {params[name]!r}: unknown parameter "
                                 f"(expected one of {', '.join(DEFAULT_PARAMETERS)})")
        values = {}
        for name, default in DEFAULT_PARAMETERS.items():
            values[name] = check_parameter(name, params.get(name, default))
        _check_combination(values)
        self._values = values
        self.path = values["path"]
        self.law = values["law"]
        self.eso_heading = values["eso_heading"]
        self.current_observer = values["current_observer"]
        self.states = {name: 0.0 for name in STATE_NAMES}
        self.states["w"] = values["w0"]
        self.outputs = {name: 0.0 for name in OUTPUT_NAMES}
        self._tunables_seen = self._tunables_in_params()
        self._refresh_tunables()

    def _tunables_in_params(self):
        try:  # the adapter's dict holds every parameter: one fast C-level lookup per step
            return _get_tunables(self.params)
        except KeyError:
            params = self.params
            return tuple(params.get(name, DEFAULT_PARAMETERS[name]) for name in TUNABLE_PARAMETERS)

    def _follow_params(self):
        """Take up tunable values written straight into the params dict (the adapter restores
        FMU states that way), with the checks of set_parameter. Fixed parameters are read only
        by __init__."""
        seen = self._tunables_in_params()
        if seen == self._tunables_seen:
            return
        candidate = dict(self._values)
        for name, value, previous in zip(TUNABLE_PARAMETERS, seen, self._tunables_seen):
            if value != previous:
                candidate[name] = check_parameter(name, value)
        _check_combination(candidate)
        self._values = candidate
        self._tunables_seen = seen
        self._refresh_tunables()

    def _refresh_tunables(self):
        values = self._values
        self.Delta = values["Delta"]
        self.kappa = values["kappa"]
        self.l_alos = values["l_alos"]
        self.sigma_ilos = values["sigma_ilos"]
        self.k_eso = values["k_eso"]
        self.r_td = values["r_td"]
        self.h_td = values["h_td"]
        self.beta_max = values["beta_max"]
        self.U_ref = values["U_ref"]
        self.z_ref = values["z_ref"]
        self.eso_min_denominator = values["eso_min_denominator"]
        self.dt_internal = values["dt_internal"]
        self.td_step = values["td_step"]
        self.vehicle_model = _colos.VehicleModel(values["model_mass"], values["model_drag_linear"],
                                                 values["model_drag_quadratic"])
        self.observer_bandwidth = values["observer_bandwidth"]
        self.current_max = values["current_max"]
        self.k_trim = values["k_trim"]
        self.trim_gate = values["trim_gate"]
        self.r_d_max = values["r_d_max"]
        self.acceleration_filter = values["acceleration_filter"]

    def set_parameter(self, name, value):
        """Change a tunable parameter between steps, with the checks of __init__."""
        if name not in DEFAULT_PARAMETERS:
            raise ValueError(f"parameter {name} = {value!r}: unknown parameter")
        if name not in TUNABLE_PARAMETERS:
            raise ValueError(f"parameter {name} = {value!r}: fixed, cannot change after start")
        checked = check_parameter(name, value)
        candidate = dict(self._values)
        candidate[name] = checked
        _check_combination(candidate)
        self._values = candidate
        self.params[name] = value
        self._tunables_seen = self._tunables_in_params()
        self._refresh_tunables()

    # ------------------------------------------------------------------ evaluation

    def _evaluate(self, held, w, beta_alos, y_int, p_eso, td_v1, los_angle_prev, colos=None):
        """Everything the states' rates and the outputs need at one instant, as an Evaluation,
        from the held inputs and the states (los_angle = psi_d - alpha; colos: ColosStates,
        for COLOS only)."""
        point = self.path.evaluate(w)
        alpha = math.atan2(point.dy_k, point.dx_k)
        x_e, y_e = _laws.path_errors(held.x, held.y, point.x_k, point.y_k, alpha)
        law = self.law
        if law == COLOS:
            return self._evaluate_colos(held, point, alpha, x_e, y_e, colos)
        Delta = self.Delta
        U = held.U
        beta_eso = 0.0
        g_hat = 0.0
        if law == LOS:
            beta_used = 0.0
            los_angle = _laws.los_angle_los(y_e, Delta)
        elif law == ALOS:
            beta_used = beta_alos
            los_angle = _laws.los_angle_compensated(y_e, Delta, beta_used)
        elif law == ILOS:
            # psi_d = alpha + atan(-y_e/Delta - sigma y_int/Delta): the equivalent estimate.
            beta_used = self.sigma_ilos * y_int / Delta
            los_angle = _laws.los_angle_ilos(y_e, y_int, Delta, self.sigma_ilos)
        elif law == ELOS:
            g_hat = _laws.eso_disturbance_estimate(p_eso, y_e, self.k_eso)
            # psi_d depends on beta_hat here, so the division uses psi_d of the previous step.
            heading_angle = los_angle_prev if self.eso_heading == 0 else held.psi - alpha
            beta_eso = _laws.eso_beta_estimate(g_hat, U, heading_angle, self.eso_min_denominator)
            beta_used = beta_eso
            los_angle = _laws.los_angle_compensated(y_e, Delta, beta_used)
        else:  # IELOS: psi_d uses the saturated TD output, so the current psi_d is available.
            beta_used = _td.sat(td_v1, self.beta_max)
            los_angle = _laws.los_angle_compensated(y_e, Delta, beta_used)
            g_hat = _laws.eso_disturbance_estimate(p_eso, y_e, self.k_eso)
            heading_angle = los_angle if self.eso_heading == 0 else held.psi - alpha
            beta_eso = _laws.eso_beta_estimate(g_hat, U, heading_angle, self.eso_min_denominator)
        u_p = _laws.path_point_speed(U, los_angle, x_e, self.kappa)
        w_dot = _laws.path_variable_rate(u_p, math.hypot(point.dx_k, point.dy_k))
        alpha_dot = w_dot * point.dalpha_dw
        return Evaluation(point.x_k, point.y_k, alpha, x_e, y_e, los_angle, beta_used, beta_eso,
                          g_hat, u_p, w_dot, alpha_dot)

    def _evaluate_colos(self, held, point, alpha, x_e, y_e, colos):
        """COLOS (auh_guidance_colos): the course command C1-C3, the heading C6, the
        path-point speed over ground and the rates of the trim C2 and observer C5."""
        north, east = _velocity_over_ground(held)
        cos_alpha, sin_alpha = math.cos(alpha), math.sin(alpha)
        along = north * cos_alpha + east * sin_alpha
        normal = -north * sin_alpha + east * cos_alpha
        speed_norm = math.hypot(point.dx_k, point.dy_k)
        u_p = _laws.path_point_speed_over_ground(along, x_e, self.kappa)
        w_dot = _laws.path_variable_rate(u_p, speed_norm)
        alpha_dot = w_dot * point.dalpha_dw
        y_trim_rate = _colos.trim_rate(y_e, self.k_trim, self.trim_gate)
        command = _colos.course_command(alpha, point.dalpha_dw / speed_norm, along, y_e,
                                        normal - alpha_dot * x_e, colos.y_trim, y_trim_rate,
                                        self.Delta)
        psi_d = _colos.heading_for_course(command, max(held.U, self.U_ref), colos.current_north,
                                          colos.current_east, self.vehicle_model,
                                          colos.along_acceleration)
        if self.current_observer:   # the surge force is connected: C5 and C6a
            current = (colos.current_north, colos.current_east)
            observer = _colos.observer_rates(
                (north, east), held.psi, held.tau_X, (colos.observer_north, colos.observer_east),
                current, self.vehicle_model, self.observer_bandwidth)
            acceleration = _colos.along_track_acceleration(
                (north, east), held.psi, held.tau_X, current, self.vehicle_model, command.chi_d)
        else:
            observer, acceleration = _NO_CURRENT_RATES, 0.0
        return Evaluation(point.x_k, point.y_k, alpha, x_e, y_e, psi_d - alpha,
                          _laws.wrap_to_pi(command.chi_d - psi_d), 0.0, 0.0, u_p, w_dot,
                          alpha_dot,
                          ColosRates(observer, y_trim_rate,
                                     (acceleration - colos.along_acceleration)
                                     / self.acceleration_filter))

    def _update_outputs(self, evaluation, w, td_v1):
        outputs = self.outputs
        outputs["psi_d"] = _laws.wrap_to_pi(evaluation.alpha + evaluation.los_angle)
        outputs["U_d"] = self.U_ref
        outputs["z_d"] = self.z_ref
        outputs["x_e"] = evaluation.x_e
        outputs["y_e"] = evaluation.y_e
        outputs["beta_hat"] = evaluation.beta_used
        outputs["alpha"] = _laws.wrap_to_pi(evaluation.alpha)
        outputs["w_path"] = w
        outputs["x_p"] = evaluation.x_k
        outputs["y_p"] = evaluation.y_k
        outputs["beta_eso"] = evaluation.beta_eso
        outputs["beta_td"] = td_v1
        outputs["g_hat"] = evaluation.g_hat
        outputs["u_p"] = evaluation.u_p
        states = self.states
        outputs["current_north"] = states["current_north_state"]
        outputs["current_east"] = states["current_east_state"]

    def _colos_states(self):
        states = self.states
        return ColosStates(states["observer_north"], states["observer_east"],
                           states["current_north_state"], states["current_east_state"],
                           states["y_trim"], states["along_acceleration"])

    @staticmethod
    def _held_inputs(inputs):
        u, v = inputs["u"], inputs["v"]
        return HeldInputs(inputs["x"], inputs["y"], inputs["psi"], math.hypot(u, v), u, v,
                          inputs.get("tau_X", 0.0))

    # ------------------------------------------------------------------ model API

    def start(self, inputs):
        """Initial states and outputs: w = w0; beta_alos = y_int = 0; TD at rest v1 = v2 = 0;
        p(0) = -k_eso y_e(0) so that g_hat(0) = 0 (fmus/guidance/README.md). Every sideslip
        estimate is therefore 0 and psi_d(0) = alpha(w0) + atan(-y_e(0)/Delta) for the paper's
        laws.
        COLOS: no current, no trim, the observer's velocity the measured one, r_d = 0."""
        self._follow_params()
        held = self._held_inputs(inputs)
        w = self._values["w0"]
        point = self.path.evaluate(w)
        _, y_e = _laws.path_errors(held.x, held.y, point.x_k, point.y_k,
                                   math.atan2(point.dy_k, point.dx_k))
        states = self.states
        states["w"] = w
        states["beta_alos"] = 0.0
        states["y_int"] = 0.0
        states["p_eso"] = -self.k_eso * y_e
        states["td_v1"] = 0.0
        states["td_v2"] = 0.0
        states["los_angle_prev"] = 0.0
        states["observer_north"], states["observer_east"] = _velocity_over_ground(held)
        states["current_north_state"] = 0.0
        states["current_east_state"] = 0.0
        states["y_trim"] = 0.0
        states["along_acceleration"] = 0.0
        evaluation = self._evaluate(held, w, 0.0, 0.0, states["p_eso"], 0.0, 0.0,
                                    self._colos_states())
        states["los_angle_prev"] = evaluation.los_angle
        self._update_outputs(evaluation, w, 0.0)
        states["psi_d_prev"] = self.outputs["psi_d"]
        self.outputs["r_d"] = 0.0

    def step(self, inputs, h):
        """Advance h seconds with the inputs held (zero-order hold), in
        n = ceil(h/dt_internal - 1e-9) equal explicit-Euler sub-steps (see module docstring)."""
        if not h >= 0.0 or not math.isfinite(h):
            raise ValueError(f"step size h = {h!r}: must be finite and >= 0")
        self._follow_params()
        held = self._held_inputs(inputs)
        substeps = max(1, substep_count(h, self.dt_internal)) if h > 0.0 else 0
        if self.law == COLOS:
            self._integrate_colos(held, h / substeps if substeps else 0.0, substeps)
        else:
            self._integrate(held, h / substeps if substeps else 0.0, substeps)
        states = self.states
        evaluation = self._evaluate(held, states["w"], states["beta_alos"], states["y_int"],
                                    states["p_eso"], states["td_v1"], states["los_angle_prev"],
                                    self._colos_states() if self.law == COLOS else None)
        self._update_outputs(evaluation, states["w"], states["td_v1"])
        if self.law == COLOS and h > 0.0:
            psi_d = self.outputs["psi_d"]
            self.outputs["r_d"] = _colos.rate_feedforward(psi_d, states["psi_d_prev"], h,
                                                          self.r_d_max)
            states["psi_d_prev"] = psi_d

    def _integrate(self, held, dt, substeps):
        """Advance the states by `substeps` explicit-Euler sub-steps of dt [s], every state from
        its value at the start of the sub-step (module docstring); the paper's laws."""
        states = self.states
        w = states["w"]
        beta_alos = states["beta_alos"]
        y_int = states["y_int"]
        p_eso = states["p_eso"]
        td_v1 = states["td_v1"]
        td_v2 = states["td_v2"]
        los_angle_prev = states["los_angle_prev"]
        law = self.law
        evaluate = self._evaluate
        if law == IELOS:
            td_substeps = max(1, substep_count(dt, self.td_step)) if self.td_step > 0.0 else 1
            td_dt = dt / td_substeps
            r_td, h_td = self.r_td, self.h_td
            td_update = _td.td_update
        if law >= ELOS:
            k_eso = self.k_eso
            eso_rate = _laws.eso_auxiliary_rate
            use_desired_heading = self.eso_heading == 0
        Delta = self.Delta
        U = held.U

        for _ in range(substeps):
            now = evaluate(held, w, beta_alos, y_int, p_eso, td_v1, los_angle_prev)
            y_e = now.y_e
            w += dt * now.w_dot
            if law == ALOS:
                beta_alos += dt * _laws.alos_beta_rate(y_e, U, Delta, beta_alos, self.l_alos)
            elif law == ILOS:
                y_int += dt * _laws.ilos_integral_rate(y_e, y_int, Delta, self.sigma_ilos)
            elif law >= ELOS:
                heading_angle = now.los_angle if use_desired_heading else held.psi - now.alpha
                p_eso += dt * eso_rate(p_eso, y_e, U, heading_angle, now.alpha_dot, now.x_e,
                                       k_eso)
                if law == IELOS:
                    for _ in range(td_substeps):  # the ESO estimate is held over the TD steps
                        td_v1, td_v2 = td_update(td_v1, td_v2, now.beta_eso, r_td, h_td, td_dt)
                else:
                    los_angle_prev = now.los_angle

        states["w"] = w
        states["beta_alos"] = beta_alos
        states["y_int"] = y_int
        states["p_eso"] = p_eso
        states["td_v1"] = td_v1
        states["td_v2"] = td_v2
        states["los_angle_prev"] = los_angle_prev

    def _integrate_colos(self, held, dt, substeps):
        """COLOS's _integrate: w, the trim and the observer (C2, C5), the current estimate
        kept within current_max after each sub-step."""
        states = self.states
        w = states["w"]
        colos = self._colos_states()
        evaluate = self._evaluate
        current_max = self.current_max
        for _ in range(substeps):
            now = evaluate(held, w, 0.0, 0.0, 0.0, 0.0, 0.0, colos)
            w += dt * now.w_dot
            rates = now.colos.observer
            current_north, current_east = _colos.bounded_current(
                colos.current_north + dt * rates.current_north,
                colos.current_east + dt * rates.current_east, current_max)
            colos = ColosStates(colos.observer_north + dt * rates.velocity_north,
                                colos.observer_east + dt * rates.velocity_east,
                                current_north, current_east,
                                colos.y_trim + dt * now.colos.y_trim,
                                colos.along_acceleration + dt * now.colos.along_acceleration)
        states["w"] = w
        states["observer_north"], states["observer_east"] = colos.observer_north, \
            colos.observer_east
        states["current_north_state"] = colos.current_north
        states["current_east_state"] = colos.current_east
        states["y_trim"] = colos.y_trim
        states["along_acceleration"] = colos.along_acceleration
