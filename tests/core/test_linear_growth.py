"""A single long-wavelength plane wave in a comoving periodic box grows as the linear growth
factor D(a) of the Friedmann equation (issue 4: to 1%).

Before shell crossing a one-dimensional perturbation evolves exactly as the Zel'dovich
approximation says, x = q + D(a)/D(a0) psi0(q), so the displacement amplitude must follow
D(a)/D(a0) (Zel'dovich 1970). The ICs are a 16^3 lattice displaced along x by one sine wave of
the box length, with growing-mode velocities v = a H f D psi (snapshot convention sqrt(a) dx/dt).
The growth from a = 0.05 to a = 1 is a factor ~20 (LCDM); the amplitude stays a quarter of the
shell-crossing one. The 1% bound is the issue's. What is left comes mostly from discreteness:
the force of a 16^3 lattice on its fundamental mode is 0.3-0.4% stronger than the continuum's
4 pi G rho psi (measured with gadgetpy.gravity.accelerations: 1.0030 geometric theta 0.5-0.3,
1.0040 relative; an 8^3 lattice gives 1.0156 and grows 2.2% too fast by a = 0.8, which is why
this test uses 16^3), and it makes the growth exponent ~0.6 x that larger.
Gravity is TreePM (PMGRID 32 = 2 N^(1/3), ASMTH 1.25, RCUT 4.5): measured growth errors at
a = 0.8 +0.27% (EdS) and +0.31% (LCDM); tree + Ewald gave -0.18% and -0.15%, ~1.4x slower.
"""
import glob

import h5py
import numpy as np
import pytest

from testutils import write_hdf5_ics_independently, write_params
from gadgetpy.cosmology import Cosmology
from gadgetpy.simulation import Simulation
from gadgetpy.units import GRAVITY, HUBBLE, Units


@pytest.mark.parametrize("omega0, omega_lambda", [(1.0, 0.0), (0.3, 0.7)])
def test_plane_wave_grows_as_linear_theory(tmp_path, omega0, omega_lambda):
    n, box, a0 = 16, 100000.0, 0.05  # 100 Mpc/h in kpc/h
    units = Units(3.085678e21, 1.989e43, 1e5)
    cosmo = Cosmology(omega0, omega_lambda, units.H0)
    q = (np.stack(np.meshgrid(*[np.arange(n)] * 3, indexing="ij"), axis=-1).reshape(-1, 3) + 0.5) * (box / n)
    k = 2 * np.pi / box
    amplitude0 = 0.25 / k * cosmo.growth_factor(a0) / cosmo.growth_factor(1.0)  # shell crossing at k A D = 1
    psi = np.zeros_like(q)
    psi[:, 0] = amplitude0 * np.sin(k * q[:, 0])
    pos = np.mod(q + psi, box)
    hubble_a = float(cosmo.H(a0))
    vel = np.sqrt(a0) * hubble_a * cosmo.growth_rate(a0) * psi  # sqrt(a) dx/dt of the growing mode
    rho_crit = 3 * units.H0**2 / (8 * np.pi * units.G)
    mass = omega0 * rho_crit * box**3 / n**3
    ids = np.arange(1, n**3 + 1, dtype=np.uint64)
    write_hdf5_ics_independently(tmp_path / "ics.hdf5", {1: {"Coordinates": pos, "Velocities": vel,
                                                             "ParticleIDs": ids}},
                                 mass_table=[0, mass, 0, 0, 0, 0], box=box, time=a0)
    params = write_params(tmp_path / "p.yml", InitCondFile=str(tmp_path / "ics.hdf5"), OutputDir=str(tmp_path / "out"),
                          ComovingIntegrationOn=1, TimeBegin=a0, TimeMax=1.0, TimeOfFirstSnapshot=a0,
                          TimeBetSnapshot=2.0, MaxSizeTimestep=0.05, Omega0=omega0, OmegaLambda=omega_lambda,
                          HubbleParam=0.7, BoxSize=box, PERIODIC=True, SELFGRAVITY=True, PMGRID=2 * n, TypeOfOpeningCriterion=0,
                          ErrTolTheta=0.5, SofteningClassOfPartType1=1, SofteningComovingClass1=box / n / 30,
                          SofteningMaxPhysClass1=box / n / 30, OUTPUT_IN_DOUBLEPRECISION=True,
                          UnitLength_in_cm=3.085678e21, UnitMass_in_g=1.989e43, UnitVelocity_in_cm_per_s=1e5)
    Simulation.from_file(params, progress=False).run()
    snaps = sorted(glob.glob(str(tmp_path / "out" / "snapshot_*.hdf5")))
    assert len(snaps) == 6  # a = 0.05, 0.1, 0.2, 0.4, 0.8 and TimeMax = 1
    errors = []
    for snap in snaps:
        with h5py.File(snap, "r") as f:
            a = f["Header"].attrs["Time"]
            order = np.argsort(f["PartType1/ParticleIDs"][...])
            x = f["PartType1/Coordinates"][...][order]
        s = np.mod(x - q + box / 2, box) - box / 2  # periodic displacement
        measured = 2.0 * np.mean(s[:, 0] * np.sin(k * q[:, 0]))
        expected = amplitude0 * cosmo.growth_factor(a) / cosmo.growth_factor(a0)
        errors.append(measured / expected - 1)
        assert np.abs(s[:, 1:]).max() < 1e-3 * box / n  # no transverse motion
    print("relative growth errors", errors)
    assert max(np.abs(errors)) < 0.01
