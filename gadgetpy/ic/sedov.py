"""3D Sedov-Taylor point explosion (Sedov 1959) on a lattice in a unit periodic box.

Density rho0 = 1; the blast energy E is shared equally (as internal energy) by the ``--ninject``
particles nearest the centre; the background has a small internal energy. The shock radius is
R(t) = xi0 (E t^2 / rho0)^(1/5), xi0 ~ 1.15 for gamma = 5/3 (TEST_PROBLEMS.md section 2).
"""
import numpy as np

from gadgetpy.ic.lattice import lattice_positions
from gadgetpy.io.snapdata import SnapshotData


def add_arguments(parser):
    parser.add_argument("--n", type=int, default=32, help="particles per side (default 32)")
    parser.add_argument("--energy", type=float, default=1.0, help="blast energy (default 1)")
    parser.add_argument("--ninject", type=int, default=32, help="particles that share the energy (default 32)")
    parser.add_argument("--u-background", type=float, default=1.0e-6 / (2.0 / 3.0),
                        help="background specific energy (default: P = 1e-6 at rho = 1, gamma = 5/3)")


def make(args):
    pos = lattice_positions(args.n, 1.0)
    n = len(pos)
    mass = 1.0 / n
    r = np.linalg.norm(pos - 0.5, axis=1)
    nearest = np.argsort(r, kind="stable")[: args.ninject]
    u = np.full(n, args.u_background)
    u[nearest] = args.energy / (args.ninject * mass)
    datasets = {"Coordinates": pos, "Velocities": np.zeros_like(pos),
                "ParticleIDs": np.arange(1, n + 1, dtype=np.uint64), "InternalEnergy": u}
    mass_table = np.zeros(6)
    mass_table[0] = mass
    return SnapshotData(header={"BoxSize": 1.0, "MassTable": mass_table}, particles={0: datasets})
