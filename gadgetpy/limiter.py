"""The neighbour timestep limiter with wake-up (Saitoh & Makino 2009; Durier & Dalla Vecchia 2012).

In SPH a particle on a long step must not sleep while a neighbour on a short step sends a shock
through it. After the active particles chose their new steps, every gas particle's step is capped
at ``factor`` times the shortest step among its *active* neighbours (pairs closer than the larger
of the two smoothing lengths):

- an active particle simply takes the capped step;
- an inactive particle is woken: its current step is cut to end at the next time the capped step
  divides, and the part of its first half kick that it no longer gets is taken back (with the
  drift that part of the velocity has made since the step began), so that the particle is on
  the leapfrog of the shortened step (Durier & Dalla Vecchia 2012, sect. 3).

Neighbours come from the SPH cell grid (gadgetpy.sph.neighbours.Grid, periodic and stretched
boxes included): one numba pass over the cells, each particle gathering min ti_step over the
active particles of the cells within reach, r < max(h_i, h_j). Every particle writes only its
own minimum and a minimum does not depend on the order of the candidates, so the result is the
same bits on any thread count. A candidate cell is skipped when it holds no active particle or
when the gap between the two cells exceeds max(search radius of the target cell, hmax of the
active particles of the candidate cell); a target cell searches as far as the largest active h that
reaches it (neighbours.reach_radius), which keeps the search local in clustered sets.
"""
import numpy as np
from numba import njit, prange

from gadgetpy.integrator import ActiveSet, Integrator
from gadgetpy.io.ics import wrap_positions
from gadgetpy.parallel.comm import comm_of
from gadgetpy.sph.neighbours import Grid, alloc_buffers, gather_cells, reach_radius

NO_STEP = np.iinfo(np.int64).max


@njit(cache=True)
def _cell_stats(h, active, start):
    """Per cell: max h of all particles, max h of the active ones (0: none active)."""
    ncell = start.size - 1
    hall = np.zeros(ncell)
    hact = np.zeros(ncell)
    for c in range(ncell):
        for s in range(start[c], start[c + 1]):
            hall[c] = max(hall[c], h[s])
            if active[s]:
                hact[c] = max(hact[c], h[s])
    return hall, hact


@njit(cache=True, parallel=True)
def shortest_active_step(nc, cs, box, periodic, start, x, y, z, h, astart, ax, ay, az, ah, astep, hall, hact, reach,
                         step, factor):
    """For each particle (sorted order): the smallest step of an active particle j with
    r_ij < max(h_i, h_j) (NO_STEP when there is none). The active particles come as compact
    copies in cell order (``astart`` per cell, positions, h, step): the gather sees active
    candidates only, and skips cells without any. With ``factor`` > 0, a particle whose own
    ``step`` is at most factor x the shortest step among all candidates of its cell cannot be
    capped, and gets NO_STEP without the distance loop (the limiter's caps are unchanged)."""
    n = x.size
    ncell = start.size - 1
    out = np.full(n, NO_STEP, dtype=np.int64)
    for c in prange(ncell):
        if start[c + 1] == start[c]:
            continue
        bx, by, bz, bidx, _a, _b = alloc_buffers(np.int64(256))  # not a literal (sph.density)
        radius = max(hall[c], reach[c])
        m = gather_cells(c, radius, hall[c], hact, True, nc, cs, box, periodic, astart, ax, ay, az, bx, by, bz,
                         bidx)
        if m < 0:
            bx, by, bz, bidx, _a, _b = alloc_buffers(-m)
            m = gather_cells(c, radius, hall[c], hact, True, nc, cs, box, periodic, astart, ax, ay, az, bx, by, bz,
                             bidx)
        skip_below = -1  # a target with step <= skip_below cannot be capped
        if factor > 0:
            cmin = NO_STEP
            for k in range(m):
                cmin = min(cmin, astep[bidx[k]])
            if cmin < NO_STEP // factor:
                skip_below = factor * cmin
            else:
                skip_below = NO_STEP
        for i in range(start[c], start[c + 1]):
            if step[i] <= skip_below:
                continue
            xi = x[i]
            yi = y[i]
            zi = z[i]
            hi = h[i]
            best = NO_STEP
            for k in range(m):
                dx = bx[k] - xi
                dy = by[k] - yi
                dz = bz[k] - zi
                s = bidx[k]
                hm = max(hi, ah[s])
                st = astep[s]
                if dx * dx + dy * dy + dz * dz < hm * hm and st < best:
                    best = st
            out[i] = best
    return out


