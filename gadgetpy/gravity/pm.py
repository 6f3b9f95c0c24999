"""Particle-mesh long-range force of the TreePM split for periodic boxes (GADGET's PMGRID).

The Newtonian potential of a periodic box is split in Fourier space (Springel 2005, GADGET-2
paper sect. 3.3; GADGET-4 paper sect. 2.4) with the split scale r_s = ASMTH * (cell size):

    phi_long(k) = -4 pi G rho(k) / k^2 * exp(-k^2 r_s^2)            (k != 0)
    phi_short(r) = -G m erfc(r / 2 r_s) / r                          (tree, nearest image)

so the short-range pair force is the Newtonian one times
    f_s(r) = erfc(r / 2 r_s) + r / (sqrt(pi) r_s) exp(-r^2 / 4 r_s^2).

What this module does (one call, all particles):
1. mass assignment by cloud-in-cell (CIC) onto a periodic mesh whose nodes sit at i * h
   (h = cell size; cells are cubic, GADGET-4's convention for stretched boxes: n_k = PMGRID *
   L_k / max(L)); serial numba loop (deterministic; 262k particles take a few ms);
2. real-to-complex FFT (scipy.fft.rfftn, pocketfft; threaded over independent 1D transforms,
   deterministic);
3. multiplication by the Green's function above and deconvolution by the CIC window squared
   (one window for the assignment, one for the interpolation): divide by
   prod_k sinc(k_k h / 2)^4, as GADGET-2's pm_periodic.c does; Nyquist modes are zeroed (their
   split factor is exp(-(pi ASMTH)^2) ~ 2e-7 for ASMTH 1.25);
4. the force by *spectral* differentiation, a_k = -i k phi_k, three inverse FFTs (GADGET uses a
   4-point finite difference of the potential in real space, one inverse FFT; spectral
   differentiation removes the finite-difference error, ~(k h)^4 / 30, at the cost of two more
   inverse FFTs, which is cheap next to the tree at the mesh sizes used here);
5. CIC interpolation of the three force meshes (and the potential mesh) at the particles,
   parallel over particles (a gather: deterministic for any thread count).

Potential conventions (so that TreePM potentials equal the tree+Ewald ones, which follow the
Ewald sum: a unit mass plus its images has zero mean potential over the box, and a particle
feels its own images, m psi(0)): the mesh has no k = 0 mode; the short-range kernel has
integral -4 pi r_s^2 over space, so the long-range part gets the constant + 4 pi G r_s^2 M / V
(M the total mass, V the volume); and the mesh includes each particle's own long-range
potential, which at zero separation is psi(0) - 1 / (sqrt(pi) r_s) instead of psi(0), so
+ G m_i / (sqrt(pi) r_s) is added. (The mesh's own self-potential and self-force depend
slightly on where a particle sits in its cell: CIC aliasing.)
"""
import math

import numpy as np
from numba import njit, prange

from gadgetpy.errors import ParameterError

#: default split scale in mesh cells and short-range cut-off in units of r_s (GADGET's)
ASMTH_DEFAULT = 1.25
RCUT_DEFAULT = 4.5


def mesh_shape(boxsize, pmgrid):
    """Mesh cells per axis for box lengths ``boxsize`` (3,) and PMGRID cells along the longest
    side; the cells are cubes, so every side must hold a whole number of them."""
    L = np.asarray(boxsize, dtype=np.float64).reshape(3)
    pmgrid = int(pmgrid)
    if pmgrid < 2:
        raise ParameterError(f"PMGRID must be >= 2 (0 switches TreePM off), got {pmgrid}")
    h = L.max() / pmgrid
    nk = L / h
    shape = np.rint(nk).astype(np.int64)
    if np.any(np.abs(nk - shape) > 1e-9 * nk) or np.any(shape < 2):
        raise ParameterError(
            f"PMGRID = {pmgrid}: the box sides {L.tolist()} do not hold whole numbers of cubic mesh "
            f"cells of side max(L) / PMGRID = {h:g} (stretched boxes need PMGRID divisible by "
            "2^LONG_*_BITS)")
    return tuple(int(s) for s in shape), h


def split_scale(boxsize, pmgrid, asmth=ASMTH_DEFAULT):
    """r_s = ASMTH * cell size (GADGET's Asmth: split scale in mesh cells)."""
    _, h = mesh_shape(boxsize, pmgrid)
    return float(asmth) * h


def check_split(boxsize, pmgrid, asmth, rcut):
    """ParameterError unless the short-range sphere fits in the box (nearest image only):
    RCUT * r_s must be below half the shortest side."""
    L = np.asarray(boxsize, dtype=np.float64).reshape(3)
    if not asmth > 0.0 or not rcut > 0.0:
        raise ParameterError(f"ASMTH and RCUT must be > 0, got {asmth}, {rcut}")
    rs = split_scale(L, pmgrid, asmth)
    if rcut * rs >= 0.5 * L.min():
        raise ParameterError(
            f"TreePM: the short-range cut-off RCUT * ASMTH * max(L) / PMGRID = {rcut * rs:g} reaches "
            f"half the shortest box side ({0.5 * L.min():g}): raise PMGRID (to > "
            f"{2 * rcut * asmth * L.max() / L.min():.0f}) or lower ASMTH / RCUT")
    return rs


@njit(cache=True)
def _cic_weights(x, inv_h, n):
    u = x * inv_h
    i = int(math.floor(u))
    f = u - i
    i = i % n
    if i < 0:
        i += n
    j = i + 1
    if j == n:
        j = 0
    return i, j, f


