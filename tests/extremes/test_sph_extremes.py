"""Stability at the extremes (issue 16, item 6), the fast SPH cases: very hot (1e9 K) and very
cold (10 K) gas, fewer particles than neighbours (27 particles, DesNumNgb 32), many neighbours
(DesNumNgb 400). Each is a uniform periodic lattice at rest: by symmetry every particle has the
same density and zero net force, so the exact solution is the initial state (positions, u) and
a density the same for every particle; the run must end with every particle, finite values and
that solution (to round-off: 1e-9)."""
import h5py
import numpy as np
import pytest

from testutils import write_params
from gadgetpy.ic.lattice import lattice_positions
from gadgetpy.simulation import Simulation

# kpc, 1e10 Msun, km/s: u = k T / ((gamma - 1) mu m_p) with mu = 0.6: 1e9 K -> 2.07e6 (km/s)^2, 10 K -> 2.07e-2
UNITS = dict(UnitLength_in_cm=3.085678e21, UnitMass_in_g=1.989e43, UnitVelocity_in_cm_per_s=1e5)


@pytest.mark.parametrize("name, n, u, ngb, t_max", [
    ("hot_1e9K", 6, 2.07e6, 32, 1e-3),     # c_s = 1500 km/s: ~10 Courant steps
    ("cold_10K", 6, 2.07e-2, 32, 0.01),
    ("27_particles_32_neighbours", 3, 1.0, 32, 0.01),
    ("400_neighbours", 8, 1.0, 400, 0.01),
])
def test_uniform_lattice_at_an_extreme_stays_as_it_is(tmp_path, name, n, u, ngb, t_max):
    params = write_params(tmp_path / "p.yml", InitCondFile=str(tmp_path / "ics.hdf5"),
                          InitCondGenerator=f"lattice --n {n} --type 0 --box 1 --density 0.003 --u {u!r}",
                          OutputDir=str(tmp_path / "out"), TimeBegin=0.0, TimeMax=t_max, TimeBetSnapshot=t_max,
                          MaxSizeTimestep=t_max / 10, BoxSize=1.0, PERIODIC=True, DesNumNgb=ngb, MaxNumNgbDeviation=2,
                          OUTPUT_IN_DOUBLEPRECISION=True, **UNITS)
    sim = Simulation.from_file(params, progress=False)
    sim.run()
    assert sim.step >= 5
    with h5py.File(tmp_path / "out" / "snapshot_001.hdf5", "r") as f:
        g = f["PartType0"]
        order = np.argsort(g["ParticleIDs"][...])
        x, v = g["Coordinates"][...][order], g["Velocities"][...][order]
        uu, rho = g["InternalEnergy"][...], g["Density"][...]
    assert len(x) == n**3 and np.isfinite(x).all() and np.isfinite(rho).all() and np.isfinite(uu).all()
    x0 = lattice_positions(n, 1.0)
    assert np.abs(np.mod(x - x0 + 0.5, 1.0) - 0.5).max() < 1e-9
    assert np.abs(v).max() < 1e-9 * np.sqrt(u)
    assert np.abs(uu / u - 1).max() < 1e-9
    assert np.abs(rho / rho.mean() - 1).max() < 1e-9 and rho.min() > 0
