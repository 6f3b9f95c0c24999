"""Direct summation (O(N M), numba): the reference the tree is tested and benchmarked against.

Same spline softening (max(h_i, h_j)) and, for periodic boxes, the same nearest image plus
tabulated Ewald correction as the tree walk, so tree-vs-direct differences are the tree's
multipole and opening errors alone.
"""
import math

import numpy as np
from numba import njit, prange

from gadgetpy.gravity.ewald import interpolate
from gadgetpy.gravity.softening import spline_kernel


@njit(parallel=True, cache=True)
def direct_sum(targets, pos, mass, hsoft, G, periodic, L, ewtable, ewen, psi0):
    """Accelerations and potentials at particles ``targets`` (indices into pos) from all
    particles. Returns acc (M,3), pot (M,), nbad (coincident pairs at zero softening)."""
    m_ = targets.shape[0]
    n = pos.shape[0]
    acc = np.zeros((m_, 3))
    pot = np.zeros(m_)
    bad = np.zeros(m_, dtype=np.int64)
    half = 0.5 * L
    halfinv = 2.0 / L
    for a in prange(m_):
        t = targets[a]
        xi = pos[t, 0]
        yi = pos[t, 1]
        zi = pos[t, 2]
        hi = hsoft[t]
        ax = 0.0
        ay = 0.0
        az = 0.0
        ph = 0.0
        for j in range(n):
            dx = xi - pos[j, 0]
            dy = yi - pos[j, 1]
            dz = zi - pos[j, 2]
            if periodic:
                dx = dx - L[0] if dx > half[0] else (dx + L[0] if dx < -half[0] else dx)
                dy = dy - L[1] if dy > half[1] else (dy + L[1] if dy < -half[1] else dy)
                dz = dz - L[2] if dz > half[2] else (dz + L[2] if dz < -half[2] else dz)
            r2 = dx * dx + dy * dy + dz * dz
            h = max(hi, hsoft[j])
            mj = mass[j]
            if r2 == 0.0:
                if j == t:
                    continue
                if h == 0.0:
                    bad[a] += 1
                    continue
            gk, wk = spline_kernel(math.sqrt(r2), h)
            ax -= mj * gk * dx
            ay -= mj * gk * dy
            az -= mj * gk * dz
            ph += mj * wk
            if periodic:
                cx, cy, cz, cp = interpolate(dx, dy, dz, ewtable, halfinv, ewen)
                ax += mj * cx
                ay += mj * cy
                az += mj * cz
                ph += mj * cp
        if periodic:
            ph += mass[t] * psi0
        acc[a, 0] = G * ax
        acc[a, 1] = G * ay
        acc[a, 2] = G * az
        pot[a] = G * ph
    return acc, pot, bad.sum()
