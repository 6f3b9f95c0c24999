"""Matter power spectrum of particles in a periodic box.

    k, P, nmodes = measure_power(pos, box, ngrid, mass=None, scheme="cic", interlace=True,
                                 subtract_shot_noise=True)

Mass assignment by cloud-in-cell (CIC) or triangular-shaped cloud (TSC) onto an ngrid^3 mesh,
interlacing (a second mesh shifted by half a cell, combined with the phase factor; Hockney &
Eastwood 1981, Sefusatti et al. 2016), which cancels the odd alias images, then division by the
assignment window W(k) = prod_i sinc(k_i H / 2)^p (p = 2 CIC, 3 TSC) and subtraction of the
Poisson shot noise V sum(m^2) / (sum m)^2. Modes are binned in spherical shells of width
dk = 2 pi / box centred on integer multiples of 2 pi / box, up to the mesh Nyquist frequency
pi ngrid / box. Units: k in 1/[box units], P in [box units]^3; nmodes counts k and -k separately
(the relative cosmic-variance scatter of a bin is sqrt(2 / nmodes)).

Shot noise: the Poisson term is right for randomly placed particles. A displaced lattice (initial
conditions) has far less shot noise at k below the particle Nyquist frequency: measure ICs with
subtract_shot_noise=False.
"""
import math

import numba
import numpy as np

SCHEMES = {"cic": 2, "tsc": 3}


@numba.njit(cache=True)
def _assign_cic(pos, weights, box, ngrid, shift, grid):
    cell = box / ngrid
    for p in range(pos.shape[0]):
        idx = np.empty(3, dtype=np.int64)
        frac = np.empty(3)
        for d in range(3):
            x = (pos[p, d] + shift) / cell
            i = math.floor(x)
            frac[d] = x - i
            idx[d] = i
        w = weights[p]
        for a in range(2):
            wa = frac[0] if a else 1.0 - frac[0]
            ia = (idx[0] + a) % ngrid
            for b in range(2):
                wb = frac[1] if b else 1.0 - frac[1]
                ib = (idx[1] + b) % ngrid
                for c in range(2):
                    wc = frac[2] if c else 1.0 - frac[2]
                    ic = (idx[2] + c) % ngrid
                    grid[ia, ib, ic] += w * wa * wb * wc


@numba.njit(cache=True)
def _assign_tsc(pos, weights, box, ngrid, shift, grid):
    cell = box / ngrid
    wts = np.empty((3, 3))
    idx = np.empty(3, dtype=np.int64)
    for p in range(pos.shape[0]):
        for d in range(3):
            x = (pos[p, d] + shift) / cell
            i = math.floor(x + 0.5)  # nearest node
            dx = x - i
            idx[d] = i
            wts[d, 0] = 0.5 * (0.5 - dx) ** 2
            wts[d, 1] = 0.75 - dx * dx
            wts[d, 2] = 0.5 * (0.5 + dx) ** 2
        w = weights[p]
        for a in range(3):
            ia = (idx[0] + a - 1) % ngrid
            for b in range(3):
                ib = (idx[1] + b - 1) % ngrid
                for c in range(3):
                    ic = (idx[2] + c - 1) % ngrid
                    grid[ia, ib, ic] += w * wts[0, a] * wts[1, b] * wts[2, c]


def assign(pos, box, ngrid, weights=None, scheme="cic", shift=0.0):
    """Density mesh (ngrid^3, float64) of the weights (default 1 per particle), positions shifted by
    ``shift`` along each axis before assignment; node j sits at j * box / ngrid."""
    if scheme not in SCHEMES:
        raise ValueError(f"unknown assignment scheme {scheme!r}; known: {', '.join(SCHEMES)}")
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    weights = np.ones(len(pos)) if weights is None else np.ascontiguousarray(weights, dtype=np.float64)
    grid = np.zeros((ngrid, ngrid, ngrid))
    (_assign_cic if scheme == "cic" else _assign_tsc)(pos, weights, float(box), int(ngrid), float(shift), grid)
    return grid


