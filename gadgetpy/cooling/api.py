"""Array functions of the cooling module: code units in and out, cgs inside the kernels."""
import numpy as np
from numba import get_num_threads

from gadgetpy.cooling import kernels
from gadgetpy.units import BOLTZMANN, PROTONMASS


# fewest particles for which cool_gas uses numba's threads: a parallel region costs a thread wake-up
# (tens of us on an idle machine, up to a scheduler slice, ~10 ms, on a loaded one)
THREADS_MIN = 20000


def _arr(v, n, dtype=np.float64):
    a = np.asarray(v, dtype=dtype)
    if a.ndim == 0:
        a = np.full(n, a, dtype=dtype)
    return np.ascontiguousarray(a.reshape(-1), dtype=dtype)


def _zfac(metallicity, n, tables):
    if metallicity is None or not tables.has_metals:
        return np.zeros(n)
    return np.maximum(_arr(metallicity, n), 0.0) / tables.solar_metallicity


def _u_min_internal(tables):
    """Specific energy [erg/g] of neutral gas at 1 K: the lowest energy the solver goes to (the rates
    are not meant for colder gas)."""
    X = tables.X
    y = (1 - X) / (4 * X)
    return BOLTZMANN * 1.0 * (1 + y) * X / ((tables.gamma - 1) * PROTONMASS)


def cool_gas(u, rho, du_hydro, dt, z, metallicity, no_cool, tables, units, u_floor=0.0, ne_guess=None,
             uvb=True, T_floor=0.0):
    """Implicit update of the specific internal energy over a step, for arrays of gas particles.

    Solves u_new = u_old + dt (Lambda_net(u_new) / rho + du_hydro) (backward Euler; GADGET's bracketed
    implicit scheme): u_new lies between u_old and the first equilibrium of du/dt = Lambda_net / rho
    + du_hydro in the direction of the change, and never below u_floor, for any dt.

    u: specific internal energy [code units, physical]; rho: physical density [code units];
    du_hydro: the SPH du/dt of the step [code units, physical]; dt: step(s) [code time, physical
    seconds / units.time]; z: redshift (one value); metallicity: metal mass fraction Z (array,
    scalar or None); no_cool: boolean array (True: skip radiative cooling, e.g. "no cooling until"
    time in the future; these get u + dt du_hydro, floored at u_floor only); u_floor: floor of u [code
    units]; T_floor: floor of the temperature [K] (MinGasTemp; the floor of a particle is the larger of
    u_floor and the equilibrium u at T_floor and its density);
    ne_guess: previous ElectronAbundance (speeds up the solve; None: start from 1).
    Returns (u_new [code units], ElectronAbundance n_e / n_H, NeutralHydrogenAbundance n_HI / n_H).
    """
    u = np.asarray(u, dtype=np.float64).reshape(-1)
    n = u.shape[0]
    su = units.specific_energy
    u_c = np.ascontiguousarray(u * su)
    rho_c = _arr(rho, n) * units.density
    du_c = _arr(du_hydro, n) * (su / units.time)
    dt_c = _arr(dt, n) * units.time
    skip = _arr(False if no_cool is None else no_cool, n, np.bool_)
    zf = _zfac(metallicity, n, tables)
    x0 = _arr(1.0 if ne_guess is None else ne_guess, n)
    uf = max(float(u_floor) * su, _u_min_internal(tables))
    par = tables.parameters(z, uvb)
    out_u = np.empty(n)
    out_x = np.empty(n)
    out_h = np.empty(n)
    kern = kernels.cool_kernel_threads if (n >= THREADS_MIN and get_num_threads() > 1) else kernels.cool_kernel
    kern(u_c, rho_c, du_c, dt_c, skip, zf, x0, uf, float(T_floor), par, *tables.kernel_tables(), out_u, out_x, out_h)
    return out_u / su, out_x, out_h


def cool_gas_fields(gas, fields, dt, z, metallicity, ne, nhi, ti, tables, units, h=1.0, u_floor=0.0, T_floor=0.0):
    """cool_gas on SPH's fields in one pass (what CoolingModule.subgrid does, the same bits as its array
    path: hydro.state, the split, cool_gas, hydro.set_u): gas the active gas particles (type-relative),
    fields = sim.hydro.kernel_fields(gas) (the entropy formulation), dt their steps [code time, per
    particle or one], z the redshift, metallicity the Metallicity field (whole array) or None, ne and
    nhi the ElectronAbundance and NeutralHydrogenAbundance fields (ne: the solve's start; both
    overwritten at gas), ti the current tick (cooling is off where fields.no_cooling_until > ti), h the
    HubbleParam of comoving runs' code units (1 otherwise). Writes the entropy and u of gas."""
    gas = np.ascontiguousarray(gas, dtype=np.int64)
    n = gas.shape[0]
    su = units.specific_energy
    conv = np.array([su, h**2, su / units.time, units.density, units.time])
    metals = metallicity is not None and tables.has_metals
    zm = metallicity if metals else np.zeros(0)
    uf = max(float(u_floor) * su, _u_min_internal(tables))
    par = tables.parameters(z)
    kern = kernels.cool_field_kernel_threads if (n >= THREADS_MIN and get_num_threads() > 1) else kernels.cool_field_kernel
    kern(gas, fields.rho, fields.rg, fields.entropy, fields.dAdt, fields.lag, fields.u, fields.no_cooling_until,
         int(ti), float(fields.g1), _arr(dt, n), float(h), conv, metals, zm, tables.solar_metallicity, ne, nhi, uf,
         float(T_floor), par, *tables.kernel_tables())


