"""An SPH run stopped with --steps and resumed from its restart files ends on the same bits as
the uninterrupted run (hierarchical steps on four bins with the neighbour limiter capping them,
time-dependent viscosity, conduction; density- and pressure-entropy SPH). The module's state
between steps (lag of the entropy prediction, grad-h factors, div v, curl v, signal and sound
speeds, neighbour numbers, the pressure-entropy sums) travels in restart_state(); rho, h, A,
dA/dt and alpha are field rows with restart=True."""
import glob
import os

import h5py
import pytest
import yaml

from gadgetpy.params import loader
from gadgetpy.simulation import Simulation

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FIELDS = ("Coordinates", "Velocities", "InternalEnergy", "Density", "SmoothingLength", "Pressure")


def _params(tmp_path, **extra):
    with open(os.path.join(ROOT, "params", "sedov.yml")) as f:
        params = yaml.safe_load(f)
    # 12^3 Sedov to t = 0.02: 10 steps on four timestep bins (measured), a few seconds
    params.update({"InitCondFile": str(tmp_path / "ics.hdf5"), "OutputDir": str(tmp_path / "out"),
                   "InitCondGenerator": "sedov --n 12 --ninject 8 --u-background 1e-6", "TimeMax": 0.02,
                   "TimeBetSnapshot": 0.01, "MaxSizeTimestep": 0.02,
                   "OUTPUT_IN_DOUBLEPRECISION": True, "TIMEDEP_ART_VISC": True, "ArtCondConst": 0.5})
    params.update(extra)
    path = tmp_path / "p.yml"
    with open(path, "w") as f:
        yaml.safe_dump(params, f)
    return str(path)


def _snapshots(tmp_path):
    out = {}
    for s in sorted(glob.glob(str(tmp_path / "out" / "snapshot_*.hdf5"))):
        with h5py.File(s, "r") as f:
            out[os.path.basename(s)] = {k: f["PartType0"][k][...].tobytes() for k in FIELDS}
            out[os.path.basename(s)]["ArtificialViscosity"] = f["PartType0/ArtificialViscosity"][...].tobytes()
    return out


@pytest.mark.parametrize("pe", [False, True])
def test_sph_restart_equals_continuous_run(tmp_path, pe):
    params = _params(tmp_path, PRESSURE_ENTROPY_SPH=pe)
    sim = Simulation.from_file(params, progress=False)
    sim.run()
    steps = sim.step
    assert len(set(sim.particles.ti_step.tolist())) >= 3  # hierarchical steps
    full = _snapshots(tmp_path)
    for s in glob.glob(str(tmp_path / "out" / "snapshot_*.hdf5")):
        os.remove(s)
    status = Simulation.from_file(params, progress=False, max_steps=3).run()
    assert status == "stopped"
    segments = 1
    while status == "stopped":
        status = Simulation(loader.load(params), restart_run=True, progress=False, max_steps=3).run()
        segments += 1
    assert segments >= 3
    again = _snapshots(tmp_path)
    assert set(again) == set(full) and len(full) == 3
    for name in full:
        for k in full[name]:
            assert again[name][k] == full[name][k], (name, k)
