"""Desired paths (x_k(w), y_k(w)) of the guidance, built from the string parameter ``path``.

Grammar (whitespace is ignored; names are case-sensitive)::

    path     := TYPE "(" [ args ] ")"
    args     := arg { "," arg }            positional arguments first, then keyword arguments
    arg      := value | NAME "=" value
    value    := NUMBER | NAME | point      NAME values: only cw / ccw (circle direction)
    point    := "(" NUMBER "," NUMBER ")"
    NUMBER   := decimal literal with optional sign and exponent, e.g. 10, -2.5, 1e3

Path types (positional order = the order listed; every argument in metres unless stated):

- ``circle(cx=0, cy=0, R=10, dir=ccw)``: path variable w = polar angle [rad].
  ccw: x_k = cx + R cos w, y_k = cy + R sin w (paper eq. 32, centred at (cx, cy));
  cw:  x_k = cx + R cos w, y_k = cy - R sin w. R > 0.
- ``line(x0, y0, x1, y1)`` (all four required): the infinite straight line through (x0, y0)
  towards (x1, y1); w = arc length from (x0, y0) [m], negative behind it.
- ``waypoints((x0, y0), (x1, y1), ...)``: at least two points, no two consecutive equal;
  piecewise straight, w = arc length from the first waypoint [m]. Switching rule: segment i
  (from waypoint i to i+1) is used for s_i <= w < s_{i+1}, s_i the arc length at waypoint i,
  so the segment changes as soon as w reaches the corner. Before the first waypoint (w < 0)
  the first segment is extended backwards; after the last waypoint the last segment is
  extended indefinitely (the vehicle continues straight on).
- ``lemniscate(cx=0, cy=0, a=10)``: lemniscate of Gerono, a figure eight through its centre
  (cx, cy), x_k = cx + a sin w, y_k = cy + a sin w cos w, w [rad], period 2 pi, |x_k - cx| <= a,
  |y_k - cy| <= a/2; it starts at the centre heading north-east (alpha = pi/4). a > 0.
  Its speed |p'| = a sqrt(cos^2 w + cos^2 2w) never vanishes (cos w = 0 gives cos 2w = -1).

Every path object has ``evaluate(w) -> PathPoint(x_k, y_k, dx_k, dy_k, dalpha_dw)`` with
dx_k = x_k'(w), dy_k = y_k'(w) and dalpha_dw = (x_k' y_k'' - y_k' x_k'') / (x_k'^2 + y_k'^2),
the rate of the path-tangential angle alpha = atan2(y_k', x_k') along w (signed curvature times
|p'|), so that alpha_dot = w_dot * dalpha_dw.

Any error raises ValueError "parameter path = '<text>': <reason>".
"""
import bisect
import math
import re
from typing import NamedTuple

_TOKEN = re.compile(
    r"\s*(?:(?P<number>[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)"
    r"|(?P<name>[A-Za-z_][A-Za-z_0-9]*)|(?P<punct>[(),=]))"
)
PATH_TYPES = ("circle", "line", "waypoints", "lemniscate")


class PathPoint(NamedTuple):
    """A path's point, its first derivatives and the rate of its tangential angle at one w."""

    x_k: float         # north coordinate [m]
    y_k: float         # east coordinate [m]
    dx_k: float        # x_k'(w) [m per unit of w]
    dy_k: float        # y_k'(w) [m per unit of w]
    dalpha_dw: float   # d(alpha)/dw [rad per unit of w]


class CirclePath:
    """Circle of radius R [m] about (cx, cy); w is the polar angle [rad] (paper eq. 32).

    direction +1 (ccw): x_k = cx + R cos w, y_k = cy + R sin w
    direction -1 (cw):  x_k = cx + R cos w, y_k = cy - R sin w
    x_k' = -R sin w, y_k' = direction R cos w, and
    dalpha/dw = (x'y'' - y'x'')/(x'^2 + y'^2) = direction (R^2 / R^2) = direction.
    """

    def __init__(self, cx, cy, radius, direction):
        self.cx, self.cy, self.radius, self.direction = cx, cy, radius, direction

    def evaluate(self, w):
        """Path point, first derivatives and dalpha/dw at path variable w [rad]."""
        radius_cos = self.radius * math.cos(w)
        radius_sin = self.radius * math.sin(w)
        sense = self.direction
        return PathPoint(self.cx + radius_cos, self.cy + sense * radius_sin,
                         -radius_sin, sense * radius_cos, sense)


class LinePath:
    """Infinite straight line through (x0, y0) towards (x1, y1); w = arc length [m] from (x0, y0).

    x_k = x0 + w cos(alpha), y_k = y0 + w sin(alpha), alpha = atan2(y1 - y0, x1 - x0),
    (x_k', y_k') = (cos alpha, sin alpha) (unit speed), dalpha/dw = 0.
    """

    def __init__(self, x0, y0, x1, y1):
        length = math.hypot(x1 - x0, y1 - y0)
        self.x0, self.y0 = x0, y0
        self.ux, self.uy = (x1 - x0) / length, (y1 - y0) / length

    def evaluate(self, w):
        """Path point, first derivatives and dalpha/dw at arc length w [m]."""
        return PathPoint(self.x0 + w * self.ux, self.y0 + w * self.uy, self.ux, self.uy, 0.0)


