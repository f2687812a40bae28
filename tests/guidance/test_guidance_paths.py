"""Path geometry and the path grammar: hand-computed points, finite-difference derivatives,
waypoint switching, and every kind of bad path text."""
import math

import numpy as np
import pytest

import auh_guidance_laws as laws
from auh_guidance_paths import parse_path

ALL_PATHS = ("circle(cx=1, cy=-2, R=10, dir=ccw)", "circle(3, 4, 7.5, cw)", "line(1, 2, 4, 6)",
             "waypoints((0,0), (10,0), (10,10), (-5, 20))", "lemniscate(cx=2, cy=1, a=10)")


def errors_at(path, w, x, y):
    point = path.evaluate(w)
    alpha = math.atan2(point.dy_k, point.dx_k)
    x_e, y_e = laws.path_errors(x, y, point.x_k, point.y_k, alpha)
    return point.x_k, point.y_k, alpha, x_e, y_e


def test_paper_start_on_the_r10_circle():
    """Paper section 4 (the contract's cases): start (0,0), w(0) = 0, R = 10: y_e(0) = 10."""
    x_k, y_k, alpha, x_e, y_e = errors_at(parse_path("circle(cx=0, cy=0, R=10, dir=ccw)"), 0.0, 0.0, 0.0)
    assert (x_k, y_k) == (10.0, 0.0)
    assert alpha == pytest.approx(math.pi / 2, abs=1e-15)
    assert x_e == pytest.approx(0.0, abs=1e-14)
    assert y_e == pytest.approx(10.0, abs=1e-14)


def test_circle_hand_computed_points():
    # ccw about (1, -2), w = pi/2: point (1, 8), tangent pointing -x (south): alpha = pi.
    # Vehicle at (3, 9): d = (2, 1); x_e = cos(pi) 2 + sin(pi) 1 = -2; y_e = -sin(pi) 2 + cos(pi) 1 = -1.
    x_k, y_k, alpha, x_e, y_e = errors_at(parse_path("circle(cx=1, cy=-2, R=10)"), math.pi / 2, 3.0, 9.0)
    assert (x_k, y_k) == pytest.approx((1.0, 8.0), abs=1e-14)
    assert abs(alpha) == pytest.approx(math.pi, abs=1e-14)
    assert (x_e, y_e) == pytest.approx((-2.0, -1.0), abs=1e-13)
    # cw about (0, 0), R = 10, w = 0: point (10, 0), tangent -y: alpha = -pi/2; the path turns to
    # port, so its centre lies left of the path direction: y_e = -10 (ccw: right, y_e = +10).
    x_k, y_k, alpha, x_e, y_e = errors_at(parse_path("circle(dir=cw)"), 0.0, 0.0, 0.0)
    assert (x_k, y_k, alpha) == pytest.approx((10.0, 0.0, -math.pi / 2), abs=1e-14)
    assert (x_e, y_e) == pytest.approx((0.0, -10.0), abs=1e-13)
    # cw, w = pi/2: point (0, -10), tangent -x: alpha = pi.
    x_k, y_k, alpha, _, _ = errors_at(parse_path("circle(dir=cw)"), math.pi / 2, 0.0, 0.0)
    assert (x_k, y_k, abs(alpha)) == pytest.approx((0.0, -10.0, math.pi), abs=1e-13)


def test_line_hand_computed_errors():
    """line(1,2,4,6): tangent (3,4)/5, right-hand normal (-4,3)/5; the vehicle placed 1 m ahead of
    and 2 m right of the point w = 5 (which is (4,6)) is at (3, 8): x_e = 1, y_e = 2."""
    x_k, y_k, alpha, x_e, y_e = errors_at(parse_path("line(1, 2, 4, 6)"), 5.0, 3.0, 8.0)
    assert (x_k, y_k) == pytest.approx((4.0, 6.0), abs=1e-14)
    assert alpha == pytest.approx(math.atan2(4.0, 3.0), abs=1e-15)
    assert (x_e, y_e) == pytest.approx((1.0, 2.0), abs=1e-14)
    # Behind the start (w < 0) the line continues.
    behind = parse_path("line(1, 2, 4, 6)").evaluate(-5.0)
    assert (behind.x_k, behind.y_k) == pytest.approx((-2.0, -2.0), abs=1e-14)


