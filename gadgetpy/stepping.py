"""Stepping: the kick-drift-kick leapfrog on GADGET's hierarchical timestep bins, the domain
update, the force computation of the modules, the sub-grid slot, new timesteps and the limiter
(a part of ``Simulation``; see gadgetpy.simulation for the order of a step and
gadgetpy.integrator for the factors and bins).
"""
import time as wallclock

import numpy as np

from gadgetpy import modules as modulereg
from gadgetpy.errors import UserError
from gadgetpy.integrator import ActiveSet, Integrator, Interval
from gadgetpy.io.ics import wrap_positions
from gadgetpy.timeline import TIMEBASE


class Stepping:
    def _update_domain(self, full=False):
        """Keep every particle on the rank that owns its cube (``parallel.domain``); every field
        of the table travels with its particle."""
        t0 = wallclock.perf_counter()
        old = self.particles
        work = None
        for module in getattr(self, "modules", []):
            w = module.work()
            if w is not None:
                work = w if work is None else work + w
        before = self.domain.decompositions
        new = self.domain.decompose(old, work) if full else self.domain.update(old, work)
        if self.domain.decompositions != before and self.comm.size > 1:
            self.info_log.write(f"domain decomposition {self.domain.decompositions} at step {self.step}: "
                                f"{len(self.domain.top_key)} top leaves\n")
        if new is not old:
            self.particles_changed(new)
        self.timings["domain"] += wallclock.perf_counter() - t0

    def particles_changed(self, new):
        """The particle set is now ``new`` (after an exchange or a change of the set): the modules
        refresh what they derived from it."""
        self.particles = new
        for module in self.modules:
            module.particles_changed(self)

    def _compute_forces(self):
        p = self.particles
        if self.active.all:
            p.acc[...] = 0.0
        else:
            p.acc[self.active.index] = 0.0
        for module in self.modules:
            t0 = wallclock.perf_counter()
            module.compute_forces(self, self.active)
            self.timings[module.id] += wallclock.perf_counter() - t0

    def kick(self, active, ti0, ti1):
        """Kick the particles of the ActiveSet ``active`` from ti0 to ti1 (arrays aligned with it):
        velocities with the accelerations, the modules' variables with their own kicks."""
        t0 = wallclock.perf_counter()
        if self.modules:
            p = self.particles
            interval = Interval(self.integrator, ti0, ti1)
            factor = interval.kick
            if active.all:  # everybody (active is then 0 .. n-1): no gather and scatter
                p.vel += p.acc * factor[:, None]
            else:
                p.vel[active.index] += p.acc[active.index] * factor[:, None]
            for module in self.modules:
                module.kick(self, active, interval)
        self.timings["kick"] += wallclock.perf_counter() - t0

    def _half_kick_forward(self):
        p, a = self.particles, self.active.index
        self.kick(self.active, p.ti_begin[a], p.ti_begin[a] + p.ti_step[a] // 2)
        if self.long_range is not None:  # TreePM: the long-range step that begins now (all particles)
            self.long_range.kick_forward(self)

    def _half_kick_to_now(self):
        p, a = self.particles, self.active.index
        self.kick(self.active, p.ti_begin[a] + p.ti_step[a] // 2, np.full(len(a), self.ti, dtype=np.int64))
        lr = self.long_range
        if lr is None:
            p.vel_pred[a] = p.vel[a]
            return
        # TreePM with the mesh on its own step: at that step's end every particle is active and gets
        # the long-range kick to now; otherwise the velocity holds the long-range kicks up to the
        # step's middle and the prediction adds the rest (gadgetpy.gravity.pmstep)
        t0 = wallclock.perf_counter()
        lr.close_and_open(self)
        p.vel_pred[a] = p.vel[a] + lr.predicted_offset(self, a)
        self.timings["kick"] += wallclock.perf_counter() - t0

    def _subgrid(self):
        """The sub-grid slot: after the second half kick, before the new timesteps (GADGET's
        cooling_and_starformation), each module over the step that ended for the active
        particles; changes of the particle set they asked for are applied after each module."""
        p, a = self.particles, self.active.index
        interval = None
        for module in self.modules:
            if type(module).subgrid is modulereg.Module.subgrid:
                continue
            t0 = wallclock.perf_counter()
            if interval is None:
                interval = Interval(self.integrator, p.ti_begin[a], np.full(len(a), self.ti, dtype=np.int64))
            module.subgrid(self, self.active, interval)
            if self.comm.max(int(self.lifecycle.pending())):  # every rank applies (collectives follow)
                self.lifecycle.apply()
                # births and deaths change the counts of the top-level nodes: the decomposition's
                # invariants are checked again (a force or potential computation may follow before
                # the next step's update: the energy log); on one rank nothing moves
                self._update_domain()
                p = self.particles
                self.active = ActiveSet(p, np.flatnonzero(p.ti_begin + p.ti_step == self.ti))
                a = self.active.index
                interval = None
            self.timings[module.id] += wallclock.perf_counter() - t0

    def _drift(self, ti0, ti1):
        """Everybody to ti1: positions with the velocity variable (leapfrog), predicted
        velocities with the accelerations, module variables by their own drift."""
        t0 = wallclock.perf_counter()
        p = self.particles
        interval = Interval(self.integrator, ti0, ti1)
        p.pos += p.vel * interval.drift
        if self.boxsize is not None:
            p.pos[:] = wrap_positions(p.pos, self.boxsize)
        if self.modules:
            p.vel_pred += p.acc * interval.kick
            if self.long_range is not None:
                p.vel_pred += p.acc_pm * interval.kick
            for module in self.modules:
                module.drift(self, interval)
        self.timings["drift"] += wallclock.perf_counter() - t0

    def _assign_timesteps(self):
        """New steps for the active particles: the smallest of MaxSizeTimestep and every module's
        criterion, as a power of two of ticks on which the current time lies."""
        t0 = wallclock.perf_counter()
        p, active = self.particles, self.active.index
        limit = np.full(len(active), np.inf)
        source = np.full(len(active), -1, dtype=np.int64)
        for k, module in enumerate(self.modules):
            dts = module.timestep_limit(self, self.active)
            if dts is not None:
                dts = np.asarray(dts, dtype=np.float64)
                smaller = dts < limit
                limit[smaller] = dts[smaller]
                source[smaller] = k
        ticks = self.integrator.ticks_for(limit, self.ti, self.time.a)
        if self.long_range is not None:  # TreePM: the particles' steps nest in the long-range step
            ticks = self.long_range.cap(ticks)
        # outputs do not cut the steps (GADGET-4): a snapshot inside a step is written from the
        # particles drifted and predicted to its time (Stepping._drift_to_outputs)
        ticks = Integrator.align(ticks, self.ti)
        step = ticks * self.timeline.interval  # in the time variable (d ln a if comoving)
        too_small = (ticks == 0) | (step < self.params["MinSizeTimestep"])
        if too_small.any():  # (on the rank that has the particle; parallel.failure stops the others)
            i = int(np.flatnonzero(too_small)[0])
            j = int(active[i])
            who = self.modules[source[i]].name if source[i] >= 0 else "MaxSizeTimestep"
            raise UserError(f"{self.source}: the timestep of particle ID {int(p.ids[j])} (type {int(p.ptype[j])}, "
                            f"position {p.pos[j].tolist()}) would be {limit[i]:.6g}, set by {who}, below "
                            f"MinSizeTimestep = {self.params['MinSizeTimestep']} (or one tick of the timeline, "
                            f"{self.timeline.interval:.3g}) at time {self.time.t:.8g}; the run stops")
        p.ti_begin[active] = self.ti
        p.ti_step[active] = ticks
        self.timings["timesteps"] += wallclock.perf_counter() - t0

    def _limit_timesteps(self):
        if self.params["TimestepLimiter"] and self.comm.sum(int(self.particles.npart[0])) and \
                hasattr(self.particles, "hsml"):
            t0 = wallclock.perf_counter()
            from gadgetpy.limiter import limit_timesteps

            self.woken = limit_timesteps(self, self.params["TimestepLimiterFactor"])
            self.timings["timesteps"] += wallclock.perf_counter() - t0

    def _next_sync_point(self):
        p = self.particles
        ti_next = int((p.ti_begin + p.ti_step).min()) if p.n else TIMEBASE
        ti_next = int(self.comm.min(np.int64(ti_next)))
        return min(ti_next, TIMEBASE)

    def _drift_to_outputs(self, ti_next):
        """Snapshots due before the next sync point ti_next, as GADGET-4 writes them: every particle
        drifted to the output time (positions with the leapfrog's velocity, predicted velocities
        and the modules' predicted variables), no step cut and no force computed there. The drift
        to ti_next then goes on from the output time. (An output at ti_next itself is written
        after that step, by _outputs_due.)"""
        while self.next_output < len(self.outputs) and int(self.outputs[self.next_output]) < ti_next:
            ti_out = int(self.outputs[self.next_output])
            if ti_out > self.ti:
                self._drift(self.ti, ti_out)
                self.ti = ti_out
                self.time.ti = ti_out
            self.write_snapshot(self.time.t)
            self.next_output += 1
