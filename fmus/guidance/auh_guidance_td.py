"""Han's nonlinear tracking differentiator (TD) and the saturation of the IELOS guidance law.

Sources:
- Han, J. (2009), "From PID to active disturbance rejection control", IEEE Trans. Industrial
  Electronics 56(3), 900-906: the time-optimal synthesis function ``fhan`` and the discrete TD.
- The paper (Li et al., IELOS), eqs. (9)-(10) for the TD and eq. (12) for the saturation, with
  the two misprints of eq. (10) corrected as fmus/guidance/README.md records (correction 2):
  the output line is -r (a/d) fsg(a, d) - r sign(a) (1 - fsg(a, d)) (the paper prints a/b), and
  a2 = a0 + sign(y) (a1 - d) / 2 (the paper divides the whole sum by 2).

Naming: the paper's ``h`` in fhan is Han's *filter factor* h0; the integration step of the
discrete update is a separate quantity ``dt``.

Standard library only (``math``).
"""
import math


def sign(x):
    """Unit sign function: +1 for x > 0, -1 for x < 0, 0 for x = 0 (the ``sign`` of eq. 10)."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0


def fsg(x, d):
    """Han's switching function, paper eq. (10) / Han 2009:

        fsg(x, d) = (sign(x + d) - sign(x - d)) / 2

    It is 1 for |x| < d, 0 for |x| > d and 1/2 exactly at |x| = d (d > 0).
    """
    return (sign(x + d) - sign(x - d)) * 0.5


def fhan(x1, x2, r, h0):
    """Han's time-optimal synthesis function (paper eq. 10, with correction 2 of
    fmus/guidance/README.md).

        d  = r h0^2
        a0 = h0 x2
        y  = x1 + a0
        a1 = sqrt(d (d + 8 |y|))
        a2 = a0 + sign(y) (a1 - d) / 2
        a  = (a0 + y) fsg(y, d) + a2 (1 - fsg(y, d))
        fhan = -r (a / d) fsg(a, d) - r sign(a) (1 - fsg(a, d))

    x1 is the tracking error (TD state v1 minus the signal tracked), x2 its rate (v2),
    r > 0 the speed factor [signal units / s^2], h0 > 0 the filter factor [s].
    Returns the acceleration command, bounded by |fhan| <= r.
    """
    d = r * h0 * h0
    a0 = h0 * x2
    y = x1 + a0
    a1 = math.sqrt(d * (d + 8.0 * abs(y)))
    a2 = a0 + sign(y) * (a1 - d) * 0.5
    fsg_y = fsg(y, d)
    a = (a0 + y) * fsg_y + a2 * (1.0 - fsg_y)
    fsg_a = fsg(a, d)
    return -r * (a / d) * fsg_a - r * sign(a) * (1.0 - fsg_a)


def td_update(v1, v2, signal, r, h0, dt):
    """One explicit step of Han's discrete tracking differentiator (paper eq. 9, Han 2009):

        fh = fhan(v1 - signal, v2, r, h0)
        v1(k+1) = v1(k) + dt v2(k)
        v2(k+1) = v2(k) + dt fh

    The update is simultaneous (both right-hand sides use the values at step k). v1 tracks
    ``signal``, v2 is its derivative estimate. Returns (v1, v2) after dt seconds.
    """
    fh = fhan(v1 - signal, v2, r, h0)
    return v1 + dt * v2, v2 + dt * fh


def sat(x, limit):
    """Anti-saturation of the sideslip estimate, paper eq. (12) (Chen 2022):

        sat(x) = limit sign(x)   if |x| >= limit
                 x               if |x| <  limit

    ``limit`` > 0 is beta_m (pi rad in the paper).
    """
    if x >= limit:
        return limit
    if x <= -limit:
        return -limit
    return x
