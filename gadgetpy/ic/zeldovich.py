"""Zel'dovich pancake: one sine-wave plane perturbation in an Einstein-de Sitter box.

``gadgetpy ic zeldovich -o pancake.hdf5 --n 32 --box 64000 --redshift 100 --caustic-redshift 1``

Zel'dovich (1970), in the parametrisation of the SWIFT / GIZMO / AREPO pancake test (Springel 2010):
with wavelength lambda = box, k = 2 pi / box, Lagrangian coordinate q along x and the caustic
forming at q = 0 at redshift z_c, for a <= a_c = 1 / (1 + z_c),

    x(q, a) = q - (a / a_c) sin(k q) / k                    (EdS: D(a) / D(a_c) = a / a_c)
    rho / rho_mean = 1 / (1 - (a / a_c) cos(k q))
    peculiar velocity a dx/dt = -a H(a) (a / a_c) sin(k q) / k = -H0 sqrt(a) / a_c sin(k q) / k

(H(a) = H0 a^(-3/2)); files hold the peculiar velocity / sqrt(a) (GADGET's convention). The gas
(type 0, Omega_b = Omega_0 = 1 by default; --dark-matter for type 1 instead) starts at
temperature T_i (default 100 K) times the adiabatic factor (rho / rho_mean)^(2/3).
Particles sit on a lattice at (i + 1/2) box / n and only x is displaced.
"""
import math

import numpy as np

from gadgetpy import units as u
from gadgetpy.errors import UserError
from gadgetpy.ic.cosmo_box import add_unit_arguments, comoving_snapshot
from gadgetpy.ic.lattice import lattice_positions

GAMMA = 5.0 / 3.0


def add_arguments(parser):
    parser.add_argument("--n", type=int, default=32, help="particles per side (default 32)")
    parser.add_argument("--box", type=float, default=64000.0,
                        help="box side = wavelength, code length (default 64000 = 64 Mpc/h in kpc/h)")
    parser.add_argument("--redshift", type=float, default=100.0, help="starting redshift (default 100)")
    parser.add_argument("--caustic-redshift", type=float, default=1.0, help="redshift of the caustic (default 1)")
    parser.add_argument("--temperature", type=float, default=100.0, help="initial gas temperature in K (default 100)")
    parser.add_argument("--dark-matter", action="store_true", help="dark matter (type 1) instead of gas")
    parser.add_argument("--hubble-param", type=float, default=1.0, help="h (default 1)")
    add_unit_arguments(parser)


def analytic(q, a, box, caustic_redshift=1.0, hubble=0.1):
    """Positions x (wrapped into [0, box)), velocities (peculiar / sqrt(a), the snapshot
    convention) and rho / rho_mean at scale factor a <= a_c of the particles with Lagrangian x
    coordinate q. hubble: H0 in code units (0.1 for kpc/h and km/s)."""
    a_c = 1.0 / (1.0 + caustic_redshift)
    if a > a_c * (1 + 1e-12):
        raise ValueError(f"the Zel'dovich solution holds before the caustic only (a = {a} > a_c = {a_c})")
    q = np.asarray(q, dtype=np.float64)
    k = 2.0 * math.pi / box
    growth = a / a_c
    x = np.mod(q - growth * np.sin(k * q) / k, box)
    x = np.where(x >= box, x - box, x)
    v = -hubble / a_c * np.sin(k * q) / k  # peculiar velocity -H0 sqrt(a)/a_c sin/k, divided by sqrt(a)
    density = 1.0 / (1.0 - growth * np.cos(k * q))
    return x, v, density


def make(args):
    if args.n < 1 or not args.box > 0:
        raise UserError(f"zeldovich: need --n >= 1 and --box > 0, got {args.n} and {args.box}")
    if not args.redshift > args.caustic_redshift > -1:
        raise UserError(f"zeldovich: the start (--redshift {args.redshift}) must be before the caustic "
                        f"(--caustic-redshift {args.caustic_redshift})")
    units = u.Units(args.unit_length_in_cm, args.unit_mass_in_g, args.unit_velocity_in_cm_per_s)
    n, box = args.n, float(args.box)
    a = 1.0 / (1.0 + args.redshift)
    pos = lattice_positions(n, box, offset=0.5)
    x, v, density = analytic(pos[:, 0], a, box, args.caustic_redshift, units.H0)
    pos[:, 0] = x
    vel = np.zeros_like(pos)
    vel[:, 0] = v
    ptype = 1 if args.dark_matter else 0
    rho_crit = 3.0 * units.H0**2 / (8.0 * math.pi * units.G)
    mass_table = np.zeros(6)
    mass_table[ptype] = rho_crit * box**3 / n**3  # Omega0 = 1
    datasets = {"Coordinates": pos, "Velocities": vel, "ParticleIDs": np.arange(1, n**3 + 1, dtype=np.uint64)}
    if ptype == 0:
        datasets["InternalEnergy"] = units.u_from_temperature(args.temperature, GAMMA) * density ** (GAMMA - 1.0)
    return comoving_snapshot({ptype: datasets}, args, a, args.redshift, box, mass_table, 1.0, 0.0,
                             0.0 if args.dark_matter else 1.0, args.hubble_param)
