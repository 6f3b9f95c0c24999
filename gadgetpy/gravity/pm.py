"""Particle-mesh long-range force of the TreePM split for periodic boxes (GADGET's PMGRID).

The Newtonian potential of a periodic box is split in Fourier space (Springel 2005, GADGET-2
paper sect. 3.3; GADGET-4 paper sect. 2.4) with the split scale r_s = ASMTH * (cell size):

    phi_long(k) = -4 pi G rho(k) / k^2 * exp(-k^2 r_s^2)            (k != 0)
    phi_short(r) = -G m erfc(r / 2 r_s) / r                          (tree, nearest image)

so the short-range pair force is the Newtonian one times
    f_s(r) = erfc(r / 2 r_s) + r / (sqrt(pi) r_s) exp(-r^2 / 4 r_s^2).

What this module does (one call, all particles):
1. mass assignment by triangular-shaped cloud (TSC, 27 nodes per particle) onto a periodic
   mesh whose nodes sit at i * h (h = cell size; cells are cubic, GADGET-4's convention for
   stretched boxes: n_k = PMGRID * L_k / max(L)), and again onto a second mesh shifted by h/2
   along every axis (interlacing: Hockney & Eastwood 1988 sect. 7-8; Sefusatti et al. 2016);
   the masses are added in integer units (``assign_fixed``), exact in any order, so the mesh is
   the same on any number of MPI ranks (the slab layout is in ``pm_forces``);
2. real-to-complex FFTs (scipy.fft, pocketfft: one-dimensional transforms along z, y, then x,
   threaded over independent lines, deterministic); the shifted mesh's transform is
   phase-shifted by exp(-i k.s) and the two
   are averaged, which cancels the odd aliases of the assignment;
3. multiplication by the Green's function above and deconvolution by the TSC window squared
   (one window for the assignment, one for the interpolation): divide by
   prod_k sinc(k_k h / 2)^6; Nyquist modes are zeroed (their split factor is
   exp(-(pi ASMTH)^2) ~ 2e-7 for ASMTH 1.25);
4. the force by *spectral* differentiation, a_k = -i k phi_k, three inverse FFTs per mesh
   (GADGET uses a 4-point finite difference of the potential in real space, one inverse FFT;
   spectral differentiation removes the finite-difference error, ~(k h)^4 / 30);
5. TSC interpolation of the force meshes (and the potential mesh) of both meshes at the
   particles, averaged; parallel over particles (a gather: deterministic for any thread count).

Why TSC and interlacing, where GADGET uses CIC without: the TreePM error on a random periodic
distribution (4096 particles, PMGRID 32, against the Ewald sum) is all mesh (an exact
short-range sum gives the same error to 3 digits): CIC median 5.1e-3 / p99 3.4e-2, CIC +
interlacing 1.3e-3 / 7.3e-3, TSC 7.0e-4 / 4.7e-3, TSC + interlacing 7.6e-5 / 4.5e-4. At
PMGRID 128 with 64^3 particles the mesh then costs ~2-3x the CIC one, still well below the
short-range tree. ``interlace=False`` and ``order=2`` (CIC) remain available for comparison.

Potential conventions (so that TreePM potentials equal the tree+Ewald ones, which follow the
Ewald sum: a unit mass plus its images has zero mean potential over the box, and a particle
feels its own images, m psi(0)): the mesh has no k = 0 mode; the short-range kernel has
integral -4 pi r_s^2 over space, so the long-range part gets the constant + 4 pi G r_s^2 M / V
(M the total mass, V the volume); and the mesh includes each particle's own long-range
potential, which at zero separation is psi(0) - 1 / (sqrt(pi) r_s) instead of psi(0), so
+ G m_i / (sqrt(pi) r_s) is added. (The mesh's own self-potential depends slightly on where a
particle sits in its cell, aliasing; its self-force is zero: the same window assigns and
interpolates and the gradient is odd, so the mesh operator is antisymmetric.)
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


@njit(cache=True, inline="always")
def _local(i, s, n):
    """Index in a box of the periodic mesh that starts at node s (node i of a mesh of n)."""
    j = i - s
    return j + n if j < 0 else j


@njit(parallel=True, cache=True)
def cic_interpolate(pos, grids, inv_h, start, nglobal):
    """Values of the meshes grids (nf, m0, m1, m2) at the particles (CIC): (N, nf). The meshes
    hold the box of the periodic mesh nglobal that starts at node start (the whole mesh: zeros)."""
    nf = grids.shape[0]
    n0, n1, n2 = nglobal[0], nglobal[1], nglobal[2]
    s0, s1, s2 = start[0], start[1], start[2]
    out = np.empty((pos.shape[0], nf))
    for p in prange(pos.shape[0]):
        i0, i1, fx = _cic_weights(pos[p, 0], inv_h, n0)
        j0, j1, fy = _cic_weights(pos[p, 1], inv_h, n1)
        k0, k1, fz = _cic_weights(pos[p, 2], inv_h, n2)
        i0, i1 = _local(i0, s0, n0), _local(i1, s0, n0)
        j0, j1 = _local(j0, s1, n1), _local(j1, s1, n1)
        k0, k1 = _local(k0, s2, n2), _local(k1, s2, n2)
        gx = 1.0 - fx
        gy = 1.0 - fy
        gz = 1.0 - fz
        for c in range(nf):
            out[p, c] = (gx * (gy * (gz * grids[c, i0, j0, k0] + fz * grids[c, i0, j0, k1])
                               + fy * (gz * grids[c, i0, j1, k0] + fz * grids[c, i0, j1, k1]))
                         + fx * (gy * (gz * grids[c, i1, j0, k0] + fz * grids[c, i1, j0, k1])
                                 + fy * (gz * grids[c, i1, j1, k0] + fz * grids[c, i1, j1, k1])))
    return out


@njit(cache=True, inline="always")
def _tsc_weights(x, inv_h, n):
    """Nodes c-1, c, c+1 (wrapped) around the nearest node c of x and their TSC weights."""
    u = x * inv_h
    c = int(math.floor(u + 0.5))
    d = u - c
    w0 = 0.5 * (0.5 - d) * (0.5 - d)
    w1 = 0.75 - d * d
    w2 = 0.5 * (0.5 + d) * (0.5 + d)
    i1 = c % n
    if i1 < 0:
        i1 += n
    i0 = i1 - 1 if i1 > 0 else n - 1
    i2 = i1 + 1 if i1 < n - 1 else 0
    return i0, i1, i2, w0, w1, w2


@njit(parallel=True, cache=True)
def tsc_interpolate(pos, grids, inv_h, shift, out, weight, start, nglobal):
    """Adds weight x (values of the meshes grids (nf, m0, m1, m2) with nodes at i h + shift,
    TSC-interpolated at the particles) to out (N, nf). The meshes hold the box of the periodic
    mesh nglobal that starts at node start (the whole mesh: start zeros)."""
    nf = grids.shape[0]
    n0, n1, n2 = nglobal[0], nglobal[1], nglobal[2]
    s0, s1, s2 = start[0], start[1], start[2]
    for p in prange(pos.shape[0]):
        x0, x1, x2, u0, u1, u2 = _tsc_weights(pos[p, 0] - shift, inv_h, n0)
        y0, y1, y2, v0, v1, v2 = _tsc_weights(pos[p, 1] - shift, inv_h, n1)
        z0, z1, z2, t0, t1, t2 = _tsc_weights(pos[p, 2] - shift, inv_h, n2)
        ix = (_local(x0, s0, n0), _local(x1, s0, n0), _local(x2, s0, n0))
        iy = (_local(y0, s1, n1), _local(y1, s1, n1), _local(y2, s1, n1))
        iz = (_local(z0, s2, n2), _local(z1, s2, n2), _local(z2, s2, n2))
        wx = (u0, u1, u2)
        wy = (v0, v1, v2)
        wz = (t0, t1, t2)
        for c in range(nf):
            acc = 0.0
            for a in range(3):
                sa = 0.0
                for b in range(3):
                    ia = ix[a]
                    ib = iy[b]
                    sa += wy[b] * (wz[0] * grids[c, ia, ib, iz[0]] + wz[1] * grids[c, ia, ib, iz[1]]
                                   + wz[2] * grids[c, ia, ib, iz[2]])
                acc += wx[a] * sa
            out[p, c] += weight * acc


_GREEN = {}


def _green(shape, L, h, rs, order=3):
    """k vectors (broadcastable), the Green's function -4 pi exp(-k^2 rs^2) / k^2 / W^2 on the
    rfft half mesh (G = 1; includes the 1/V of rho = mass / cell volume; W the assignment window
    prod sinc(k h / 2)^order: 2 CIC, 3 TSC) and the interlacing phase factor exp(-i k.s),
    s = h/2 (1, 1, 1), cached per mesh."""
    key = (shape, tuple(L.tolist()), h, rs, order)
    if key not in _GREEN:
        ks = []
        ws = []
        phase = 1.0
        for ax, n in enumerate(shape):
            idx = np.arange(n // 2 + 1) if ax == 2 else np.fft.fftfreq(n, 1.0 / n)
            k = 2.0 * np.pi * idx / L[ax]
            arg = np.pi * idx / n  # k h / 2
            w = np.ones_like(arg)
            nz = idx != 0
            w[nz] = (np.sin(arg[nz]) / arg[nz]) ** order  # assignment window per axis
            knyq = np.abs(idx) == n / 2
            k = np.where(knyq, 0.0, k)  # zeroed below; keeps the derivative odd
            shp = [1, 1, 1]
            shp[ax] = len(idx)
            ks.append(k.reshape(shp))
            w = np.where(knyq, np.inf, w)  # Nyquist: Green's function 0
            ws.append(w.reshape(shp))
            phase = phase * np.exp(-1j * arg).reshape(shp)  # exp(-i k_ax h / 2)
        k2 = ks[0] ** 2 + ks[1] ** 2 + ks[2] ** 2
        W = ws[0] * ws[1] * ws[2]
        with np.errstate(divide="ignore", invalid="ignore"):
            gr = -4.0 * np.pi * np.exp(-k2 * rs * rs) / k2 / (W * W) / h ** 3
        gr[0, 0, 0] = 0.0
        gr[~np.isfinite(gr)] = 0.0
        _GREEN.clear()  # one mesh at a time
        _GREEN[key] = (ks, gr, phase)
    return _GREEN[key]


def _workers():
    import numba

    return max(1, numba.get_num_threads())


@njit(cache=True)
def assign_fixed(pos, mass, inv_h, shift, n0, n1, n2, inv_unit, order, start, size):
    """Mass per mesh node in integer units of 1 / inv_unit (TSC for order 3, CIC for 2; nodes at
    i h + shift), on the box of ``size`` nodes of the periodic (n0, n1, n2) mesh that starts at
    node ``start`` (the whole mesh: start 0, size n). Integer sums are exact, so the mesh does
    not depend on the order in which particles are assigned, nor on how many ranks assign them
    and add their meshes: the mesh force has the same bits on any number of ranks (the rounding
    of each contribution to the unit, ~1e-18 of the total mass, is far below the mesh's own
    error)."""
    grid = np.zeros((size[0], size[1], size[2]), dtype=np.int64)
    s0, s1, s2 = start[0], start[1], start[2]
    ix = np.empty(3, dtype=np.int64)
    iy = np.empty(3, dtype=np.int64)
    iz = np.empty(3, dtype=np.int64)
    wx = np.zeros(3)
    wy = np.zeros(3)
    wz = np.zeros(3)
    for p in range(pos.shape[0]):
        if order == 3:
            ix[0], ix[1], ix[2], wx[0], wx[1], wx[2] = _tsc_weights(pos[p, 0] - shift, inv_h, n0)
            iy[0], iy[1], iy[2], wy[0], wy[1], wy[2] = _tsc_weights(pos[p, 1] - shift, inv_h, n1)
            iz[0], iz[1], iz[2], wz[0], wz[1], wz[2] = _tsc_weights(pos[p, 2] - shift, inv_h, n2)
            npts = 3
        else:
            ix[0], ix[1], f = _cic_weights(pos[p, 0] - shift, inv_h, n0)
            wx[0], wx[1] = 1.0 - f, f
            iy[0], iy[1], f = _cic_weights(pos[p, 1] - shift, inv_h, n1)
            wy[0], wy[1] = 1.0 - f, f
            iz[0], iz[1], f = _cic_weights(pos[p, 2] - shift, inv_h, n2)
            wz[0], wz[1] = 1.0 - f, f
            npts = 2
        m = mass[p] * inv_unit
        for a in range(npts):
            ma = m * wx[a]
            for b in range(npts):
                mab = ma * wy[b]
                for c in range(npts):
                    grid[_local(ix[a], s0, n0), _local(iy[b], s1, n1), _local(iz[c], s2, n2)] += \
                        np.int64(np.rint(mab * wz[c]))
    return grid


@njit(cache=True)
def _touched(pos, inv_h, shifts, n0, n1, n2, order):
    """Per axis, which mesh planes the particles' assignment stencils reach (for every shift)."""
    t0 = np.zeros(n0, dtype=np.bool_)
    t1 = np.zeros(n1, dtype=np.bool_)
    t2 = np.zeros(n2, dtype=np.bool_)
    for shift in shifts:
        for p in range(pos.shape[0]):
            if order == 3:
                a, b, c, w0, w1, w2 = _tsc_weights(pos[p, 0] - shift, inv_h, n0)
                t0[a] = t0[b] = t0[c] = True
                a, b, c, w0, w1, w2 = _tsc_weights(pos[p, 1] - shift, inv_h, n1)
                t1[a] = t1[b] = t1[c] = True
                a, b, c, w0, w1, w2 = _tsc_weights(pos[p, 2] - shift, inv_h, n2)
                t2[a] = t2[b] = t2[c] = True
            else:
                a, b, f = _cic_weights(pos[p, 0] - shift, inv_h, n0)
                t0[a] = t0[b] = True
                a, b, f = _cic_weights(pos[p, 1] - shift, inv_h, n1)
                t1[a] = t1[b] = True
                a, b, f = _cic_weights(pos[p, 2] - shift, inv_h, n2)
                t2[a] = t2[b] = True
    return t0, t1, t2


