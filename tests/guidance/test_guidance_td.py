"""Han's tracking differentiator and the saturation (paper eqs. 9, 10, 12; Han 2009)."""
import math

import numpy as np
import pytest

import auh_guidance_td as td


def fhan_velocity_form(x1, x2, r, h0):
    """Han (2009), IEEE TIE 56(3), velocity form of fhan, written independently of the model:
    d = r h0, d0 = h0 d, y = x1 + h0 x2, a0 = sqrt(d^2 + 8 r |y|),
    a = x2 + (a0 - d)/2 sign(y) if |y| > d0 else x2 + y/h0,
    fhan = -r sign(a) if |a| > d else -r a/d.
    Returns (fhan, margin): margin is the smallest relative distance of |y| and |a| to their
    switching values d0 and d (a tie there makes the two forms legitimately differ)."""
    d = r * h0
    d0 = h0 * d
    y = x1 + h0 * x2
    a0 = math.sqrt(d * d + 8.0 * r * abs(y))
    a = x2 + (a0 - d) / 2.0 * math.copysign(1.0, y) if abs(y) > d0 else x2 + y / h0
    value = -r * math.copysign(1.0, a) if abs(a) > d else -r * a / d
    margin = min(abs(abs(y) - d0) / d0, abs(abs(a) - d) / d)
    return value, margin


def test_fhan_equals_hans_velocity_form_on_random_inputs():
    rng = np.random.default_rng(20240501)
    compared = 0
    for _ in range(5000):
        r = 10.0 ** rng.uniform(-1.0, 2.0)
        h0 = 10.0 ** rng.uniform(-3.0, math.log10(0.5))
        scale = r * h0 * h0 * 10.0 ** rng.uniform(-2.0, 3.0)  # around the switching scale d
        x1, x2 = scale * rng.uniform(-1.0, 1.0), scale * rng.uniform(-1.0, 1.0) / h0
        velocity_form, margin = fhan_velocity_form(x1, x2, r, h0)
        if margin < 1e-9:
            continue
        assert abs(td.fhan(x1, x2, r, h0) - velocity_form) <= 1e-12 * r, (x1, x2, r, h0)
        compared += 1
    assert compared > 4900


@pytest.mark.parametrize("r, arrival_time", [(1.0, 2.0), (4.0, 1.0), (0.25, 4.0)])
def test_unit_step_arrives_at_the_time_optimal_instant_without_overshoot(r, arrival_time):
    """Bang-bang double integrator |v1''| <= r from rest to 1: T = 2 sqrt(1/r) (correction 2,
    guidance README)."""
    dt = h0 = 0.05
    v1 = v2 = 0.0
    history = []
    for step in range(1, int(round(3.0 * arrival_time / dt)) + 1):
        v1, v2 = td.td_update(v1, v2, 1.0, r, h0, dt)
        history.append((step * dt, v1))
    first_arrival = next(t for t, value in history if round(value, 3) == 1.0)
    assert abs(first_arrival - arrival_time) <= dt + 1e-9
    assert max(value for _, value in history) <= 1.0 + 1e-9
    assert all(abs(value - 1.0) < 5e-4 for t, value in history if t >= first_arrival)


def test_fhan_is_bounded_by_r_and_zero_at_rest():
    rng = np.random.default_rng(7)
    for x1, x2 in rng.uniform(-10.0, 10.0, size=(2000, 2)):
        assert abs(td.fhan(x1, x2, 30.0, 0.05)) <= 30.0 * (1.0 + 1e-12)
    assert td.fhan(0.0, 0.0, 30.0, 0.05) == 0.0


def test_fsg_and_sign():
    assert td.fsg(0.5, 1.0) == 1.0
    assert td.fsg(-1.5, 1.0) == 0.0
    assert td.fsg(1.0, 1.0) == 0.5
    assert (td.sign(-3.0), td.sign(0.0), td.sign(2.0)) == (-1.0, 0.0, 1.0)


@pytest.mark.parametrize("value, limit, expected", [
    (0.3, math.pi, 0.3), (4.0, math.pi, math.pi), (-4.0, math.pi, -math.pi),
    (math.pi, math.pi, math.pi), (-0.2, 0.1, -0.1)])
def test_saturation_eq_12(value, limit, expected):
    assert td.sat(value, limit) == expected
