"""Surge-speed and depth control in closed loop with plants written here.

Surge plant: m_u u_dot + X_u u + X_uu |u| u = tau_X (first estimates).
Heave plant: m_w w_dot + Z_w w + Z_ww |w| w = tau_Z, z_dot = w (neutral buoyancy).
Truths: the steady force balance of the plant, and the final values of the set-points.
"""
import numpy as np
import pytest

import auh_autopilot_model as ap

COMM_STEP = 0.05
SURGE_PLANT = dict(mass=750.0 + 126.0, linear=20.0, quadratic=600.0)   # first estimate
# Heave: m + added mass from the first estimates; quadratic drag 0.5 rho Cd A of the plan disk
# with Cd = 0.9 (short cylinder in axial flow), A = pi 0.9^2 m2, rho = 1025 kg/m3; linear part
# assumed.
HEAVE_PLANT = dict(mass=750.0 + 1863.0, linear=40.0,
                   quadratic=0.5 * 1025.0 * 0.9 * np.pi * 0.9 ** 2)


def _inputs(**values):
    base = dict(psi_d=0.0, U_d=0.0, z_d=0.0, psi=0.0, r=0.0, u=0.0, z=0.0, w=0.0)
    base.update(values)
    return base


def _drag(plant, speed):
    return (plant["linear"] + plant["quadratic"] * abs(speed)) * speed


def _rk4(derivative, state, dt):
    k1 = derivative(state)
    k2 = derivative([s + 0.5 * dt * k for s, k in zip(state, k1)])
    k3 = derivative([s + 0.5 * dt * k for s, k in zip(state, k2)])
    k4 = derivative([s + dt * k for s, k in zip(state, k3)])
    return [s + dt / 6.0 * (a + 2 * b + 2 * c + d)
            for s, a, b, c, d in zip(state, k1, k2, k3, k4)]


def _surge_closed_loop(params, plant, u0, U_d, duration):
    model = ap.AutopilotModel(dict(params))
    u = u0
    model.start(_inputs(U_d=U_d, u=u))
    speeds = [u]
    for _ in range(int(round(duration / COMM_STEP))):
        tau = model.outputs["tau_X"]
        model.step(_inputs(U_d=U_d, u=u), COMM_STEP)
        for _ in range(5):
            (u,) = _rk4(lambda s: [(tau - _drag(plant, s[0])) / plant["mass"]], [u], COMM_STEP / 5)
        speeds.append(u)
    return np.array(speeds)


def _heave_closed_loop(params, plant, z0, z_d, duration):
    model = ap.AutopilotModel(dict(params))
    z, w = z0, 0.0
    model.start(_inputs(z_d=z_d, z=z, w=w))
    depths, forces = [z], []
    for _ in range(int(round(duration / COMM_STEP))):
        tau = model.outputs["tau_Z"]
        forces.append(tau)
        model.step(_inputs(z_d=z_d, z=z, w=w), COMM_STEP)
        for _ in range(5):
            z, w = _rk4(lambda s: [s[1], (tau - _drag(plant, s[1])) / plant["mass"]],
                        [z, w], COMM_STEP / 5)
        depths.append(z)
    return np.array(depths), np.array(forces)


@pytest.mark.parametrize("u0, U_d", [(0.0, 0.5), (0.5, 0.3), (0.0, -0.3)])
@pytest.mark.parametrize("drag_scale", [1.0, 1.3])
def test_speed_reaches_desired_with_zero_steady_error(u0, U_d, drag_scale):
    """The feed-forward uses the model's default drag; a plant with 30 % more drag is a model
    error that only the integral removes."""
    plant = dict(SURGE_PLANT, linear=20.0 * drag_scale, quadratic=600.0 * drag_scale)
    speeds = _surge_closed_loop({}, plant, u0, U_d, 60.0)
    assert abs(speeds[-1] - U_d) < 1e-5
    direction = np.sign(U_d - u0)
    overshoot = np.max(direction * (speeds - U_d))
    assert overshoot < 0.2 * abs(U_d - u0)              # acceptance: below 20 % of the step


@pytest.mark.parametrize("U_d", [-0.4, 0.3, 0.5, 0.75])
def test_drag_feed_forward_alone_is_the_steady_force_balance(U_d):
    params = {"Kp_u": 0.0, "Ki_u": 0.0, "X_u": SURGE_PLANT["linear"],
              "X_uu": SURGE_PLANT["quadratic"]}
    model = ap.AutopilotModel(dict(params))
    model.start(_inputs(U_d=U_d, u=U_d))
    model.step(_inputs(U_d=U_d, u=U_d), 1.0)
    # The plant at u = U_d is in equilibrium under the realized force.
    assert model.outputs["tau_X"] == pytest.approx(_drag(SURGE_PLANT, U_d), rel=1e-12)
    # From rest the feed-forward alone drives the plant to U_d (drag is monotone in u).
    speeds = _surge_closed_loop(params, SURGE_PLANT, 0.0, U_d, 40.0)
    assert speeds[-1] == pytest.approx(U_d, abs=1e-6)


def test_depth_step_3_to_4_m_settles_without_large_overshoot():
    depths, forces = _heave_closed_loop({}, HEAVE_PLANT, 3.0, 4.0, 120.0)
    times = np.arange(depths.size) * COMM_STEP
    assert depths.max() - 4.0 < 0.10                      # below 10 % of the step
    assert depths.min() >= 3.0 - 1e-12                     # no initial wrong-way motion
    assert np.abs(depths[times >= 100.0] - 4.0).max() < 0.02
    assert np.abs(forces).max() <= 4 * 200.0               # never beyond the four propellers


def test_depth_saturated_step_overshoots_less_with_anti_windup():
    overshoot = {}
    for anti_windup in (True, False):
        depths, forces = _heave_closed_loop({"anti_windup": anti_windup}, HEAVE_PLANT, 0.0, 10.0, 150.0)
        assert forces[0] == pytest.approx(800.0)           # 4600 N demanded: saturated
        overshoot[anti_windup] = depths.max() - 10.0
    assert overshoot[True] < 0.5 * overshoot[False]
    assert overshoot[True] < 1.0                            # below 10 % of the step


def test_depth_force_stays_zero_when_at_the_set_point():
    model = ap.AutopilotModel({})
    model.start(_inputs())
    for k in range(200):
        model.step(_inputs(psi_d=0.3 * np.sin(0.1 * k), U_d=0.5, u=0.2, r=0.05), COMM_STEP)
        assert model.outputs["tau_Z"] == 0.0
        assert all(model.outputs[f"thrust_{i}"] == 0.0 for i in range(3, 7))
