"""Allocation to the six propellers: limits, yaw before surge, realized = produced.

Truths: the moments recomputed here from the propeller positions by a cross product, and the
largest feasible surge force for a given yaw moment from a linear program (scipy linprog).
"""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.optimize import linprog

import auh_autopilot_model as ap

ARM_Y = 0.6        # the first estimates: horizontal propellers at +-0.6 m
T_MAX_H = 200.0    # the contract: 400 N for the pair
T_MAX_V = 200.0
YAW_CAPACITY = 2.0 * ARM_Y * T_MAX_H     # 240 N.m with the two propellers fully differential
VERTICAL_ARM = 0.5  # any symmetric placement; the value does not matter for the moments

# Body-frame positions (x fwd, y stbd, z down) and unit thrust directions of the six propellers.
POSITIONS = np.array([
    [0.0, -ARM_Y, 0.0], [0.0, ARM_Y, 0.0],                                  # 1 port, 2 stbd
    [VERTICAL_ARM, -VERTICAL_ARM, 0.0], [VERTICAL_ARM, VERTICAL_ARM, 0.0],  # 3 fore-port, 4 fore-stbd
    [-VERTICAL_ARM, VERTICAL_ARM, 0.0], [-VERTICAL_ARM, -VERTICAL_ARM, 0.0],  # 5 aft-stbd, 6 aft-port
])
DIRECTIONS = np.array([[1.0, 0, 0]] * 2 + [[0, 0, 1.0]] * 4)


def _wrench(thrusts):
    """Force and moment (about the origin) of the thrusts: F = sum T d, M = sum p x T d."""
    forces = np.asarray(thrusts)[:, None] * DIRECTIONS
    return forces.sum(axis=0), np.cross(POSITIONS, forces).sum(axis=0)


def _all_thrusts(tau_X, tau_N, tau_Z):
    return (ap.allocate_horizontal(tau_X, tau_N, ARM_Y, T_MAX_H)
            + ap.allocate_vertical(tau_Z, T_MAX_V))


demands = st.floats(min_value=-3000.0, max_value=3000.0, allow_nan=False)


@settings(max_examples=400, deadline=None)
@given(demands, demands, demands)
def test_no_propeller_exceeds_its_limit_and_realized_is_what_they_produce(tau_X, tau_N, tau_Z):
    thrusts = _all_thrusts(tau_X, tau_N, tau_Z)
    assert all(abs(t) <= T_MAX_H for t in thrusts[:2])
    assert all(abs(t) <= T_MAX_V for t in thrusts[2:])
    force, moment = _wrench(thrusts)
    realized_X, realized_Z, realized_N = ap.realized_forces(thrusts, ARM_Y)
    assert realized_X == pytest.approx(force[0], abs=1e-9)
    assert realized_Z == pytest.approx(force[2], abs=1e-9)
    assert realized_N == pytest.approx(moment[2], abs=1e-9)
    # No side force, and equal vertical thrusts give no roll or pitch moment.
    assert force[1] == 0.0
    assert moment[0] == pytest.approx(0.0, abs=1e-9) and moment[1] == pytest.approx(0.0, abs=1e-9)


def test_sign_convention_port_thrust_turns_bow_to_starboard():
    # Port propeller alone forward: positive N (NED, z down: bow swings to starboard).
    _, moment = _wrench([100.0, 0, 0, 0, 0, 0])
    assert moment[2] == pytest.approx(ARM_Y * 100.0)
    thrust_port, thrust_starboard = ap.allocate_horizontal(0.0, 30.0, ARM_Y, T_MAX_H)
    assert thrust_port > 0.0 > thrust_starboard