@pytest.mark.parametrize("w, point, alpha", [
    (5.0, (5.0, 0.0), 0.0),
    (math.nextafter(10.0, 0.0), (10.0, 0.0), 0.0),  # just before the corner: first segment
    (10.0, (10.0, 0.0), math.pi / 2),                # at the corner: second segment already
    (15.0, (10.0, 5.0), math.pi / 2),
    (20.0, (10.0, 10.0), math.pi / 2),               # last waypoint: last segment
    (25.0, (10.0, 15.0), math.pi / 2),               # beyond it: the last segment extended
    (-3.0, (-3.0, 0.0), 0.0),                        # before the first: first segment extended
])
def test_waypoint_switching_rule(w, point, alpha):
    path = parse_path("waypoints((0,0), (10,0), (10,10))")
    at = path.evaluate(w)
    assert (at.x_k, at.y_k) == pytest.approx(point, abs=1e-12)
    assert math.atan2(at.dy_k, at.dx_k) == pytest.approx(alpha, abs=1e-15)
    assert math.hypot(at.dx_k, at.dy_k) == pytest.approx(1.0, abs=1e-15)  # w is arc length
    assert at.dalpha_dw == 0.0


def test_waypoint_arc_length_over_several_segments():
    path = parse_path("waypoints((0,0), (3,4), (3,-1), (-5,-1))")  # lengths 5, 5, 8
    assert path.total_length == 18.0
    for w, point in ((7.5, (3.0, 1.5)), (14.0, (-1.0, -1.0)), (20.0, (-7.0, -1.0))):
        at = path.evaluate(w)
        assert (at.x_k, at.y_k) == pytest.approx(point, abs=1e-14)


def test_lemniscate_hand_computed_points():
    path = parse_path("lemniscate(cx=2, cy=1, a=10)")
    centre = path.evaluate(0.0)  # heading north-east
    assert (centre.x_k, centre.y_k) == (2.0, 1.0)
    assert math.atan2(centre.dy_k, centre.dx_k) == pytest.approx(math.pi / 4, abs=1e-15)
    tip = path.evaluate(math.pi / 2)  # (cx + a, cy), heading -y
    assert (tip.x_k, tip.y_k) == pytest.approx((12.0, 1.0), abs=1e-14)
    assert math.atan2(tip.dy_k, tip.dx_k) == pytest.approx(-math.pi / 2, abs=1e-14)
    # y_k = cy + (a/2) sin 2w peaks at w = pi/4 with a/2 = 5.
    assert path.evaluate(math.pi / 4).y_k == pytest.approx(6.0, abs=1e-14)
    # Closed with period 2 pi.
    later, now = path.evaluate(1.234 + 2 * math.pi), path.evaluate(1.234)
    assert (later.x_k, later.y_k) == pytest.approx((now.x_k, now.y_k), abs=1e-12)


@pytest.mark.parametrize("text", ALL_PATHS)
def test_derivatives_and_alpha_rate_agree_with_finite_differences(text):
    """x_k', y_k' against central differences of the point; dalpha/dw against central
    differences of the unwrapped alpha = atan2(y_k', x_k') (away from waypoint corners)."""
    path = parse_path(text)
    step = 1e-6
    for w in np.linspace(-3.0, 40.0, 173):
        if text.startswith("waypoints") and min(abs(w - s) for s in (0.0, 10.0, 20.0, 38.0)) < 1e-3:
            continue
        at = path.evaluate(w)
        ahead, behind = path.evaluate(w + step), path.evaluate(w - step)
        assert (ahead.x_k - behind.x_k) / (2 * step) == pytest.approx(at.dx_k, abs=1e-6)
        assert (ahead.y_k - behind.y_k) / (2 * step) == pytest.approx(at.dy_k, abs=1e-6)
        alpha_change = laws.wrap_to_pi(math.atan2(ahead.dy_k, ahead.dx_k)
                                       - math.atan2(behind.dy_k, behind.dx_k))
        assert alpha_change / (2 * step) == pytest.approx(at.dalpha_dw, abs=1e-5)


