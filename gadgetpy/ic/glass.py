"""Glass: uniform-density particle set without a lattice's preferred directions.

A random (seeded) set in a periodic box, stretched boxes included, relaxed by the SPH pressure
force of a uniform pressure (every pair pushes apart along -grad W(r, h) with the kernel support
h fixed by DesNumNgb at the mean density): each iteration moves particle i by

    dx_i = eta h F_i / S_i,  F_i = sum_j (x_ij / r_ij) |w'(r_ij / h)|,  S_i = sum_j |w'(r_ij / h)|,

the normalised imbalance of the kernel-gradient forces (|F_i| / S_i is 1 for a particle pushed
from one side only, 0 in a balanced neighbourhood). eta decays linearly from --eta to zero over
the iterations (a damped relaxation: the stand-in for GADGET's glass runs with gravity of
negative sign and friction, White 1994). Overdense spots push their particles out, voids fill:
the SPH density scatter of a 64-neighbour cubic-spline estimate drops from 32% (random) to
0.67% after 60 iterations and 0.39% after 120 (4096 particles, measured; scripts/glass_check.py
prints it). Deterministic: one numba pass per iteration, each
particle writing only its own displacement.

``glass_positions(n, box, ...)`` is there for other IC makers.
"""
import math

import numpy as np
from numba import njit, prange

from gadgetpy.io.snapdata import SnapshotData
from gadgetpy.sph.kernels import CUBIC, DEFAULT_NGB, w_dw
from gadgetpy.sph.neighbours import Grid, alloc_buffers, gather_cells


def add_arguments(parser):
    parser.add_argument("--n", type=int, default=32, help="particles = n^3 x (box volume / box[0]^3) (default 32)")
    parser.add_argument("--box", type=float, nargs="+", default=[1.0], help="box side, or three sides (default 1)")
    parser.add_argument("--iterations", type=int, default=100, help="relaxation iterations (default 100)")
    parser.add_argument("--eta", type=float, default=0.3, help="first step in units of h (default 0.3)")
    parser.add_argument("--ngb", type=float, default=DEFAULT_NGB[CUBIC], help="kernel neighbour number (default 64)")
    parser.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    parser.add_argument("--density", type=float, default=1.0, help="mean density (default 1)")
    parser.add_argument("--u", type=float, default=1.0, help="specific internal energy (default 1)")
    parser.add_argument("--type", type=int, default=0, choices=range(6), help="particle type (default 0, gas)")


@njit(cache=True, parallel=True)
def _push(nc, cs, box, start, x, y, z, h, kid, dx_out, dy_out, dz_out):
    ncell = start.size - 1
    dummy = np.zeros(1)
    hinv = 1.0 / h
    for c in prange(ncell):
        if start[c + 1] == start[c]:
            continue
        bx, by, bz, bidx, _a, _b = alloc_buffers(1024)
        m = gather_cells(c, h, h, dummy, False, nc, cs, box, True, start, x, y, z, bx, by, bz, bidx)
        if m < 0:
            bx, by, bz, bidx, _a, _b = alloc_buffers(-m)
            m = gather_cells(c, h, h, dummy, False, nc, cs, box, True, start, x, y, z, bx, by, bz, bidx)
        for i in range(start[c], start[c + 1]):
            fx = 0.0
            fy = 0.0
            fz = 0.0
            s = 0.0
            for k in range(m):
                ex = x[i] - bx[k]
                ey = y[i] - by[k]
                ez = z[i] - bz[k]
                r2 = ex * ex + ey * ey + ez * ez
                if r2 >= h * h or r2 == 0.0:
                    continue
                r = math.sqrt(r2)
                g = -w_dw(kid, r * hinv)[1]
                fx += g * ex / r
                fy += g * ey / r
                fz += g * ez / r
                s += g
            if s > 0.0:
                dx_out[i] = fx / s
                dy_out[i] = fy / s
                dz_out[i] = fz / s
            else:
                dx_out[i] = 0.0
                dy_out[i] = 0.0
                dz_out[i] = 0.0


def glass_positions(npart, box, iterations=100, eta=0.3, ngb=64.0, seed=1, kid=CUBIC):
    """``npart`` glass positions in the periodic box (3,) (float64 (N, 3))."""
    box = np.asarray(box, dtype=np.float64).reshape(3)
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0.0, 1.0, (npart, 3)) * box
    h = (3.0 * ngb * float(np.prod(box)) / (4.0 * math.pi * npart)) ** (1.0 / 3.0)
    disp = np.zeros((npart, 3))
    for it in range(iterations):
        grid = Grid(pos, box, h)
        sx = np.empty(npart)
        sy = np.empty(npart)
        sz = np.empty(npart)
        _push(grid.nc, grid.cs, grid.box, grid.cell_start, grid.x, grid.y, grid.z, h, kid, sx, sy, sz)
        disp[grid.order, 0] = sx
        disp[grid.order, 1] = sy
        disp[grid.order, 2] = sz
        step = eta * h * (1.0 - it / iterations)
        pos = np.mod(pos + step * disp, box)
        pos = np.where(pos >= box, pos - box, pos)  # mod can round up to the box side
    return pos


def make(args):
    sides = args.box if len(args.box) == 3 else [args.box[0]] * 3
    box = np.array(sides, dtype=np.float64)
    volume = float(np.prod(box))
    npart = int(round(args.n**3 * volume / box[0] ** 3))
    pos = glass_positions(npart, box, args.iterations, args.eta, args.ngb, args.seed)
    mass_table = np.zeros(6)
    mass_table[args.type] = args.density * volume / npart
    datasets = {"Coordinates": pos, "Velocities": np.zeros_like(pos),
                "ParticleIDs": np.arange(1, npart + 1, dtype=np.uint64)}
    if args.type == 0:
        datasets["InternalEnergy"] = np.full(npart, args.u)
    header = {"BoxSize": float(box[0]), "MassTable": mass_table}
    return SnapshotData(header=header, particles={args.type: datasets})


def density_scatter(pos, box, ngb=64.0, kid=CUBIC):
    """std / mean of the SPH density (equal masses, DesNumNgb = ngb +- 0.01)."""
    from gadgetpy.sph.density import compute_densities

    n = len(pos)
    box = np.asarray(box, dtype=np.float64).reshape(3)
    h0 = (3.0 * ngb * float(np.prod(box)) / (4.0 * math.pi * n)) ** (1.0 / 3.0)
    out = {"rho": np.zeros(n), "h": np.zeros(n)}
    grid = Grid(pos, box, h0)
    compute_densities(grid, np.zeros((n, 3)), np.full(n, 1.0 / n), None, np.ones(n, bool), np.full(n, h0), out, kid,
                      ngb, 0.01, 0.0, 0.0, np.arange(n), 8.0 * float(box.max()))
    return float(out["rho"].std() / out["rho"].mean()), out
