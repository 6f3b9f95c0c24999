"""Artificial conduction (Price 2008) in a Sedov hot spot: the energy bookkeeping of the
pairwise exchange with individual timesteps.

The conduction term moves energy between the members of a pair antisymmetrically,
m_i du_i/dt|_ij = -m_j du_j/dt|_ij (forces.py: v_sig,u, rho_ij and the mean kernel gradient are
symmetric in i and j). Kicked over the same interval with the same rates (GADGET's half kicks at
both ends of a step), the pair's exchange therefore conserves energy to round-off, whatever the
step: what the time integration gets wrong is the value of u, not the total. Two ways to break it,
both found in the Sedov run with ArtCondConst 1 (docs/tradeoff.md: "loses 6.7%"):

1. the energy log's first line read 1.12 E: the prediction of A back to the step's start (just
   after the first half kick) was floored at half the kicked A, which for a cold particle next to
   the hot spot (A grows ~1e6-fold in half a step) replaced its A by half the kicked one;
2. the cold partners of the hot particles sat on steps twice as long as the hot ones' (Courant
   v_sig c_cold + c_hot against the hot pairs' 2 c_hot) and applied the rate of the step's start
   for the whole of it while the hot partner's u fell: +4.7% in the first steps.
"""
import os

import numpy as np
import yaml

from gadgetpy.ic import make_from_command
from gadgetpy.simulation import Simulation

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _hot_spot(tmp_path, n=16, **keys):
    """The Sedov scene (params/sedov.yml: E = 1 in 32 particles, P0 = 1e-6) at n^3 with
    conduction on, set up (forces and timesteps at t = 0, the first half kick) but not run."""
    ics = str(tmp_path / "ics.hdf5")
    make_from_command(f"sedov --n {n} --ninject 32", ics, 3)
    with open(os.path.join(ROOT, "params", "sedov.yml")) as f:
        params = yaml.safe_load(f)
    params.update(InitCondFile=ics, OutputDir=str(tmp_path / "out"), ArtCondConst=1.0, MaxNumNgbDeviation=1.0,
                  **keys)
    path = tmp_path / "params.yml"
    with open(path, "w") as f:
        yaml.safe_dump(params, f)
    import h5py

    with h5py.File(ics, "r") as f:
        u0 = f["PartType0/InternalEnergy"][:]
        g = f["PartType0"]
        m0 = g["Masses"][:] if "Masses" in g else np.full(len(u0), f["Header"].attrs["MassTable"][0])
    return Simulation.from_file(str(path), progress=False), float(np.dot(m0, u0))


def test_energy_at_the_start_is_the_ics_energy(tmp_path):
    """After the first half kick, u predicted back to t = 0 is the ICs' u: sum m u equals the ICs'
    thermal energy to round-off (the particles are at rest: no kinetic energy). Bound: 1e-12
    relative (the prediction A_kicked - dA/dt dt / 2 cancels the kick to a few ulp of the kicked A,
    ~1e-16 of the total). Before the fix: 1.1215 of the ICs' 1.0000015."""
    sim, e_ics = _hot_spot(tmp_path)
    p = sim.particles
    thermal = float(np.dot(p.mass[: p.npart[0]], p.u))
    assert abs(thermal / e_ics - 1) < 1e-12, (thermal, e_ics)


def test_conduction_partners_share_the_step_of_the_hot_spot(tmp_path):
    """Exact conservation of the exchange needs both members of a pair on the same interval. At
    t = 0 only conduction changes A (the gas is at rest: no viscous heating), so the particles
    with dA/dt != 0 (beyond round-off) are the hot spot and its conduction partners; with the conduction's speed
    alpha_u v_sig,u in the pair's Courant signal velocity (forces.py) the cold partners' criterion
    2 C h / (c_c + c_h + alpha_u v_sig,u), v_sig,u = sqrt((gamma - 1) u_h) = 0.775 c_h for
    gamma 5/3, is within 2 / 1.775 = 1.13 of the hot particles' 2 C h / (2 c_h). Here that puts them
    on the hot spot's step (before: twice it, and the run gained 4.7% of its energy)."""
    sim, _ = _hot_spot(tmp_path)
    p = sim.particles
    ng = int(p.npart[0])
    hot = np.flatnonzero(p.u > 0.5 * p.u.max())
    hot_step = p.ti_step[hot]
    dt_hot = hot_step[0] * sim.timeline.interval
    # (the uniform background's pressures differ by round-off: rates ~1e-18 A / dt there)
    exchanging = np.flatnonzero(np.abs(p.dAdt[:ng]) * dt_hot > 1e-6 * p.entropy[:ng])
    assert len(hot) == 32 and len(exchanging) > 2 * len(hot)
    assert np.all(hot_step == hot_step[0])
    assert np.all(p.ti_step[exchanging] == hot_step[0]), np.unique(p.ti_step[exchanging] / hot_step[0])


def test_conduction_loss_limit_and_limiter_at_a_long_courant_step(tmp_path):
    """At CourantFac 0.3 the pair speed alone no longer keeps the partners together and the Courant
    step lets a particle lose up to 80% of its A in a step (the run drifted +1.05%; now +0.05%,
    docs/benchmarks.md). What the two added criteria guarantee, at t = 0: no particle's A falls by
    more than COND_LOSS of itself over its step (at a constant rate, so the kick's halving of A,
    a fall of more than half in a half step, is never reached), and every particle that its dA/dt
    changes by more than COND_SHARE of A over its step is on no longer a step than its shortest
    neighbour (r < max(h_i, h_j): the neighbours of the limiter, gadgetpy.limiter)."""
    from gadgetpy.limiter import NO_STEP, shortest_neighbour_step
    from gadgetpy.sph.module import COND_LOSS, COND_SHARE

    sim, _ = _hot_spot(tmp_path, CourantFac=0.3)
    p = sim.particles
    ng = int(p.npart[0])
    dt = p.ti_step[:ng] * sim.timeline.interval
    change = p.dAdt[:ng] * dt / p.entropy[:ng]
    assert change.min() >= -COND_LOSS * (1 + 1e-12) and change.min() < -0.2  # the limit binds
    strong = np.abs(change) > COND_SHARE
    assert strong.sum() > 100
    shortest = shortest_neighbour_step(p.pos[:ng], p.hsml, p.ti_step[:ng], np.ones(ng, dtype=bool), np.ones(3))
    assert np.all(shortest[strong] < NO_STEP)
    assert np.all(p.ti_step[:ng][strong] <= shortest[strong])
