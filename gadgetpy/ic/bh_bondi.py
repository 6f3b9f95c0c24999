"""A black hole (type 5) at rest in a uniform, static gas: a periodic cubic lattice of gas particles
and one black hole at the box centre (for even --n a point equidistant from eight lattice points),
for the Bondi accretion scene (params/bh_bondi.yml) and the Eddington-limited growth scene.
"""
import numpy as np

from gadgetpy.ic.lattice import lattice_positions
from gadgetpy.io.snapdata import SnapshotData


def add_arguments(parser):
    parser.add_argument("--n", type=int, default=16, help="gas particles per side (default 16)")
    parser.add_argument("--box", type=float, default=1.0, help="box side (default 1)")
    parser.add_argument("--density", type=float, default=1.0, help="gas density (default 1)")
    parser.add_argument("--u", type=float, default=1.0, help="specific internal energy of the gas (default 1)")
    parser.add_argument("--bh-mass", type=float, default=1e-3, help="BH_Mass of the black hole (default 1e-3)")
    parser.add_argument("--bh-dynamical-mass", type=float, default=None,
                        help="its dynamical mass, Masses (default: the BH_Mass)")
    parser.add_argument("--bh-velocity", type=float, nargs=3, default=(0.0, 0.0, 0.0), metavar=("VX", "VY", "VZ"))


def make(args):
    n3 = args.n**3
    gas = {"Coordinates": lattice_positions(args.n, args.box), "Velocities": np.zeros((n3, 3)),
           "ParticleIDs": np.arange(1, n3 + 1, dtype=np.uint64), "InternalEnergy": np.full(n3, args.u),
           "Masses": np.full(n3, args.density * args.box**3 / n3)}
    m_dyn = args.bh_mass if args.bh_dynamical_mass is None else args.bh_dynamical_mass
    bh = {"Coordinates": np.full((1, 3), 0.5 * args.box), "Velocities": np.asarray([args.bh_velocity], dtype=float),
          "ParticleIDs": np.array([n3 + 1], dtype=np.uint64), "Masses": np.array([m_dyn]),
          "BH_Mass": np.array([args.bh_mass])}
    return SnapshotData(header={"BoxSize": args.box, "MassTable": np.zeros(6)}, particles={0: gas, 5: bh})
