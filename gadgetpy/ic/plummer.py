"""Plummer sphere initial conditions (Plummer 1911; sampling as Aarseth, Henon & Wielen 1974).

Density rho(r) = 3 M / (4 pi a^3) (1 + r^2/a^2)^(-5/2); radii from the cumulative mass
M(<r)/M = r^3 / (r^2 + a^2)^(3/2), speeds from the isotropic distribution function,
f(q) ~ q^2 (1 - q^2)^(7/2) with q = v / v_esc (rejection sampling). Equilibrium facts used by
scripts/plummer_check.py: Lagrangian radius of mass fraction f, a / sqrt(f^(-2/3) - 1);
total energy E = -3 pi G M^2 / (64 a); crossing time G M^(5/2) / (-2E)^(3/2).
With a = 3 pi / 16 and G = M = 1 (Henon units) E = -1/4 and the crossing time is 2 sqrt(2).
"""
import numpy as np

HENON_A = 3.0 * np.pi / 16.0
#: radii are drawn for mass fractions below this (drops the few particles beyond ~ 20 a)
MAX_MASS_FRACTION = 0.999


def lagrangian_radius(fraction, a=1.0):
    f = np.asarray(fraction, dtype=np.float64)
    return a / np.sqrt(f ** (-2.0 / 3.0) - 1.0)


def total_energy(a=1.0, mass=1.0, G=1.0):
    return -3.0 * np.pi * G * mass * mass / (64.0 * a)


def crossing_time(a=1.0, mass=1.0, G=1.0):
    return G * mass ** 2.5 / (-2.0 * total_energy(a, mass, G)) ** 1.5


def make_plummer(n, seed, a=1.0, mass=1.0, G=1.0):
    """(pos (n,3), vel (n,3), mass (n,)) of an equal-mass Plummer sphere, deterministic in
    ``seed``; centre of mass and mean velocity removed."""
    n = int(n)
    if n < 1:
        raise ValueError("make_plummer: n must be >= 1")
    rng = np.random.default_rng(seed)
    x = rng.uniform(0.0, MAX_MASS_FRACTION, n)
    x = np.maximum(x, 1e-12)
    r = a / np.sqrt(x ** (-2.0 / 3.0) - 1.0)
    pos = r[:, None] * _isotropic(rng, n)
    # speeds: rejection sampling of g(q) = q^2 (1 - q^2)^3.5, max 0.1 at q^2 = 2/9
    q = np.empty(n)
    todo = np.arange(n)
    while todo.size:
        q1 = rng.uniform(0.0, 1.0, todo.size)
        q2 = rng.uniform(0.0, 0.1, todo.size)
        ok = q2 < q1 * q1 * (1.0 - q1 * q1) ** 3.5
        q[todo[ok]] = q1[ok]
        todo = todo[~ok]
    vesc = np.sqrt(2.0 * G * mass / np.sqrt(r * r + a * a))
    vel = (q * vesc)[:, None] * _isotropic(rng, n)
    m = np.full(n, mass / n)
    pos -= np.average(pos, axis=0, weights=m)
    vel -= np.average(vel, axis=0, weights=m)
    return pos, vel, m


def _isotropic(rng, n):
    cost = rng.uniform(-1.0, 1.0, n)
    phi = rng.uniform(0.0, 2.0 * np.pi, n)
    sint = np.sqrt(1.0 - cost * cost)
    return np.column_stack((sint * np.cos(phi), sint * np.sin(phi), cost))


def add_arguments(parser):
    parser.add_argument("--n", type=int, default=20000, help="number of particles (default 20000)")
    parser.add_argument("--seed", type=int, default=42, help="random seed (default 42)")
    parser.add_argument("--a", type=float, default=HENON_A,
                        help="Plummer scale radius (default 3 pi / 16: Henon units, E = -1/4, "
                             "crossing time 2 sqrt 2 for G = M = 1)")
    parser.add_argument("--mass", type=float, default=1.0, help="total mass (default 1)")
    parser.add_argument("--G", type=float, default=1.0,
                        help="gravitational constant in code units used for the velocities (default 1)")


def make(args):
    """The Plummer sphere as a SnapshotData (particle type 1, non-periodic, Time 0)."""
    from gadgetpy.io.snapdata import SnapshotData

    pos, vel, m = make_plummer(args.n, args.seed, a=args.a, mass=args.mass, G=args.G)
    n = len(m)
    header = {"Time": 0.0, "BoxSize": 0.0, "MassTable": np.zeros(6)}
    particles = {1: {
        "Coordinates": pos,
        "Velocities": vel,
        "ParticleIDs": np.arange(1, n + 1, dtype=np.uint64),
        "Masses": m,
    }}
    return SnapshotData(header=header, particles=particles)