@njit(cache=True)
def cic_assign(pos, mass, inv_h, n0, n1, n2):
    """Mass per mesh node (CIC, nodes at i h), serial: the same bits on every run."""
    grid = np.zeros((n0, n1, n2))
    for p in range(pos.shape[0]):
        i0, i1, fx = _cic_weights(pos[p, 0], inv_h, n0)
        j0, j1, fy = _cic_weights(pos[p, 1], inv_h, n1)
        k0, k1, fz = _cic_weights(pos[p, 2], inv_h, n2)
        m = mass[p]
        gx = 1.0 - fx
        gy = 1.0 - fy
        gz = 1.0 - fz
        grid[i0, j0, k0] += m * gx * gy * gz
        grid[i0, j0, k1] += m * gx * gy * fz
        grid[i0, j1, k0] += m * gx * fy * gz
        grid[i0, j1, k1] += m * gx * fy * fz
        grid[i1, j0, k0] += m * fx * gy * gz
        grid[i1, j0, k1] += m * fx * gy * fz
        grid[i1, j1, k0] += m * fx * fy * gz
        grid[i1, j1, k1] += m * fx * fy * fz
    return grid


@njit(parallel=True, cache=True)
def cic_interpolate(pos, grids, inv_h):
    """Values of the meshes grids (nf, n0, n1, n2) at the particles (CIC): (N, nf)."""
    nf, n0, n1, n2 = grids.shape
    out = np.empty((pos.shape[0], nf))
    for p in prange(pos.shape[0]):
        i0, i1, fx = _cic_weights(pos[p, 0], inv_h, n0)
        j0, j1, fy = _cic_weights(pos[p, 1], inv_h, n1)
        k0, k1, fz = _cic_weights(pos[p, 2], inv_h, n2)
        gx = 1.0 - fx
        gy = 1.0 - fy
        gz = 1.0 - fz
        for c in range(nf):
            out[p, c] = (gx * (gy * (gz * grids[c, i0, j0, k0] + fz * grids[c, i0, j0, k1])
                               + fy * (gz * grids[c, i0, j1, k0] + fz * grids[c, i0, j1, k1]))
                         + fx * (gy * (gz * grids[c, i1, j0, k0] + fz * grids[c, i1, j0, k1])
                                 + fy * (gz * grids[c, i1, j1, k0] + fz * grids[c, i1, j1, k1])))
    return out


_GREEN = {}


def _green(shape, L, h, rs):
    """k vectors (broadcastable) and the Green's function -4 pi exp(-k^2 rs^2) / k^2 / W^2 on the
    rfft half mesh (G = 1; includes the 1/V of rho = mass / cell volume), cached per mesh."""
    key = (shape, tuple(L.tolist()), h, rs)
    if key not in _GREEN:
        ks = []
        ws = []
        for ax, n in enumerate(shape):
            idx = np.arange(n // 2 + 1) if ax == 2 else np.fft.fftfreq(n, 1.0 / n)
            k = 2.0 * np.pi * idx / L[ax]
            arg = np.pi * idx / n  # k h / 2
            w = np.ones_like(arg)
            nz = idx != 0
            w[nz] = (np.sin(arg[nz]) / arg[nz]) ** 2  # CIC window per axis
            knyq = np.abs(idx) == n / 2
            k = np.where(knyq, 0.0, k)  # zeroed below; keeps the derivative odd
            shp = [1, 1, 1]
            shp[ax] = len(idx)
            ks.append(k.reshape(shp))
            w = np.where(knyq, np.inf, w)  # Nyquist: Green's function 0
            ws.append(w.reshape(shp))
        k2 = ks[0] ** 2 + ks[1] ** 2 + ks[2] ** 2
        W = ws[0] * ws[1] * ws[2]
        with np.errstate(divide="ignore", invalid="ignore"):
            gr = -4.0 * np.pi * np.exp(-k2 * rs * rs) / k2 / (W * W) / h ** 3
        gr[0, 0, 0] = 0.0
        gr[~np.isfinite(gr)] = 0.0
        _GREEN.clear()  # one mesh at a time
        _GREEN[key] = (ks, gr)
    return _GREEN[key]


def _workers():
    import numba

    return max(1, numba.get_num_threads())


def pm_forces(pos, mass, G, boxsize, pmgrid, asmth=ASMTH_DEFAULT, potential=True):
    """Long-range TreePM accelerations (N,3) and potentials (N,) (or None) of all particles.

    pos must lie in the box [0, L_k). Conventions as in the module docstring: the sum with the
    short-range tree part (``gadgetpy.gravity.tree_forces`` with ``rsplit``) gives the Ewald
    accelerations and potentials."""
    import scipy.fft

    L = np.asarray(boxsize, dtype=np.float64).reshape(3)
    shape, h = mesh_shape(L, pmgrid)
    rs = float(asmth) * h
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    mass = np.ascontiguousarray(mass, dtype=np.float64)
    inv_h = 1.0 / h
    grid = cic_assign(pos, mass, inv_h, *shape)
    ks, gr = _green(shape, L, h, rs)
    wk = _workers()
    rhok = scipy.fft.rfftn(grid, workers=wk)
    phik = rhok * gr
    nf = 4 if potential else 3
    meshes = np.empty((nf,) + shape)
    for ax in range(3):
        meshes[ax] = scipy.fft.irfftn(-1j * ks[ax] * phik, s=shape, workers=wk)
    if potential:
        meshes[3] = scipy.fft.irfftn(phik, s=shape, workers=wk)
    vals = cic_interpolate(pos, meshes, inv_h)
    acc = G * vals[:, :3]
    pot = None
    if potential:
        vol = L[0] * L[1] * L[2]
        pot = G * (vals[:, 3] + 4.0 * np.pi * rs * rs * mass.sum() / vol
                   + mass / (math.sqrt(math.pi) * rs))
    return np.ascontiguousarray(acc), pot