def test_demands_that_fit_are_realized_exactly():
    rng = np.random.default_rng(11)
    for _ in range(2000):
        # Inside the feasible diamond |tau_X|/2 + |tau_N|/(2 arm) <= T_max (and the vertical box).
        share = rng.uniform(0.0, 1.0)
        tau_X = rng.choice([-1, 1]) * share * 2.0 * T_MAX_H * rng.uniform(0.0, 1.0)
        tau_N = rng.choice([-1, 1]) * (1.0 - share) * YAW_CAPACITY * rng.uniform(0.0, 1.0)
        tau_Z = rng.uniform(-4.0 * T_MAX_V, 4.0 * T_MAX_V)
        realized = ap.realized_forces(_all_thrusts(tau_X, tau_N, tau_Z), ARM_Y)
        assert realized == pytest.approx((tau_X, tau_Z, tau_N), rel=1e-12, abs=1e-9)


def _largest_surge_force(tau_N, sign):
    """max sign (T1 + T2) s.t. arm (T1 - T2) = tau_N, |T_i| <= T_max (linear program)."""
    result = linprog(c=[-sign, -sign], A_eq=[[ARM_Y, -ARM_Y]], b_eq=[tau_N],
                     bounds=[(-T_MAX_H, T_MAX_H)] * 2, method="highs")
    assert result.status == 0
    return result.x[0] + result.x[1]


def test_large_surge_demand_keeps_full_yaw_authority():
    for tau_N in np.linspace(-YAW_CAPACITY, YAW_CAPACITY, 41):
        for tau_X in (5000.0, -5000.0, 400.0, -400.0):
            thrusts = _all_thrusts(tau_X, tau_N, 0.0)
            realized_X, _, realized_N = ap.realized_forces(thrusts, ARM_Y)
            assert realized_N == pytest.approx(tau_N, rel=1e-12, abs=1e-9)
            # Surge gets exactly the largest force still feasible with that yaw moment.
            best = _largest_surge_force(tau_N, math.copysign(1.0, tau_X))
            assert realized_X == pytest.approx(best, rel=1e-9, abs=1e-7)


def test_infeasible_yaw_demand_gives_full_differential_and_no_surge():
    for tau_N in (300.0, -1000.0):
        for tau_X in (0.0, 350.0, -5000.0):
            realized_X, _, realized_N = ap.realized_forces(_all_thrusts(tau_X, tau_N, 0.0), ARM_Y)
            assert realized_N == pytest.approx(math.copysign(YAW_CAPACITY, tau_N), rel=1e-12)
            assert realized_X == pytest.approx(0.0, abs=1e-9)


def test_vertical_demand_beyond_capacity_saturates_all_four_equally():
    thrusts = ap.allocate_vertical(-5000.0, T_MAX_V)
    assert thrusts == (-T_MAX_V,) * 4


def test_model_outputs_obey_limits_and_geometry_for_random_inputs():
    rng = np.random.default_rng(3)
    params = {"arm_y": 0.45, "T_max_h": 150.0, "T_max_v": 120.0}
    model = ap.AutopilotModel(dict(params))
    for k in range(300):
        inputs = dict(psi_d=rng.uniform(-4, 4), U_d=rng.uniform(-1.5, 1.5),
                      z_d=rng.uniform(-5, 5), psi=rng.uniform(-4, 4), r=rng.uniform(-1, 1),
                      u=rng.uniform(-1.5, 1.5), z=rng.uniform(-5, 5), w=rng.uniform(-1, 1))
        if k == 0:
            model.start(inputs)
        else:
            model.step(inputs, 0.1)
        out = model.outputs
        thrusts = [out[f"thrust_{i}"] for i in range(1, 7)]
        assert max(abs(t) for t in thrusts[:2]) <= params["T_max_h"]
        assert max(abs(t) for t in thrusts[2:]) <= params["T_max_v"]
        assert out["tau_X"] == pytest.approx(thrusts[0] + thrusts[1], abs=1e-9)
        assert out["tau_N"] == pytest.approx(params["arm_y"] * (thrusts[0] - thrusts[1]), abs=1e-9)
        assert out["tau_Z"] == pytest.approx(sum(thrusts[2:]), abs=1e-9)
        yaw_alone_fits = abs(out["tau_N_demand"]) <= 2.0 * params["arm_y"] * params["T_max_h"]
        if yaw_alone_fits:
            assert out["tau_N"] == pytest.approx(out["tau_N_demand"], rel=1e-12, abs=1e-9)