def _cyclic_cover(touched):
    """(start, length) of the shortest cyclic interval of planes that holds every touched one:
    the complement of the longest cyclic run of untouched planes."""
    n = len(touched)
    if touched.all():
        return 0, n
    if not touched.any():
        return 0, 0
    idx = np.flatnonzero(touched)
    gaps = np.diff(np.append(idx, idx[0] + n)) - 1  # untouched planes after each touched one
    k = int(np.argmax(gaps))
    start = int(idx[(k + 1) % len(idx)])
    return start, n - int(gaps[k])


def local_box(pos, inv_h, shifts, shape, order):
    """start (3,) and size (3,) of the box of mesh nodes this rank's particles touch."""
    t = _touched(pos, inv_h, np.asarray(shifts, dtype=np.float64), shape[0], shape[1], shape[2], order)
    cover = [_cyclic_cover(x) for x in t]
    return np.array([c[0] for c in cover], dtype=np.int64), np.array([c[1] for c in cover], dtype=np.int64)


def _box_planes(start, size, n, lo, hi):
    """Positions j in a box (start, size) along an axis of n planes whose plane (start + j) % n
    lies in [lo, hi), and those planes."""
    j = np.arange(size, dtype=np.int64)
    g = (start + j) % n
    inside = (g >= lo) & (g < hi)
    return j[inside], g[inside]


