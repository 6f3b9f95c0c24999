"""A uniform cubic lattice filling a periodic box: gas (type 0) or dark matter (type 1).

Optionally with a uniform bulk velocity and random (Gaussian, seeded) velocities, which makes the
ballistic scene: without force modules each particle must move exactly as x0 + v t.
"""
import numpy as np

from gadgetpy.io.snapdata import SnapshotData


def add_arguments(parser):
    parser.add_argument("--n", type=int, default=16, help="particles per side (default 16)")
    parser.add_argument("--box", type=float, default=1.0, help="box side (default 1)")
    parser.add_argument("--type", type=int, default=1, choices=range(6), help="particle type (default 1)")
    parser.add_argument("--density", type=float, default=1.0, help="mean density (default 1)")
    parser.add_argument("--u", type=float, default=1.0, help="specific internal energy of gas (default 1)")
    parser.add_argument("--bulk-velocity", type=float, nargs=3, default=(0.0, 0.0, 0.0), metavar=("VX", "VY", "VZ"))
    parser.add_argument("--velocity-dispersion", type=float, default=0.0,
                        help="1D dispersion of Gaussian random velocities (default 0)")
    parser.add_argument("--seed", type=int, default=1, help="random seed (default 1)")


def lattice_positions(n, box, offset=0.5):
    """n^3 points at (i + offset) * box / n per axis (z varies fastest), float64 (N, 3)."""
    cell = box / n
    axis = (np.arange(n, dtype=np.float64) + offset) * cell
    x, y, z = np.meshgrid(axis, axis, axis, indexing="ij")
    return np.column_stack([x.ravel(), y.ravel(), z.ravel()])


def make(args):
    n3 = args.n**3
    pos = lattice_positions(args.n, args.box)
    rng = np.random.default_rng(args.seed)
    vel = np.tile(np.asarray(args.bulk_velocity, dtype=np.float64), (n3, 1))
    if args.velocity_dispersion > 0:
        vel += rng.normal(0.0, args.velocity_dispersion, size=(n3, 3))
    mass = args.density * args.box**3 / n3
    datasets = {"Coordinates": pos, "Velocities": vel, "ParticleIDs": np.arange(1, n3 + 1, dtype=np.uint64)}
    if args.type == 0:
        datasets["InternalEnergy"] = np.full(n3, args.u)
    mass_table = np.zeros(6)
    mass_table[args.type] = mass
    return SnapshotData(header={"BoxSize": args.box, "MassTable": mass_table}, particles={args.type: datasets})
