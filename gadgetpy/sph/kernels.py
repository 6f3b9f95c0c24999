"""SPH kernels in 3D, written in GADGET's convention: ``h`` is the support radius, W(r, h) = 0 for
r >= h, q = r / h.

    cubic spline  (Monaghan & Lattanzio 1985; GADGET-2/4 CUBIC_SPLINE_KERNEL)
        W = 8 / (pi h^3) * [1 - 6 q^2 + 6 q^3 (q < 1/2) | 2 (1 - q)^3 (1/2 <= q < 1)]
    quintic spline (M6; Morris 1996), with s = 3 q:
        W = 27 / (120 pi h^3) * [(3 - s)^5 - 6 (2 - s)_+^5 + 15 (1 - s)_+^5]
    Wendland C2, C4, C6 (Wendland 1995; Dehnen & Aly 2012, Table 1; GADGET-4 WENDLAND_C*_KERNEL)
        C2: 21 / (2 pi h^3)     (1 - q)^4 (1 + 4 q)
        C4: 495 / (32 pi h^3)   (1 - q)^6 (1 + 6 q + 35/3 q^2)
        C6: 1365 / (64 pi h^3)  (1 - q)^8 (1 + 8 q + 25 q^2 + 32 q^3)

Every function here is numba-inlinable scalar code selected by an integer kernel id, so the
interaction loops compile once for all kernels. ``w_dw(kid, q)`` returns the dimensionless
w(q) and dw/dq; W = w / h^3 and dW/dr = dw/dq / h^4.

Wendland kernels carry the Dehnen & Aly (2012, eq. 18) self-contribution correction: the
density estimate is lowered by eps(N) m_i W(0, h_i), with eps = a (N / 100)^(-b) and
(a, b) = (0.0294, 0.977), (0.01342, 1.579), (0.0116, 2.236) for C2, C4, C6.
"""
import math

import numpy as np
from numba import njit

CUBIC, QUINTIC, WENDLAND_C2, WENDLAND_C4, WENDLAND_C6 = 0, 1, 2, 3, 4

NAMES = {CUBIC: "cubic spline", QUINTIC: "quintic spline", WENDLAND_C2: "Wendland C2",
         WENDLAND_C4: "Wendland C4", WENDLAND_C6: "Wendland C6"}
BY_NAME = {"cubic": CUBIC, "cubic_spline": CUBIC, "quintic": QUINTIC, "quintic_spline": QUINTIC,
           "wendland_c2": WENDLAND_C2, "c2": WENDLAND_C2, "wendland_c4": WENDLAND_C4, "c4": WENDLAND_C4,
           "wendland_c6": WENDLAND_C6, "c6": WENDLAND_C6}
# Default DesNumNgb per kernel (GADGET-4 examples use 64 for the cubic spline; Dehnen & Aly 2012
# sec. 5 recommend ~100 / 200 / 300 neighbours for C2 / C4 / C6; M6 is usually run with ~128).
DEFAULT_NGB = {CUBIC: 64, QUINTIC: 128, WENDLAND_C2: 100, WENDLAND_C4: 200, WENDLAND_C6: 300}

_NORM = np.array([8.0 / math.pi, 27.0 / (120.0 * math.pi), 21.0 / (2.0 * math.pi), 495.0 / (32.0 * math.pi),
                  1365.0 / (64.0 * math.pi)])
_BIAS_A = np.array([0.0, 0.0, 0.0294, 0.01342, 0.0116])
_BIAS_B = np.array([0.0, 0.0, 0.977, 1.579, 2.236])


@njit(cache=True, inline="always")
def w_dw(kid, q):
    """Dimensionless kernel w(q) and dw/dq for q >= 0 (zero for q >= 1). Branch-light: the
    pieces are selected by 0/1 factors and clamps rather than by data-dependent branches."""
    t = max(1.0 - q, 0.0)
    if kid == 0:
        inner = 1.0 if q < 0.5 else 0.0
        w = 2.5464790894703255 * (inner * (1.0 - 6.0 * q * q + 6.0 * q * q * q) + (1.0 - inner) * 2.0 * t * t * t)
        dw = 2.5464790894703255 * (inner * (-12.0 * q + 18.0 * q * q) - (1.0 - inner) * 6.0 * t * t)
        return w, dw
    elif kid == 1:
        s = 3.0 * q
        a = max(3.0 - s, 0.0)
        b = max(2.0 - s, 0.0)
        c = max(1.0 - s, 0.0)
        a2 = a * a
        b2 = b * b
        c2 = c * c
        nrm = 0.0716197243913529
        w = nrm * (a2 * a2 * a - 6.0 * b2 * b2 * b + 15.0 * c2 * c2 * c)
        dw = -3.0 * 5.0 * nrm * (a2 * a2 - 6.0 * b2 * b2 + 15.0 * c2 * c2)
        return w, dw
    elif kid == 2:
        t3 = t * t * t
        nrm = 3.3422538049298023
        w = nrm * t3 * t * (1.0 + 4.0 * q)
        dw = nrm * (-20.0 * q * t3)
        return w, dw
    elif kid == 3:
        t2 = t * t
        t5 = t2 * t2 * t
        nrm = 4.923856051905513
        w = nrm * t5 * t * (1.0 + 6.0 * q + 35.0 / 3.0 * q * q)
        dw = nrm * (-56.0 / 3.0 * q * (1.0 + 5.0 * q) * t5)
        return w, dw
    else:
        t2 = t * t
        t4 = t2 * t2
        t7 = t4 * t2 * t
        nrm = 6.78895304126366
        w = nrm * t7 * t * (1.0 + 8.0 * q + 25.0 * q * q + 32.0 * q * q * q)
        dw = nrm * (-22.0 * q * (1.0 + 7.0 * q + 16.0 * q * q) * t7)
        return w, dw


@njit(cache=True)
def kernel_values(kid, q):
    """w(q), dw/dq for an array of q (for tests and plots)."""
    w = np.empty(q.size)
    dw = np.empty(q.size)
    for i in range(q.size):
        w[i], dw[i] = w_dw(kid, q[i])
    return w, dw


def kernel_id(name):
    key = name.strip().lower().replace(" ", "_").replace("-", "_")
    if key not in BY_NAME:
        raise KeyError(name)
    return BY_NAME[key]


def self_bias(kid, nngb):
    """Dehnen & Aly (2012) eq. 18 self-contribution fraction eps(N) (0 for the splines)."""
    if _BIAS_A[kid] == 0.0:
        return 0.0
    return float(_BIAS_A[kid] * (nngb / 100.0) ** (-_BIAS_B[kid]))


def norm(kid):
    return float(_NORM[kid])
