"""Shared reading for the black-hole scene checks (scripts/bh_bondi_check.py, bh_eddington_check.py):
the details log, the run's parameters and its snapshots."""
import glob
import os

import numpy as np


def details(out):
    path = os.path.join(out, "blackhole_details.txt")
    if not os.path.exists(path):
        return None
    with open(path) as f:
        names = f.readline()[2:].split()
        rows = [line.split() for line in f if not line.startswith("#")]
    if not rows:
        return None
    cols = list(zip(*rows))
    return {n: (np.array(c, dtype=np.uint64) if n in ("ID", "step", "ngb") else np.array(c, dtype=float))
            for n, c in zip(names, cols)}


def parameters(out):
    import yaml

    with open(os.path.join(out, "used_parameters.yml")) as f:
        return yaml.safe_load(f)


def snapshots(out):
    return sorted(glob.glob(os.path.join(out, "snapshot_*.hdf5")))


def masses(path):
    """(gas masses, gas internal energies, black-hole masses, BH_Mass) of one snapshot."""
    import h5py

    with h5py.File(path, "r") as f:
        table = f["Header"].attrs["MassTable"]

        def m(t):
            g = f[f"PartType{t}"] if f"PartType{t}" in f else None
            if g is None:
                return np.zeros(0)
            return g["Masses"][...] if "Masses" in g else np.full(len(g["ParticleIDs"]), table[t])
        return m(0), f["PartType0/InternalEnergy"][...], m(5), f["PartType5/BH_Mass"][...]