class WaypointPath:
    """Piecewise straight path through waypoints; w = arc length from the first waypoint [m].

    Segment i (waypoint i to i+1, unit direction t_i, start arc length s_i) is used for
    s_i <= w < s_{i+1}; w < 0 uses the first segment, w >= s_last the last one (extensions).
    On segment i: p_k = P_i + (w - s_i) t_i, p_k' = t_i, dalpha/dw = 0 (alpha jumps at corners).
    """

    def __init__(self, points):
        self.points = tuple(points)
        self.starts = []      # arc length s_i at the start of segment i [m]
        self.directions = []  # unit direction t_i of segment i
        arc_length = 0.0
        for (xa, ya), (xb, yb) in zip(self.points[:-1], self.points[1:]):
            length = math.hypot(xb - xa, yb - ya)
            self.starts.append(arc_length)
            self.directions.append(((xb - xa) / length, (yb - ya) / length))
            arc_length += length
        self.total_length = arc_length
        self.last_segment = len(self.directions) - 1

    def segment_index(self, w):
        """Index of the segment used at arc length w (switching rule in the class docstring)."""
        index = bisect.bisect_right(self.starts, w) - 1
        if index < 0:
            return 0
        return min(index, self.last_segment)

    def evaluate(self, w):
        """Path point, first derivatives and dalpha/dw at arc length w [m]."""
        index = self.segment_index(w)
        x_start, y_start = self.points[index]
        ux, uy = self.directions[index]
        along = w - self.starts[index]
        return PathPoint(x_start + along * ux, y_start + along * uy, ux, uy, 0.0)


class LemniscatePath:
    """Lemniscate of Gerono through (cx, cy), half-width a [m]; w [rad], period 2 pi.

    x_k = cx + a sin w,         y_k = cy + a sin w cos w = cy + (a/2) sin 2w
    x_k' = a cos w,             y_k' = a cos 2w
    x_k'' = -a sin w,           y_k'' = -2 a sin 2w
    dalpha/dw = (x'y'' - y'x'')/(x'^2 + y'^2)
              = (sin w cos 2w - 2 cos w sin 2w) / (cos^2 w + cos^2 2w)
    """

    def __init__(self, cx, cy, a):
        self.cx, self.cy, self.a = cx, cy, a

    def evaluate(self, w):
        """Path point, first derivatives and dalpha/dw at path variable w [rad]."""
        sin_w, cos_w = math.sin(w), math.cos(w)
        sin_2w, cos_2w = 2.0 * sin_w * cos_w, cos_w * cos_w - sin_w * sin_w
        a = self.a
        dalpha_dw = (sin_w * cos_2w - 2.0 * cos_w * sin_2w) / (cos_w * cos_w + cos_2w * cos_2w)
        return PathPoint(self.cx + a * sin_w, self.cy + a * sin_w * cos_w,
                         a * cos_w, a * cos_2w, dalpha_dw)


# ---------------------------------------------------------------- parsing


class _PathError(Exception):
    """Internal: reason why the path text is invalid (wrapped into the ValueError)."""


def _tokenize(text):
    tokens = []
    position = 0
    stripped_end = len(text.rstrip())
    while position < stripped_end:
        match = _TOKEN.match(text, position)
        if match is None:
            bad = text[position:].lstrip()[:1]
            raise _PathError(f"unexpected character {bad!r} at position {position + 1}")
        kind = match.lastgroup
        tokens.append((kind, match.group(kind)))
        position = match.end()
    return tokens


class _Parser:
    """Recursive-descent parser of the grammar in the module docstring."""

    def __init__(self, text):
        self.tokens = _tokenize(text)
        self.index = 0

    def _peek(self):
        return self.tokens[self.index] if self.index < len(self.tokens) else (None, None)

    def _next(self, expected):
        kind, value = self._peek()
        if kind is None:
            raise _PathError(f"unexpected end of text (expected {expected})")
        self.index += 1
        return kind, value

    def _expect_punct(self, symbol):
        kind, value = self._next(repr(symbol))
        if kind != "punct" or value != symbol:
            raise _PathError(f"expected {symbol!r}, found {value!r}")

    def _number(self):
        kind, value = self._next("a number")
        if kind != "number":
            raise _PathError(f"expected a number, found {value!r}")
        number = float(value)
        if not math.isfinite(number):
            raise _PathError(f"number {value} is not finite")
        return number

    def _value(self):
        kind, value = self._peek()
        if kind == "punct" and value == "(":
            self.index += 1
            x = self._number()
            self._expect_punct(",")
            y = self._number()
            self._expect_punct(")")
            return (x, y)
        if kind == "number":
            return self._number()
        if kind == "name":
            self.index += 1
            return value
        if kind is None:
            raise _PathError("unexpected end of text (expected a value)")
        raise _PathError(f"expected a value, found {value!r}")

    def parse(self):
        """Return (type name, positional values, keyword values) of the whole text."""
        kind, type_name = self._next("a path type")
        if kind != "name":
            raise _PathError(f"expected a path type, found {type_name!r}")
        if type_name not in PATH_TYPES:
            raise _PathError(f"unknown path type {type_name!r} (expected {', '.join(PATH_TYPES)})")
        self._expect_punct("(")
        positional, keywords = [], {}
        if self._peek() != ("punct", ")"):
            while True:
                kind, value = self._peek()
                following = self.tokens[self.index + 1] if self.index + 1 < len(self.tokens) else None
                if kind == "name" and following == ("punct", "="):
                    self.index += 2
                    if value in keywords:
                        raise _PathError(f"argument {value!r} given twice")
                    keywords[value] = self._value()
                else:
                    if keywords:
                        raise _PathError("positional argument after keyword argument")
                    positional.append(self._value())
                kind, value = self._next("',' or ')'")
                if (kind, value) == ("punct", ")"):
                    break
                if (kind, value) != ("punct", ","):
                    raise _PathError(f"expected ',' or ')', found {value!r}")
        else:
            self.index += 1
        if self.index != len(self.tokens):
            raise _PathError(f"unexpected text after ')': {self.tokens[self.index][1]!r}")
        return type_name, positional, keywords