def _planes(n, size):
    """First plane of each rank's slab (size + 1 entries): contiguous, near-equal slabs."""
    return [n * r // size for r in range(size + 1)]


def pm_forces(pos, mass, G, boxsize, pmgrid, asmth=ASMTH_DEFAULT, potential=True, order=3,
              interlace=True, comm=None):
    """Long-range TreePM accelerations (N,3) and potentials (N,) (or None) of the particles.

    pos must lie in the box [0, L_k). Conventions as in the module docstring: the sum with the
    short-range tree part (``gadgetpy.gravity.tree_forces`` with ``rsplit``) gives the Ewald
    accelerations and potentials. order 3 (TSC, default) or 2 (CIC, GADGET's) assignment;
    interlace: average with the mesh shifted by h/2 (default).

    comm: the run's communicator (None: one rank). The mesh is cut into slabs of x-planes, one
    per rank (FFTW-MPI's layout; our own slab transposes, since mpi4py-fft needs an FFTW build
    this project cannot install): each rank assigns its particles in integer units and sends
    every slab to its owner, which adds them (exactly); the forward transform runs along z and
    y on the slabs, an Alltoallv transposes to y-slabs, then along x; the inverse in reverse. The
    same sequence of one-dimensional transforms runs on one rank, so the mesh force has the same
    bits on any number of ranks. Each rank assigns onto, and interpolates from, only the box of
    mesh nodes its particles' stencils touch (per axis the shortest cyclic interval, so a domain
    across the periodic boundary stays compact): the planes of that box go to their slab owners
    and the force and potential values of it come back (Alltoallv both ways), so memory and
    traffic per rank are the mesh slab plus the domain's box, ~ mesh / P for compact domains,
    like GADGET-2's pm_periodic."""
    import scipy.fft

    from gadgetpy.parallel.comm import SerialComm

    comm = comm if comm is not None else SerialComm()
    L = np.asarray(boxsize, dtype=np.float64).reshape(3)
    shape, h = mesh_shape(L, pmgrid)
    n0, n1, n2 = shape
    rs = float(asmth) * h
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    mass = np.ascontiguousarray(mass, dtype=np.float64)
    inv_h = 1.0 / h
    if order not in (2, 3):
        raise ValueError(f"pm_forces: order must be 2 (CIC) or 3 (TSC), got {order}")
    ks, gr, phase = _green(shape, L, h, rs, order)
    wk = _workers()
    shifts = (0.0, 0.5 * h) if interlace else (0.0,)
    P, me = comm.size, comm.rank
    xs, ys = _planes(n0, P), _planes(n1, P)
    x0, x1, y0, y1 = xs[me], xs[me + 1], ys[me], ys[me + 1]
    # the integer unit: a power of two from quantities that are exact on any rank count
    mmax = float(comm.max(float(mass.max()) if len(mass) else 0.0))
    ntot = int(comm.sum(len(mass)))
    unit = 2.0 ** (math.ceil(math.log2(max(mmax * ntot, 1e-300))) - 61)

    # the box of mesh nodes each rank's particles touch (assignment and interpolation stencils)
    full = np.array(shape, dtype=np.int64)
    if P == 1:
        bstart, bsize = np.zeros(3, dtype=np.int64), full.copy()
    else:
        bstart, bsize = local_box(pos, inv_h, shifts, shape, order)
    boxes = comm.allgatherv(np.concatenate((bstart, bsize))[None, :]).reshape(P, 6)

    def wrapped_range(start, size, n):
        return (start + np.arange(size, dtype=np.int64)) % n

    def density_slab(shift):
        grid = assign_fixed(pos, mass, inv_h, shift, n0, n1, n2, 1.0 / unit, order, bstart, bsize)
        if P == 1:
            return grid.astype(np.float64) * unit, int(grid.sum())
        # the planes of my box to their slab owners; each adds what it gets (integers: exact)
        blocks = [grid[_box_planes(bstart[0], bsize[0], n0, xs[r], xs[r + 1])[0]].reshape(-1) for r in range(P)]
        got = comm.alltoallv(np.concatenate(blocks), np.array([len(b) for b in blocks], dtype=np.int64))
        mine = np.zeros((x1 - x0, n1, n2), dtype=np.int64)
        off = 0
        for q in range(P):
            qs, qm = boxes[q, :3], boxes[q, 3:]
            j, g = _box_planes(qs[0], qm[0], n0, x0, x1)
            cnt = len(j) * int(qm[1]) * int(qm[2])
            if cnt:
                mine[np.ix_(g - x0, wrapped_range(qs[1], qm[1], n1), wrapped_range(qs[2], qm[2], n2))] += \
                    got[off:off + cnt].reshape(len(j), qm[1], qm[2])
            off += cnt
        return mine.astype(np.float64) * unit, int(comm.sum(int(mine.sum())))

    def box_meshes(slabs):
        """The force and potential meshes on my box, from the slab owners."""
        nfield = slabs.shape[0]
        blocks = []
        for q in range(P):
            qs, qm = boxes[q, :3], boxes[q, 3:]
            j, g = _box_planes(qs[0], qm[0], n0, x0, x1)
            blocks.append(slabs[np.ix_(np.arange(nfield), g - x0, wrapped_range(qs[1], qm[1], n1),
                                       wrapped_range(qs[2], qm[2], n2))].reshape(-1))
        got = comm.alltoallv(np.concatenate(blocks), np.array([len(b) for b in blocks], dtype=np.int64))
        meshes = np.empty((nfield, bsize[0], bsize[1], bsize[2]))
        off = 0
        for r in range(P):
            j, g = _box_planes(bstart[0], bsize[0], n0, xs[r], xs[r + 1])
            cnt = nfield * len(j) * int(bsize[1]) * int(bsize[2])
            meshes[:, j] = got[off:off + cnt].reshape(nfield, len(j), bsize[1], bsize[2])
            off += cnt
        return meshes

    def transpose(a, forward):
        """x-slabs (nx, n1, m) <-> y-slabs (n0, ny, m) of a complex mesh."""
        if P == 1:
            return a
        if forward:
            blocks = [a[:, ys[r]:ys[r + 1], :].reshape(-1) for r in range(P)]
            got = comm.alltoallv(np.concatenate(blocks), np.array([len(b) for b in blocks], dtype=np.int64))
            sizes = [(xs[r + 1] - xs[r]) * (y1 - y0) * a.shape[2] for r in range(P)]
            parts = np.split(got, np.cumsum(sizes)[:-1])
            return np.concatenate([q.reshape(xs[r + 1] - xs[r], y1 - y0, a.shape[2]) for r, q in enumerate(parts)],
                                  axis=0)
        blocks = [a[xs[r]:xs[r + 1], :, :].reshape(-1) for r in range(P)]
        got = comm.alltoallv(np.concatenate(blocks), np.array([len(b) for b in blocks], dtype=np.int64))
        sizes = [(x1 - x0) * (ys[r + 1] - ys[r]) * a.shape[2] for r in range(P)]
        parts = np.split(got, np.cumsum(sizes)[:-1])
        return np.concatenate([q.reshape(x1 - x0, ys[r + 1] - ys[r], a.shape[2]) for r, q in enumerate(parts)],
                              axis=1)

    def forward(slab):
        a = scipy.fft.rfft(slab, axis=2, workers=wk)
        a = scipy.fft.fft(a, axis=1, workers=wk)
        return scipy.fft.fft(transpose(a, True), axis=0, workers=wk)

    def backward(b):
        b = transpose(scipy.fft.ifft(b, axis=0, workers=wk), False)
        b = scipy.fft.ifft(b, axis=1, workers=wk)
        return scipy.fft.irfft(b, n=n2, axis=2, workers=wk)

    ysl = slice(y0, y1)
    gr_s = gr[:, ysl, :]
    phase_s = phase[:, ysl, :]
    ks_s = (ks[0], ks[1][:, ysl, :], ks[2])
    rho0, total_units = density_slab(0.0)
    rhok = forward(rho0)
    if interlace:
        rhok = 0.5 * (rhok + forward(density_slab(shifts[1])[0]) * phase_s)
    phik = rhok * gr_s
    nf = 4 if potential else 3
    vals = np.zeros((pos.shape[0], nf))
    weight = 1.0 / len(shifts)
    for shift in shifts:
        ph = phik if shift == 0.0 else phik * np.conj(phase_s)
        slabs = np.empty((nf, x1 - x0, n1, n2))
        for ax in range(3):
            slabs[ax] = backward(-1j * ks_s[ax] * ph)
        if potential:
            slabs[3] = backward(ph)
        meshes = slabs if P == 1 else box_meshes(slabs)
        if order == 3:
            tsc_interpolate(pos, meshes, inv_h, shift, vals, weight, bstart, full)
        else:
            vals += weight * cic_interpolate(pos - shift, meshes, inv_h, bstart, full)
    acc = G * vals[:, :3]
    pot = None
    if potential:
        vol = L[0] * L[1] * L[2]
        total_mass = total_units * unit  # the mass on the mesh, the same bits on any rank count
        pot = G * (vals[:, 3] + 4.0 * np.pi * rs * rs * total_mass / vol
                   + mass / (math.sqrt(math.pi) * rs))
    return np.ascontiguousarray(acc), pot