def test_lemniscate_has_varying_signed_curvature():
    path = parse_path("lemniscate()")
    rates = [path.evaluate(w).dalpha_dw for w in np.linspace(0.0, 2 * math.pi, 400)]
    assert min(rates) < -0.5 and max(rates) > 0.5  # turns both ways: a figure eight


@pytest.mark.parametrize("text", [
    "circle()", "circle(0, 0, 10, cw)", "  circle ( R = 10.5 , dir = ccw )  ", "circle(cx=-1e1, cy=.5)",
    "line(0, 0, 1, 1)", "line(x1=1, y1=0, x0=0, y0=0)", "waypoints((0,0),(10,0),(10,10))",
    "lemniscate()", "lemniscate(1, 2, a=5)"])
def test_valid_path_texts_parse(text):
    path = parse_path(text)
    assert all(math.isfinite(value) for value in path.evaluate(0.3))


@pytest.mark.parametrize("text, reason", [
    ("circel(R=10)", "unknown path type 'circel' (expected circle, line, waypoints, lemniscate)"),
    ("", "empty"),
    ("   ", "empty"),
    ("circle", "unexpected end"),
    ("circle(R=10", "unexpected end"),
    ("circle R=10", "expected '('"),
    ("circle(R=10) extra", "unexpected text after ')'"),
    ("circle(R=10);", "unexpected character ';'"),
    ("circle(R=-1)", "R = -1.0: must be > 0"),
    ("circle(R=0)", "R = 0.0: must be > 0"),
    ("circle(r=10)", "unknown argument 'r' for circle"),
    ("circle(cx=1, cx=2)", "'cx' given twice"),
    ("circle(1, cx=2)", "'cx' given twice"),
    ("circle(R=10, 5)", "positional argument after keyword"),
    ("circle(1, 2, 3, ccw, 5)", "at most 4 arguments"),
    ("circle(dir=up)", "dir = 'up': must be ccw or cw"),
    ("circle(R=ten)", "R = 'ten': must be a number"),
    ("circle(R=1e999)", "not finite"),
    ("circle(R=(1,2))", "must be a number"),
    ("line(0, 0, 1)", "missing argument 'y1' for line"),
    ("line(0, 0, 0, 0)", "must differ"),
    ("waypoints((0,0))", "at least two points, got 1"),
    ("waypoints()", "at least two points, got 0"),
    ("waypoints((0,0), (0,0), (1,1))", "waypoints 0 and 1 are the same point"),
    ("waypoints((0,0), (1,1), (1,1))", "waypoints 1 and 2 are the same point"),
    ("waypoints((0,0), 5)", "waypoint 1 = 5.0: must be a point"),
    ("waypoints(a=(0,0))", "not keyword argument 'a'"),
    ("waypoints((0,0), (1,))", "expected a number"),
    ("lemniscate(a=0)", "a = 0.0: must be > 0"),
])
def test_bad_path_texts_raise_value_error_naming_path_and_text(text, reason):
    with pytest.raises(ValueError) as caught:
        parse_path(text)
    message = str(caught.value)
    assert message.startswith(f"parameter path = {text!r}: ")
    assert reason in message


def test_non_string_path_is_refused():
    with pytest.raises(ValueError, match=r"parameter path = 5: must be a string"):
        parse_path(5)
