"""Test helpers: run the CLI in a subprocess, write parameter files and independent ICs.

(A module of its own: several test folders have a conftest.py, so ``from conftest import``
would be ambiguous.)"""
import os
import subprocess
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run_cli(*args, cwd=None, timeout=600):
    """Run ``python -m gadgetpy ARGS`` and return the CompletedProcess (text output)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = ROOT + os.pathsep + env.get("PYTHONPATH", "")
    return subprocess.run([sys.executable, "-m", "gadgetpy", *map(str, args)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout)


def write_params(path, **values):
    import yaml

    with open(path, "w") as f:
        yaml.safe_dump(values, f, sort_keys=False)
    return str(path)


def write_hdf5_ics_independently(path, particles, mass_table=None, box=0.0, time=0.0, nfiles=1):
    """GADGET-4-layout HDF5 ICs written with plain h5py calls, following
    docs/reference/SNAPSHOT_FORMAT.md, not gadgetpy's writer. particles: {type: {name: array}}."""
    import h5py

    mass_table = np.zeros(6) if mass_table is None else np.asarray(mass_table, dtype=float)
    counts = np.zeros(6, dtype=np.int64)
    for t, sets in particles.items():
        counts[t] = len(sets["Coordinates"])
    names = [str(path)] if nfiles == 1 else [f"{path}.{i}.hdf5" for i in range(nfiles)]
    for i, name in enumerate(names):
        with h5py.File(name, "w") as f:
            this = np.array([len(np.array_split(np.arange(c), nfiles)[i]) for c in counts], dtype=np.uint64)
            h = f.create_group("Header")
            h.attrs["NumPart_ThisFile"] = this
            h.attrs["NumPart_Total"] = counts.astype(np.uint64)
            h.attrs["NumPart_Total_HighWord"] = np.zeros(6, dtype=np.uint32)
            h.attrs["MassTable"] = mass_table
            h.attrs["Time"] = time
            h.attrs["Redshift"] = 0.0
            h.attrs["BoxSize"] = box
            h.attrs["NumFilesPerSnapshot"] = np.int32(nfiles)
            for t, sets in particles.items():
                g = f.create_group(f"PartType{t}")
                for dname, array in sets.items():
                    g.create_dataset(dname, data=np.array_split(array, nfiles)[i])
    return names


def pancake_errors(out_dir, times, n, box, hubble, caustic_redshift=1.0):
    """[(a, position error / wavelength, velocity error / peak velocity)] of the Zel'dovich pancake's
    snapshots 000, 001, ... in out_dir at the scale factors ``times`` against the analytic solution
    (gadgetpy.ic.zeldovich.analytic; the wave along x, wavelength = box; the peak velocity is
    H0 / (a_c k) with a_c = 1 / (1 + caustic_redshift))."""
    import h5py

    from gadgetpy.ic.lattice import lattice_positions
    from gadgetpy.ic.zeldovich import analytic

    q = lattice_positions(n, box)[:, 0]
    k = 2 * np.pi / box
    v_peak = hubble * (1.0 + caustic_redshift) / k
    errors = []
    for number, a_out in enumerate(times):
        with h5py.File(os.path.join(out_dir, f"snapshot_{number:03d}.hdf5"), "r") as f:
            a = f["Header"].attrs["Time"]
            assert abs(a - a_out) < 1e-6 * a_out
            order = np.argsort(f["PartType1/ParticleIDs"][...])
            x = f["PartType1/Coordinates"][...][order]
            v = f["PartType1/Velocities"][...][order]
        x_ref, v_ref, _ = analytic(q, a, box, caustic_redshift=caustic_redshift, hubble=hubble)
        dx = np.mod(x[:, 0] - x_ref + box / 2, box) - box / 2
        errors.append((a, np.abs(dx).max() / box, np.abs(v[:, 0] - v_ref).max() / v_peak))
        print(f"a = {a:.3f}: max position error {errors[-1][1]:.2e} of the wavelength, "
              f"max velocity error {errors[-1][2]:.2e} of the peak velocity")
    return errors
