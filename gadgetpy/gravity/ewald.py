"""Ewald correction for periodic boxes, tabulated and interpolated as in GADGET-2.

The periodic force on a target at displacement x from a unit point mass is the Ewald sum
(Hernquist, Bouchet & Suto 1991, eq. 2.8-2.9; GADGET-2 paper, Springel 2005, sect. 3.2):

    phi(x) = - sum_n erfc(alpha |x - n|) / |x - n|
             - (4 pi / V) sum_{k != 0} exp(-k^2 / (4 alpha^2)) / k^2 cos(k.x) + pi / (alpha^2 V)

with lattice vectors n = (i Lx, j Ly, k Lz) and wave vectors k = 2 pi (i/Lx, j/Ly, k/Lz), so
boxes stretched along any axis are handled (V = Lx Ly Lz). The *correction* is the difference
between the Ewald force/potential and the Newtonian one of the nearest image,
a_corr = a_ewald(x) + x/|x|^3 and psi(x) = phi(x) + 1/|x|. It is smooth, odd in each coordinate
for the force component along that coordinate and even otherwise, so, like GADGET-2, it is
tabulated on a grid over one octant, 0 <= x_k <= L_k / 2, and trilinearly interpolated; the
signs of the displacement restore the other octants. psi(0) is the potential a particle feels
from its own periodic images (-2.8372975 / L for a cube).
"""
import math

import numpy as np
from numba import njit, prange

#: table cells per axis over half a box (as GADGET-2; setup ~1 s per box on 2 cores, cached in
#: memory; trilinear interpolation errors ~1e-4 of the force, see tests/gravity)
EWALD_CELLS = 64

_CACHE = {}


@njit(cache=True)
def _correction_point(x, y, z, L, alpha, nreal, nk, kmax2, rcut2):
    """Ewald correction (ax, ay, az, psi) at displacement (x, y, z) from a unit mass, G = 1."""
    lx, ly, lz = L[0], L[1], L[2]
    vol = lx * ly * lz
    ax = 0.0
    ay = 0.0
    az = 0.0
    pot = math.pi / (alpha * alpha * vol)
    twoa_sqrtpi = 2.0 * alpha / math.sqrt(math.pi)
    for i in range(-nreal[0], nreal[0] + 1):
        for j in range(-nreal[1], nreal[1] + 1):
            for k in range(-nreal[2], nreal[2] + 1):
                dx = x - i * lx
                dy = y - j * ly
                dz = z - k * lz
                r2 = dx * dx + dy * dy + dz * dz
                if r2 > rcut2:
                    continue
                if i == 0 and j == 0 and k == 0:
                    # the nearest image minus its Newtonian part: erf instead of -erfc
                    if r2 == 0.0:
                        pot += twoa_sqrtpi
                        continue
                    r = math.sqrt(r2)
                    ar = alpha * r
                    pot += math.erf(ar) / r
                    f = (math.erf(ar) - twoa_sqrtpi * r * math.exp(-ar * ar)) / (r2 * r)
                    ax += f * dx
                    ay += f * dy
                    az += f * dz
                else:
                    r = math.sqrt(r2)
                    ar = alpha * r
                    pot -= math.erfc(ar) / r
                    f = (math.erfc(ar) + twoa_sqrtpi * r * math.exp(-ar * ar)) / (r2 * r)
                    ax -= f * dx
                    ay -= f * dy
                    az -= f * dz
    # Fourier part: k and -k together (factor 2), half space i > 0 or (i = 0, j > 0) or ...
    for i in range(0, nk[0] + 1):
        for j in range(-nk[1], nk[1] + 1):
            for k in range(-nk[2], nk[2] + 1):
                if i == 0 and (j < 0 or (j == 0 and k <= 0)):
                    continue
                kx = 2.0 * math.pi * i / lx
                ky = 2.0 * math.pi * j / ly
                kz = 2.0 * math.pi * k / lz
                k2 = kx * kx + ky * ky + kz * kz
                if k2 > kmax2:
                    continue
                c = 2.0 * 4.0 * math.pi / vol * math.exp(-k2 / (4.0 * alpha * alpha)) / k2
                kr = kx * x + ky * y + kz * z
                pot -= c * math.cos(kr)
                s = c * math.sin(kr)
                ax -= s * kx
                ay -= s * ky
                az -= s * kz
    return ax, ay, az, pot