def _bind(type_name, names, defaults, positional, keywords):
    """Match positional and keyword values to the argument names of one path type."""
    if len(positional) > len(names):
        raise _PathError(f"{type_name} takes at most {len(names)} arguments ({', '.join(names)}), "
                         f"got {len(positional)}")
    values = dict(zip(names, positional))
    for name, value in keywords.items():
        if name not in names:
            raise _PathError(f"unknown argument {name!r} for {type_name} (expected {', '.join(names)})")
        if name in values:
            raise _PathError(f"argument {name!r} given twice")
        values[name] = value
    for name in names:
        if name not in values:
            if name not in defaults:
                raise _PathError(f"missing argument {name!r} for {type_name}")
            values[name] = defaults[name]
    return values


def _require_number(type_name, name, value):
    if not isinstance(value, float):
        raise _PathError(f"{type_name} argument {name} = {value!r}: must be a number")
    return value


def _build(type_name, positional, keywords):
    if type_name == "circle":
        names = ("cx", "cy", "R", "dir")
        values = _bind(type_name, names, {"cx": 0.0, "cy": 0.0, "R": 10.0, "dir": "ccw"},
                       positional, keywords)
        cx, cy, radius = (_require_number(type_name, n, values[n]) for n in names[:3])
        if radius <= 0.0:
            raise _PathError(f"circle radius R = {radius!r}: must be > 0")
        direction = values["dir"]
        if direction not in ("ccw", "cw"):
            raise _PathError(f"circle dir = {direction!r}: must be ccw or cw")
        return CirclePath(cx, cy, radius, 1.0 if direction == "ccw" else -1.0)
    if type_name == "line":
        names = ("x0", "y0", "x1", "y1")
        values = _bind(type_name, names, {}, positional, keywords)
        x0, y0, x1, y1 = (_require_number(type_name, n, values[n]) for n in names)
        if x0 == x1 and y0 == y1:
            raise _PathError(f"line points (x0, y0) = (x1, y1) = ({x0!r}, {y0!r}): must differ")
        return LinePath(x0, y0, x1, y1)
    if type_name == "waypoints":
        if keywords:
            raise _PathError("waypoints takes only points, e.g. waypoints((0,0), (10,0)), "
                             f"not keyword argument {next(iter(keywords))!r}")
        for index, point in enumerate(positional):
            if not isinstance(point, tuple):
                raise _PathError(f"waypoint {index} = {point!r}: must be a point (x, y)")
        if len(positional) < 2:
            raise _PathError(f"waypoints needs at least two points, got {len(positional)}")
        for index in range(1, len(positional)):
            if positional[index] == positional[index - 1]:
                raise _PathError(f"waypoints {index - 1} and {index} are the same point "
                                 f"{positional[index]!r}")
        return WaypointPath(positional)
    names = ("cx", "cy", "a")  # lemniscate (the type name was checked by the parser)
    values = _bind(type_name, names, {"cx": 0.0, "cy": 0.0, "a": 10.0}, positional, keywords)
    cx, cy, a = (_require_number(type_name, n, values[n]) for n in names)
    if a <= 0.0:
        raise _PathError(f"lemniscate size a = {a!r}: must be > 0")
    return LemniscatePath(cx, cy, a)


def parse_path(text):
    """Build the path object described by ``text`` (grammar in the module docstring).

    Raises ValueError "parameter path = '<text>': <reason>" for text that does not parse, an
    unknown path type, an unknown, repeated or missing argument, a non-positive size, fewer than
    two waypoints or two equal consecutive waypoints.
    """
    if not isinstance(text, str):
        raise ValueError(f"parameter path = {text!r}: must be a string")
    try:
        if not text.strip():
            raise _PathError("empty path description")
        type_name, positional, keywords = _Parser(text).parse()
        return _build(type_name, positional, keywords)
    except _PathError as error:
        raise ValueError(f"parameter path = {text!r}: {error}") from None
