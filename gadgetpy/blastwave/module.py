"""BlastwaveModule: the supernova feedback of Stinson et al. 2006, MNRAS 373, 1074 (S06), in the
sub-grid slot after star formation (order 45 > 40), as GASOLINE/ChaNGa's feedback.cpp does it
without the mass and metal return.

For the active star particles (type 4) every step:
- the SN II energy released by now, E(t) = m E_SN n_SN f(age) (gadgetpy.blastwave.model: the
  IMF's SN II per Msun, Raiteri et al. 1996 lifetimes at the star's metallicity); the star
  remembers what it gave already (the field bw_energy_released, SNIIEnergyReleased in snapshots),
  so it gives dE = E(t) - released in this step and exactly m E_SN n_SN over its life.
- its gas neighbours: the nSmoothFeedback (default DesNumNgb) nearest, with the smoothing length
  h the distance of the next one (the kernel covers exactly those), found with the neighbour
  service from the star's position (ghosts of other ranks included; the radius grows until the
  count is reached).
- the energy kernel- and mass-weighted, dE_j = dE m_j W_j / sum_k m_k W_k (ChaNGa's weights),
  summed at each gas particle's owner (scatter_add) and added to its thermal energy
  (sim.hydro.set_u).
- cooling off (bSNTurnOffCooling): the ambient density n0 = rho / m_p and pressure P = (gamma - 1)
  sum m_j u_j W_j at the star (ChaNGa, with its default mean molecular weight 1), E51 = dE / 1e51
  erg; the neighbours within R_E (S06 eq. 9) do not cool until t_E after now (S06 eq. 10): the
  latest end wins where several stars reach one gas particle (scatter_min of the complement of the
  end tick) and where an earlier switch-off lasts longer.

Units: comoving runs carry h in the code units and comoving positions, so a physical density is
rho a^-3 h^2 UnitDensity, a physical length r a / h UnitLength, an energy E UnitMass / h
UnitVelocity^2, a time t UnitTime / h.
"""
import numpy as np

from gadgetpy.errors import ParameterError
from gadgetpy.modules import Module
from gadgetpy.units import BOLTZMANN, PROTONMASS, SEC_PER_YEAR, SOLAR_MASS

PARSEC = 3.085678e18  # cm
NO_KEY = np.iinfo(np.uint64).max


