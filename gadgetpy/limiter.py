"""The neighbour timestep limiter with wake-up (Saitoh & Makino 2009; Durier & Dalla Vecchia 2012).

In SPH a particle on a long step must not sleep while a neighbour on a short step sends a shock
through it. After the active particles chose their new steps, every gas particle's step is capped
at ``factor`` times the shortest step among its neighbours (pairs closer than the larger of the
two smoothing lengths):

- an active particle simply takes the capped step;
- an inactive particle is woken: its current step is cut to end at the next time the capped step
  divides, and the part of its first half kick that it no longer gets is taken back (with the
  drift that part of the velocity has made since the step began), so that the particle is on
  the leapfrog of the shortened step (Durier & Dalla Vecchia 2012, sect. 3).

Neighbours come from a k-d tree (scipy.spatial.cKDTree, periodic boxes included).
"""
import numpy as np
from scipy.spatial import cKDTree

from gadgetpy.integrator import Integrator
from gadgetpy.io.ics import wrap_positions


def limit_timesteps(sim, factor):
    """Apply the limiter after ``sim._assign_timesteps()``; returns the number of particles woken."""
    p = sim.particles
    hsml = getattr(p, "hsml", None)
    if hsml is None or p.npart[0] == 0:
        return 0
    gas = p.slice(0)
    ngas = int(p.npart[0])
    active = sim.active
    active_gas = active[(active >= gas.start) & (active < gas.stop)] - gas.start
    if len(active_gas) == 0:
        return 0
    pos = p.pos[gas]
    box = sim.boxsize
    tree_all = cKDTree(pos, boxsize=box)
    tree_active = cKDTree(pos[active_gas], boxsize=box)
    step_active = p.ti_step[gas][active_gas]
    # pairs (active i, any j) closer than the largest smoothing length, all in compiled code;
    # then kept where they are closer than max(h_i, h_j)
    pairs = tree_active.sparse_distance_matrix(tree_all, float(hsml.max()), output_type="ndarray")
    i, j, d = pairs["i"], pairs["j"], pairs["v"]
    near = d < np.maximum(hsml[active_gas][i], hsml[j])
    shortest = np.full(ngas, np.iinfo(np.int64).max, dtype=np.int64)
    np.minimum.at(shortest, j[near], step_active[i[near]])
    cap = np.where(shortest < np.iinfo(np.int64).max, shortest * factor, np.iinfo(np.int64).max)
    step = p.ti_step[gas]
    too_long = step > cap
    if not too_long.any():
        return 0
    is_active = np.zeros(ngas, dtype=bool)
    is_active[active_gas] = True
    # active: cap the step they are about to begin
    capped_active = np.flatnonzero(too_long & is_active)
    if len(capped_active):
        ticks = Integrator.align(np.minimum(step[capped_active], cap[capped_active]), sim.ti)
        p.ti_step[gas.start + capped_active] = ticks
    # inactive: wake up
    woken = np.flatnonzero(too_long & ~is_active)
    if len(woken):
        j = gas.start + woken
        new_ticks = cap[woken]
        ti_end = (sim.ti // new_ticks + 1) * new_ticks  # next time the capped step divides
        old_end = p.ti_begin[j] + p.ti_step[j]
        ti_end = np.minimum(ti_end, old_end)
        begin = p.ti_begin[j]
        old_mid = begin + p.ti_step[j] // 2
        new_step = ti_end - begin
        new_mid = begin + new_step // 2
        # take back the part of the first half kick beyond the new midpoint (a signed kick), and
        # the drift that the taken-back velocity has made since the step began, so that the
        # particle is on the leapfrog of the shortened step
        v_before = p.vel[j].copy()
        sim._kick(j, old_mid, new_mid)
        drift = sim.integrator.per_particle("drift", begin, np.full(len(j), sim.ti, dtype=np.int64))
        p.pos[j] += (p.vel[j] - v_before) * drift[:, None]
        if sim.boxsize is not None:
            p.pos[j] = wrap_positions(p.pos[j], sim.boxsize)
        p.ti_step[j] = new_step
    return len(woken)