def _sum_limits(L):
    L = np.asarray(L, dtype=np.float64)
    alpha = 2.0 / L.min()
    rcut = 5.6 / alpha  # erfc(5.6) ~ 1e-15
    kmax = 2.0 * alpha * 5.6  # exp(-kmax^2 / 4 alpha^2) ~ 2e-14
    nreal = np.ceil(rcut / L + 0.5).astype(np.int64)
    nk = np.ceil(kmax * L / (2.0 * np.pi)).astype(np.int64)
    return alpha, nreal, nk, kmax * kmax, (rcut + 0.5 * np.sqrt((L * L).sum())) ** 2


def correction(dx, L):
    """Exact (summed, not tabulated) Ewald correction at displacements dx (M,3): (M,4) array."""
    L = np.asarray(L, dtype=np.float64)
    alpha, nreal, nk, kmax2, rcut2 = _sum_limits(L)
    dx = np.atleast_2d(np.asarray(dx, dtype=np.float64))
    out = np.empty((len(dx), 4))
    for m in range(len(dx)):
        out[m] = _correction_point(dx[m, 0], dx[m, 1], dx[m, 2], L, alpha, nreal, nk, kmax2, rcut2)
    return out


@njit(parallel=True, cache=True)
def _build_table(L, en, alpha, nreal, nk, kmax2, rcut2):
    n1 = en + 1
    table = np.empty((n1, n1, n1, 4))
    for flat in prange(n1 * n1 * n1):
        i = flat // (n1 * n1)
        j = (flat // n1) % n1
        k = flat % n1
        x = 0.5 * L[0] * i / en
        y = 0.5 * L[1] * j / en
        z = 0.5 * L[2] * k / en
        ax, ay, az, pot = _correction_point(x, y, z, L, alpha, nreal, nk, kmax2, rcut2)
        table[i, j, k, 0] = ax
        table[i, j, k, 1] = ay
        table[i, j, k, 2] = az
        table[i, j, k, 3] = pot
    # exact symmetry: a component vanishes on its own zero plane (the table is odd there)
    table[0, :, :, 0] = 0.0
    table[:, 0, :, 1] = 0.0
    table[:, :, 0, 2] = 0.0
    return table


def table(boxsize, cells=EWALD_CELLS):
    """The correction table for box lengths ``boxsize`` (3,), computed once per box and cached."""
    L = np.asarray(boxsize, dtype=np.float64).reshape(3)
    key = (tuple(L.tolist()), cells)
    if key not in _CACHE:
        alpha, nreal, nk, kmax2, rcut2 = _sum_limits(L)
        _CACHE[key] = _build_table(L, cells, alpha, nreal, nk, kmax2, rcut2)
    return _CACHE[key]


@njit(cache=True, inline="always")
def interpolate(dx, dy, dz, table, halfinv, en):
    """Trilinear interpolation of the correction at a nearest-image displacement (|dx_k| <= L_k/2).

    Returns (ax, ay, az, psi) for a unit mass and G = 1. ``halfinv`` = 2 / L (3,)."""
    sx = 1.0
    sy = 1.0
    sz = 1.0
    if dx < 0.0:
        dx = -dx
        sx = -1.0
    if dy < 0.0:
        dy = -dy
        sy = -1.0
    if dz < 0.0:
        dz = -dz
        sz = -1.0
    u = dx * halfinv[0] * en
    v = dy * halfinv[1] * en
    w = dz * halfinv[2] * en
    i = min(int(u), en - 1)
    j = min(int(v), en - 1)
    k = min(int(w), en - 1)
    u -= i
    v -= j
    w -= k
    res0 = 0.0
    res1 = 0.0
    res2 = 0.0
    res3 = 0.0
    for c in range(8):
        di = c >> 2
        dj = (c >> 1) & 1
        dk = c & 1
        wt = (u if di else 1.0 - u) * (v if dj else 1.0 - v) * (w if dk else 1.0 - w)
        res0 += wt * table[i + di, j + dj, k + dk, 0]
        res1 += wt * table[i + di, j + dj, k + dk, 1]
        res2 += wt * table[i + di, j + dj, k + dk, 2]
        res3 += wt * table[i + di, j + dj, k + dk, 3]
    return sx * res0, sy * res1, sz * res2, res3
