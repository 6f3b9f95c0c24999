"""Whole runs of the hydro scenes against their references (TEST_PROBLEMS.md, PEERS.md)."""
import os

import h5py
import numpy as np
import pytest
import yaml

from gadgetpy.simulation import Simulation

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run_scene(tmp_path, scene_yml, **overrides):
    """Run params/<scene_yml> in tmp_path with overrides; return the last snapshot (h5py File)."""
    with open(os.path.join(ROOT, "params", scene_yml)) as f:
        params = yaml.safe_load(f)
    params.update({"InitCondFile": str(tmp_path / "ics.hdf5"), "OutputDir": str(tmp_path / "out"),
                   "OUTPUT_IN_DOUBLEPRECISION": True})
    params.update(overrides)
    path = tmp_path / "params.yml"
    with open(path, "w") as f:
        yaml.safe_dump(params, f)
    sim = Simulation.from_file(str(path), progress=False)
    sim.run()
    snaps = sorted(p for p in os.listdir(tmp_path / "out") if p.startswith("snapshot_"))
    return h5py.File(tmp_path / "out" / snaps[-1], "r"), sim


def energy_log(tmp_path):
    return np.loadtxt(tmp_path / "out" / "energy.txt")


def test_sod_gamma_14_at_least_as_good_as_gadget4(tmp_path):
    """PEERS.md's tube (48x24x24 + 24x12x12, gamma 1.4, t = 0.2, cubic, 64 +- 2 neighbours,
    alpha 1): GADGET-4 gives L1 per particle in 0.5 < x < 1.5 of 0.0221 (rho), 0.0405 (v),
    0.0272 (P). Measured here: 0.02140 / 0.03917 / 0.02650 (deterministic: same bits on every
    run and thread count); at n = 12 / 16 / 32 across: L1(rho) = 0.0260 / 0.0238 / 0.0224, so
    the convergence is slow (lattice noise behind the shock) and GADGET-4's figures are the bound."""
    from gadgetpy.ic.sod import l1_errors

    f, sim = run_scene(tmp_path, "sod.yml")
    g = f["PartType0"]
    x = g["Coordinates"][:, 0]
    l1 = l1_errors(x, g["Density"][:], g["Velocities"][:, 0], g["Pressure"][:], f["Header"].attrs["Time"])
    assert l1[0] < 0.0221 and l1[1] < 0.0405 and l1[2] < 0.0272
    assert abs(l1[0] - 0.02140) < 2e-4  # the measured figure (guards against silent changes)
    e = energy_log(tmp_path)
    # energy: +1.19e-4 measured with 63 steps (our Courant step rounds to 0.2/64); GADGET-4 took
    # 128 steps and reports +5.6e-5, i.e. the same error per unit step length (~ dt)
    assert abs(e[-1, 1] / e[0, 1] - 1) < 1.5e-4
    assert np.all(g["InternalEnergy"][:] > 0)
    assert f["Header"].attrs["Kernel"] in (b"cubic spline", "cubic spline")
