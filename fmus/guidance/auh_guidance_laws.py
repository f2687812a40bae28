"""Guidance laws and path-tangential errors (paper section 3, with the corrections in
fmus/guidance/README.md).

Equation numbers refer to the paper (Li et al., "An Improved ESO-Based Line-of-Sight Guidance Law
for Path Following of Underactuated AUH ..."), numbered in the order of its equation environments:
(2) errors, (6)/(7) error dynamics, (8) reduced-order ESO, (9)-(10) TD, (12) saturation,
(13) IELOS heading, (14) path speed, (15) path-variable rate, (30) LOS, (31) ALOS, (32) circle.

Sign convention (NED, x north, y east): alpha is the path-tangential angle, x_e the along-track
and y_e the cross-track error, y_e > 0 when the vehicle is to the right of the path direction.
Sideslip beta = atan2(v, u), so the course over ground is psi + beta.

Correction 1 (fmus/guidance/README.md): the small-angle expansion of eq. (6),
y_e_dot = U sin(psi - alpha + beta) - alpha_dot x_e, is
    y_e_dot = U sin(psi - alpha) + U cos(psi - alpha) beta - alpha_dot x_e
(the paper's eq. 7 prints a minus before the beta term). With g = U cos(psi - alpha) beta the ESO
below estimates g and every law compensates +beta by subtracting it inside the arctangent.

Standard library only (``math``, ``enum``).
"""
import enum
import math

TWO_PI = 2.0 * math.pi


class GuidanceLaw(enum.IntEnum):
    """The guidance laws by code: the values of guidance.fmu's Integer parameter ``law``."""

    LOS = 0
    ALOS = 1
    ILOS = 2
    ELOS = 3
    IELOS = 4
    COLOS = 5


# Where each law comes from, for the description of ``law`` (law_description).
LAW_SOURCES = {
    GuidanceLaw.LOS: "eq. 30",
    GuidanceLaw.ALOS: "eq. 31, Fossen 2015",
    GuidanceLaw.ILOS: "Caharija 2016",
    GuidanceLaw.ELOS: "ESO eq. 8, Liu 2016",
    GuidanceLaw.IELOS: "ESO + TD + saturation, eqs. 8-13",
    GuidanceLaw.COLOS: "course LOS + current observer + turning lead, not in the paper",
}


def law_description():
    """The description of the FMU's ``law`` parameter: "Guidance law: 0 LOS (eq. 30), 1 ALOS
    (...), ...". The studies read the codes from its "N NAME" pairs: keep that format."""
    return "Guidance law: " + ", ".join(f"{int(law)} {law.name} ({LAW_SOURCES[law]})"
                                        for law in GuidanceLaw)


def wrap_to_pi(angle):
    """Wrap an angle [rad] to (-pi, pi] (math.remainder is exact, then -pi is mapped to +pi)."""
    wrapped = math.remainder(angle, TWO_PI)
    if wrapped <= -math.pi:
        wrapped += TWO_PI
    return wrapped


def path_errors(x, y, x_k, y_k, alpha):
    """Along-track and cross-track errors in the path-tangential frame, paper eq. (2):

        x_e =  cos(alpha) (x - x_k) + sin(alpha) (y - y_k)
        y_e = -sin(alpha) (x - x_k) + cos(alpha) (y - y_k)

    Positions in m, alpha in rad. Returns (x_e, y_e) in m.
    """
    dx, dy = x - x_k, y - y_k
    cos_alpha, sin_alpha = math.cos(alpha), math.sin(alpha)
    return cos_alpha * dx + sin_alpha * dy, -sin_alpha * dx + cos_alpha * dy


def path_point_speed_over_ground(along, x_e, kappa):
    """Speed of the virtual path point from the course over ground (COLOS; eq. 14 with the
    course psi + beta in place of psi_d, so that x_e_dot = -kappa x_e + alpha_dot y_e):

        u_p = max(0, V . t + kappa x_e)

    along = V . t [m/s] the velocity over ground along the path tangent, x_e [m], kappa [1/s].
    The point never moves backwards (at a corner of a waypoint path it would chatter between
    the two segments)."""
    speed = along + kappa * x_e
    return speed if speed > 0.0 else 0.0


def path_point_speed(U, los_angle, x_e, kappa):
    """Speed of the virtual path point, paper eq. (14):

        u_p = U cos(psi_d - alpha) + kappa x_e

    U [m/s] vehicle speed over ground, los_angle = psi_d - alpha [rad], x_e [m], kappa [1/s].
    """
    return U * math.cos(los_angle) + kappa * x_e


def path_variable_rate(u_p, path_speed_norm):
    """Rate of the path variable, paper eqs. (4) and (15):

        w_dot = u_p / sqrt(x_k'^2 + y_k'^2)

    u_p [m/s]; path_speed_norm = |dp_k/dw| [m per unit of w]. Returns w_dot [unit of w / s].
    """
    return u_p / path_speed_norm


