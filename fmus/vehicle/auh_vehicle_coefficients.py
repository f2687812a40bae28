"""The default coefficients of vehicle.fmu and their grounds (README "Coefficients").

auh_vehicle_interface writes these numbers into its table as the parameters' start values, the
only place the model takes its defaults from. Standard library only (math).
"""
import math
from typing import NamedTuple

# ---------------------------------------------------------------------------------------------
# Geometry and fluid
# ---------------------------------------------------------------------------------------------
AUH_MASS_KG = 750.0            # paper, Table "Specification" (Weight 750 kg)
AUH_RADIUS_M = 0.9             # paper, Table "Specification" (Diameter 1.8 m)
AUH_HEIGHT_M = 1.6             # paper, Table "Specification" (Height 1.6 m)
SEAWATER_DENSITY = 1025.0      # kg/m3: sea water of salinity 35 g/kg near 15 C (1025 to 1026);
                               # a fresh-water pool has 1000 (README "Water density")

# The bodies the coefficients may come from (README "Coefficients", "One body"):
# - the envelope: the oblate spheroid that fills the paper's 1.8 m x 1.6 m outline, semi-axes
#   a = 0.9 m, c = 0.8 m. Its volume (2.71 m3) is 3.7 times the 0.73 m3 the 750 kg displace:
#   the rest is water inside the fairing.
# - the thin equivalent spheroid: a = 0.9 m and c such that rho (4/3) pi a^2 c = m (neutrally
#   buoyant, the first estimate): c = 0.2157 m, a body 0.43 m thick that has the vehicle's volume
#   but not its outline.
ENVELOPE_POLAR_SEMI_AXIS_M = 0.5 * AUH_HEIGHT_M
SPHEROID_POLAR_SEMI_AXIS_M = AUH_MASS_KG / (SEAWATER_DENSITY * 4.0 / 3.0 * math.pi
                                            * AUH_RADIUS_M ** 2)

# Drag coefficients (README "Coefficients", damping):
HORIZONTAL_DRAG_COEFFICIENT = 0.4   # on the side silhouette D x H = 1.8 x 1.6 m: below a short
                                    # cylinder broadside (Cd 0.63 at l/d = 1; Hoerner 1965,
                                    # Fluid-Dynamic Drag, tabulated in Carvill, Aeronautical
                                    # Engineer's Data Book, section 5.9) for the faired rim
THIN_SPHEROID_EDGEWISE_DRAG_COEFFICIENT = 0.2   # on its frontal ellipse pi a c = 0.61 m2:
                                    # a section 4.2 times longer than thick, rounded, met
                                    # edgewise; an estimate (streamlined thick sections lie at
                                    # 0.1 to 0.2, appendages raise it), not a tabulated value
HEAVE_DRAG_COEFFICIENT = 0.9        # on the plan disk pi a^2: short cylinder in axial flow,
                                    # l/d ~ 1 (Cd 0.91, same table), below a thin flat plate
                                    # normal to the flow (1.17, same table)
YAW_APPENDAGE_DRAG_AREA_M2 = 0.32   # Cd A of thrusters, housings and frame at the rim radius:
                                    # d2r = 0.5 rho (Cd A) a^3 = 120 N.m.s2 (first estimates)
YAW_ADDED_INERTIA_FRACTION = 0.10   # of Iz: appendage added inertia (README: about 33 kg.m2)


def oblate_spheroid_lamb_coefficients(a_m, c_m):
    """Lamb's coefficients (alpha0, gamma0) of an oblate spheroid, semi-axes a = b > c [m].

    Lamb 1932 (Hydrodynamics, 6th ed., ch. V, translation of an ellipsoid), Korotkin 2009
    (Added Masses of Ship Structures, ch. 2, ellipsoids), with e^2 = 1 - c^2/a^2:
        gamma0 = (2/e^2) (1 - sqrt(1 - e^2) arcsin(e) / e)       (motion along the axis c)
        alpha0 = beta0 = (2 - gamma0)/2
               = sqrt(1 - e^2) arcsin(e) / e^3 - (1 - e^2)/e^2   (motion along a or b)
    from alpha0 = a b c Int_0^inf dl / ((a^2 + l) Delta), Delta = sqrt((a^2+l)(b^2+l)(c^2+l)),
    and alpha0 + beta0 + gamma0 = 2.
    """
    if not (a_m > c_m > 0.0):
        raise ValueError(f"oblate spheroid needs a > c > 0, got a = {a_m!r}, c = {c_m!r}")
    eccentricity_sq = 1.0 - (c_m / a_m) ** 2
    eccentricity = math.sqrt(eccentricity_sq)
    root = math.sqrt(1.0 - eccentricity_sq)
    gamma0 = 2.0 / eccentricity_sq * (1.0 - root * math.asin(eccentricity) / eccentricity)
    alpha0 = 0.5 * (2.0 - gamma0)
    return alpha0, gamma0


def oblate_spheroid_added_mass(a_m, c_m, density):
    """Added masses (A11 = A22 along a, A33 along c) [kg] of an oblate spheroid in potential flow.

    Lamb 1932 (ch. V) / Newman 1977 (Marine Hydrodynamics, ch. 4): translation along an
    axis with Lamb coefficient alpha gives k = alpha/(2 - alpha) and A = k rho V,
    V = (4/3) pi a^2 c. Limits: sphere k = 1/2; thin disk A33 -> (8/3) rho a^3, A11 -> 0.
    """
    alpha0, gamma0 = oblate_spheroid_lamb_coefficients(a_m, c_m)
    displaced_mass = density * 4.0 / 3.0 * math.pi * a_m * a_m * c_m
    k_horizontal = alpha0 / (2.0 - alpha0)
    k_axial = gamma0 / (2.0 - gamma0)
    return k_horizontal * displaced_mass, k_axial * displaced_mass


