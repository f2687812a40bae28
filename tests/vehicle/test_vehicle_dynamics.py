"""Vehicle dynamics against closed-form solutions, force balances, conservation laws, symmetry
and a second implementation in absolute velocity (Fossen's general matrix formulas)."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

import auh_vehicle_model as vm

NO_FORCE = {"tau_X": 0.0, "tau_Z": 0.0, "tau_N": 0.0}


def make(**params):
    model = vm.VehicleModel(dict(params))
    model.start({})
    return model


def coefficients(model):
    p = model.params
    return dict(m11=p["mass"] + p["added_mass_surge_sway"], m33=p["mass"] + p["added_mass_heave"],
                m66=p["Iz"] + p["added_inertia_yaw"],
                d1=p["damping_surge_sway_linear"], d2=p["damping_surge_sway_quadratic"],
                d1z=p["damping_heave_linear"], d2z=p["damping_heave_quadratic"],
                d1r=p["damping_yaw_linear"], d2r=p["damping_yaw_quadratic"])


def free_deceleration(t, u0, m, d1, d2):
    """m u_dot = -d1 u - d2 |u| u, u0 > 0. With s = 1/u: s_dot = (d1/m) s + d2/m (linear), so
    s(t) = (1/u0 + d2/d1) e^{d1 t/m} - d2/d1, i.e.
    u(t) = d1 u0 e^{-d1 t/m} / (d1 + d2 u0 (1 - e^{-d1 t/m}))."""
    decay = math.exp(-d1 * t / m)
    return d1 * u0 * decay / (d1 + d2 * u0 * (1.0 - decay))


def test_free_surge_deceleration_matches_closed_form():
    model = make(u0=1.2)
    c = coefficients(model)
    worst = 0.0
    for k in range(1, 201):
        model.step(NO_FORCE, 0.05)
        expected = free_deceleration(0.05 * k, 1.2, c["m11"], c["d1"], c["d2"])
        worst = max(worst, abs(model.outputs["u"] - expected))
        assert model.outputs["v"] == 0.0 and model.outputs["r"] == 0.0
    assert worst < 1e-8


def steady_root(linear, quadratic, load):
    """Positive root of quadratic x^2 + linear x = load."""
    return (-linear + math.sqrt(linear * linear + 4.0 * quadratic * load)) / (2.0 * quadratic)


def test_steady_speed_yaw_rate_and_heave_rate_match_the_balances():
    model = make()
    c = coefficients(model)
    forces = {"tau_X": 150.0, "tau_Z": 60.0, "tau_N": 0.0}
    for _ in range(150):
        model.step(forces, 1.0)
    assert model.outputs["u"] == pytest.approx(steady_root(c["d1"], c["d2"], 150.0), abs=1e-9)
    assert model.outputs["w"] == pytest.approx(steady_root(c["d1z"], c["d2z"], 60.0), abs=1e-9)
    assert model.outputs["beta"] == 0.0
    spin = make()
    for _ in range(60):
        spin.step({"tau_X": 0.0, "tau_Z": 0.0, "tau_N": -45.0}, 1.0)
    assert spin.outputs["r"] == pytest.approx(-steady_root(c["d1r"], c["d2r"], 45.0), abs=1e-9)


def test_relative_speed_decays_by_closed_form_and_ground_velocity_tends_to_current():
    """Without thrust the Coriolis terms only rotate nu_r (u_r r v_r - v_r r u_r = 0) and the
    drag is along nu_r, so U_r obeys m11 U_r_dot = -(d1 + d2 U_r) U_r: the closed form above,
    while the vehicle spins. The velocity over ground then tends to the current."""
    speed, direction = 0.3, 2.0
    model = make(current_speed=speed, current_direction=direction, r0=0.4, psi0=-1.0)
    c = coefficients(model)
    initial_relative = model.outputs["U_r"]
    assert initial_relative == pytest.approx(speed, rel=1e-14)   # at rest over ground
    # ten of the low-speed time constants m11/d1 (102 s for the defaults): U_r falls below 1e-5
    horizon = math.ceil(10.0 * c["m11"] / c["d1"])
    for k in range(1, horizon + 1):
        model.step(NO_FORCE, 1.0)
        if k in (1, 5, 20, 100, 400, horizon):
            expected = free_deceleration(k, initial_relative, c["m11"], c["d1"], c["d2"])
            assert model.outputs["U_r"] == pytest.approx(expected, rel=1e-8, abs=1e-13)
    o = model.outputs
    north_rate = o["u"] * math.cos(o["psi"]) - o["v"] * math.sin(o["psi"])   # paper eq. (1)
    east_rate = o["u"] * math.sin(o["psi"]) + o["v"] * math.cos(o["psi"])
    assert north_rate == pytest.approx(speed * math.cos(direction), abs=1e-5)
    assert east_rate == pytest.approx(speed * math.sin(direction), abs=1e-5)


def test_kinetic_energy_never_increases_without_thrust():
    """Zero current: dT/dt = nu^T (tau - C nu - D nu) = -nu^T D nu <= 0 for the skew C;
    checked on every sub-step (h = dt_max) of a spinning, sliding, sinking start."""
    model = make(u0=1.0, v0=-0.7, w0=0.4, r0=1.5)
    c = coefficients(model)

    def energy(o):
        return 0.5 * (c["m11"] * (o["u"] ** 2 + o["v"] ** 2) + c["m33"] * o["w"] ** 2
                      + c["m66"] * o["r"] ** 2)

    previous = energy(model.outputs)
    for _ in range(3000):
        model.step(NO_FORCE, model.params["dt_max"])
        current = energy(model.outputs)
        assert current <= previous
        previous = current
    assert previous < 0.05 * energy({"u": 1.0, "v": -0.7, "w": 0.4, "r": 1.5})


def skew(vector):
    x, y, z = vector
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def absolute_velocity_rhs(model, forces):
    """Second implementation: 6-DOF absolute-velocity form (Fossen 2021 Handbook, ch. 6 and
    section 10.3) M_RB nu_dot + C_RB(nu) nu + M_A nu_r_dot + C_A(nu_r) nu_r + D(nu_r) nu_r = tau,
    with C_RB(nu) = [[0, -m S(nu1)], [-m S(nu1), -S(I nu2)]] (the linear-velocity-DEPENDENT
    parametrization), C_A from M_A, nu_c_dot from differentiating R^T(psi) v_c^n, and roll and
    pitch held at zero (their moments absorbed). State (x, y, z, psi, u, v, w, r) over ground."""
    c = coefficients(model)
    p = model.params
    mass = p["mass"]
    inertia = np.diag([1.0, 1.0, p["Iz"]])          # roll/pitch inertia irrelevant at p = q = 0
    added = np.diag([p["added_mass_surge_sway"], p["added_mass_surge_sway"],
                     p["added_mass_heave"], 0.0, 0.0, p["added_inertia_yaw"]])
    m_rb = np.zeros((6, 6))
    m_rb[:3, :3] = mass * np.eye(3)
    m_rb[3:, 3:] = inertia
    speed, direction = p["current_speed"], p["current_direction"]
    dof = [0, 1, 2, 5]
    tau = np.array([forces["tau_X"], 0.0, forces["tau_Z"], 0.0, 0.0, forces["tau_N"]])

    def rhs(_t, y):
        psi = y[3]
        nu = np.array([y[4], y[5], y[6], 0.0, 0.0, y[7]])
        nu_c = np.array([speed * math.cos(direction - psi), speed * math.sin(direction - psi),
                         0.0, 0.0, 0.0, 0.0])
        nu_c_dot = np.array([speed * math.sin(direction - psi) * y[7],
                             -speed * math.cos(direction - psi) * y[7], 0.0, 0.0, 0.0, 0.0])
        nu_r = nu - nu_c
        c_rb = np.zeros((6, 6))
        c_rb[:3, 3:] = -mass * skew(nu[:3])
        c_rb[3:, :3] = -mass * skew(nu[:3])
        c_rb[3:, 3:] = -skew(inertia @ nu[3:])
        a_nu = added @ nu_r
        c_a = np.zeros((6, 6))
        c_a[:3, 3:] = -skew(a_nu[:3])
        c_a[3:, :3] = -skew(a_nu[:3])
        c_a[3:, 3:] = -skew(a_nu[3:])
        horizontal = c["d1"] + c["d2"] * math.hypot(nu_r[0], nu_r[1])
        damping = np.array([horizontal * nu_r[0], horizontal * nu_r[1],
                            (c["d1z"] + c["d2z"] * abs(nu_r[2])) * nu_r[2], 0.0, 0.0,
                            (c["d1r"] + c["d2r"] * abs(nu_r[5])) * nu_r[5]])
        generalized = tau - c_rb @ nu - c_a @ nu_r - damping + added @ nu_c_dot
        mass_matrix = (m_rb + added)[np.ix_(dof, dof)]
        nu_dot = np.linalg.solve(mass_matrix, generalized[dof])
        return [y[4] * math.cos(psi) - y[5] * math.sin(psi),
                y[4] * math.sin(psi) + y[5] * math.cos(psi), y[6], y[7], *nu_dot]

    return rhs


def test_relative_velocity_model_equals_absolute_velocity_model_in_a_current():
    """Property 10.1: with the current constant in NED the nu_r form integrated by the model
    equals the absolute-velocity form with C_RB(nu) and C_A(nu_r)."""
    params = dict(current_speed=0.35, current_direction=-2.2, psi0=0.7, u0=0.2, v0=-0.1,
                  w0=0.05, r0=0.3, x0=1.0, y0=-2.0, z0=3.0)
    forces = {"tau_X": 120.0, "tau_Z": -30.0, "tau_N": 25.0}
    model = make(**params)
    rhs = absolute_velocity_rhs(model, forces)
    y0 = [1.0, -2.0, 3.0, 0.7, 0.2, -0.1, 0.05, 0.3]
    times = [5.0, 15.0, 30.0]
    reference = solve_ivp(rhs, (0.0, 30.0), y0, method="DOP853", t_eval=times,
                          rtol=1e-12, atol=1e-12)
    names = ("x", "y", "z", None, "u", "v", "w", "r")
    elapsed = 0.0
    for column, t in enumerate(times):
        while elapsed < t - 1e-9:
            model.step(forces, 0.1)
            elapsed += 0.1
        expected = reference.y[:, column]
        for name, value in zip(names, expected):
            if name is not None:
                assert model.outputs[name] == pytest.approx(value, abs=1e-8), (name, t)
        assert model.states["state_psi_unwrapped"] == pytest.approx(expected[3], abs=1e-9)


def test_unforced_motion_is_invariant_under_rotation_of_the_hull():
    """The disk has no preferred horizontal direction: with no thrust, the NED trajectory of a
    given NED initial velocity does not depend on the heading."""
    north0, east0 = 0.6, -0.3
    tracks = []
    for psi0 in (0.0, 1.1, -2.5):
        u0 = north0 * math.cos(psi0) + east0 * math.sin(psi0)      # R(psi)^T v^n
        v0 = -north0 * math.sin(psi0) + east0 * math.cos(psi0)
        model = make(psi0=psi0, u0=u0, v0=v0, r0=0.2)
        track = []
        for _ in range(40):
            model.step(NO_FORCE, 0.5)
            track.append((model.outputs["x"], model.outputs["y"]))
        tracks.append(np.array(track))
    assert np.max(np.abs(tracks[1] - tracks[0])) < 1e-12
    assert np.max(np.abs(tracks[2] - tracks[0])) < 1e-12


@pytest.mark.parametrize("tau_N", [30.0, -30.0])
def test_turn_with_thrust_has_large_sideslip_of_the_coriolis_sign(tau_N):
    """Steady turn: u_r_dot = v_r_dot = 0 in
        m11 u_r_dot = tau_X + m11 r v_r - D u_r,   m11 v_r_dot = -m11 r u_r - D v_r,
    D = d1 + d2 U, gives v = -m11 r u / D: tan(beta) = -m11 r / D, so beta < 0 for r > 0 (the
    hull turns to starboard faster than the velocity vector). The steady state is compared with
    the balance solved independently; a torpedo (large sway drag) has a few degrees only."""
    model = make()
    c = coefficients(model)
    forces = {"tau_X": 100.0, "tau_Z": 0.0, "tau_N": tau_N}
    r_expected = math.copysign(steady_root(c["d1r"], c["d2r"], abs(tau_N)), tau_N)

    def balance(velocity):
        u, v = velocity
        drag = c["d1"] + c["d2"] * math.hypot(u, v)
        return [100.0 + c["m11"] * r_expected * v - drag * u, -c["m11"] * r_expected * u - drag * v]

    u_steady, v_steady = fsolve(balance, [0.3, 0.0], xtol=1e-12)
    # the velocity settles with the time constant m11 / (d1 + d2 U) (22 s for the defaults);
    # 25 of them bring it within 1e-8 m/s
    horizon = math.ceil(25.0 * c["m11"] / (c["d1"] + c["d2"] * math.hypot(u_steady, v_steady)))
    for _ in range(horizon):
        model.step(forces, 1.0)
    o = model.outputs
    assert o["r"] == pytest.approx(r_expected, abs=1e-9)
    assert o["u"] == pytest.approx(u_steady, abs=1e-8)
    assert o["v"] == pytest.approx(v_steady, abs=1e-8)
    drag = c["d1"] + c["d2"] * o["U"]
    assert math.tan(o["beta"]) == pytest.approx(-c["m11"] * o["r"] / drag, rel=1e-7)
    assert math.copysign(1.0, o["beta"]) == -math.copysign(1.0, tau_N)
    assert abs(o["beta"]) > math.radians(30.0)
