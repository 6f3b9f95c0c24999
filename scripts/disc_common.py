"""Shared by the disc-galaxy scripts (disc_equilibrium_check.py, kennicutt_schmidt.py,
star_formation_history.py, wind_mass_loading.py): reading a snapshot type by type, the disc's
centre and plane, annuli."""
import glob
import os

import h5py
import numpy as np

MSUN_G = 1.989e33
KPC_CM = 3.085678e21


def snapshots(outdir):
    names = sorted(glob.glob(os.path.join(outdir, "snapshot_[0-9][0-9][0-9].hdf5")))
    return names


def read(path, ptype, fields=("Coordinates", "Velocities", "Masses")):
    """{dataset: float64 array} of PartType<ptype> (Masses from the MassTable where absent; empty
    arrays where the type is absent), the time and the units {length_kpc, mass_msun, velocity_kms}."""
    with h5py.File(path, "r") as f:
        h = f["Header"].attrs
        units = {"length_kpc": 1.0, "mass_msun": 1e10, "velocity_kms": 1.0}
        if "Units" in f:
            u = f["Units"].attrs
            units = {"length_kpc": float(u["UnitLength_in_cm"]) / KPC_CM,
                     "mass_msun": float(u["UnitMass_in_g"]) / MSUN_G,
                     "velocity_kms": float(u["UnitVelocity_in_cm_per_s"]) / 1e5}
        out = {}
        g = f.get(f"PartType{ptype}")
        n = 0 if g is None else len(g["ParticleIDs"])
        for name in fields:
            if g is not None and name in g:
                out[name] = g[name][...].astype(np.float64)
            elif name == "Masses":
                out[name] = np.full(n, float(h["MassTable"][ptype]))
            else:
                out[name] = np.zeros((n, 3) if name in ("Coordinates", "Velocities") else n)
        return out, float(h["Time"]), units


def disc_frame(pos, vel, mass, scale=3.5, iterations=4):
    """(centre, mean velocity, unit spin axis) of a disc component: the mean position of its
    particles within 2 scale lengths of the centre (iterated from the median), their mean velocity,
    and the direction of their angular momentum."""
    c = np.median(pos, axis=0)
    for _ in range(iterations):
        inner = np.linalg.norm(pos - c, axis=1) < 2 * scale
        c = np.average(pos[inner], axis=0, weights=mass[inner])
    inner = np.linalg.norm(pos - c, axis=1) < 5 * scale
    v = np.average(vel[inner], axis=0, weights=mass[inner])
    L = np.sum(mass[inner, None] * np.cross(pos[inner] - c, vel[inner] - v), axis=0)
    return c, v, L / np.linalg.norm(L)


def cylindrical(pos, vel, centre, vcentre, axis):
    """R, z, v_R, v_phi, v_z in the frame of the disc (axis: its spin)."""
    x = pos - centre
    v = vel - vcentre
    z = x @ axis
    xp = x - z[:, None] * axis
    R = np.linalg.norm(xp, axis=1)
    eR = xp / np.maximum(R, 1e-300)[:, None]
    ephi = np.cross(axis, eR)
    return R, z, np.einsum("ij,ij->i", v, eR), np.einsum("ij,ij->i", v, ephi), v @ axis
