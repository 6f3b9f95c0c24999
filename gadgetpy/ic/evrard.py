"""Evrard (1988) adiabatic collapse: a cold gas sphere of mass M = 1 and radius R = 1 with
rho(r) = M / (2 pi R^2 r), at rest, u = 0.05 G M / R, gamma = 5/3, G = 1, in vacuum.

Positions: a glass (gadgetpy.ic.glass) of the cube [-1, 1]^3 cut to the unit sphere, then each
radius stretched r -> r^(3/2), which turns the uniform density into rho ~ 1/r (the mass inside
r of the uniform sphere, r^3, is the mass inside r^(3/2) of the target, (r^(3/2))^2). Equal
masses M / N (TEST_PROBLEMS.md section 8; GADGET-4 examples/G2-gassphere).

Reference energies: W0 = -(2/3) G M^2 / R, U0 = 0.05 M, E0 = -0.617; free fall
t_ff = (pi / 2) sqrt(R^3 / (2 G M)) = 1.11. The thermal energy peaks near t = 1.1-1.2 after the
bounce (literature curves, unverified); the metric here is |E(t) - E0| / |E0| over the run and
the energy curves (scripts/evrard_check.py).
"""
import math

import numpy as np

from gadgetpy.ic.glass import glass_positions
from gadgetpy.io.snapdata import SnapshotData

W0, U0 = -2.0 / 3.0, 0.05
T_FF = 0.5 * math.pi * math.sqrt(0.5)


def add_arguments(parser):
    parser.add_argument("--n", type=int, default=10000, help="particles (about; default 10000)")
    parser.add_argument("--u", type=float, default=0.05, help="specific internal energy (default 0.05)")
    parser.add_argument("--glass-iterations", type=int, default=60, help="glass relaxation iterations (default 60)")
    parser.add_argument("--seed", type=int, default=1)


def sphere_positions(n, iterations=60, seed=1):
    # the sphere fills pi/6 of its bounding cube
    ncube = int(round(n * 6.0 / math.pi))
    cube = glass_positions(ncube, np.full(3, 2.0), iterations=iterations, seed=seed) - 1.0
    r = np.linalg.norm(cube, axis=1)
    inside = r < 1.0
    pos = cube[inside]
    r = r[inside]
    return pos * np.sqrt(r)[:, None]  # |x| -> |x|^(3/2)


def make(args):
    pos = sphere_positions(args.n, args.glass_iterations, args.seed)
    npart = len(pos)
    mass_table = np.zeros(6)
    mass_table[0] = 1.0 / npart
    datasets = {"Coordinates": pos, "Velocities": np.zeros_like(pos),
                "ParticleIDs": np.arange(1, npart + 1, dtype=np.uint64), "InternalEnergy": np.full(npart, args.u)}
    return SnapshotData(header={"BoxSize": 0.0, "MassTable": mass_table}, particles={0: datasets})


def density(r):
    return 1.0 / (2.0 * math.pi * np.maximum(r, 1e-300))
