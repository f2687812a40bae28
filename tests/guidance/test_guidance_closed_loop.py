"""Closed loop with a kinematic plant that has a constant sideslip beta:
x_dot = U cos(psi + beta), y_dot = U sin(psi + beta) (paper eq. 1 with u = U cos beta,
v = U sin beta), heading following psi_d perfectly (the paper's Assumption 1) or with a
first-order lag. Jacobi coupling with communication step h: the guidance and the plant both
advance from the values at t_k."""
import math

import pytest

import auh_guidance_laws as laws
from auh_guidance_laws import GuidanceLaw
from auh_guidance_model import ALOS, ELOS, IELOS, ILOS, LOS, GuidanceModel

SPEED = 0.5   # m/s, the paper's desired speed
STEP = 0.05   # s, communication step
# ALOS with the paper's l = 0.005 has, linearised on a line (beta_hat_dot = l U y_e,
# y_e_dot = U(-y_e/Delta - beta_hat + beta)), the slow pole l U Delta = 0.005 1/s (200 s), too
# slow to settle in a short test; l = 0.1 gives s^2 + (U/Delta) s + l U^2 with damping 0.79.
FAST_ALOS = 0.1
LAWS = tuple(GuidanceLaw)
PAPER_DELTA = 2.0   # m, the paper's lookahead (cases 1 to 6)
# COLOS on this plant: no inertia (no turning lead), no surge force for its current observer;
# what is left is the course LOS and its integral trim, here fast enough (the linearised loop
# on the line s^2 + (U/Delta) s + (U/Delta) k_trim, damping 0.79 at U = 0.5, Delta = 2) to
# settle within the tests' runs.
KINEMATIC_COLOS = {"model_mass": 0.0, "current_observer": 0, "k_trim": 0.1, "trim_gate": 1.0}


def simulate(params, start, beta, duration, heading_lag=None, step=STEP):
    """Return (model, list of x_e, list of y_e) at every communication point after the start.
    The lookahead is the paper's 2 m unless given (the tolerances below are set for it; the
    FMU's default is the project's recommended 5 m)."""
    if params.get("law") == GuidanceLaw.COLOS:
        params = {**KINEMATIC_COLOS, **params}
    model = GuidanceModel({"Delta": PAPER_DELTA, **params})
    x, y, psi = start
    u, v = SPEED * math.cos(beta), SPEED * math.sin(beta)
    model.start({"x": x, "y": y, "psi": psi, "u": u, "v": v})
    along, cross = [], []
    for _ in range(int(round(duration / step))):
        psi_d = model.outputs["psi_d"]
        model.step({"x": x, "y": y, "psi": psi, "u": u, "v": v}, step)
        if heading_lag is None:
            psi = psi_d
        else:
            psi += step / heading_lag * laws.wrap_to_pi(psi_d - psi)
        x += step * SPEED * math.cos(psi + beta)
        y += step * SPEED * math.sin(psi + beta)
        along.append(model.outputs["x_e"])
        cross.append(model.outputs["y_e"])
    return model, along, cross


def mean_absolute(values):
    return sum(abs(value) for value in values) / len(values)


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("path, start, tolerance", [
    ("line(0, 0, 100, 0)", (0.0, 5.0, 0.0), 1e-4),
    # The paper's start at the centre of the R = 10 circle. On the circle the one-step delay of
    # the heading leaves a residual of order U h (alpha_dot h) Delta ~ 1e-3 m.
    ("circle(cx=0, cy=0, R=10, dir=ccw)", (0.0, 0.0, 0.0), 1e-2),
])
def test_all_laws_converge_without_sideslip(law, path, start, tolerance):
    _, along, cross = simulate({"law": law, "path": path, "l_alos": FAST_ALOS}, start, 0.0, 150.0)
    last_30_s = slice(-int(30.0 / STEP), None)
    assert max(abs(value) for value in cross[last_30_s]) < tolerance
    assert max(abs(value) for value in along[last_30_s]) < 0.05  # sampling offset ~ U h / 2


