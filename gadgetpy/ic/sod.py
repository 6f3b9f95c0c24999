"""3D Sod shock tube (Sod 1978) as set up for GADGET-4 in shared/PEERS.md.

A periodic 2 x 0.5 x 0.5 tube (BoxSize 2 with LONG_Y_BITS = LONG_Z_BITS = 2): the left half
[0, 1) holds a lattice of 2n x n x n particles, the right half [1, 2) one of n x n/2 x n/2, so
that equal-mass particles give the 8:1 density ratio of rho_L = 1, rho_R = 0.125. Periodicity
makes a second interface at x = 0 that the analysis window must avoid.
"""
import numpy as np

from gadgetpy.errors import UserError
from gadgetpy.io.snapdata import SnapshotData


def add_arguments(parser):
    parser.add_argument("--n", type=int, default=24, help="particles across the dense side (default 24: "
                        "48x24x24 + 24x12x12)")
    parser.add_argument("--gamma", type=float, default=1.4, help="adiabatic index (default 1.4)")
    parser.add_argument("--rho-left", type=float, default=1.0)
    parser.add_argument("--p-left", type=float, default=1.0)
    parser.add_argument("--p-right", type=float, default=0.1)


def _block(nx, ny, nz, x0, length_x, width):
    ax = (np.arange(nx) + 0.5) * (length_x / nx) + x0
    ay = (np.arange(ny) + 0.5) * (width / ny)
    az = (np.arange(nz) + 0.5) * (width / nz)
    x, y, z = np.meshgrid(ax, ay, az, indexing="ij")
    return np.column_stack([x.ravel(), y.ravel(), z.ravel()])


def make(args):
    if args.n % 2:
        raise UserError(f"gadgetpy ic sod: --n = {args.n} must be even")
    n = args.n
    width = 0.5
    left = _block(2 * n, n, n, 0.0, 1.0, width)
    right = _block(n, n // 2, n // 2, 1.0, 1.0, width)
    pos = np.vstack([left, right])
    rho_right = args.rho_left / 8.0
    mass = args.rho_left * 1.0 * width * width / len(left)
    u = np.concatenate([np.full(len(left), args.p_left / ((args.gamma - 1) * args.rho_left)),
                        np.full(len(right), args.p_right / ((args.gamma - 1) * rho_right))])
    datasets = {"Coordinates": pos, "Velocities": np.zeros_like(pos),
                "ParticleIDs": np.arange(1, len(pos) + 1, dtype=np.uint64), "InternalEnergy": u}
    mass_table = np.zeros(6)
    mass_table[0] = mass
    return SnapshotData(header={"BoxSize": 2.0, "MassTable": mass_table}, particles={0: datasets})
