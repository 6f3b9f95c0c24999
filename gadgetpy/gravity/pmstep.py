"""The long-range step of TreePM: the mesh force on a timestep of its own, as GADGET does it.

With PMGRID the force splits into a short-range part (the tree within RCUT r_s) and a long-range
part (the mesh), smooth on the split scale r_s. Particles take many of their own steps while the
mesh force changes little, so GADGET computes the mesh force of all particles once per long-range
step and integrates it with a leapfrog of its own, the short-range tree force per timestep bin
(Springel 2005, MNRAS 364, 1105, sec. 4; GADGET-2's timestep.c). Here:

- at a long-range step's end (the start: every particle), the mesh force of all particles at
  their positions then is computed into ``acc_pm``; every particle gets the kick from the middle
  of the old step to now with it, and, once the new step is chosen, the kick from now to its
  middle (kick-drift-kick: the force at the end of a step closes it and opens the next);
- every particle's own step is at most the long-range step, so the steps nest in it and the
  whole set is active at its ends; the particle's timestep criterion sees the total
  acceleration (short + long range), as GADGET's get_timestep does;
- a predicted velocity (``vel_pred``, used by SPH and written to snapshots) adds the long-range
  kick from the tick the velocity holds it to, to the current time.

The step is the largest power of two of ticks that is at most the MaxSizeTimestep bin, divides
the current tick and, in comoving runs, obeys GADGET-2's displacement constraint
(find_dt_displacement_constraint): the rms velocity of each particle type may move a particle by
at most MaxRMSDisplacementFac of min(its type's mean interparticle spacing, r_s) in one step,

    d ln a = MaxRMSDisplacementFac a^2 H(a) min(d_mean, r_s) / sqrt(<p^2>),

with p = a^2 dx/dt the velocity variable (comoving dx/dt = p / a^2, d ln a = H dt) and
d_mean = (m_min / (Omega_type rho_crit))^(1/3), Omega_type = OmegaBaryon for gas and
Omega0 - OmegaBaryon for the other types (a type with Omega_type = 0 uses r_s alone). Runs
that are not comoving have no such constraint (GADGET-2 neither): the step is the MaxSizeTimestep
bin.
"""
import math

import numpy as np

from gadgetpy.integrator import Integrator


