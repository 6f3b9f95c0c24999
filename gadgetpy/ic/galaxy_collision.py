"""Two disc galaxies of gadgetpy.ic.disc_galaxy on a parabolic orbit, each with a seed black hole
(type 5) at its centre: the merger set-up of Springel, Di Matteo & Hernquist (2005, sect. 2.3).

The orbit is the Kepler parabola (e = 1) of two point masses M1 + M2 (each galaxy's total mass,
black hole included) with pericentre r_p, started at separation r0 > r_p before pericentre:
r = 2 r_p / (1 + cos f), speed v = sqrt(2 G M / r0), radial velocity sqrt(G M / (2 r_p)) sin f and
tangential sqrt(G M / (2 r_p)) (1 + cos f) (f < 0: approaching). The orbit lies in the x-y plane,
the centre of mass at rest at the origin. Each galaxy's centre (the centre of its components,
gadgetpy.ic.disc_galaxy) is put at its point of the orbit and its black hole there. Each disc's spin axis is turned to the polar angles
(theta, phi) of the options (SDH05's orientation convention: spin (sin theta cos phi,
sin theta sin phi, cos theta)). Both galaxies are the same model; the second's seed is seed + 1
(the two are different realisations). IDs run over both galaxies without repetition; the black
holes have the last two. Each black hole carries Masses = BH_Mass = --bh-mass (the black-hole
module reads BH_Mass when the ICs have it).
"""
import math

import numpy as np

from gadgetpy.errors import UserError
from gadgetpy.ic import disc_galaxy


def parabolic_orbit(m_total, r_peri, r_start, G=disc_galaxy.G_KPC):
    """(relative position, relative velocity) of galaxy 2 about galaxy 1 at separation r_start on the
    approaching branch of the parabola with pericentre r_peri (orbit in the x-y plane, pericentre on +x)."""
    if not r_peri > 0 or not r_start >= r_peri:
        raise UserError(f"galaxy-collision: need 0 < --pericentre <= --separation (got {r_peri}, {r_start})")
    cos_f = 2.0 * r_peri / r_start - 1.0
    f = -math.acos(max(-1.0, min(1.0, cos_f)))
    h = math.sqrt(G * m_total / (2.0 * r_peri))
    r = np.array([r_start * math.cos(f), r_start * math.sin(f), 0.0])
    v_r, v_t = h * math.sin(f), h * (1.0 + math.cos(f))
    er = np.array([math.cos(f), math.sin(f), 0.0])
    et = np.array([-math.sin(f), math.cos(f), 0.0])
    return r, v_r * er + v_t * et


def spin_rotation(theta_deg, phi_deg):
    """The rotation that takes the z axis to (sin theta cos phi, sin theta sin phi, cos theta): R_z(phi) R_y(theta)."""
    t, p = math.radians(theta_deg), math.radians(phi_deg)
    ry = np.array([[math.cos(t), 0.0, math.sin(t)], [0.0, 1.0, 0.0], [-math.sin(t), 0.0, math.cos(t)]])
    rz = np.array([[math.cos(p), -math.sin(p), 0.0], [math.sin(p), math.cos(p), 0.0], [0.0, 0.0, 1.0]])
    return rz @ ry


def add_arguments(parser):
    disc_galaxy.add_model_arguments(parser)
    parser.add_argument("--n-halo", type=int, default=20000, help="halo particles per galaxy (default 20000)")
    parser.add_argument("--n-disc", type=int, default=10000, help="stellar disc particles per galaxy (default 10000)")
    parser.add_argument("--n-gas", type=int, default=10000, help="gas particles per galaxy (default 10000)")
    parser.add_argument("--n-bulge", type=int, default=2000, help="bulge particles per galaxy (default 2000)")
    parser.add_argument("--pericentre", type=float, default=7.0,
                        help="pericentre distance of the parabolic orbit [kpc] (default 7)")
    parser.add_argument("--separation", type=float, default=160.0,
                        help="initial separation of the centres [kpc] (default 160)")
    parser.add_argument("--theta1", type=float, default=30.0, help="spin polar angle of galaxy 1 [deg] (default 30)")
    parser.add_argument("--phi1", type=float, default=60.0, help="spin azimuth of galaxy 1 [deg] (default 60)")
    parser.add_argument("--theta2", type=float, default=-30.0, help="spin polar angle of galaxy 2 [deg] (default -30)")
    parser.add_argument("--phi2", type=float, default=45.0, help="spin azimuth of galaxy 2 [deg] (default 45)")
    parser.add_argument("--bh-mass", type=float, default=1e-5,
                        help="seed black hole mass [1e10 Msun] (default 1e-5: 1e5 Msun, SDH05's seed)")
    parser.add_argument("--seed", type=int, default=1, help="random seed (galaxy 2: seed + 1; default 1)")


def make(args):
    from gadgetpy.io.snapdata import SnapshotData

    if not args.bh_mass > 0:
        raise UserError(f"galaxy-collision: --bh-mass must be > 0 (got {args.bh_mass})")
    model = disc_galaxy.model_from_args(args)
    counts = (args.n_halo, args.n_disc, args.n_gas, args.n_bulge)
    g1 = disc_galaxy.make_galaxy(model, *counts, args.seed, first_id=1)
    n1 = sum(len(d["Masses"]) for d in g1.values())
    g2 = disc_galaxy.make_galaxy(model, *counts, args.seed + 1, first_id=n1 + 1)
    n2 = sum(len(d["Masses"]) for d in g2.values())
    m1 = sum(d["Masses"].sum() for d in g1.values()) + args.bh_mass
    m2 = sum(d["Masses"].sum() for d in g2.values()) + args.bh_mass
    rel_x, rel_v = parabolic_orbit(m1 + m2, args.pericentre, args.separation, model.G)
    centres = [(-m2 / (m1 + m2) * rel_x, -m2 / (m1 + m2) * rel_v), (m1 / (m1 + m2) * rel_x, m1 / (m1 + m2) * rel_v)]
    rotations = [spin_rotation(args.theta1, args.phi1), spin_rotation(args.theta2, args.phi2)]
    parts = {}
    for gal, (x0, v0), rot in zip((g1, g2), centres, rotations):
        for t, d in gal.items():
            d = dict(d)
            d["Coordinates"] = d["Coordinates"] @ rot.T + x0
            d["Velocities"] = d["Velocities"] @ rot.T + v0
            parts.setdefault(t, []).append(d)
    bh_ids = np.array([n1 + n2 + 1, n1 + n2 + 2], dtype=np.uint64)
    parts[5] = [{"Coordinates": np.array([centres[0][0], centres[1][0]]),
                 "Velocities": np.array([centres[0][1], centres[1][1]]),
                 "Masses": np.full(2, args.bh_mass), "BH_Mass": np.full(2, args.bh_mass), "ParticleIDs": bh_ids}]
    joined = {t: {k: np.concatenate([d[k] for d in ds]) for k in ds[0]} for t, ds in parts.items()}
    header = {"Time": 0.0, "BoxSize": 0.0, "MassTable": np.zeros(6)}
    return SnapshotData(header=header, particles=joined)
