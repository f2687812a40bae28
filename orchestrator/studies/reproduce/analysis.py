"""Analyses computed from the FMUs' parameters, beside the simulations: the steady LOS offset
on the circle from the plant's steady-turn sideslip; the eigenvalues of the
guidance-autopilot-plant loop linearised on a straight path (`loop_matrix`), which explain the
limit cycle of ELOS and IELOS; ALOS's adaptation time; the x_e sampling offset of the master's
zero-order hold."""
import math
from pathlib import Path

import numpy as np

from ...core.modeldescription import model_description
from .paper import (ALOS_GAIN_CIRCLE, CIRCLE_DELTA_M, CIRCLE_SPEED_M_S, GUIDANCE_DT_INTERNAL_S,
                    ILOS_SIGMA_M_S, POOL_ALOS_GAIN, POOL_DELTA_M, POOL_ESO_GAIN, POOL_SPEED_M_S)

ESO_GAINS_ANALYSED = (0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0)   # k [1/s]
ESO_GAINS_WITHOUT_SIDESLIP = (0.5, 2.0, 10.0)                    # k [1/s]
POOL_TD_STEP_S = 0.1               # h of the pool's tracking differentiator


def fmu_parameter_defaults(fmu_path) -> dict[str, float]:
    """Start values of an FMU's Real parameters (its documented defaults)."""
    return {variable.name: float(variable.start)
            for variable in model_description(fmu_path).modelVariables
            if variable.causality == "parameter" and variable.type == "Real"}


def placed_heading_gains(autopilot: dict) -> dict:
    """The heading PID's gains from the autopilot's parameters: its raw Kp_psi, Ki_psi, Kd_psi,
    or, with heading_bandwidth wn > 0, the placement of fmus/autopilot/README.md ("Heading loop
    by bandwidth") at the poles (s^2 + 2 zeta wn s + wn^2)(s + wn/10) of
    Iz s^3 + (N_r + Kd) s^2 + Kp s + Ki (written again here from the README; the autopilot's
    tests check the FMU's placement against the poles, tests/stability this against both)."""
    wn = autopilot.get("heading_bandwidth", 0.0)
    if wn == 0.0:
        return {"Kp": autopilot["Kp_psi"], "Ki": autopilot["Ki_psi"], "Kd": autopilot["Kd_psi"]}
    zeta, inertia, pole = autopilot["heading_damping"], autopilot["heading_design_inertia"], wn / 10
    return {"Kp": inertia * (wn ** 2 + 2 * zeta * wn * pole), "Ki": inertia * wn ** 2 * pole,
            "Kd": inertia * (2 * zeta * wn + pole) - autopilot["N_r"]}


def plant_parameters(build_dir: Path, vehicle_overrides: dict | None = None,
                     autopilot_overrides: dict | None = None) -> dict:
    """The vehicle's and the autopilot's defaults (from the FMUs as built in `build_dir`),
    with overrides."""
    vehicle = fmu_parameter_defaults(build_dir / "vehicle.fmu")
    vehicle.update(vehicle_overrides or {})
    autopilot = fmu_parameter_defaults(build_dir / "autopilot.fmu")
    autopilot.update(autopilot_overrides or {})
    return {
        "m11": vehicle["mass"] + vehicle["added_mass_surge_sway"],                 # kg
        "m66": vehicle["Iz"] + vehicle["added_inertia_yaw"],                       # kg.m2
        "d1": vehicle["damping_surge_sway_linear"],                                # N.s/m
        "d2": vehicle["damping_surge_sway_quadratic"],                             # kg/m
        "d1r": vehicle["damping_yaw_linear"],                                      # N.m.s
        **placed_heading_gains(autopilot),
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
    for k in ESO_GAINS_ANALYSED:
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
                     for i, h in enumerate(("psi_d", "psi"))}
        for k in ESO_GAINS_WITHOUT_SIDESLIP}
    return out


def pool_stability(plant) -> dict:
    """The pool's gains (U = 0.3, Delta = 10) in the linearised loop, and ALOS's own damping."""
    speed, lookahead = POOL_SPEED_M_S, POOL_DELTA_M
    out = {law: dominant_mode(loop_matrix(plant, law, speed, lookahead, k_eso=POOL_ESO_GAIN,
                                          l_alos=POOL_ALOS_GAIN, sigma_ilos=ILOS_SIGMA_M_S,
                                          h_td=POOL_TD_STEP_S))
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


