"""Hydrostatic square (Saitoh & Makino 2013, sect. 4.2; Hopkins 2015, sect. 4.1.3) as a thin
3D slab: a square of density 4 (|x - 0.5|, |y - 0.5| < 0.25) in gas of density 1, the same
pressure P = 2.5 everywhere, at rest, gamma = 5/3, unit periodic box in x and y, z side
1 / 2^z-bits. Exact solution: nothing moves, at all times.

Set-up: one cubic lattice for both phases, the square's particles 4 times as heavy (the
density contrast by mass, not by spacing, so that the lattice stays regular across the
contact; Saitoh & Makino 2013 use spacings instead, in 2D). Density-entropy SPH then sees a
spurious surface tension at the contact (the kernel density is smooth across it while the
entropy jumps) and the square rounds off towards a circle within a few sound-crossing times;
pressure-entropy SPH (Hopkins 2013) keeps P smooth and the square square.

Metric (``square_metrics``): the corner fill, the number of square particles in the four
corner regions 0.15 < |x - 0.5|, |y - 0.5| < 0.25 relative to the initial number (1 for a
square, below 1 as it rounds off: the circle of the same area, radius 0.282, fills 0.45 of the
corner regions);
and the pressure scatter std(P) / 2.5.
"""
import numpy as np

from gadgetpy.ic.gresho import slab_lattice
from gadgetpy.io.snapdata import SnapshotData

P0 = 2.5
RHO_IN, RHO_OUT = 4.0, 1.0


def add_arguments(parser):
    parser.add_argument("--n", type=int, default=32, help="particles across x and y (default 32)")
    parser.add_argument("--z-bits", type=int, default=3, help="z side = 1 / 2^z-bits (default 3: 1/8)")
    parser.add_argument("--gamma", type=float, default=5.0 / 3.0)


def inside(pos):
    return (np.abs(pos[:, 0] - 0.5) < 0.25) & (np.abs(pos[:, 1] - 0.5) < 0.25)


def make(args):
    pos, lz = slab_lattice(args.n, args.z_bits)
    npart = len(pos)
    m_out = RHO_OUT * lz / npart  # lattice cell volume lz / npart
    ins = inside(pos)
    mass = np.where(ins, m_out * RHO_IN / RHO_OUT, m_out)
    rho = np.where(ins, RHO_IN, RHO_OUT)
    u = P0 / ((args.gamma - 1.0) * rho)
    datasets = {"Coordinates": pos, "Velocities": np.zeros_like(pos),
                "ParticleIDs": np.arange(1, npart + 1, dtype=np.uint64), "Masses": mass, "InternalEnergy": u}
    return SnapshotData(header={"BoxSize": 1.0, "MassTable": np.zeros(6)}, particles={0: datasets})


def corner_fill(pos, heavy):
    """Square particles in the corner regions 0.15 < |x|, |y| < 0.25 (from the centre)."""
    d = np.abs(pos[:, :2] - 0.5)
    corner = (d[:, 0] > 0.15) & (d[:, 1] > 0.15) & (d[:, 0] < 0.25) & (d[:, 1] < 0.25)
    return int((corner & heavy).sum())


def square_metrics(pos, mass, pres, pos0=None, mass0=None):
    """(corner fill relative to the initial lattice, std(P) / P0, max |P / P0 - 1|)."""
    heavy = mass > 1.5 * mass.min()
    n0 = corner_fill(pos0, mass0 > 1.5 * mass0.min()) if pos0 is not None else None
    fill = corner_fill(pos, heavy) / n0 if n0 else float("nan")
    return fill, float(np.std(pres) / P0), float(np.abs(pres / P0 - 1).max())