class BodyCoefficients(NamedTuple):
    """The translational inertia and horizontal drag of one body (README "One body") [SI]."""

    name: str
    added_mass_surge_sway_kg: float    # potential-flow added mass plus entrained water
    added_mass_heave_kg: float         # the same, along the axis
    entrained_water_kg: float          # water inside the outline moving with the hull
    damping_surge_sway_quadratic_kg_m: float   # 0.5 rho Cd A of the same outline
    damping_heave_quadratic_kg_m: float


def envelope_body(density, flooded) -> BodyCoefficients:
    """The body of the paper's outline (D = 1.8 m, H = 1.6 m), as the oblate spheroid a = 0.9,
    c = 0.8 m that fills it. Added mass: Lamb's k times rho V_envelope. Flooded: the water of
    the fairing, rho V_envelope - m (the hull displaces m / rho), moves with the hull and adds
    to the inertia in surge, sway and heave. Drag: the outline's side silhouette D x H with
    Cd = 0.4 and its plan disk with Cd = 0.9 (README, "Drag")."""
    a11, a33 = oblate_spheroid_added_mass(AUH_RADIUS_M, ENVELOPE_POLAR_SEMI_AXIS_M, density)
    envelope_mass = density * 4.0 / 3.0 * math.pi * AUH_RADIUS_M ** 2 * ENVELOPE_POLAR_SEMI_AXIS_M
    entrained = envelope_mass - AUH_MASS_KG if flooded else 0.0
    return BodyCoefficients(
        "envelope_flooded" if flooded else "envelope", a11 + entrained, a33 + entrained,
        entrained,
        0.5 * density * HORIZONTAL_DRAG_COEFFICIENT * (2.0 * AUH_RADIUS_M * AUH_HEIGHT_M),
        0.5 * density * HEAVE_DRAG_COEFFICIENT * math.pi * AUH_RADIUS_M ** 2)


def thin_spheroid_body(density) -> BodyCoefficients:
    """The neutrally buoyant spheroid a = 0.9 m, rho (4/3) pi a^2 c = m (0.43 m thick at sea):
    Lamb's added masses, and the drag of that same body: edgewise on its frontal ellipse
    pi a c with THIN_SPHEROID_EDGEWISE_DRAG_COEFFICIENT; broadside on the plan disk as the
    envelope (the same plan view)."""
    polar = AUH_MASS_KG / (density * 4.0 / 3.0 * math.pi * AUH_RADIUS_M ** 2)
    a11, a33 = oblate_spheroid_added_mass(AUH_RADIUS_M, polar, density)
    return BodyCoefficients(
        "thin_spheroid", a11, a33, 0.0,
        0.5 * density * THIN_SPHEROID_EDGEWISE_DRAG_COEFFICIENT * math.pi * AUH_RADIUS_M * polar,
        0.5 * density * HEAVE_DRAG_COEFFICIENT * math.pi * AUH_RADIUS_M ** 2)


def body(name, density) -> BodyCoefficients:
    """One of the named bodies (BODY_NAMES) in water of `density` [kg/m3]."""
    if name == "thin_spheroid":
        return thin_spheroid_body(density)
    if name in ("envelope", "envelope_flooded"):
        return envelope_body(density, flooded=name == "envelope_flooded")
    raise ValueError(f"body {name!r}: expected one of {', '.join(BODY_NAMES)}")


BODY_NAMES = ("envelope", "envelope_flooded", "thin_spheroid")
DEFAULT_BODY = "envelope"   # README "One body": the choice and its evidence

# ---------------------------------------------------------------------------------------------
# The default coefficients (the start values of the FMU's parameters of the same meaning)
# ---------------------------------------------------------------------------------------------
_DEFAULT = body(DEFAULT_BODY, SEAWATER_DENSITY)
ADDED_MASS_HORIZONTAL_KG = _DEFAULT.added_mass_surge_sway_kg      # 1293.60 kg
ADDED_MASS_HEAVE_KG = _DEFAULT.added_mass_heave_kg                # 1600.79 kg
IZ_KG_M2 = 0.5 * AUH_MASS_KG * AUH_RADIUS_M ** 2                   # uniform disk: 303.75 kg.m2
ADDED_INERTIA_YAW_KG_M2 = YAW_ADDED_INERTIA_FRACTION * IZ_KG_M2    # 30.375 kg.m2
# Damping, positive magnitudes (Fossen's -X_u, -X_|u|u, ...):
DAMPING_SURGE_SWAY_LINEAR_N_S_M = 20.0                            # assumed: README, Damping
DAMPING_SURGE_SWAY_QUADRATIC_KG_M = _DEFAULT.damping_surge_sway_quadratic_kg_m   # 590.4 kg/m
# Linear = quadratic at the estimates' surge crossover speed 20/600 = 1/30 m/s:
# 1173.7 kg/m / 30 = 39, rounded.
DAMPING_HEAVE_LINEAR_N_S_M = 40.0
DAMPING_HEAVE_QUADRATIC_KG_M = _DEFAULT.damping_heave_quadratic_kg_m          # 1173.7 kg/m
DAMPING_YAW_LINEAR_N_M_S = 30.0                                    # assumed: README, Damping
DAMPING_YAW_QUADRATIC_KG_M2 = (0.5 * SEAWATER_DENSITY * YAW_APPENDAGE_DRAG_AREA_M2
                               * AUH_RADIUS_M ** 3)                # 119.6 kg.m2 (N.m.s2)
DT_MAX_S = 0.01                                           # sub-step bound: README, Integration
