"""Repositioning to the potential minimum (BH_REPOSITION_ON_POTMIN) and the parameter checks."""
import numpy as np
import pytest

import bhbox
from gadgetpy.errors import ParameterError
from testutils import write_hdf5_ics_independently, write_params


def _params(d, extra=None):
    """A 10^3 gas lattice in open space (no periodic box), a heavy dark-matter particle (1e-2, three
    times the gas) 0.12 kpc from the black hole, self-gravity with the potential evaluated."""
    n = 10
    g = (np.arange(n) + 0.5) / n
    gas = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    ng = len(gas)
    parts = {0: {"Coordinates": gas, "Velocities": np.zeros((ng, 3)), "ParticleIDs": np.arange(1, ng + 1, dtype=np.uint64),
                 "Masses": np.full(ng, bhbox.RHO / ng), "InternalEnergy": np.full(ng, bhbox.U)},
             1: {"Coordinates": np.array([[0.62, 0.5, 0.5]]), "Velocities": np.zeros((1, 3)), "Masses": np.array([1e-2]),
                 "ParticleIDs": np.array([ng + 1], dtype=np.uint64)},
             5: {"Coordinates": np.array([[0.5, 0.5, 0.5]]), "Velocities": np.zeros((1, 3)), "Masses": np.array([1e-6]),
                 "ParticleIDs": np.array([ng + 2], dtype=np.uint64), "BH_Mass": np.array([1e-6])}}
    write_hdf5_ics_independently(d / "ics.hdf5", parts)
    u = bhbox.UNITS
    values = dict(InitCondFile=str(d / "ics.hdf5"), OutputDir=str(d / "out"), TimeBegin=0.0, TimeMax=1e-5,
                  TimeBetSnapshot=1e-5, MaxSizeTimestep=1e-5, DesNumNgb=32, MaxNumNgbDeviation=1, BLACK_HOLES=True,
                  BH_REPOSITION_ON_POTMIN=True, SELFGRAVITY=True, EVALPOTENTIAL=True, BlackHoleFeedbackFactor=0.0,
                  SofteningComovingClass1=0.01, SofteningMaxPhysClass1=0.01, SofteningClassOfPartType0=1,
                  SofteningClassOfPartType1=1, SofteningClassOfPartType5=1, UnitLength_in_cm=u.length,
                  UnitMass_in_g=u.mass, UnitVelocity_in_cm_per_s=u.velocity, TimeLimitCPU=1e6)
    values.update(extra or {})
    return write_params(d / "p.yml", **values)


def test_black_hole_moves_to_its_neighbours_potential_minimum(tmp_path):
    """At its step the black hole jumps to the gas neighbour (within its h) of the lowest potential, as
    the gravity module left it in the field pot (recorded just before the module's sub-grid call): the
    lattice point next to the heavy particle's side."""
    sim = bhbox.simulation(_params(tmp_path))
    module = next(m for m in sim.modules if m.id == "blackholes")
    subgrid = module.subgrid
    seen = []

    def wrapped(s, active, interval):
        p = s.particles
        gas = p.slice(0)
        before = (p.pos[gas].copy(), p.pot[gas].copy(), p.pos[p.slice(5)][0].copy(), float(p.pot[p.slice(5)][0]))
        subgrid(s, active, interval)
        seen.append((before, p.pos[p.slice(5)][0].copy(), float(p.bh_hsml[0])))

    module.subgrid = wrapped
    sim.run()
    assert len(seen) >= 1 and module.stats["repositioned"] >= 1
    (gas_pos, gas_pot, bh_pos, bh_pot), new_pos, h = seen[0]
    near = np.flatnonzero(np.linalg.norm(gas_pos - bh_pos, axis=1) < h)
    best = near[np.argmin(gas_pot[near])]
    assert gas_pot[best] < bh_pot
    assert np.allclose(new_pos, gas_pos[best], rtol=0, atol=1e-12)
    assert gas_pos[best][0] > 0.5  # towards the heavy particle at x = 0.62


def test_parameter_errors(tmp_path):
    """Repositioning without the per-step potential, and seeding without on-the-fly FOF, stop with a
    ParameterError naming the keys."""
    with pytest.raises(ParameterError, match="EVALPOTENTIAL"):
        bhbox.simulation(_params(tmp_path, dict(EVALPOTENTIAL=False)))
    with pytest.raises(ParameterError, match="TimeBetOnTheFlyFoF"):
        bhbox.simulation(_params(tmp_path, dict(BH_REPOSITION_ON_POTMIN=False, MinFoFMassForNewSeed=1.0)))