def los_angle_los(y_e, Delta):
    """LOS, paper eq. (30): psi_d = alpha + atan(-y_e / Delta).

    Returns the relative angle psi_d - alpha [rad] for cross-track error y_e [m] and lookahead
    distance Delta > 0 [m].
    """
    return math.atan(-y_e / Delta)


def los_angle_compensated(y_e, Delta, beta_hat):
    """Sideslip-compensated LOS shared by ALOS (paper eq. 31, Fossen 2015), ELOS (Liu 2016) and
    IELOS (paper eq. 13, with beta_hat = beta_sat):

        psi_d = alpha + atan(-y_e / Delta - beta_hat)

    Returns psi_d - alpha [rad]; y_e [m], Delta > 0 [m], beta_hat [rad].
    """
    return math.atan(-y_e / Delta - beta_hat)


def alos_beta_rate(y_e, U, Delta, beta_hat, l_alos):
    """ALOS adaptation law, paper eq. (31) (Fossen, Pettersen, Galeazzi 2015, IEEE TCST 23(2)):

        beta_hat_dot = l U Delta y_e / sqrt(Delta^2 + (y_e + Delta beta_hat)^2),  l >= 0

    y_e [m], U [m/s], Delta [m], beta_hat [rad], l [1/m^2]. Returns beta_hat_dot [rad/s].
    """
    shifted = y_e + Delta * beta_hat
    return l_alos * U * Delta * y_e / math.sqrt(Delta * Delta + shifted * shifted)


def los_angle_ilos(y_e, y_int, Delta, sigma):
    """ILOS heading (Caharija et al. 2016, IEEE TCST 24(5), integral LOS):

        psi_d = alpha - atan((y_e + sigma y_int) / Delta)

    Returns psi_d - alpha [rad]; y_e [m], y_int [s] (integral state), Delta [m], sigma [m/s].
    Rewritten as alpha + atan(-y_e/Delta - sigma y_int/Delta), the term sigma y_int / Delta plays
    the role of the sideslip estimate (reported as beta_hat).
    """
    return -math.atan((y_e + sigma * y_int) / Delta)


def ilos_integral_rate(y_e, y_int, Delta, sigma):
    """ILOS integral state (Caharija et al. 2016):

        y_int_dot = Delta y_e / (Delta^2 + (y_e + sigma y_int)^2)

    The Delta / (Delta^2 + ...) factor slows the integration for large errors (anti wind-up).
    Returns y_int_dot [1] (y_int in s) for y_e [m], y_int [s], Delta [m], sigma >= 0 [m/s].
    """
    shifted = y_e + sigma * y_int
    return Delta * y_e / (Delta * Delta + shifted * shifted)


def eso_auxiliary_rate(p, y_e, U, heading_angle, alpha_dot, x_e, k):
    """Reduced-order ESO auxiliary state, paper eq. (8) (Liu 2016), with the corrected model
    y_e_dot = U sin(psi - alpha) + g - alpha_dot x_e, g = U cos(psi - alpha) beta:

        p_dot = -k p - k^2 y_e - k [U sin(psi_ref - alpha) - alpha_dot x_e]

    heading_angle = psi_ref - alpha [rad], psi_ref being psi_d (as printed in eq. 8) or the
    measured psi. With g_hat = p + k y_e this gives g_hat_dot = -k (g_hat - g) when psi_ref is the
    heading that drives y_e: first-order convergence with bandwidth k [1/s].
    Returns p_dot [m/s^2]; p [m/s], y_e, x_e [m], U [m/s], alpha_dot [rad/s].
    """
    return -k * p - k * k * y_e - k * (U * math.sin(heading_angle) - alpha_dot * x_e)


def eso_disturbance_estimate(p, y_e, k):
    """ESO estimate of g = U cos(psi - alpha) beta, paper eq. (8): g_hat = p + k y_e [m/s]."""
    return p + k * y_e


def eso_beta_estimate(g_hat, U, heading_angle, min_denominator):
    """Sideslip estimate from the ESO (Liu 2016; paper text after eq. 8), with the guard of
    section 3 item 4:

        beta_hat = g_hat / D,  D = U cos(psi_ref - alpha)
        if |D| < min_denominator:  D = sign(D) min_denominator,  sign(0) = +1

    D passes through zero when the heading is perpendicular to the path or U = 0; the guard
    bounds |beta_hat| <= |g_hat| / min_denominator and keeps the sign of D.
    g_hat [m/s], U [m/s], heading_angle = psi_ref - alpha [rad], min_denominator > 0 [m/s].
    Returns beta_hat [rad].
    """
    denominator = U * math.cos(heading_angle)
    if denominator >= 0.0:
        if denominator < min_denominator:
            denominator = min_denominator
    elif denominator > -min_denominator:
        denominator = -min_denominator
    return g_hat / denominator
