"""Heading control: wrapping, no derivative kick, anti-windup under saturation, short-way turns.

Truths: numpy's complex argument for the wrap, the PID law evaluated by hand, a yaw plant
Iz psi_ddot + N_r r + N_rr |r| r = tau integrated here by RK4, and the overshoot of the
unsaturated linear closed loop computed by scipy from the same gains.
"""
import math

import numpy as np
import pytest
from scipy import signal

import auh_autopilot_model as ap

# Test plant, the first estimates: Iz = 304 kg.m2 plus 15 % added inertia, yaw damping.
PLANT_IZ = 304.0 * 1.15
PLANT_NR = 30.0
PLANT_NRR = 120.0
COMM_STEP = 0.05


def _inputs(**values):
    base = dict(psi_d=0.0, U_d=0.0, z_d=0.0, psi=0.0, r=0.0, u=0.0, z=0.0, w=0.0)
    base.update(values)
    return base


def _yaw_derivative(r, tau):
    return (tau - PLANT_NR * r - PLANT_NRR * abs(r) * r) / PLANT_IZ


def _closed_loop_heading(params, psi0, psi_d_of_t, duration, r_d=0.0, wrap_measurement=False):
    """Jacobi co-simulation: the autopilot sees the plant at t_k and its output drives the plant
    over [t_k, t_k+1]. Returns times and the unwrapped plant heading [rad]."""
    model = ap.AutopilotModel(dict(params))
    psi, r = psi0, 0.0

    def measured(t):
        heading = ap.wrap_to_pi(psi) if wrap_measurement else psi
        return _inputs(psi_d=psi_d_of_t(t), psi=heading, r=r, r_d=r_d)

    model.start(measured(0.0))
    steps = int(round(duration / COMM_STEP))
    times, headings, torques = [0.0], [psi], []
    plant_substeps = 5
    dt = COMM_STEP / plant_substeps
    for k in range(steps):
        tau = model.outputs["tau_N"]
        torques.append(tau)
        model.step(measured(k * COMM_STEP), COMM_STEP)
        for _ in range(plant_substeps):   # RK4 on (psi, r) with tau held
            k1p, k1r = r, _yaw_derivative(r, tau)
            k2p, k2r = r + 0.5 * dt * k1r, _yaw_derivative(r + 0.5 * dt * k1r, tau)
            k3p, k3r = r + 0.5 * dt * k2r, _yaw_derivative(r + 0.5 * dt * k2r, tau)
            k4p, k4r = r + dt * k3r, _yaw_derivative(r + dt * k3r, tau)
            psi += dt / 6.0 * (k1p + 2 * k2p + 2 * k3p + k4p)
            r += dt / 6.0 * (k1r + 2 * k2r + 2 * k3r + k4r)
        times.append((k + 1) * COMM_STEP)
        headings.append(psi)
    return np.array(times), np.array(headings), np.array(torques)


def test_wrap_to_pi_agrees_with_complex_argument():
    rng = np.random.default_rng(7)
    for angle in rng.uniform(-30.0, 30.0, 500):
        expected = float(np.angle(np.exp(1j * angle)))
        assert ap.wrap_to_pi(angle) == pytest.approx(expected, abs=1e-12)
    # The half-open interval (-pi, pi]: both ends map to +pi.
    assert ap.wrap_to_pi(math.pi) == math.pi
    assert ap.wrap_to_pi(-math.pi) == math.pi
    assert ap.wrap_to_pi(3.0 * math.pi) == pytest.approx(math.pi)


def test_heading_error_from_179_to_minus_179_deg_is_plus_2_deg():
    model = ap.AutopilotModel({})
    model.start(_inputs(psi=math.radians(179.0), psi_d=math.radians(-179.0)))
    assert model.outputs["heading_error"] == pytest.approx(math.radians(2.0), abs=1e-12)