class LongRangeStep:
    """The state of the long-range step: ``ti_begin``, ``ti_step`` (ticks), ``kicked_to`` (the tick
    up to which every particle's velocity holds the long-range kicks), whether the mesh force in
    ``acc_pm`` was computed at the current tick and not yet used (``fresh``)."""

    def __init__(self, sim, rs, factor):
        self.sim = sim
        self.rs = float(rs)
        self.factor = float(factor)
        self.ti_begin = 0
        self.ti_step = 0
        self.kicked_to = 0
        self.started = False
        self.fresh = False
        self.computations = 0  # mesh computations of this job (the cost report and the tests)

    # ------------------------------------------------------------------ state
    def due(self, ti):
        """A mesh force is due at tick ti: at the start and at each long-range step's end."""
        return not self.started or ti == self.ti_begin + self.ti_step

    @property
    def middle(self):
        return self.ti_begin + self.ti_step // 2

    def state(self):
        return {"pm_ti_begin": np.int64(self.ti_begin), "pm_ti_step": np.int64(self.ti_step),
                "pm_kicked_to": np.int64(self.kicked_to), "pm_started": np.int64(self.started)}

    def restore(self, state):
        self.ti_begin = int(state["pm_ti_begin"])
        self.ti_step = int(state["pm_ti_step"])
        self.kicked_to = int(state["pm_kicked_to"])
        self.started = bool(state["pm_started"])
        self.fresh = False

    # ------------------------------------------------------------------ the core's calls
    def close_and_open(self, sim):
        """After the forces of a step (the core's second half kick): if the mesh force was just
        computed, kick every particle from the old step's middle to now with it and choose the
        next long-range step (which begins now)."""
        if not self.fresh:
            return
        ti = sim.ti
        p = sim.particles
        if self.started and ti != self.kicked_to:
            p.vel += p.acc_pm * sim.integrator.kick_factor(self.kicked_to, ti)
        self.kicked_to = ti
        self.ti_begin = ti
        self.ti_step = self._choose_step(sim)
        self.started = True
        self.fresh = False
        if sim.comm.is_root and getattr(sim, "info_log", None) is not None:
            span = sim.timeline.interval * self.ti_step
            sim.info_log.write(f"long-range (PM) step at step {sim.step}, time {sim.time.t:.10g}: {self.ti_step} ticks "
                               f"(d{'ln a' if sim.comoving else 't'} = {span:.6g})\n")

    def kick_forward(self, sim):
        """The first half kick of the long-range step that begins now (the core's first half kick)."""
        if self.kicked_to == sim.ti == self.ti_begin and self.ti_step > 0:
            p = sim.particles
            p.vel += p.acc_pm * sim.integrator.kick_factor(self.ti_begin, self.middle)
            self.kicked_to = self.middle

    def predicted_offset(self, sim, index):
        """Long-range kick from ``kicked_to`` to now of the particles ``index`` (added to their
        velocity to predict it at the current time)."""
        if self.kicked_to == sim.ti:
            return 0.0
        return sim.particles.acc_pm[index] * sim.integrator.kick_factor(self.kicked_to, sim.ti)

    def cap(self, ticks):
        """Particle steps at most the long-range step."""
        return np.minimum(ticks, self.ti_step) if self.ti_step > 0 else ticks

    # ------------------------------------------------------------------ the step
    def _choose_step(self, sim):
        integ = sim.integrator
        ticks = integ.max_step_ticks
        if sim.comoving:
            dlna = self._displacement_limit(sim)
            if math.isfinite(dlna):
                ticks = min(ticks, max(int(dlna / sim.timeline.interval), 0))
        if ticks < 1:
            from gadgetpy.errors import UserError

            raise UserError(f"{sim.source}: the long-range (PM) step would be below one tick of the timeline "
                            f"at time {sim.time.t:.8g} (MaxRMSDisplacementFac {self.factor})")
        power = 1 << (int(ticks).bit_length() - 1)  # the largest power of two <= ticks
        return int(Integrator.align(np.array([power], dtype=np.int64), sim.ti)[0])

    def _displacement_limit(self, sim):
        """GADGET-2's displacement constraint in d ln a (module docstring); inf without velocities."""
        p, comm = sim.particles, sim.comm
        a = float(sim.time.a)
        params = sim.params
        cosmo = sim.integrator.cosmology
        G = float(sim.units.G)
        rho_crit = 3.0 * float(cosmo.H0) ** 2 / (8.0 * math.pi * G)
        omega_b = float(params["OmegaBaryon"])
        omega0 = float(params["Omega0"])
        v2 = np.zeros(6)
        count = np.zeros(6)
        m_min = np.full(6, np.inf)
        for t in range(6):
            sl = slice(int(p.offsets[t]), int(p.offsets[t + 1]))
            if sl.stop > sl.start:
                v2[t] = float(np.einsum("ij,ij->", p.vel[sl], p.vel[sl]))
                count[t] = sl.stop - sl.start
                m_min[t] = float(p.mass[sl].min())
        v2 = comm.exact_sum(v2)
        count = comm.exact_sum(count)
        m_min = np.array([comm.min(float(m)) for m in m_min])
        best = math.inf
        for t in range(6):
            if count[t] == 0 or v2[t] <= 0.0:
                continue
            omega = omega_b if t == 0 else omega0 - omega_b
            dmean = (m_min[t] / (omega * rho_crit)) ** (1.0 / 3.0) if omega > 0 else math.inf
            length = min(dmean, self.rs)
            best = min(best, self.factor * a * a * float(cosmo.H(a)) * length / math.sqrt(v2[t] / count[t]))
        return best