def mesh_k(ngrid, box):
    kf = 2.0 * math.pi / box
    full = np.fft.fftfreq(ngrid, d=1.0 / ngrid) * kf
    half = np.fft.rfftfreq(ngrid, d=1.0 / ngrid) * kf
    return full[:, None, None], full[None, :, None], half[None, None, :]


def density_modes(pos, box, ngrid, mass=None, scheme="cic", interlace=True):
    """delta_k (rfftn layout, Fourier-series coefficients: delta(x) = sum_k delta_k e^{ikx}) of the
    mass distribution, window-deconvolved and, with interlace, alias-reduced."""
    p = SCHEMES[scheme]
    kx, ky, kz = mesh_k(ngrid, box)
    total = len(pos) if mass is None else float(np.sum(mass))

    def modes(shift):
        grid = assign(pos, box, ngrid, mass, scheme, shift)
        return np.fft.rfftn(grid / (total / ngrid**3) - 1.0) / ngrid**3

    delta_k = modes(0.0)
    if interlace:
        h = 0.5 * box / ngrid
        delta_k = 0.5 * (delta_k + modes(h) * np.exp(1j * (kx + ky + kz) * h))
    cell = box / ngrid
    window = (np.sinc(kx * cell / (2 * math.pi)) * np.sinc(ky * cell / (2 * math.pi))
              * np.sinc(kz * cell / (2 * math.pi))) ** p  # np.sinc(x) = sin(pi x) / (pi x)
    return delta_k / window


def mode_weights(ngrid):
    """How many full-grid modes each rfftn entry stands for: 2 (it and its conjugate), 1 on the
    kz = 0 and kz = Nyquist planes (their conjugates are entries of the same half grid)."""
    w = np.full(ngrid // 2 + 1, 2.0)
    w[0] = 1.0
    if ngrid % 2 == 0:
        w[-1] = 1.0
    return w[None, None, :]


def bin_modes(values, box, ngrid, kmax=None):
    """Average an rfftn-layout array over spherical shells of width 2 pi / box centred on integer
    multiples of it. Returns (k_mean, value_mean, nmodes) for the non-empty shells below kmax
    (default: the mesh Nyquist frequency)."""
    kx, ky, kz = mesh_k(ngrid, box)
    kmag = np.sqrt(kx * kx + ky * ky + kz * kz)
    kf = 2.0 * math.pi / box
    kmax = math.pi * ngrid / box if kmax is None else kmax
    shell = np.rint(kmag / kf).astype(np.int64)
    weights = np.broadcast_to(mode_weights(ngrid), kmag.shape)
    use = (shell > 0) & (kmag <= kmax)
    nbins = int(shell[use].max()) + 1 if use.any() else 1
    count = np.bincount(shell[use], weights=weights[use], minlength=nbins)
    ksum = np.bincount(shell[use], weights=(weights * kmag)[use], minlength=nbins)
    vsum = np.bincount(shell[use], weights=(weights * values)[use], minlength=nbins)
    keep = count > 0
    return ksum[keep] / count[keep], vsum[keep] / count[keep], count[keep].astype(np.int64)


def measure_power(pos, box, ngrid, mass=None, scheme="cic", interlace=True, subtract_shot_noise=True, kmax=None):
    """(k, P, nmodes) of particles at pos (N, 3) in a periodic box; see the module docstring."""
    delta_k = density_modes(pos, box, ngrid, mass, scheme, interlace)
    power = box**3 * np.abs(delta_k) ** 2
    k, pk, nmodes = bin_modes(power, box, ngrid, kmax)
    if subtract_shot_noise:
        m = np.ones(len(pos)) if mass is None else np.asarray(mass, dtype=np.float64)
        pk = pk - box**3 * np.sum(m * m) / np.sum(m) ** 2
    return k, pk, nmodes
