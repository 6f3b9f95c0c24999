"""SPHModule: smoothed particle hydrodynamics plugged into a gadgetpy run.

Evolved variable: the entropic function A = P / rho^gamma of each gas particle (Springel &
Hernquist 2002), kicked with dA/dt like the velocities; ``sim.particles.u`` is kept equal to
A rho^(gamma-1) / (gamma-1) after every kick, so the core's thermal energy and the snapshots'
InternalEnergy are GADGET's. Between kicks, A and v are predicted at the current time as GADGET
does (A_pred = A + dA/dt (t - t_A), v_pred = v + a (t - t_v)); the per-particle lag t - t_A is
the field ``sph_lag`` (kick: lag -= dt, drift: lag += dt), which holds for hierarchical steps too.
Every per-particle array of the module is a row of the field table (``sph/declare.py``): the
domain exchange, restarts and the particle lifecycle move them with the particles.
See density.py and forces.py for the equations.

Comoving integration (ComovingIntegrationOn; GADGET-2's form, Springel 2005 sect. 3, hydra.c and
timestep.c). Positions x and smoothing lengths h are comoving, the velocity variable is the
canonical momentum p = a^2 dx/dt, densities rho are comoving (rho_phys = rho / a^3), the entropic
function A is the physical one (P_phys = A rho_phys^gamma), which adiabatic expansion leaves
unchanged. With the comoving pressure P = A rho^gamma = a^(3 gamma) P_phys, the physical equation
of motion d(a^2 dx/dt)/dt = -grad_x P_phys / rho_phys becomes

    dp/dt = a^(-3 (gamma - 1)) * h,   h = -grad_x P / rho (the SPH force of comoving x, rho, P)

so h is kicked with the hydro factor int dt / a^(3 (gamma - 1)) (integrator.hydrokick_factor),
gravity with int dt / a. Viscosity: the physical pair velocity along x_ij is
w = (p_ij . x_ij + a^2 H r^2) / (a r) (Hubble flow included), and the loop works in GADGET-2's
scaled velocities c = sqrt(gamma P / rho) = a^(3 (gamma - 1) / 2) c_phys, mu = a^(3 (gamma - 1) / 2) w
(fac_mu = a^(3 (gamma - 1) / 2) / a times (p_ij . x_ij + a^2 H r^2) / r), which puts the same
a^(-3 (gamma - 1)) in front of the viscous acceleration. Heating: du_phys/dt = a^(-2 - 3 (gamma - 1))
times the loop's sum (1/2) sum_j m_j Pi_ij (p_ij . x_ij + a^2 H r^2) W'_ij / r, hence

    dA/dt = (gamma - 1) / rho^(gamma - 1) * a^-2 * that sum        (physical time)
    (conduction: a^(-1 - 3 (gamma - 1) / 2) times its sum, the same conversions).

Timesteps (physical, turned into d ln a by the integrator), GADGET-2's timestep.c factors:
Courant 2 CourantFac a h / (a^(-3 (gamma - 1) / 2) v_sig), the kinematic step with the physical
acceleration g / a^2 + h / a^(3 gamma - 2), the smoothing-length step 3 CourantFac / |div_x p / a^2|
(the comoving h changes at that rate). The Balsara switch compares div_x p and curl_x p with
1e-4 c / (h fac_mu), GADGET-2's. Snapshot InternalEnergy is physical, u = A rho_phys^(gamma - 1) /
(gamma - 1); Density is comoving, as GADGET writes them.

The kicks: the core kicks the velocities with ``particles.acc`` times the gravity factor; for a gas
particle the module puts g + s h there with s = a^-(3 gamma - 4) at the force time (so that
acc / a^2 is the physical acceleration every timestep criterion wants) and adds h (K_hydro - s K_grav)
in its own kick (and the same to the predicted velocity in its drift), which makes the kick
exactly g K_grav + h K_hydro, as GADGET-2's. Module.kick and Module.drift are handed the interval
(``gadgetpy.integrator.Interval``: its ticks and factors), so the hydro kick factor of the same
interval is at hand.
"""
import math

import numpy as np

from gadgetpy import fields as fieldtable
from gadgetpy.errors import ParameterError
from gadgetpy.modules import Module
from gadgetpy.parallel.comm import comm_of
from gadgetpy.sph import kernels
from gadgetpy.sph.density import compute_densities
from gadgetpy.sph.forces import compute_forces
from gadgetpy.sph.neighbours import Grid, reach_radius

FIRST_RADIUS = 1.1  # the density loop's first search radius, in units of the guessed h
SPH_PAIR_COST = 10.0  # cost of a neighbour pair (both loops) in gravity interactions (domain balance)

