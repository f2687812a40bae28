"""Added-mass derivation of the equivalent oblate spheroid against Lamb's integrals (quadrature)
and the known sphere and thin-disk limits; neutral buoyancy of the default geometry."""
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


def test_default_spheroid_is_neutrally_buoyant_and_defaults_use_it():
    c = vc.SPHEROID_POLAR_SEMI_AXIS_M
    displaced = vc.SEAWATER_DENSITY * 4.0 / 3.0 * math.pi * 0.9 ** 2 * c
    assert displaced == pytest.approx(750.0, rel=1e-14)
    defaults = vm.DEFAULT_PARAMETERS
    a11, a33 = vc.oblate_spheroid_added_mass(0.9, c, 1025.0)
    assert defaults["added_mass_surge_sway"] == a11
    assert defaults["added_mass_heave"] == a33
    # SPEC section 4 estimate (750 + 126, 750 + 1863) reproduced
    assert round(a11) == 126 and round(a33) == 1863
    assert defaults["Iz"] == pytest.approx(0.5 * 750.0 * 0.9 ** 2)