def test_set_point_step_gives_no_derivative_kick():
    """tau_N = Kp e + Ki e h - Kd r after one step: a set-point jump enters only through Kp, Ki."""
    params = ap.DEFAULT_PARAMETERS
    model = ap.AutopilotModel({})
    model.start(_inputs(r=0.02))
    error, rate, h = 0.1, 0.02, 0.05
    model.step(_inputs(psi_d=error, r=rate), h)
    expected = params["Kp_psi"] * error + params["Ki_psi"] * error * h - params["Kd_psi"] * rate
    assert model.outputs["tau_N_demand"] == pytest.approx(expected, rel=1e-12)
    assert model.outputs["tau_N"] == pytest.approx(expected, rel=1e-12)   # 42 N.m: not saturated


def _linear_overshoot_fraction(params):
    """Step overshoot of the linearised, unsaturated loop with derivative on the measurement:
    psi/psi_d = (Kp s + Ki) / (Iz s^3 + (N_r + Kd) s^2 + Kp s + Ki)."""
    kp, ki, kd = params["Kp_psi"], params["Ki_psi"], params["Kd_psi"]
    system = signal.lti([kp, ki], [PLANT_IZ, PLANT_NR + kd, kp, ki])
    _, response = signal.step(system, T=np.linspace(0.0, 120.0, 12001))
    return response.max() - 1.0


def test_large_step_with_saturated_torque_settles_without_windup():
    step = math.radians(150.0)      # P term alone 1100 N.m against 240 N.m available
    bound = _linear_overshoot_fraction(ap.DEFAULT_PARAMETERS) * step
    overshoots = {}
    for anti_windup in (True, False):
        times, headings, torques = _closed_loop_heading(
            {"anti_windup": anti_windup}, 0.0, lambda t: step, 70.0)
        available = 2.0 * 0.6 * 200.0
        assert np.max(np.abs(torques)) <= available * (1 + 1e-12)
        assert np.all(np.abs(torques[:20]) >= available * (1 - 1e-12))   # saturated for 1 s
        overshoots[anti_windup] = headings.max() - step
        if anti_windup:
            settled = np.abs(headings[times >= 60.0] - step)
            assert settled.max() < math.radians(0.5)
    assert overshoots[True] < bound < overshoots[False]


def test_turn_from_179_to_minus_179_deg_goes_through_180():
    """The plant heading is fed back wrapped, so it jumps from +pi to -pi on the way."""
    start, target = math.radians(179.0), math.radians(-179.0)
    times, headings, _ = _closed_loop_heading(
        {}, start, lambda t: target, 40.0, wrap_measurement=True)
    # Continuous plant heading: from 179 deg up through 180 deg to 181 deg = -179 deg.
    assert headings.min() > start - math.radians(0.01)
    assert headings[-1] == pytest.approx(math.radians(181.0), abs=math.radians(0.05))
    assert np.all(np.abs(np.array([ap.wrap_to_pi(h) for h in headings])) > math.radians(170.0))


def test_ramp_of_circle_turn_rate_is_followed_with_vanishing_error():
    """psi_d = 0.05 t (10 m circle at 0.5 m/s): the integral makes the loop type 2, so the ramp
    error decays to zero; the yaw-rate feed-forward removes most of the transient lag."""
    turn_rate = 0.05
    lag = {}
    for r_d in (0.0, turn_rate):
        times, headings, _ = _closed_loop_heading(
            {}, 0.0, lambda t: turn_rate * t, 80.0, r_d=r_d)
        error = turn_rate * times - headings
        assert np.abs(error[times >= 60.0]).max() < math.radians(0.05)
        lag[r_d] = np.abs(error).max()
    # PD-only lag (N_r + Kd) r / Kp bounds the lag with the integral from above.
    p = ap.DEFAULT_PARAMETERS
    assert lag[0.0] < (PLANT_NR + p["Kd_psi"]) * turn_rate / p["Kp_psi"]
    assert lag[turn_rate] < 0.25 * lag[0.0]
