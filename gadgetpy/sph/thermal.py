"""The thermal interface of SPH for sub-grid modules (cooling, star formation, feedback, winds):
``sim.hydro`` when the SPH module is on, None otherwise.

Sub-grid modules never touch the evolved variable (the entropic function A) or SPH's internals;
they read and set physical quantities, and SPH keeps A consistent:

    hydro.u(idx)                     physical specific energy of gas particles idx (type-relative)
                                     at the current time (A predicted: A + dA/dt lag)
    hydro.state(idx)                 (u, du_dt, density) of idx in one call (the same values)
    hydro.set_u(idx, u[, rho])       set it: A is chosen so that the prediction at the current time
                                     gives u (for an active particle in the sub-grid slot the lag is
                                     zero and A itself is set); p.u follows
    hydro.density(idx)               physical density of the equation of state (pressure-entropy
                                     SPH: y / A^(1/gamma))
    hydro.du_dt(idx)                 the hydrodynamic du/dt of the step (viscous heating, conduction,
                                     adiabatic work is in A's constancy: physical du/dt from dA/dt)
    hydro.set_pressure_override(idx, P)   the pressure the force loop uses for these particles
                                     (physical; the Springel & Hernquist effective equation of
                                     state); clear_pressure_override(idx) ends it
    hydro.decouple(idx, until_tick)  hydrodynamically decoupled until that tick (wind particles):
                                     neither sources nor targets of hydrodynamic forces (the SPH
                                     loops run on the particle set without them: the others' h,
                                     densities and forces are what they would be if the decoupled
                                     particles were not there)
    hydro.cooling_allowed(idx)       False while the field sph_no_cooling_until is in the future
                                     (blastwave feedback switches cooling off, Stinson et al. 2006)
    hydro.set_no_cooling_until(idx, tick)

For a numba kernel that reads and sets the energies of many particles in one pass (cooling, every
step, on all the active gas), without the gathers and scatters of the calls above:

    hydro.kernel_fields(idx)         None unless the gas follows the entropy formulation (not
                                     pressure-entropy SPH, not isothermal: use state and set_u then);
                                     else a KernelFields tuple: the physical density of idx, its
                                     power rho^(gamma-1), and the whole particle fields the kernel
                                     reads and writes in place (entropy, dA/dt, lag, u, the no-cooling
                                     tick), with gamma - 1
    entropy_state(A, dAdt, lag, rg, g1)  -> (u, du/dt) of one particle, the bits of state()
    entropy_for_u(u, dAdt, lag, rg, g1)  -> (A, u): what set_u() stores in the entropy and in u

The override and the decoupling cost nothing unless a module enables them in its setup
(``enable_pressure_override``, ``enable_decoupling``), on every rank.
"""
from typing import NamedTuple

import numpy as np
from numba import njit

from gadgetpy.sph.module import predicted_entropy


class KernelFields(NamedTuple):
    """What a kernel needs to read and set the energies of gas particles idx (kernel_fields):
    rho, rg are aligned with idx; the fields are whole (type-relative) arrays, indexed by idx."""
    rho: np.ndarray  # physical density of idx (density(idx))
    rg: np.ndarray  # rho^(gamma - 1), numpy's power (the bits state() and set_u() use)
    entropy: np.ndarray  # A (written by entropy_for_u's first value)
    dAdt: np.ndarray
    lag: np.ndarray  # t - t_A: A is predicted as A + dA/dt lag
    u: np.ndarray  # the field u (written by entropy_for_u's second value)
    no_cooling_until: np.ndarray  # tick: radiative cooling off while it is > the current tick
    g1: float  # gamma - 1


@njit(cache=True, error_model="numpy")
def _predicted(A, dAdt, lag):
    """A + dA/dt lag, at least A / 2 when lag > 0 (sph.module.predicted_entropy, one particle; as
    np.maximum: nan propagates)."""
    a = A + dAdt * lag
    if lag > 0.0:
        h = 0.5 * A
        return a if (a >= h or a != a) else h
    return a


@njit(cache=True, error_model="numpy")
def entropy_state(A, dAdt, lag, rg, g1):
    """u and du/dt of one particle of the entropy formulation (A, dA/dt and lag its fields, rg =
    rho_phys^(gamma-1)): the operations of Thermal.state, so the same bits."""
    return _predicted(A, dAdt, lag) * rg / g1, dAdt * rg / g1


@njit(cache=True, error_model="numpy")
def entropy_for_u(u, dAdt, lag, rg, g1):
    """(A, u_field): the entropy that Thermal.set_u stores for the physical energy u (so that the
    prediction at the current time gives u), and the u that SPH then stores in its field u (from the
    predicted A, as SPHModule._set_u); the operations of both, so the same bits."""
    A = g1 * u / rg - dAdt * lag
    return A, _predicted(A, dAdt, lag) * rg / g1