@pytest.mark.parametrize("beta", [0.2, -0.3])
def test_los_keeps_the_analytic_steady_error_with_sideslip(beta):
    """Straight line alpha = 0, steady course psi + beta = 0 and psi = psi_d = atan(-y_e/Delta):
    y_e = Delta tan(beta)."""
    Delta = 2.0
    _, _, cross = simulate({"law": LOS, "path": "line(0, 0, 100, 0)", "Delta": Delta},
                           (0.0, 5.0, 0.0), beta, 100.0)
    assert cross[-1] == pytest.approx(Delta * math.tan(beta), abs=1e-6)


@pytest.mark.parametrize("law", (ALOS, ILOS, ELOS, IELOS))
@pytest.mark.parametrize("beta", [0.2, -0.3])
@pytest.mark.parametrize("heading_lag", [None, 1.0])
def test_sideslip_compensating_laws_remove_the_steady_error(law, beta, heading_lag):
    # k = 0.1 1/s: the ESO's time constant 10 s settles within the 150 s at the tolerance
    model, _, cross = simulate({"law": law, "path": "line(0, 0, 100, 0)", "l_alos": FAST_ALOS,
                                "k_eso": 0.1}, (0.0, 5.0, 0.0), beta, 150.0, heading_lag)
    assert abs(cross[-1]) < 1e-4
    # On the line with y_e = 0 the course psi_d + beta must be 0 and psi_d = -atan(beta_hat),
    # so beta_hat = tan(beta).
    assert model.outputs["beta_hat"] == pytest.approx(math.tan(beta), abs=1e-3)


def run_elos_with_sign(monkeypatch, sign, path, start, beta, heading_lag):
    if sign < 0:
        corrected = laws.eso_beta_estimate
        monkeypatch.setattr(laws, "eso_beta_estimate",
                            lambda *args: -corrected(*args))  # the paper's eq. (7) sign
    _, _, cross = simulate({"law": ELOS, "path": path}, start, beta, 150.0, heading_lag)
    monkeypatch.undo()
    return mean_absolute(cross)


@pytest.mark.parametrize("path, start", [
    ("line(0, 0, 100, 0)", (0.0, 5.0, 0.0)),
    ("circle(cx=0, cy=0, R=10, dir=ccw)", (0.0, 0.0, 0.0)),
])
@pytest.mark.parametrize("heading_lag", [None, 1.0])
def test_corrected_sign_beats_los_and_the_flipped_sign_loses(monkeypatch, path, start, heading_lag):
    """Correction 1 (guidance README): with the corrected '+' the ELOS beats LOS on MAE y_e; the
    same ESO with the sign of beta_hat flipped (the paper's printed eq. 7) is worse than LOS."""
    beta = 0.2
    _, _, los_cross = simulate({"law": LOS, "path": path}, start, beta, 150.0, heading_lag)
    los_mae = mean_absolute(los_cross)
    elos_mae = run_elos_with_sign(monkeypatch, +1, path, start, beta, heading_lag)
    flipped_mae = run_elos_with_sign(monkeypatch, -1, path, start, beta, heading_lag)
    assert elos_mae < 0.9 * los_mae
    assert flipped_mae > 1.1 * los_mae


@pytest.mark.parametrize("law, eso_heading", [
    (LOS, 0), (ALOS, 0), (ILOS, 0), (ELOS, 0), (ELOS, 1), (IELOS, 0), (IELOS, 1)])
def test_rotating_the_whole_scenario_across_plus_minus_pi_changes_nothing(law, eso_heading):
    """The closed loop is invariant under a rotation of the plane: a line heading north
    (alpha = 0) and the same scenario rotated by pi (alpha = pi, headings near +-pi, wrapping on
    every step) give the same errors; so does a rotation by 2.5 rad."""
    beta = 0.25
    params = {"law": law, "l_alos": FAST_ALOS, "eso_heading": eso_heading}
    results = []
    for rotation in (0.0, math.pi, 2.5):
        c, s = math.cos(rotation), math.sin(rotation)
        path = f"line(0, 0, {100.0 * c!r}, {100.0 * s!r})"
        start = (-3.0 * s, 3.0 * c, rotation + 0.4)  # (0, 3) rotated, heading 0.4 rad off the path
        _, along, cross = simulate(dict(params, path=path), start, beta, 60.0, heading_lag=1.0)
        results.append((along, cross))
    reference_along, reference_cross = results[0]
    assert max(abs(value) for value in reference_cross) > 1.0  # a real transient
    for along, cross in results[1:]:
        assert max(abs(a - b) for a, b in zip(cross, reference_cross)) < 1e-9
        assert max(abs(a - b) for a, b in zip(along, reference_along)) < 1e-9


