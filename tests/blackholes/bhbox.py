"""A uniform periodic gas lattice (kpc, 1e10 Msun, km/s; n_H = 1 cm^-3, c_s = 10 km/s) with black
holes placed in it, no gravity: SPH forces cancel on the lattice, so the gas stays the uniform medium
the Bondi rate refers to until black holes swallow or heat it. Shared by the black-hole tests."""
import os
import sys

import numpy as np

from gadgetpy.units import PROTONMASS, Units
from testutils import write_hdf5_ics_independently, write_params

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tests", "starformation"))
from sfbox import assert_same_bits, read, run  # noqa: E402,F401  (the star formation tests' run helpers)
UNITS = Units(3.085678e21, 1.989e43, 1e5)
RHO = 1.0 * PROTONMASS / 0.76 / UNITS.density  # n_H = 1 cm^-3, X = 0.76
GAMMA = 5.0 / 3.0
C_S = 10.0
U = C_S**2 / (GAMMA * (GAMMA - 1.0))


def box(d, n=12, bh_pos=((0.5, 0.5, 0.5),), bh_mass=(1e-4,), bh_dyn=None, bh_vel=None, gas_vel=None, t_end=0.004,
        dt=0.0005, snap=None, jitter=0.0, extra=None):
    """ICs and parameters in folder d: n^3 gas particles in a 1 kpc box and black holes at bh_pos
    with BH_Mass bh_mass (dynamical masses bh_dyn, default the same), velocities bh_vel; gas_vel: a
    function of the positions (default at rest); jitter: random displacement of the gas (fraction of
    the spacing)."""
    g = (np.arange(n) + 0.5) / n
    pos = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    if jitter:
        pos = (pos + jitter / n * np.random.default_rng(5).uniform(-1, 1, pos.shape)) % 1.0
    ng, nb = len(pos), len(bh_pos)
    vel = np.zeros((ng, 3)) if gas_vel is None else gas_vel(pos)
    bh_dyn = bh_mass if bh_dyn is None else bh_dyn
    particles = {0: {"Coordinates": pos, "Velocities": vel, "ParticleIDs": np.arange(1, ng + 1, dtype=np.uint64),
                     "InternalEnergy": np.full(ng, U), "Masses": np.full(ng, RHO / ng)},
                 5: {"Coordinates": np.asarray(bh_pos, dtype=float),
                     "Velocities": np.zeros((nb, 3)) if bh_vel is None else np.asarray(bh_vel, dtype=float),
                     "ParticleIDs": np.arange(ng + 1, ng + nb + 1, dtype=np.uint64),
                     "Masses": np.asarray(bh_dyn, dtype=float), "BH_Mass": np.asarray(bh_mass, dtype=float)}}
    write_hdf5_ics_independently(os.path.join(d, "ics.hdf5"), particles, box=1.0)
    values = dict(InitCondFile=os.path.join(d, "ics.hdf5"), OutputDir=os.path.join(d, "out"), TimeBegin=0.0,
                  TimeMax=t_end, TimeBetSnapshot=snap or t_end / 2, MaxSizeTimestep=dt, BoxSize=1.0, PERIODIC=True,
                  DesNumNgb=64, MaxNumNgbDeviation=1, GAMMA=GAMMA, BLACK_HOLES=True, BlackHoleAccretionFactor=1.0,
                  BlackHoleEddingtonFactor=1.0, BlackHoleRadiativeEfficiency=0.1, BlackHoleFeedbackFactor=0.0,
                  BlackHoleNgbFactor=2.0, UnitLength_in_cm=UNITS.length, UnitMass_in_g=UNITS.mass,
                  UnitVelocity_in_cm_per_s=UNITS.velocity, OUTPUT_IN_DOUBLEPRECISION=True, RandomSeed=42,
                  DebugCheckUniqueIDs=True, TimeLimitCPU=1e6, TimeBetStatistics=0.0)
    values.update(extra or {})
    return write_params(os.path.join(d, "p.yml"), **values)


def simulation(params):
    from gadgetpy.params import loader
    from gadgetpy.simulation import Simulation

    return Simulation(loader.load(params), progress=False)


def details(out):
    """The details log as {column: array} (IDs as uint64)."""
    with open(os.path.join(out, "blackhole_details.txt")) as f:
        names = f.readline()[2:].split()
        rows = [line.split() for line in f if not line.startswith("#")]
    cols = list(zip(*rows))
    return {name: (np.array(c, dtype=np.uint64) if name in ("ID", "step", "ngb") else np.array(c, dtype=float))
            for name, c in zip(names, cols)}