# per-particle state kept between steps (fields sph_<key>, in restart files): grad-h factor, div v,
# |curl v|, signal velocity, sound speed, neighbour number; pressure-entropy SPH: y, dy/dh, dn/dh;
# the entropy's lag, neighbour pairs; comoving runs: the SPH acceleration h and its scale s
STATE_KEYS = ("f", "divv", "curl", "vsig", "csnd", "nngb", "y", "dydh", "dndh", "lag", "pairs")
COMOVING_KEYS = ("hacc", "hscale")
PE_INIT_ITERATIONS = 5
# conduction (ArtCondConst > 0): the largest fraction of A that its decrease may take in one step
# (timestep_limit), and the change of A over a step above which a particle takes no longer a step
# than its shortest active neighbour (limiter_factors); docs/benchmarks.md, "Conduction's energy"
COND_LOSS = 0.5
COND_SHARE = 0.5
FOUR_PI_3 = 4.0 * math.pi / 3.0


def predicted_entropy(entropy, dadt, lag):
    """A predicted at the current time, A + dA/dt lag. A forward prediction (lag > 0: past the
    middle of the step, where A was last kicked) is kept above A / 2, GADGET's floor against a
    decrease overshooting to a negative pressure. A backward one (lag < 0: just after the first
    half kick, the prediction back to the step's start) is not: it lies between the A of the
    step's start and the kicked A, both positive, and the floor there would replace the start's A
    by half the kicked one, i.e. raise the energy and pressure of a particle whose A grows more
    than twofold in half a step (a cold particle next to a hot one with conduction: Sedov with
    ArtCondConst 1 started at 1.12 E)."""
    a = entropy + dadt * lag
    return np.where(lag > 0.0, np.maximum(a, 0.5 * entropy), a)


def choose_kernel(params):
    """Kernel id from SPHKernel or the GADGET-4 Config flags (at most one may be on)."""
    name = params["SPHKernel"]
    if name:
        return kernels.kernel_id(name)
    flags = [(k, kid) for k, kid in (("CUBIC_SPLINE_KERNEL", kernels.CUBIC), ("WENDLAND_C2_KERNEL", kernels.WENDLAND_C2),
                                     ("WENDLAND_C4_KERNEL", kernels.WENDLAND_C4),
                                     ("WENDLAND_C6_KERNEL", kernels.WENDLAND_C6)) if params[k]]
    if len(flags) > 1:
        raise ParameterError(f"{params.source}: more than one kernel option is on: "
                             f"{', '.join(k for k, _ in flags)}")
    return flags[0][1] if flags else kernels.CUBIC


class _Field:
    """An attribute of the module that is the particle field ``sph_<name>`` of the run."""

    def __set_name__(self, owner, name):
        self.field = "sph_" + name.lstrip("_")

    def __get__(self, module, owner=None):
        return getattr(module._sim.particles, self.field)

    def __set__(self, module, value):
        module._sim.particles.set_field(self.field, value)


