"""The reduced-order ESO (paper eq. 8, the error dynamics of correction 1 in
fmus/guidance/README.md) and the division guard (its correction 4), checked against the
analytic first-order convergence."""
import math

import pytest

import auh_guidance_laws as laws


@pytest.mark.parametrize("k", [2.0, 10.0])
@pytest.mark.parametrize("beta", [0.15, -0.4])
def test_eso_converges_to_g_within_five_over_k(k, beta):
    """Synthetic cross-track error obeying the corrected small-angle dynamics with psi = psi_d:
    y_e_dot = U sin(psi - alpha) + U cos(psi - alpha) beta - alpha_dot x_e, constant U, psi - alpha,
    alpha_dot, x_e. The ESO error then obeys e_dot = -k e, e = g_hat - g: |e| = |g| exp(-k t),
    so below 1 % of g after 5/k s (exp(-5) = 0.0067)."""
    U, heading_angle, alpha_dot, x_e = 0.5, 0.3, 0.05, 0.2
    g = U * math.cos(heading_angle) * beta
    dt = 1e-3
    y_e = 5.0
    p = -k * y_e  # g_hat(0) = 0
    steps = int(round(5.0 / k / dt))
    for step in range(steps):
        g_hat = laws.eso_disturbance_estimate(p, y_e, k)
        t = step * dt
        assert abs(g_hat - g * (1.0 - math.exp(-k * t))) <= 2e-3 * abs(g)
        p_dot = laws.eso_auxiliary_rate(p, y_e, U, heading_angle, alpha_dot, x_e, k)
        y_e_dot = U * math.sin(heading_angle) + g - alpha_dot * x_e
        p, y_e = p + dt * p_dot, y_e + dt * y_e_dot
    g_hat = laws.eso_disturbance_estimate(p, y_e, k)
    assert abs(g_hat - g) < 0.01 * abs(g)
    beta_hat = laws.eso_beta_estimate(g_hat, U, heading_angle, 0.05)
    assert abs(beta_hat - beta) < 0.01 * abs(beta)


def test_eso_estimate_has_the_sign_of_the_true_sideslip():
    """If the plant really moves with +beta (course psi + beta), the model y_e_dot = ... - U cos()
    beta printed in the paper's eq. (7) would need g_hat -> -U cos() beta; the ESO as written
    estimates the true +U cos() beta, so beta_hat = g_hat/(U cos()) has the sign of the true beta."""
    U, heading_angle, beta, k, dt = 0.5, -0.2, 0.3, 10.0, 1e-3
    y_e, p = 1.0, -10.0
    for _ in range(2000):
        p_dot = laws.eso_auxiliary_rate(p, y_e, U, heading_angle, 0.0, 0.0, k)
        y_e_dot = U * math.sin(heading_angle + beta)  # exact kinematics, not the expansion
        p, y_e = p + dt * p_dot, y_e + dt * y_e_dot
    beta_hat = laws.eso_beta_estimate(laws.eso_disturbance_estimate(p, y_e, k), U, heading_angle, 0.05)
    # Exact: g = U sin(heading_angle + beta) - U sin(heading_angle); beta_hat = g / (U cos(heading_angle)).
    expected = (math.sin(heading_angle + beta) - math.sin(heading_angle)) / math.cos(heading_angle)
    assert beta_hat == pytest.approx(expected, rel=1e-6)
    assert beta_hat > 0.0


@pytest.mark.parametrize("g_hat, U, heading_angle, expected", [
    (0.1, 0.5, 0.0, 0.2),                      # no guard: 0.1 / 0.5
    (0.01, 0.5, math.pi / 2, 0.2),             # D = 3e-17 > 0 raised to +0.05
    (0.01, 0.5, math.pi / 2 + 0.01, -0.2),     # D = -0.005 lowered to -0.05: sign kept
    (0.01, 0.0, 0.0, 0.2),                     # D = 0: sign(0) = +1
    (0.01, 0.5, math.pi, -0.02),               # D = -0.5, no guard
    (-0.02, 0.04, 0.0, -0.4),                  # |D| = 0.04 < 0.05
])
def test_division_guard_keeps_the_sign(g_hat, U, heading_angle, expected):
    assert laws.eso_beta_estimate(g_hat, U, heading_angle, 0.05) == pytest.approx(expected, rel=1e-12)