class Thermal:
    def __init__(self, sph, sim):
        self.sph = sph
        self.sim = sim

    # ---------------------------------------------------------------- energies
    def _a3inv(self):
        return self.sph._a3inv(self.sim.time.a)

    def _predicted_a(self, idx):
        p = self.sim.particles
        return predicted_entropy(p.entropy[idx], p.dAdt[idx], self.sph.lag[idx])

    def density(self, idx):
        p, sph = self.sim.particles, self.sph
        if sph.pressure_entropy:
            rho = sph.y[idx] / self._predicted_a(idx) ** (1.0 / sph.gamma)
        else:
            rho = p.rho[idx]
        return rho * self._a3inv()

    def u(self, idx):
        sph = self.sph
        if sph.isothermal:
            return self.sim.particles.u[idx].copy()
        g1 = sph.gamma - 1.0
        if sph.pressure_entropy:  # u = A^(1/gamma) y_phys^(gamma-1) / (gamma-1)
            a = self._predicted_a(idx)
            return a ** (1.0 / sph.gamma) * (sph.y[idx] * self._a3inv()) ** g1 / g1
        return self._predicted_a(idx) * self.density(idx) ** g1 / g1

    def state(self, idx):
        """(u(idx), du_dt(idx), density(idx)) in one call: the same values, with one prediction of A
        and one power of the density instead of one per call (for a module that needs all three,
        as cooling does every step)."""
        p, sph = self.sim.particles, self.sph
        if sph.isothermal:
            return p.u[idx].copy(), np.zeros(len(np.atleast_1d(idx))), self.density(idx)
        g1 = sph.gamma - 1.0
        a3inv = self._a3inv()
        a = self._predicted_a(idx)
        if sph.pressure_entropy:
            y = sph.y[idx]
            a1 = a ** (1.0 / sph.gamma)
            u = a1 * (y * a3inv) ** g1 / g1
            rho = y / a1 * a3inv
            return u, p.dAdt[idx] * rho ** g1 / g1, rho
        rho = p.rho[idx] * a3inv
        rg = rho ** g1
        return a * rg / g1, p.dAdt[idx] * rg / g1, rho

    def set_u(self, idx, u, rho=None):
        """rho: density(idx) if the caller has it (from state), else computed (pressure-entropy SPH
        does not need it)."""
        p, sph = self.sim.particles, self.sph
        idx = np.asarray(idx, dtype=np.int64)
        u = np.asarray(u, dtype=np.float64)
        if sph.isothermal:
            p.u[idx] = u
            return
        g1 = sph.gamma - 1.0
        if sph.pressure_entropy:
            a_pred = (g1 * u / (sph.y[idx] * self._a3inv()) ** g1) ** sph.gamma
        else:
            a_pred = g1 * u / (self.density(idx) if rho is None else rho) ** g1
        p.entropy[idx] = a_pred - p.dAdt[idx] * sph.lag[idx]
        sph._set_u(self.sim, idx)

    def kernel_fields(self, idx):
        """KernelFields for a numba kernel over gas particles idx (with entropy_state and entropy_for_u),
        or None where the gas does not follow the entropy formulation (pressure-entropy SPH, isothermal
        gas: the kernel's caller uses state and set_u)."""
        p, sph = self.sim.particles, self.sph
        if sph.isothermal or sph.pressure_entropy:
            return None
        g1 = sph.gamma - 1.0
        rho = p.rho[idx] * self._a3inv()
        return KernelFields(rho, rho ** g1, p.entropy, p.dAdt, sph.lag, p.u, p.sph_no_cooling_until, g1)

    def du_dt(self, idx):
        """Physical du/dt from the hydrodynamics of the last force computation."""
        p, sph = self.sim.particles, self.sph
        if sph.isothermal:
            return np.zeros(len(np.atleast_1d(idx)))
        g1 = sph.gamma - 1.0
        return p.dAdt[idx] * self.density(idx) ** g1 / g1

    # ---------------------------------------------------------------- overrides
    def enable_pressure_override(self):
        self.sim.particles.allocate("sph_pressure_override")
        self.sph.pressure_override = True

    def set_pressure_override(self, idx, pressure):
        self.sim.particles.sph_pressure_override[idx] = pressure

    def clear_pressure_override(self, idx):
        self.sim.particles.sph_pressure_override[idx] = -1.0

    def enable_decoupling(self):
        self.sph.decoupling = True

    def decouple(self, idx, until_tick):
        self.sim.particles.sph_decoupled_until[idx] = until_tick

    def decoupled(self):
        """Mask over the gas: decoupled now."""
        return self.sim.particles.sph_decoupled_until > self.sim.ti

    def cooling_allowed(self, idx):
        return self.sim.particles.sph_no_cooling_until[idx] <= self.sim.ti

    def set_no_cooling_until(self, idx, tick):
        self.sim.particles.sph_no_cooling_until[idx] = tick