def test_heading_outputs_near_plus_minus_pi():
    """Line heading south (alpha = pi), vehicle 0.1 m east of it (left: y_e = -0.1), heading
    -pi + 0.01: compared with the mirror scenario rotated by pi (line north, vehicle 0.1 m west,
    heading 0.01), errors and estimates are equal and psi_d is rotated by pi and wrapped."""
    inputs_south = {"x": 0.0, "y": 0.1, "psi": -math.pi + 0.01, "u": 0.45, "v": 0.1}
    inputs_north = {"x": 0.0, "y": -0.1, "psi": 0.01, "u": 0.45, "v": 0.1}
    for law, eso_heading in ((0, 0), (3, 1), (4, 1), (3, 0)):
        south = GuidanceModel({"law": law, "eso_heading": eso_heading, "path": "line(0, 0, -10, 0)"})
        north = GuidanceModel({"law": law, "eso_heading": eso_heading, "path": "line(0, 0, 10, 0)"})
        for model, inputs in ((south, inputs_south), (north, inputs_north)):
            model.start(inputs)
            for _ in range(40):
                model.step(inputs, 0.05)
        assert south.outputs["y_e"] == pytest.approx(north.outputs["y_e"], abs=1e-12)
        assert south.outputs["beta_hat"] == pytest.approx(north.outputs["beta_hat"], abs=1e-12)
        assert abs(south.outputs["alpha"]) == pytest.approx(math.pi, abs=1e-15)
        psi_d_south = south.outputs["psi_d"]
        assert -math.pi < psi_d_south <= math.pi
        assert laws.wrap_to_pi(psi_d_south - north.outputs["psi_d"] - math.pi) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("angle, expected", [
    (math.pi, math.pi), (-math.pi, math.pi), (3 * math.pi, math.pi), (-0.5, -0.5),
    (2 * math.pi + 0.25, 0.25), (-2 * math.pi - 0.25, -0.25), (math.pi + 0.1, -math.pi + 0.1)])
def test_wrap_to_pi_range(angle, expected):
    assert laws.wrap_to_pi(angle) == pytest.approx(expected, abs=1e-12)
    assert -math.pi < laws.wrap_to_pi(angle) <= math.pi


@pytest.mark.parametrize("law", LAWS)
def test_waypoint_path_is_followed_past_its_last_waypoint(law):
    """Three segments of 20 m (60 m) travelled for 150 s at 0.5 m/s (75 m): the vehicle turns two
    corners and then follows the extension of the last segment, heading -x; with beta = 0.2 LOS
    ends at Delta tan(beta), the compensating laws at 0."""
    path = "waypoints((0,0), (20,0), (20,20), (0,20))"
    model, _, cross = simulate({"law": law, "path": path, "l_alos": FAST_ALOS}, (0.0, 3.0, 0.0), 0.2, 150.0)
    assert model.outputs["w_path"] > 70.0
    assert abs(model.outputs["alpha"]) == pytest.approx(math.pi, abs=1e-12)
    assert model.outputs["y_p"] == pytest.approx(20.0, abs=1e-9)
    expected = 2.0 * math.tan(0.2) if law == LOS else 0.0
    assert cross[-1] == pytest.approx(expected, abs=1e-3)


@pytest.mark.slow
@pytest.mark.parametrize("law", LAWS)
def test_lemniscate_is_followed_without_sideslip(law):
    _, _, cross = simulate({"law": law, "path": "lemniscate(a=20)", "l_alos": FAST_ALOS},
                           (3.0, -2.0, 0.5), 0.0, 250.0)
    assert max(abs(value) for value in cross[-int(60.0 / STEP):]) < 0.02
