"""GADGET's cubic-spline softening of the Newtonian force and potential.

The softened potential of a point mass is that of the cubic-spline (Monaghan & Lattanzio 1985)
mass distribution with support radius ``h`` (Springel, Yoshida & White 2001, eq. 71-72;
Springel 2005, GADGET-2 paper, eq. 4). ``h = 2.8 epsilon`` where ``epsilon`` is the
Plummer-equivalent softening (the spline potential at r = 0 equals the Plummer potential
-G m / epsilon). Beyond ``h`` the force is exactly Newtonian. Between two particles with different
softenings the larger support is used, ``h = max(h_i, h_j)``, as in GADGET.
"""
import numpy as np
from numba import njit

#: spline support radius in units of the Plummer-equivalent softening
SPLINE_FACTOR = 2.8


@njit(cache=True, inline="always")
def spline_kernel(r, h):
    """Force factor ``g`` and potential factor ``w`` of the spline-softened interaction.

    For a source of mass m at separation vector dx (target - source) and distance r:
    acceleration = -G m g dx, potential = G m w. For r >= h, g = 1/r^3 and w = -1/r.
    Requires h > 0 when r < h (r = 0 is allowed and gives g finite, w = -2.8 / epsilon).
    """
    if r >= h:
        rinv = 1.0 / r
        return rinv * rinv * rinv, -rinv
    hinv = 1.0 / h
    u = r * hinv
    h3inv = hinv * hinv * hinv
    u2 = u * u
    if u < 0.5:
        g = h3inv * (10.666666666666666 + u2 * (32.0 * u - 38.4))
        w = hinv * (-2.8 + u2 * (5.333333333333333 + u2 * (6.4 * u - 9.6)))
    else:
        g = h3inv * (21.333333333333333 - 48.0 * u + 38.4 * u2 - 10.666666666666666 * u2 * u
                     - 0.06666666666666667 / (u2 * u))
        w = hinv * (-3.2 + 0.06666666666666667 / u
                    + u2 * (10.666666666666666 + u * (-16.0 + u * (9.6 - 2.1333333333333333 * u))))
    return g, w


def support_radius(softening):
    """Spline support h = 2.8 epsilon for Plummer-equivalent softening epsilon (array or scalar)."""
    return SPLINE_FACTOR * np.asarray(softening, dtype=np.float64)