def shortest_neighbour_step(pos, hsml, step, active_mask, box, factor=0):
    """min ti_step of the active neighbours (r < max(h_i, h_j)) of every particle, original order;
    ``box`` None (open) or the (3,) periodic box. With ``factor`` > 0 only where it can cap the
    particle's own step (step > factor x the minimum); NO_STEP elsewhere."""
    n = len(pos)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    cs = 1.1 * float(np.median(hsml))
    grid = Grid(pos, box, cs)
    order = grid.order
    s_h = np.ascontiguousarray(hsml[order], dtype=np.float64)
    s_step = np.ascontiguousarray(step[order], dtype=np.int64)
    s_act = np.ascontiguousarray(active_mask[order])
    hall, hact = _cell_stats(s_h, s_act, grid.cell_start)
    if not s_act.any():
        return np.full(n, NO_STEP, dtype=np.int64)
    # the largest active h whose cell box reaches each cell: the search radius of that cell
    reach = reach_radius(hact, grid.cell_start, grid.nc, grid.cs, grid.periodic)
    sel = np.flatnonzero(s_act)  # ascending: still grouped by cell
    astart = np.zeros(grid.ncell + 1, dtype=np.int64)
    np.cumsum(np.bincount(grid.cell[sel], minlength=grid.ncell), out=astart[1:])
    res = shortest_active_step(grid.nc, grid.cs, grid.box, grid.periodic, grid.cell_start, grid.x, grid.y, grid.z,
                               s_h, astart, grid.x[sel], grid.y[sel], grid.z[sel], s_h[sel], s_step[sel], hall, hact,
                               reach, s_step, int(factor))
    out = np.empty(n, dtype=np.int64)
    out[order] = res
    return out


def limit_timesteps(sim, factor):
    """Apply the limiter after ``sim._assign_timesteps()``; returns the number of particles woken."""
    p = sim.particles
    hsml = getattr(p, "hsml", None)
    if hsml is None or comm_of(sim).sum(int(p.npart[0])) == 0:
        return 0
    gas = p.slice(0)
    ngas = int(p.npart[0])
    active_gas = sim.active.of_type(0)
    comm = comm_of(sim)
    if comm.sum(len(active_gas)) == 0:  # (decisions that lead to collectives are global)
        return 0
    step = p.ti_step[gas]
    # per-particle factors from the modules (SPH with conduction: 1 for the particles it changes
    # strongly, sph.module.SPHModule.limiter_factors); the smallest of all ranks decides what to search
    factors = np.full(ngas, int(factor), dtype=np.int64)
    for module in sim.modules:
        own = getattr(module, "limiter_factors", None)
        own = own(sim, factor) if own is not None else None
        if own is not None:
            factors = np.minimum(factors, own)
    fmin = int(comm.min(int(factors.min()) if ngas else int(factor)))
    longest = int(comm.max(int(step.max()) if ngas else 0))
    shortest_active = int(comm.min(int(step[active_gas].min()) if len(active_gas) else NO_STEP))
    if longest <= fmin * shortest_active:
        return 0  # no step can exceed factor x the shortest active one: nothing to cap (exact)
    is_active = np.zeros(ngas, dtype=bool)
    is_active[active_gas] = True
    box = None if sim.boxsize is None else np.broadcast_to(np.asarray(sim.boxsize, dtype=np.float64), (3,))
    pos, h = p.pos[gas], np.asarray(hsml, dtype=np.float64)
    if comm.size > 1:
        # the active gas of other ranks within max(h_i, h_j) of mine (ghosts, parallel.ghosts);
        # a minimum over integer steps: the same on any rank count
        from gadgetpy.parallel.ghosts import Ghosts

        ghosts = Ghosts(comm, getattr(sim, "domain", None), sim.boxsize)
        ghosts.describe(pos, np.ones(ngas, dtype=bool), h)
        ghosts.select(pos, h)
        gpos, gh, gstep, gact = ghosts.send(pos, h, step, is_active)
        pos, h = np.concatenate((pos, gpos)), np.concatenate((h, gh))
        ext_step, ext_active = np.concatenate((step, gstep)), np.concatenate((is_active, gact))
        shortest = shortest_neighbour_step(pos, h, ext_step, ext_active, box, fmin)[:ngas]
    else:
        shortest = shortest_neighbour_step(pos, h, step, is_active, box, fmin)
    cap = np.where(shortest < NO_STEP, shortest * factors, NO_STEP)
    too_long = step > cap
    if not too_long.any():
        return 0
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
        sim.kick(ActiveSet(p, j), old_mid, new_mid)
        drift = sim.integrator.per_particle("drift", begin, np.full(len(j), sim.ti, dtype=np.int64))
        p.pos[j] += (p.vel[j] - v_before) * drift[:, None]
        if sim.boxsize is not None:
            p.pos[j] = wrap_positions(p.pos[j], sim.boxsize)
        p.ti_step[j] = new_step
    return len(woken)