class BlastwaveModule(Module):
    header_flags = {"Flag_Feedback": 1}

    def __init__(self, sim):
        from gadgetpy.blastwave.model import IMF, SupernovaII

        p, src = sim.params, sim.source
        if not p["STARFORMATION"]:
            raise ParameterError(f"{src}: BLASTWAVE_FEEDBACK: needs STARFORMATION: true (the star particles it "
                                 "forms explode)")
        if p["MULTIPHASE"]:
            raise ParameterError(f"{src}: BLASTWAVE_FEEDBACK: blastwave feedback is the alternative to the "
                                 "Springel & Hernquist (2003) multiphase model: set MULTIPHASE: false (star "
                                 "formation then runs at SfrEfficiency rho / t_ff above CritPhysDensity)")
        if p["dMSNIImin"] >= p["dMSNIImax"]:
            raise ParameterError(f"{src}: dMSNIImin: {p['dMSNIImin']} must be below dMSNIImax: {p['dMSNIImax']}")
        self.supernova = SupernovaII(IMF(p["achIMF"]), float(p["dMSNIImin"]), float(p["dMSNIImax"]))
        self.esn = float(p["dESN"])
        self.turn_off = bool(p["bSNTurnOffCooling"])
        self.nsmooth = int(p["nSmoothFeedback"])
        self.comoving = bool(p["ComovingIntegrationOn"])
        self.h = float(p["HubbleParam"]) if self.comoving else 1.0
        self.gamma = float(p["GAMMA"])
        self.name = (f"blastwave feedback (Stinson et al. 2006; {p['achIMF']} IMF, "
                     f"{self.supernova.per_msun:.4g} SN II per Msun of {self.esn:.3g} erg"
                     + (", cooling off within R_E for t_E)" if self.turn_off else ", no cooling shut-off)"))
        self.stats = {"events": 0, "energy": 0.0, "shutoffs": 0}

    # ------------------------------------------------------------------ setup
    def setup(self, sim, resumed):
        if sim.hydro is None:
            raise ParameterError(f"{sim.source}: BLASTWAVE_FEEDBACK: needs the gas to be evolved by SPH")
        p, units = sim.particles, sim.units
        released = p.allocate("bw_energy_released")
        p.allocate("bw_radius")
        p.allocate("bw_cooling_shutoff_time")
        p.allocate("sf_formation_time")
        p.allocate("metallicity")
        # SN II energy per unit mass of stars, code units (a specific energy: no h)
        self.e_sn = self.esn * self.supernova.per_msun / SOLAR_MASS / units.specific_energy
        sph = next(m for m in sim.modules if m.id == "sph")
        self.kid = sph.kid
        self.ngb = self.nsmooth if self.nsmooth > 0 else max(int(round(sph.ndes)), 1)
        if not resumed:  # stars of the ICs without SNIIEnergyReleased: old, their energy is out
            old = released < 0
            released[old] = p.of_type(4, "mass")[old] * self.e_sn

    def particles_changed(self, sim):
        p = sim.particles
        if p.has("bw_energy_released"):
            p.bw_energy_released[p.bw_energy_released < 0] = 0.0  # stars born in this step

    # ------------------------------------------------------------------ helpers
    def _age_years(self, sim, formed):
        """Physical age [yr] of stars formed at ``formed`` (time, or scale factor in comoving runs)."""
        units = sim.units
        if self.comoving:  # stars formed in one step share their scale factor: one integral each
            c = sim.integrator.cosmology
            a_form, inverse = np.unique(formed, return_inverse=True)
            age = np.array([c.cosmic_time(float(a), float(sim.time.a)) for a in a_form])[inverse.ravel()] \
                if len(formed) else np.zeros(0)
        else:
            age = float(sim.time.t) - formed
        return age * (units.time / self.h) / SEC_PER_YEAR

    def released_by_now(self, sim, stars):
        """E(t) of active stars (type-relative indices) in code units."""
        p = sim.particles
        age = self._age_years(sim, p.sf_formation_time[stars])
        z = p.metallicity[p.offsets[4] + stars]
        return p.mass[p.offsets[4] + stars] * self.e_sn * self.supernova.fraction_released(age, z)

    @staticmethod
    def _grouped_search(sim, targets, radius):
        """The neighbour service searches every target of a call out to the largest radius of the
        call: one call per power-of-two class of the radius (the classes of all ranks, each a
        collective call) keeps the candidate pairs near each target's own. Yields (positions in
        ``targets``, Neighbours)."""
        comm = sim.comm
        with np.errstate(divide="ignore"):  # classes below 2^-64 of the code length are one
            cls = np.floor(np.log2(np.maximum(radius, 2.0**-64))).astype(np.int64)
        lo = int(comm.min(int(cls.min()) if len(cls) else 1 << 40))
        hi = int(comm.max(int(cls.max()) if len(cls) else -(1 << 40)))
        for c in range(lo, hi + 1) if lo <= hi else ():
            sel = np.flatnonzero(cls == c)
            if not comm.max(len(sel)):
                continue
            yield sel, sim.neighbours.search(targets[sel], radius[sel], source_type=0, fields=("mass", "u"))

    def _smoothing_lengths(self, sim, targets, guess):
        """h of each target (global indices): the distance of its (ngb+1)-th nearest gas particle
        (twice the farthest when there is no more gas than ngb), found by searching from ``guess``
        and doubling the radius of those with too few until each has more. Collective."""
        comm = sim.comm
        n_gas = int(comm.sum(int(sim.particles.npart[0])))
        k = min(self.ngb, n_gas)
        h = np.zeros(len(targets))
        radius = guess.copy()
        pending = np.arange(len(targets))
        while comm.max(len(pending)):
            left = []
            for sel, nb in self._grouped_search(sim, targets[pending], radius[pending]):
                count = nb.count()
                r_sorted = nb.r[np.lexsort((nb.r, nb.pair_target))]
                more, everything = count > k, (count <= k) & (count >= n_gas)
                h[pending[sel[more]]] = r_sorted[nb.offsets[:-1][more] + k]
                h[pending[sel[everything]]] = 2.0 * r_sorted[nb.offsets[1:][everything] - 1]
                left.append(pending[sel[~(more | everything)]])
            pending = np.concatenate(left) if left else np.zeros(0, dtype=np.int64)
            radius[pending] *= 2.0
        return h

    # ------------------------------------------------------------------ the step
    def subgrid(self, sim, active, interval):
        from gadgetpy.sph.kernels import kernel_values

        p, hydro, comm = sim.particles, sim.hydro, sim.comm
        stars = active.of_type(4)
        energy = self.released_by_now(sim, stars) if len(stars) else np.zeros(0)
        de = energy - p.bw_energy_released[stars]
        go = de > 0
        if not comm.max(int(go.any())) or not int(comm.sum(int(p.npart[0]))):
            return
        stars, energy, de = stars[go], energy[go], de[go]
        targets = p.offsets[4] + stars
        ng = int(p.npart[0])
        typical = comm.max(float(np.median(p.hsml[:ng])) if ng else 0.0)  # first guess of new stars
        guess = np.where(p.bw_radius[stars] > 0, 1.1 * p.bw_radius[stars], typical if typical > 0 else 1.0)
        h = self._smoothing_lengths(sim, targets, guess)
        p.bw_radius[stars] = h
        gained = np.zeros(ng)
        shutoff = np.full(ng, NO_KEY, dtype=np.uint64)
        ok = np.zeros(len(stars), dtype=np.bool_)
        for sel, nb in self._grouped_search(sim, targets, h):  # the pairs r < h of each star
            hp = h[sel][nb.pair_target]
            w = kernel_values(self.kid, np.ascontiguousarray(nb.r / hp))[0] / hp**3
            mass = nb.values["mass"][nb.source]
            mw = mass * w
            norm = nb.gather(mw)
            ok[sel] = norm > 0  # a star whose kernel holds no gas keeps its energy for later
            share = np.where(ok[sel][nb.pair_target], mw / np.where(norm > 0, norm, 1.0)[nb.pair_target], 0.0)
            gained += nb.scatter_add(share * de[sel][nb.pair_target])[p.offsets[0]:p.offsets[0] + ng]
            if self.turn_off:
                keys = self._shutoff_keys(sim, nb, w, mass, norm, de[sel], ok[sel])
                np.minimum(shutoff, nb.scatter_min(keys)[p.offsets[0]:p.offsets[0] + ng], out=shutoff)
        heated = np.flatnonzero(gained > 0)
        if len(heated):
            hydro.set_u(heated, hydro.u(heated) + gained[heated] / p.mass[p.offsets[0] + heated])
        p.bw_energy_released[stars[ok]] = energy[ok]
        self.stats["events"] += int(ok.sum())
        self.stats["energy"] += float(de[ok].sum())
        hit = np.flatnonzero(shutoff != NO_KEY)
        if len(hit):  # the latest end wins (scatter_min of the complement), also against earlier ones
            end = (NO_KEY - shutoff[hit]).astype(np.int64)
            hydro.set_no_cooling_until(hit, np.maximum(p.sph_no_cooling_until[hit], end))
            self.stats["shutoffs"] += len(hit)

    def _shutoff_keys(self, sim, nb, w, mass, norm, de, ok):
        """S06 eqs. 9-10 at each star of ``nb``: per pair the key NO_KEY - (end tick) where the gas
        lies within R_E (NO_KEY elsewhere), for scatter_min: the smallest key is the latest end."""
        from gadgetpy.blastwave.model import blast_radius_pc, shutoff_time_yr

        units = sim.units
        a = float(sim.time.a) if self.comoving else 1.0
        to_cgs = units.density * self.h**2 / a**3
        rho = norm * to_cgs  # g cm^-3
        pressure = (self.gamma - 1.0) * nb.gather(mass * nb.values["u"][nb.source] * w) * to_cgs * units.specific_energy
        e51 = de * (units.mass / self.h) * units.specific_energy / 1e51
        use = ok & (rho > 0) & (pressure > 0)
        r_e = np.zeros(len(de))
        t_e = np.zeros(len(de))
        n0, p04 = rho[use] / PROTONMASS, pressure[use] / BOLTZMANN / 1e4
        r_e[use] = blast_radius_pc(e51[use], n0, p04) * PARSEC / (units.length / self.h) / a  # code, comoving
        t_e[use] = shutoff_time_yr(e51[use], n0, p04) * SEC_PER_YEAR / (units.time / self.h)
        until = np.full(len(de), sim.ti, dtype=np.int64)
        if use.any():
            until[use] = np.maximum(sim.integrator.ticks_after(np.full(int(use.sum()), sim.ti), t_e[use]), sim.ti + 1)
        inside = use[nb.pair_target] & (nb.r < r_e[nb.pair_target]) & (w > 0)
        return np.where(inside, NO_KEY - until[nb.pair_target].astype(np.uint64), NO_KEY)

    def before_snapshot(self, sim):
        p = sim.particles
        tick = p.sph_no_cooling_until
        out = np.full(len(tick), -1.0)
        on = tick >= 0
        tl = sim.integrator.timeline  # Timeline.time of the ticks, as arrays
        x = tick[on] * tl.interval
        out[on] = tl.time_begin * np.exp(x) if tl.comoving else tl.time_begin + x
        p.bw_cooling_shutoff_time[:] = out
