"""CoolingModule: radiative cooling and photoheating in the run's sub-grid slot (COOLING).

Every step, for the active gas (after the second half kick, when its entropy holds the whole
step's hydrodynamics): the step is taken again as one implicit update from the energy at the
step's start, u_0 = u - dt du_hydro/dt, with the SPH du/dt as a constant source and the radiative
rates of the end state (``gadgetpy.cooling.cool_gas``: bracketed backward Euler, never past
equilibrium, never below the floor); the result is set through SPH's thermal interface
(``sim.hydro.set_u``), which keeps the entropy consistent. Where u_0 would not be positive (the
hydrodynamics heated the particle by more than its energy) the step's heating is kept as it is
and cooling acts from the end state (a split update). Particles whose sph_no_cooling_until tick
is in the future (blastwave feedback) are skipped. ElectronAbundance and NeutralHydrogenAbundance
go to snapshots and restart files (the next solve starts from the stored electron abundance: a
restart gives the same bits).

With SPH's entropy formulation (the default) all of this is one numba pass over the particle fields
(``cool_gas_fields``: no gathered temporaries; the u <-> entropy conversion is the thermal
interface's, ``sim.hydro.kernel_fields`` and ``gadgetpy.sph.thermal.entropy_state`` /
``entropy_for_u``); pressure-entropy SPH and isothermal gas go through ``hydro.state`` and
``hydro.set_u`` (``_subgrid_arrays``). Both give the same bits (tests/cooling/test_fused_update.py).

Units: the code's density, energy and time are physical here; in comoving runs the code units
carry h (GADGET's kpc/h, 1e10 Msun/h, km/s), so the physical density in cgs is rho h^2 in code
units and a time t / h: the module passes rho h^2, dt / h and du/dt h. The redshift is 1/a - 1 in
comoving runs and 0 otherwise (the UV background of today; TreecoolFile none switches it off).
"""
import numpy as np

from gadgetpy.errors import ParameterError
from gadgetpy.modules import Module


class CoolingModule(Module):
    header_flags = {"Flag_Cooling": 1}

    def __init__(self, sim):
        from gadgetpy.cooling.tables import CoolingTables

        p = sim.params
        self.tables = CoolingTables.from_params(p)
        self.comoving = bool(p["ComovingIntegrationOn"])
        self.h = float(p["HubbleParam"]) if self.comoving else 1.0
        self.u_floor = float(p["MinEgySpec"])
        self.t_floor = float(p["MinGasTemp"])
        self.dt_factor = float(p["CoolingTimestepFactor"])
        self.metals = bool(p["METAL_COOLING"])
        background = "no UV background" if self.tables.treecool_file is None else \
            f"UV background {self.tables.treecool_file.split('/')[-1]}"
        self.name = (f"cooling (H + He in ionisation equilibrium, Katz et al. 1996 rates, {background}"
                     + (", Rahmati et al. 2013 self-shielding" if self.tables.self_shielding else "")
                     + (", metal lines (Cloudy, Smith et al. 2017)" if self.metals else "") + ")")
        self.stats = {"updates": 0}

    def setup(self, sim, resumed):
        if sim.hydro is None:
            raise ParameterError(f"{sim.source}: COOLING needs the gas to be evolved by SPH (gas particles in the "
                                 "ICs and HydrodynamicsOn: 1)")
        p = sim.particles
        p.allocate("cool_ne")
        p.allocate("cool_nhi")
        if self.metals:
            p.allocate("metallicity")
        self.header_flags = {"Flag_Cooling": 1, "Flag_Metals": int(self.metals)}

    def _redshift(self, sim):
        return 1.0 / sim.time.a - 1.0 if self.comoving else 0.0

    def _arguments(self, sim, gas):
        p = sim.particles
        rho = sim.hydro.density(gas) * self.h**2
        z_metal = p.metallicity[gas] if self.metals else None
        return rho, z_metal

    def subgrid(self, sim, active, interval):
        gas = active.of_type(0)
        if not len(gas):
            return
        p, hydro = sim.particles, sim.hydro
        dt = interval.subset(active.range_of(0)).dt
        fields = hydro.kernel_fields(gas)
        if fields is None:  # pressure-entropy SPH or isothermal gas: through hydro.state and set_u
            self._subgrid_arrays(sim, gas, dt)
        else:
            from gadgetpy.cooling.api import cool_gas_fields

            cool_gas_fields(gas, fields, dt, self._redshift(sim), p.metallicity if self.metals else None, p.cool_ne,
                            p.cool_nhi, sim.ti, self.tables, sim.units, h=self.h, u_floor=self.u_floor,
                            T_floor=self.t_floor)
        self.stats["updates"] += len(gas)

    def _subgrid_arrays(self, sim, gas, dt):
        """subgrid through the thermal interface's array calls (any formulation of SPH; the same bits
        as cool_gas_fields where both apply)."""
        from gadgetpy.cooling.api import cool_gas

        p, hydro = sim.particles, sim.hydro
        dt = dt / self.h
        u_end, du, rho_code = hydro.state(gas)  # (one call: one power of the density)
        du = du * self.h
        u_start = u_end - du * dt
        split = u_start <= 0.0  # heated by more than its energy: keep the heating, cool from the end
        if split.any():
            u_start = np.where(split, u_end, u_start)
            du = np.where(split, 0.0, du)
        rho = rho_code * self.h**2
        z_metal = p.metallicity[gas] if self.metals else None
        no_cool = ~hydro.cooling_allowed(gas)
        u_new, ne, nhi = cool_gas(u_start, rho, du, dt, self._redshift(sim), z_metal, no_cool, self.tables,
                                  sim.units, u_floor=self.u_floor, ne_guess=p.cool_ne[gas], T_floor=self.t_floor)
        hydro.set_u(gas, u_new, rho=rho_code)
        p.cool_ne[gas] = ne
        p.cool_nhi[gas] = nhi

    def timestep_limit(self, sim, active):
        """CoolingTimestepFactor times the cooling time u / |du/dt| of the active gas (heated gas:
        no limit)."""
        if self.dt_factor <= 0:
            return None
        from gadgetpy.cooling.api import cooling_timestep

        out = np.full(len(active), np.inf)
        gas = active.of_type(0)
        if len(gas):
            rho, z_metal = self._arguments(sim, gas)
            dt = cooling_timestep(sim.hydro.u(gas), rho, self._redshift(sim), z_metal, self.tables, sim.units,
                                  factor=self.dt_factor, ne_guess=sim.particles.cool_ne[gas])
            out[active.range_of(0)] = dt * self.h
        return out