class SPHModule(Module):
    evolves_gas = True
    header_flags = {}
    f = _Field()
    divv = _Field()
    curl = _Field()
    vsig = _Field()
    csnd = _Field()
    nngb = _Field()
    y = _Field()
    dydh = _Field()
    dndh = _Field()
    lag = _Field()
    _pairs = _Field()
    hacc = _Field()
    hscale = _Field()

    def __init__(self, sim):
        self._sim = sim
        p = sim.params
        self.comoving = bool(p["ComovingIntegrationOn"])
        self.kid = choose_kernel(p)
        ndes = p["DesNumNgb"]
        self.ndes = float(ndes) if ndes is not None else float(kernels.DEFAULT_NGB[self.kid])
        p.resolve("DesNumNgb", self.ndes)  # the kernel's default, written as a value
        self.dev = float(p["MaxNumNgbDeviation"])
        self.alpha_visc = float(p["ArtBulkViscConst"])
        self.courant = float(p["CourantFac"])
        self.errtol_int = float(p["ErrTolIntAccuracy"])
        self.min_hsml_frac = float(p["MinGasHsmlFractional"])
        self.timedep = bool(p["TIMEDEP_ART_VISC"])
        self.alpha_min = float(p["ViscosityAlphaMin"])
        self.decay = float(p["ViscosityDecayLength"])
        self.balsara = not bool(p["NO_SHEAR_VISCOSITY_LIMITER"])
        self.isothermal = bool(p["ISOTHERM_EQS"])
        self.pressure_entropy = bool(p["PRESSURE_ENTROPY_SPH"])
        if self.pressure_entropy and self.isothermal:
            raise ParameterError(f"{p.source}: PRESSURE_ENTROPY_SPH and ISOTHERM_EQS: pressure-entropy SPH needs an "
                                 "adiabatic gas (switch one of them off)")
        self.cond_alpha = float(p["ArtCondConst"])
        mode = p["ArtCondSignalVelocity"]
        if mode == "auto":
            mode = "velocity" if bool(p["SELFGRAVITY"]) else "pressure"
        self.cond_mode = 0 if mode == "pressure" else 1
        bias_on = bool(p["WENDLAND_BIAS_CORRECTION"])
        self.bias = kernels.self_bias(self.kid, self.ndes) if bias_on else 0.0
        self.gamma = 1.0 if self.isothermal else float(sim.gamma)
        u_min = float(p["MinEgySpec"])
        t_min = float(p["MinGasTemp"])
        if t_min > 0:
            u_min = max(u_min, sim.units.u_from_temperature(t_min, float(sim.gamma)))
        self.u_min = u_min
        if self.ndes <= self.dev:
            raise ParameterError(f"{p.source}: MaxNumNgbDeviation = {self.dev} must be below DesNumNgb = {self.ndes}")
        scheme = ("pressure-entropy SPH (Hopkins 2013)" if self.pressure_entropy
                  else "density-entropy SPH (Springel & Hernquist 2002)")
        visc = ("time-dependent viscosity (Morris & Monaghan 1997)" if self.timedep
                else f"viscosity alpha {self.alpha_visc:g}") + (", Balsara switch" if self.balsara else "")
        cond = f"; conduction alpha_u {self.cond_alpha:g} ({mode})" if self.cond_alpha > 0 else ""
        eos = "; isothermal" if self.isothermal else ""
        self.name = f"SPH ({scheme}; {kernels.NAMES[self.kid]} kernel, {self.ndes:g} neighbours; {visc}{cond}{eos})"
        sim.kernel_name = kernels.NAMES[self.kid]
        self._pairs_valid = False
        self.pressure_override = False  # enabled by a sub-grid module (sim.hydro, sph/thermal.py)
        self.decoupling = False
        self.stats = {"density_rounds": 0, "interactions": 0.0, "updates": 0}

    # ------------------------------------------------------------------------ set-up
    def setup(self, sim, resumed):
        p = sim.particles
        for name in ("rho", "hsml", "pressure", "entropy", "dAdt", "sph_decoupled_until", "sph_no_cooling_until"):
            p.allocate(name)
        if self.timedep:
            p.allocate("alpha")
        for k in STATE_KEYS + (COMOVING_KEYS if self.comoving else ()):
            p.allocate("sph_" + k)
        self.particles_changed(sim)
        self.comm = comm_of(sim)
        self.ghosts = None
        if comm_of(sim).size > 1:
            from gadgetpy.parallel.ghosts import Ghosts

            self.ghosts = Ghosts(comm_of(sim), getattr(sim, "domain", None), sim.boxsize)
        self.hmin = self._hmin(sim)
        from gadgetpy.sph.thermal import Thermal

        sim.hydro = Thermal(self, sim)
        if resumed:
            return
        ng = self.ng
        if self.comoving:
            self.hscale[:] = 1.0  # the comoving SPH acceleration h and its scale s (module docstring)
        if self.timedep:
            p.alpha[:] = self.alpha_min
        p.hsml[:] = self._initial_h(sim)
        mask = np.ones(ng, dtype=np.bool_)
        # twice: each pass ends with a Newton step onto the h constraint (sph/density.py), so the
        # second takes the residual g of the first to O(g^2 / N): the entropy below is then computed
        # from the density that the first step finds again (to round-off), not one h moves away from
        self._density(sim, mask, p.vel[self.gas])
        self._density(sim, mask, p.vel[self.gas])
        a3inv = self._a3inv(sim.time.a)  # u is physical, rho comoving
        if self.isothermal:
            p.entropy[:] = p.u
        else:
            p.entropy[:] = (self.gamma - 1.0) * p.u / (p.rho * a3inv) ** (self.gamma - 1.0)
        if self.pressure_entropy:
            # A and the pressure-weighted density y / A^(1/gamma) depend on each other: fixed-point
            # iterations from the kernel density's A (each a density pass with h kept)
            for _ in range(PE_INIT_ITERATIONS):
                self._density(sim, mask, p.vel[self.gas], weight=p.entropy ** (1.0 / self.gamma))
                p.entropy[:] = (self.gamma - 1.0) * p.u / (self._rho_eff(p.entropy) * a3inv) ** (self.gamma - 1.0)
            self._density(sim, mask, p.vel[self.gas], weight=p.entropy ** (1.0 / self.gamma))
        p.dAdt[:] = 0.0
        self._set_u(sim, np.arange(ng))

    def _source_mass(self, sim):
        return sim.particles.mass[self.gas]

    def _hmin(self, sim):
        if self.min_hsml_frac <= 0:
            return 0.0
        from gadgetpy.gravity.module import softening_per_type
        from gadgetpy.gravity.softening import support_radius

        eps = softening_per_type(sim.params, 1.0, False, sim.particles.npart)[0]
        return float(self.min_hsml_frac * support_radius(eps))

    def _initial_h(self, sim):
        """A first guess from the number density of a coarse grid (the iteration does the rest)."""
        p = sim.particles
        pos = p.pos[self.gas]
        comm = comm_of(sim)
        ng_total = int(comm.sum(self.ng))
        bounds = self._gas_bounds(sim)
        if sim.boxsize is not None:
            volume = float(np.prod(sim.boxsize))
        else:
            volume = float(np.prod(np.maximum(bounds[1] - bounds[0], 1e-300)))
        h_mean = (3.0 * self.ndes * volume / (4.0 * math.pi * max(ng_total, 1))) ** (1.0 / 3.0)
        # counts in a coarse grid of all ranks' gas (the same cells on any rank count)
        grid = Grid(pos, sim.boxsize, 2.0 * h_mean, max_cells=max(ng_total // 16, 1), bounds=bounds)
        counts = comm.sum(np.diff(grid.cell_start).astype(np.int64))
        cell_volume = float(np.prod(grid.cs))
        n_loc = np.maximum(counts[grid.cell], 1) / cell_volume
        h = np.empty(self.ng)
        h[grid.order] = (3.0 * self.ndes / (4.0 * math.pi * n_loc)) ** (1.0 / 3.0)
        return np.maximum(h, self.hmin)

    def _gas_bounds(self, sim):
        """(lo, hi) of all ranks' gas positions (None in a periodic box)."""
        if sim.boxsize is not None:
            return None
        pos = sim.particles.pos[self.gas]
        lo = comm_of(sim).min(pos.min(axis=0) if len(pos) else np.full(3, np.inf))
        hi = comm_of(sim).max(pos.max(axis=0) if len(pos) else np.full(3, -np.inf))
        if not np.all(np.isfinite(lo)):
            lo, hi = np.zeros(3), np.ones(3)
        return lo, hi

    def _hmax_allowed(self, sim):
        if sim.boxsize is not None:
            return 8.0 * float(np.max(sim.boxsize))
        lo, hi = self._gas_bounds(sim)
        return 2.0 * float(np.linalg.norm(hi - lo)) + 1e-300

    # ------------------------------------------------------------------------ loops
    def _cell_size(self, sim):
        """Neighbour-grid cell size: 1.1 x the median h of all ranks' gas, from a histogram of
        log2 h in steps of 2^(1/8) (integer counts: the same cells on any rank count)."""
        h = sim.particles.hsml
        q = np.floor(8.0 * np.log2(np.maximum(h, 1e-300))).astype(np.int64) if len(h) else np.zeros(0, np.int64)
        ends = comm_of(sim).max(np.array([-q.min(), q.max()] if len(q) else [-(1 << 40), -(1 << 40)], dtype=np.int64))
        lo, hi = -int(ends[0]), int(ends[1])
        if lo > hi:
            return 1.0
        counts = comm_of(sim).sum(np.bincount(q - lo, minlength=hi - lo + 1).astype(np.int64))
        k = int(np.searchsorted(np.cumsum(counts), (int(counts.sum()) + 1) // 2)) + lo
        return 1.1 * 2.0 ** ((k + 0.5) / 8.0)

    def _grid(self, sim, pos=None, ids=None):
        p = sim.particles
        if pos is None:
            pos, ids = p.pos[self.gas], p.ids[self.gas]
        bounds = self._gas_bounds(sim)
        max_cells = max(8 * self.ng_total, 64)
        return Grid(pos, sim.boxsize, self.cell_size, max_cells=max_cells, ids=ids, bounds=bounds)

    def _density(self, sim, mask, vpred, grid=None, weight=None):
        p = sim.particles
        self.cell_size = self._cell_size(sim)
        self.ng_total = int(comm_of(sim).sum(self.ng))  # (for the grids of this step)
        out = {"h": p.hsml, "rho": p.rho, "f": self.f, "divv": self.divv, "curl": self.curl,
               "nngb": self.nngb}
        if weight is not None:
            out.update({"y": self.y, "dydh": self.dydh, "dndh": self.dndh})
        if self.ghosts is not None:
            return self._density_with_ghosts(sim, mask, vpred, weight, out)
        grid = grid if grid is not None else self._grid(sim)
        rounds = compute_densities(grid, vpred, self._source_mass(sim), weight, mask, p.hsml.copy(), out, self.kid,
                                   self.ndes, self.dev, self.hmin, self.bias, p.ids[self.gas],
                                   self._hmax_allowed(sim), want_y=weight is not None, first_radius=FIRST_RADIUS)
        self.stats["density_rounds"] += rounds
        return grid

    def _density_with_ghosts(self, sim, mask, vpred, weight, out):
        """The density loop on several ranks: own gas plus ghosts within the reach of the targets;
        targets whose search went beyond the layer they had run again with a wider one (see
        gadgetpy.parallel.ghosts)."""
        p = sim.particles
        g = self.gas
        pos = p.pos[g]
        hguess = p.hsml.copy()
        reach_had = np.maximum(FIRST_RADIUS * np.maximum(hguess, self.hmin), self.hmin * (1.0 + 1e-12))
        todo = mask.copy()
        w = np.ones(self.ng) if weight is None else weight
        hmax_allowed = self._hmax_allowed(sim)
        while True:
            leaf = self.ghosts.describe(pos, todo, reach_had)
            self.ghosts.select(pos)
            gpos, gvel, gmass, gw, gids = self.ghosts.send(pos, vpred, self._source_mass(sim), w, p.ids[g])
            n_ext = self.ng + len(gids)
            ext_ids = np.concatenate((p.ids[g], gids))
            grid = self._grid(sim, np.concatenate((pos, gpos)), ext_ids)
            ext_mask = np.zeros(n_ext, dtype=np.bool_)
            ext_mask[: self.ng] = todo
            reach = np.zeros(self.ng)
            out_round = dict(out, reach=reach)
            rounds = compute_densities(grid, np.concatenate((vpred, gvel)), np.concatenate((self._source_mass(sim), gmass)),
                                       None if weight is None else np.concatenate((w, gw)), ext_mask,
                                       np.concatenate((hguess, np.zeros(len(gids)))), out_round, self.kid, self.ndes,
                                       self.dev, self.hmin, self.bias, ext_ids, hmax_allowed,
                                       want_y=weight is not None, first_radius=FIRST_RADIUS)
            self.stats["density_rounds"] += rounds
            # the layer of each top leaf reached as far as the largest first radius of its targets
            layer = np.zeros(len(self.domain_top()))
            np.maximum.at(layer, leaf[todo], reach_had[todo])
            again, anyone = self.ghosts.widen(np.where(todo, reach, 0.0), layer[leaf])
            if not anyone:
                return None
            todo = again
            reach_had = np.where(again, 1.26 * reach, reach_had)

    def domain_top(self):
        return self.ghosts.domain.top_key

    def _rho_eff(self, entropy):
        """Pressure-entropy SPH: the density of the equation of state, y / A^(1/gamma) (Hopkins 2013)."""
        return self.y / entropy ** (1.0 / self.gamma)

    def _pressure(self, sim, entropy):
        if self.pressure_entropy:
            return self.y ** self.gamma
        rho = sim.particles.rho
        return entropy * rho ** self.gamma

    def _a3inv(self, a):
        """rho_phys / rho of the scale factor a (1 in non-comoving runs)."""
        return 1.0 / a**3 if self.comoving else 1.0

    def _cosmo_factors(self, sim):
        """a, a^2 H(a), fac_mu = a^(3 (gamma - 1) / 2) / a, fac3 = a^(-3 (gamma - 1) / 2) (scaled to
        physical velocities) and s = a^-(3 gamma - 4) (see the module docstring) at the current time."""
        if not self.comoving:
            return 1.0, 0.0, 1.0, 1.0, 1.0
        a = float(sim.time.a)
        g1 = self.gamma - 1.0
        hubble = float(sim.integrator.cosmology.H(a))
        return a, a * a * hubble, a ** (1.5 * g1) / a, a ** (-1.5 * g1), a ** -(3.0 * self.gamma - 4.0)

    def _set_u(self, sim, idx, a_now=None):
        """u = A_pred rho_phys^(gamma-1) / (gamma-1) with A predicted at the current time (scale
        factor a_now, default sim.time.a), so that the energy log and snapshots (written after the
        first half kick) see synchronised values; physical in comoving runs, as GADGET's."""
        p = sim.particles
        if self.isothermal:
            return
        a = predicted_entropy(p.entropy[idx], p.dAdt[idx], self.lag[idx])
        rho = self.y[idx] / a ** (1.0 / self.gamma) if self.pressure_entropy else p.rho[idx]
        if self.comoving:
            rho = rho * self._a3inv(sim.time.a if a_now is None else a_now)
        p.u[idx] = a * rho ** (self.gamma - 1.0) / (self.gamma - 1.0)

    def compute_forces(self, sim, active):
        if self.decoupling and comm_of(sim).max(int(sim.hydro.decoupled().any())):
            return self._forces_without_decoupled(sim, active)
        self._compute_forces(sim, active)

    def _forces_without_decoupled(self, sim, active):
        """Hydrodynamically decoupled particles (winds) are neither sources nor targets: the loops
        run on the particle set without them (their own fields are left as they are), and the
        results are copied back. Every rank takes part (the loops are collective)."""
        from gadgetpy.integrator import ActiveSet

        p = sim.particles
        keep = np.ones(p.n, dtype=np.bool_)
        keep[self.gas.start + np.flatnonzero(sim.hydro.decoupled())] = False
        kept = np.flatnonzero(keep)
        coupled = p.take(kept)
        position = np.full(p.n, -1, dtype=np.int64)
        position[kept] = np.arange(len(kept))
        act = position[active.index]
        sim.particles = coupled
        self.particles_changed(sim)
        try:
            self._compute_forces(sim, ActiveSet(coupled, act[act >= 0]))
        finally:
            sim.particles = p
            self.particles_changed(sim)
        for name in coupled.field_names():
            field = fieldtable.table()[name]
            if field.per_type():  # the kept rows of the field's type (all but gas: all)
                t = field.types[0]
                rows = kept[(kept >= p.offsets[t]) & (kept < p.offsets[t + 1])] - p.offsets[t]
            else:
                rows = kept
            getattr(p, name)[rows] = getattr(coupled, name)
        # no SPH rates while decoupled: no heating, and no velocity divergence or signal velocity of
        # the last coupled force loop, which the drift would otherwise go on applying to rho and h
        # (rho e^(-div v t), h e^(div v t / 3): a wind launched from collapsing gas shrank its h and
        # the Courant step 2 C h / v_sig without bound), nor (comoving) the hydro acceleration
        decoupled = ~keep[self.gas]
        p.dAdt[decoupled] = 0.0
        self.divv[decoupled] = 0.0
        self.vsig[decoupled] = 0.0
        if self.comoving:
            self.hacc[decoupled] = 0.0

    def _compute_forces(self, sim, active):
        p = sim.particles
        act, mask = active.of_type(0), active.mask_of_type(0)
        if comm_of(sim).sum(act.size) == 0:  # (collective: ranks without active gas take part too)
            return
        g = self.gas
        vpred = p.vel_pred[g] if p.has("vel_pred") else p.vel[g]
        a_pred = self._predicted_entropy(sim)
        pe = self.pressure_entropy
        a_root = a_pred ** (1.0 / self.gamma) if pe else None
        grid = self._density(sim, mask, vpred, weight=a_root)
        pres = self._pressure(sim, a_pred)
        if self.pressure_override:  # the equation of state of a sub-grid model (physical pressure)
            override = p.sph_pressure_override
            use = override >= 0.0
            pres[use] = override[use] / self._a3inv(sim.time.a) ** self.gamma
        rho = p.rho
        h = p.hsml
        rho_eos = self.y / a_root if pe else rho
        csnd = np.sqrt(self.gamma * pres / rho_eos)
        self.csnd = csnd
        if pe:
            xw = self._source_mass(sim) * a_root
            n_num = self.nngb / (FOUR_PI_3 * h**3)
            fn = 1.0 / (1.0 + h * self.dndh / (3.0 * n_num))
            cpe = h / (3.0 * n_num) * self.dydh * fn
            pterm = self.y ** (self.gamma - 2.0)
        else:
            xw = cpe = None
            pterm = self.f * pres / rho**2
        alpha = p.alpha if self.timedep else np.full(self.ng, self.alpha_visc)
        a_now, hubble_a2, fac_mu, fac3, scale = self._cosmo_factors(sim)
        if self.balsara:
            adiv = np.abs(self.divv)
            bal = adiv / (adiv + self.curl + 1e-4 * csnd / h / fac_mu) if self.comoving else \
                adiv / (adiv + self.curl + 1e-4 * csnd / h)
        else:
            bal = np.ones(self.ng)
        avisc = alpha * bal
        u_pred = pres / (rho_eos * (self.gamma - 1.0)) if not self.isothermal else p.u
        acc, dvisc, dcond, vsig, nngb = self._force_loop(sim, grid, mask, vpred, self._source_mass(sim), h, rho, pterm, csnd,
                                                         avisc, u_pred, pres, xw, cpe, hubble_a2, fac_mu)
        self.vsig[act] = vsig[act]
        if self.comoving:
            # acc holds g + s h for the core's gravity kick and the timestep criteria; kick() adds
            # the rest of GADGET-2's hydro kick (module docstring)
            p.acc[g.start + act] += scale * acc[act]
            self.hacc[act] = acc[act]
            self.hscale[act] = scale
            if not self.isothermal:
                g1 = self.gamma - 1.0
                p.dAdt[act] = g1 / rho_eos[act] ** g1 * (dvisc[act] / a_now**2
                                                         + dcond[act] * a_now ** (-1.0 - 1.5 * g1))
        else:
            p.acc[g.start + act] += acc[act]
            if not self.isothermal:
                p.dAdt[act] = (self.gamma - 1.0) / rho_eos[act] ** (self.gamma - 1.0) * (dvisc[act] + dcond[act])
        self.stats["interactions"] += float(nngb[act].sum())
        if not self._pairs_valid:
            self._pairs[:] = float(self.ndes)
            self._pairs_valid = True
        self._pairs[act] = nngb[act]
        self._n_all = sim.particles.n
        self.stats["updates"] += int(act.size)

    def _force_loop(self, sim, grid, mask, vpred, mass, h, rho, pterm, csnd, avisc, u_pred, pres, xw, cpe,
                    hubble_a2, fac_mu):
        """forces.compute_forces on the own gas, plus (several ranks) the ghosts within
        max(h_i, h_j) of the targets, with their values of this step."""
        n = self.ng
        if self.ghosts is not None:
            p = sim.particles
            pos = p.pos[self.gas]
            self.ghosts.describe(pos, mask, h)
            self.ghosts.select(pos, h)
            pe = xw is not None
            extra = (xw, cpe) if pe else ()
            got = self.ghosts.send(pos, p.ids[self.gas], vpred, mass, h, rho, pterm, csnd, avisc, u_pred, pres, *extra)
            cat = [np.concatenate((a, b)) for a, b in zip((pos, p.ids[self.gas], vpred, mass, h, rho, pterm, csnd,
                                                          avisc, u_pred, pres, *extra), got)]
            pos_x, ids_x, vpred, mass, h, rho, pterm, csnd, avisc, u_pred, pres = cat[:11]
            if pe:
                xw, cpe = cat[11:]
            grid = self._grid(sim, pos_x, ids_x)
            mask = np.concatenate((mask, np.zeros(len(ids_x) - n, dtype=np.bool_)))
        hcell = grid.cell_max(h[grid.order])
        crad = reach_radius(hcell, grid.cell_start, grid.nc, grid.cs, grid.periodic)
        out = compute_forces(grid, hcell, crad, vpred, mass, h, rho, pterm, csnd, avisc, u_pred, pres, mask, self.kid,
                             self.cond_alpha, self.cond_mode, xw, cpe, hubble_a2, fac_mu)
        return tuple(a[:n] for a in out)

    def particles_changed(self, sim):
        p = sim.particles
        self.ng = int(p.npart[0])
        self.gas = p.slice(0)
        self._n_all = p.n

    def work(self):
        """Neighbour pairs of each gas particle's last force loop, in units of gravity
        interactions (a pair of the two SPH loops costs about ten tree interactions here:
        ~65 ns against ~6.5 ns, docs/benchmarks.md), zero for the other types."""
        if not self._pairs_valid:
            return None
        w = np.zeros(self._n_all)
        w[self.gas] = SPH_PAIR_COST * self._pairs
        return w

    def _predicted_entropy(self, sim):
        p = sim.particles
        return predicted_entropy(p.entropy, p.dAdt, self.lag)

    # ------------------------------------------------------------------------ time integration
    def kick(self, sim, active, interval):
        if self.ng == 0:
            return
        p = sim.particles
        act = active.of_type(0)
        gas_interval = interval.subset(active.range_of(0))
        dt = gas_interval.dt
        if self.comoving and act.size:
            k = gas_interval.hydrokick(self.gamma) - self.hscale[act] * gas_interval.kick
            p.vel[self.gas.start + act] += self.hacc[act] * k[:, None]
        if not self.isothermal:
            a = p.entropy[act]
            da = p.dAdt[act] * dt
            # GADGET-2 kick: an entropy decrease (conduction) of more than half halves A instead;
            # a negative dt (the limiter taking back part of a kick) is applied as it is
            a = np.where((da > -0.5 * a) | (dt < 0), a + da, 0.5 * a)
            if self.u_min > 0:
                a3inv = self._a3inv(sim.time.a)  # u_min is physical
                if self.pressure_entropy:  # u = A^(1/gamma) y^(gamma-1) / (gamma-1)
                    a_min = ((self.gamma - 1.0) * self.u_min
                             / (self.y[act] * a3inv) ** (self.gamma - 1.0)) ** self.gamma
                else:
                    a_min = (self.gamma - 1.0) * self.u_min / (p.rho[act] * a3inv) ** (self.gamma - 1.0)
                a = np.maximum(a, a_min)
            p.entropy[act] = a
        if self.timedep:
            self._kick_alpha(sim, act, dt)
        self.lag[act] -= dt
        self._set_u(sim, act)

    def _kick_alpha(self, sim, act, dt):
        """d alpha/dt = -(alpha - alpha_min) / tau + S (alpha_max - alpha), S = max(-div v, 0),
        tau = h / (2 l c) (Morris & Monaghan 1997; Rosswog et al. 2000), integrated implicitly
        so that alpha stays in [alpha_min, alpha_max] for any dt."""
        p = sim.particles
        h = p.hsml[act]
        c = np.maximum(self.csnd[act], 1e-300)
        divv = self.divv[act]
        if self.comoving:  # physical c, h and div v (with the Hubble flow 3 H)
            a, hubble_a2, _, fac3, _ = self._cosmo_factors(sim)
            c = c * fac3
            h = h * a
            divv = divv / a**2 + 3.0 * hubble_a2 / a**2
        inv_tau = 2.0 * self.decay * c / h
        s = np.maximum(-divv, 0.0)
        a = p.alpha[act]
        dt = np.maximum(dt, 0.0)  # a taken-back kick leaves alpha alone
        a_new = (a + dt * (inv_tau * self.alpha_min + s * self.alpha_visc)) / (1.0 + dt * (inv_tau + s))
        p.alpha[act] = np.clip(a_new, self.alpha_min, max(self.alpha_visc, self.alpha_min))

    def drift(self, sim, interval):
        if self.ng == 0:
            return
        p = sim.particles
        dt = interval.dt
        self.lag += dt
        a_end = None
        if self.comoving:
            k = interval.hydrokick(self.gamma) - self.hscale * interval.kick
            p.vel_pred[self.gas] += self.hacc * k[:, None]
            dt_rho = interval.drift  # d rho / dt = -rho div_x p / a^2
            a_end = sim.integrator.timeline.time(interval.ti1)
        else:
            dt_rho = dt
        # GADGET-2 drift of density and smoothing length (guesses for the next density loop)
        fac = np.clip(self.divv * dt_rho, -1.0, 1.0)
        p.rho *= np.exp(-fac)
        if self.pressure_entropy:
            self.y *= np.exp(-fac)
        p.hsml *= np.exp(fac / 3.0)
        self._set_u(sim, slice(None), a_end)

    def timestep_limit(self, sim, active):
        """GADGET-4's hydro step (timestep.cc get_timestep_hydro), h the support radius:
        the smallest of the Courant step 2 CourantFac h / v_sig,max, the kinematic step
        sqrt(2 ErrTolIntAccuracy h / |a|) with the total acceleration, and the smoothing-length
        step CourantFac |h / (dh/dt)| = 3 CourantFac / |div v|; with conduction on (whose signal
        velocity is in v_sig, forces.py) also COND_LOSS A / |dA/dt| where A decreases. Decoupled
        (wind) particles get no limit here: no hydrodynamic force acts on them (gravity's criterion
        sets their step)."""
        p = sim.particles
        out = np.full(len(active), np.inf)
        gi, sel = active.of_type(0), active.range_of(0)
        h = p.hsml[gi]
        vsig = self.vsig[gi]
        divv = self.divv[gi]
        acc = np.sqrt(np.einsum("ij,ij->i", p.acc[self.gas.start + gi], p.acc[self.gas.start + gi]))
        if self.comoving:
            # physical h, v_sig and acceleration (acc holds g + s h: acc / a^2 is physical), and
            # the rate of the comoving h (GADGET-2 timestep.c: fac1, fac3)
            a, _, _, fac3, _ = self._cosmo_factors(sim)
            h = h * a
            vsig = vsig * fac3
            acc = acc / a**2
            divv = divv / a**2
        with np.errstate(divide="ignore"):
            dt = 2.0 * self.courant * h / np.where(vsig > 0, vsig, 0.0)
            dt = np.minimum(dt, np.sqrt(2.0 * self.errtol_int * h / acc))
            dt = np.minimum(dt, 3.0 * self.courant / np.abs(divv))
        if self.cond_alpha > 0.0 and not self.isothermal:
            # conduction is the only term that takes A down: no more than COND_LOSS of A per step, an
            # accuracy limit of its own (the Courant step allows a particle to lose up to 80% of A per
            # step at CourantFac 0.3 in the Sedov hot spot), which also keeps the kick's halving of A
            # (a decrease of more than half in a half step) out of reach at a constant rate
            loss = np.minimum(p.dAdt[gi], 0.0)
            with np.errstate(divide="ignore"):
                dt = np.minimum(dt, np.where(loss < 0.0, COND_LOSS * p.entropy[gi] / np.abs(loss), np.inf))
        if self.decoupling:
            dt[sim.hydro.decoupled()[gi]] = np.inf
        out[sel] = dt
        return out

    def limiter_factors(self, sim, factor):
        """The timestep limiter's factor per gas particle (gadgetpy.limiter; None: TimestepLimiterFactor
        for all). With conduction on, 1 for a particle whose A changes by more than COND_SHARE of
        itself over its step, so that it takes no longer a step than its shortest active neighbour:
        the conduction exchange is antisymmetric in the pair and conserves energy exactly when both
        members kick it over the same interval, while a member on a longer step applies the rate of
        its step's start throughout (the cold partners of a hot spot; tests/sph/test_conduction.py)."""
        if self.cond_alpha <= 0.0 or self.ng == 0 or self.isothermal:
            return None
        from gadgetpy.integrator import Interval

        p = sim.particles
        g = self.gas
        dt = Interval(sim.integrator, p.ti_begin[g], p.ti_begin[g] + p.ti_step[g]).dt
        strong = np.abs(p.dAdt) * dt > COND_SHARE * p.entropy
        return np.where(strong, 1, int(factor)).astype(np.int64)

    def energies(self, sim):
        return {}

    def before_snapshot(self, sim):
        p = sim.particles
        if self.ng:
            p.pressure[:] = self._pressure(sim, self._predicted_entropy(sim))

    def restart_state(self):
        return {"pairs_valid": np.int64(self._pairs_valid)}

    def restore_state(self, state):
        self._pairs_valid = bool(state["pairs_valid"])