def gas_state(u, rho, z, metallicity, tables, units, ne_guess=None, uvb=True):
    """Equilibrium state at given specific energies (code units): dict with temperature [K],
    ne (n_e / n_H), nHI (n_HI / n_H), nH [cm^-3], net heating - cooling [erg s^-1 cm^-3] and
    du_dt [code units] (the radiative du/dt, net)."""
    u = np.asarray(u, dtype=np.float64).reshape(-1)
    n = u.shape[0]
    out = np.empty((n, 6))
    kernels.state_u_kernel(np.ascontiguousarray(u * units.specific_energy), _arr(rho, n) * units.density,
                           _zfac(metallicity, n, tables), _arr(1.0 if ne_guess is None else ne_guess, n),
                           tables.parameters(z, uvb), *tables.kernel_tables(), out)
    return {"temperature": out[:, 0], "net_rate": out[:, 1], "ne": out[:, 2], "nHI": out[:, 3],
            "nH": out[:, 4], "du_dt": out[:, 5] / (units.specific_energy / units.time)}


def cooling_time(u, rho, z, metallicity, tables, units, ne_guess=None, uvb=True):
    """u / |du/dt_radiative| [code time] where the gas cools on net; +inf where it heats (no limit).
    Same arguments as gas_state."""
    s = gas_state(u, rho, z, metallicity, tables, units, ne_guess, uvb)
    u = np.asarray(u, dtype=np.float64).reshape(-1)
    rate = s["du_dt"]
    t = np.full(u.shape, np.inf)
    m = rate < 0
    t[m] = u[m] / -rate[m]
    return t


def cooling_timestep(u, rho, z, metallicity, tables, units, factor=0.1, ne_guess=None):
    """Optional timestep criterion: factor * cooling time [code time] (+inf for heated gas). The
    implicit update is stable for any step; this only bounds the first-order error of backward
    Euler when the caller wants the cooling history resolved."""
    return factor * cooling_time(u, rho, z, metallicity, tables, units, ne_guess)


def equilibrium_abundances(T, nH, z, tables, metallicity=None, uvb=True):
    """Ionisation equilibrium at temperatures T [K] and hydrogen densities nH [cm^-3] (arrays or
    scalars, cgs). Returns a dict of arrays: ne, nHI, nHII (per n_H), nHeI, nHeII, nHeIII (per
    n_He), heating, cooling_primordial (incl. Compton), cooling_metal, net [erg s^-1 cm^-3], u [erg/g]."""
    T = np.atleast_1d(np.asarray(T, dtype=np.float64))
    nH = np.atleast_1d(np.asarray(nH, dtype=np.float64))
    T, nH = np.broadcast_arrays(T, nH)
    shape = T.shape
    T = np.ascontiguousarray(T.reshape(-1))
    nH = np.ascontiguousarray(nH.reshape(-1))
    n = T.shape[0]
    zf = _zfac(metallicity, n, tables)
    out = np.empty((n, 11))
    kernels.state_T_kernel(T, nH, zf, tables.parameters(z, uvb), *tables.kernel_tables(), out)
    names = ("ne", "nHI", "nHII", "nHeI", "nHeII", "nHeIII", "heating", "cooling_primordial", "cooling_metal",
             "u", "net")
    return {k: out[:, i].reshape(shape) for i, k in enumerate(names)}


def cooling_rate(T, nH, z, tables, metallicity=None, uvb=True):
    """Lambda_net / n_H^2 [erg cm^3 s^-1] (cooling minus heating; positive = net cooling) in ionisation
    equilibrium at T [K], nH [cm^-3]."""
    e = equilibrium_abundances(T, nH, z, tables, metallicity, uvb)
    nH = np.broadcast_to(np.asarray(nH, dtype=np.float64), e["net"].shape)
    return -e["net"] / nH**2


def equilibrium_temperature(nH, z, tables, metallicity=None, t_lo=10.0, t_hi=1e9):
    """Temperature [K] at which heating balances cooling (the highest root of Lambda_net(T) = 0 in
    [t_lo, t_hi], found by bisection in log T on a fine scan); nan if there is none."""
    Ts = np.logspace(np.log10(t_lo), np.log10(t_hi), 801)
    net = equilibrium_abundances(Ts, nH, z, tables, metallicity)["net"]
    idx = np.nonzero((net[:-1] > 0) & (net[1:] <= 0))[0]
    if len(idx) == 0:
        return np.nan
    i = idx[-1]
    a, b = np.log10(Ts[i]), np.log10(Ts[i + 1])
    for _ in range(60):
        m = 0.5 * (a + b)
        if equilibrium_abundances(10**m, nH, z, tables, metallicity)["net"][0] > 0:
            a = m
        else:
            b = m
    return 10 ** (0.5 * (a + b))
