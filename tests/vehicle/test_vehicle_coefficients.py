"""Added-mass derivation of the oblate spheroids (the envelope, the thin equivalent body) against
Lamb's integrals (quadrature) and the known sphere and thin-disk limits; the bodies of the README
("One body") and the default chosen among them."""
import math

import pytest
from scipy.integrate import quad

import auh_vehicle_coefficients as vc
import auh_vehicle_model as vm


def lamb_integral(a, c, along):
    """alpha0 (along = a) or gamma0 (along = c) by quadrature of Lamb's integral (Lamb 1932):
    coefficient = a a c Int_0^inf dl / ((along^2 + l) sqrt((a^2 + l)^2 (c^2 + l)))."""
    integrand = lambda l: 1.0 / ((along * along + l) * (a * a + l) * math.sqrt(c * c + l))
    value, _ = quad(integrand, 0.0, math.inf, epsabs=0.0, epsrel=1e-13, limit=500)
    return a * a * c * value


@pytest.mark.parametrize("c_over_a", [0.02, 0.2396, 0.5, 0.9])
def test_closed_form_lamb_coefficients_match_quadrature(c_over_a):
    a = 0.9
    c = c_over_a * a
    alpha0, gamma0 = vc.oblate_spheroid_lamb_coefficients(a, c)
    assert alpha0 == pytest.approx(lamb_integral(a, c, a), rel=1e-9)
    assert gamma0 == pytest.approx(lamb_integral(a, c, c), rel=1e-9)
    assert 2.0 * alpha0 + gamma0 == pytest.approx(2.0, rel=1e-12)   # alpha0 + beta0 + gamma0 = 2


def test_sphere_limit_gives_half_the_displaced_mass():
    """A sphere has k = 1/2 in every direction (classical potential-flow result)."""
    a, rho = 0.9, 1025.0
    c = a * (1.0 - 1e-6)
    displaced = rho * 4.0 / 3.0 * math.pi * a * a * c
    a11, a33 = vc.oblate_spheroid_added_mass(a, c, rho)
    assert a11 / displaced == pytest.approx(0.5, abs=1e-5)
    assert a33 / displaced == pytest.approx(0.5, abs=1e-5)


def test_thin_disk_limit():
    """A thin circular disk: A33 -> (8/3) rho a^3 broadside, A11 -> 0 edgewise (classical
    potential-flow result, e.g. Newman 1977, ch. 4)."""
    a, rho = 0.9, 1025.0
    a11, a33 = vc.oblate_spheroid_added_mass(a, 1e-5 * a, rho)
    assert a33 == pytest.approx(8.0 / 3.0 * rho * a ** 3, rel=1e-4)
    assert a11 < 1e-3


def test_thin_spheroid_is_neutrally_buoyant_and_keeps_the_spec_estimate():
    c = vc.SPHEROID_POLAR_SEMI_AXIS_M
    displaced = vc.SEAWATER_DENSITY * 4.0 / 3.0 * math.pi * 0.9 ** 2 * c
    assert displaced == pytest.approx(750.0, rel=1e-14)
    thin = vc.body("thin_spheroid", 1025.0)
    # the first estimate (750 + 126, 750 + 1863) reproduced
    assert round(thin.added_mass_surge_sway_kg) == 126
    assert round(thin.added_mass_heave_kg) == 1863
    # its own drag: 0.5 rho Cd (pi a c) edgewise
    assert thin.damping_surge_sway_quadratic_kg_m == pytest.approx(
        0.5 * 1025.0 * vc.THIN_SPHEROID_EDGEWISE_DRAG_COEFFICIENT * math.pi * 0.9 * c, rel=1e-14)


def envelope_added_mass_by_quadrature(density):
    """README "One body": A = k rho V_env, k = alpha/(2 - alpha), alpha from Lamb's integral of
    the spheroid a = D/2 = 0.9 m, c = H/2 = 0.8 m (the paper's outline)."""
    a, c = 0.9, 0.8
    volume = 4.0 / 3.0 * math.pi * a * a * c
    alpha, gamma = lamb_integral(a, c, a), lamb_integral(a, c, c)
    return (alpha / (2.0 - alpha) * density * volume, gamma / (2.0 - gamma) * density * volume,
            density * volume)


@pytest.mark.parametrize("density", [1025.0, 1000.0])
def test_envelope_body_matches_the_readme_formula(density):
    a11, a33, envelope_mass = envelope_added_mass_by_quadrature(density)
    dry = vc.body("envelope", density)
    assert dry.added_mass_surge_sway_kg == pytest.approx(a11, rel=1e-9)
    assert dry.added_mass_heave_kg == pytest.approx(a33, rel=1e-9)
    assert dry.entrained_water_kg == 0.0
    flooded = vc.body("envelope_flooded", density)
    entrained = envelope_mass - 750.0     # the water inside the outline, the hull displaces m
    assert flooded.entrained_water_kg == pytest.approx(entrained, rel=1e-12)
    assert flooded.added_mass_surge_sway_kg == pytest.approx(a11 + entrained, rel=1e-9)
    assert flooded.added_mass_heave_kg == pytest.approx(a33 + entrained, rel=1e-9)
    # the drag of the same outline: Cd 0.4 on D x H, Cd 0.9 on the plan disk
    assert dry.damping_surge_sway_quadratic_kg_m == pytest.approx(
        0.5 * density * 0.4 * 1.8 * 1.6, rel=1e-14)
    assert dry.damping_heave_quadratic_kg_m == pytest.approx(
        0.5 * density * 0.9 * math.pi * 0.81, rel=1e-14)
    # the envelope is nearly a sphere (c/a = 0.89): k close to 1/2 in both directions
    assert 0.4 < a11 / envelope_mass < 0.5 < a33 / envelope_mass < 0.6


def test_the_plant_defaults_are_the_chosen_body():
    """The FMU's defaults are the README's chosen body (the envelope, not flooded, sea water)."""
    assert vc.DEFAULT_BODY == "envelope"
    a11, a33, _ = envelope_added_mass_by_quadrature(1025.0)
    defaults = vm.DEFAULT_PARAMETERS
    assert defaults["added_mass_surge_sway"] == pytest.approx(a11, rel=1e-9)
    assert defaults["added_mass_heave"] == pytest.approx(a33, rel=1e-9)
    assert defaults["damping_surge_sway_quadratic"] == pytest.approx(590.4, rel=1e-12)
    assert round(defaults["mass"] + defaults["added_mass_surge_sway"], 1) == 2043.6  # README
    assert defaults["Iz"] == pytest.approx(0.5 * 750.0 * 0.9 ** 2)


def test_unknown_body_is_refused_by_name():
    with pytest.raises(ValueError, match="'sphere'"):
        vc.body("sphere", 1025.0)
