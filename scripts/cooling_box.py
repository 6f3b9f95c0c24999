"""Cooling box: uniform gas at a grid of (n_H, T0), no hydrodynamics, cooled with the module's implicit
update (gadgetpy.cooling.cool_gas, fixed steps, tabulated rates) and, independently, by scipy's
solve_ivp (Radau, rtol 1e-10) on du/dt = Lambda_net(u) / rho with the exact KWH96 formulas
(gadgetpy.cooling.gas_state on exact_rates tables: the same rates, another integrator and no rate
table). Compares the time to cool from T0 to T_end.

The must-show of issue 13: n_H = 1 cm^-3 primordial gas from 1e6 K to 3e4 K, to 3%.

    python scripts/cooling_box.py [--steps-per-tcool 20] [--uvb] [--z 0] [--metallicity 0]
"""
import argparse

import numpy as np

from gadgetpy.cooling import (CoolingTables, cool_gas, cooling_time, cooling_timestep, equilibrium_abundances,
                              gas_state)
from gadgetpy.units import PROTONMASS, SEC_PER_MEGAYEAR, Units
from gadgetpy.validate.metrics import cooling_reference_time

UNITS = Units(3.085678e21, 1.989e43, 1e5)  # kpc, 1e10 Msun, km/s


def module_time(nH, T0, T_end, z, Z, uvb, steps_per_tcool, tables, max_steps=200000, adaptive=None):
    """Time [s] for the module's implicit update with dt = t_cool(T0) / steps_per_tcool (or, with
    adaptive = f, dt = f t_cool(u) of the current state: the optional cooling_timestep criterion) to
    bring the gas from T0 to T_end (linear interpolation in log T within the step that crosses T_end).
    Returns (time, number of steps)."""
    e = equilibrium_abundances(T0, nH, z, tables, metallicity=Z, uvb=uvb)
    u = e["u"] / UNITS.specific_energy
    rho = np.array([nH * PROTONMASS / tables.X / UNITS.density])
    dt = cooling_time(u, rho, z, Z, tables, UNITS, uvb=uvb)[0] / steps_per_tcool
    T_prev, t, ne = T0, 0.0, e["ne"]
    for k in range(max_steps):
        if adaptive:
            dt = cooling_timestep(u, rho, z, Z, tables, UNITS, factor=adaptive, ne_guess=ne)[0]
        u, ne, _ = cool_gas(u, rho, 0.0, dt, z, Z, None, tables, UNITS, ne_guess=ne, uvb=uvb)
        T = gas_state(u, rho, z, Z, tables, UNITS, ne_guess=ne, uvb=uvb)["temperature"][0]
        if T <= T_end:
            f = (np.log(T_prev) - np.log(T_end)) / (np.log(T_prev) - np.log(T))
            return (t + f * dt) * UNITS.time, k + 1
        T_prev, t = T, t + dt
    return np.nan, max_steps


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps-per-tcool", type=float, nargs="+", default=[5.0, 20.0, 100.0])
    ap.add_argument("--adaptive", type=float, nargs="*", default=[0.3, 0.1],
                    help="factors f of the cooling-time step criterion dt = f t_cool(u)")
    ap.add_argument("--uvb", action="store_true", help="with the UV background (default: none, CIE)")
    ap.add_argument("--z", type=float, default=0.0)
    ap.add_argument("--metallicity", type=float, default=0.0, help="in solar units")
    a = ap.parse_args()
    tables = CoolingTables()
    exact = CoolingTables(exact_rates=True)
    Z = a.metallicity * tables.solar_metallicity
    grid = [(1.0, 1e6, 3e4), (1e-3, 1e6, 3e4), (1e-1, 1e7, 3e4), (1e2, 1e5, 2e4), (1.0, 1e8, 1e5)]
    print(f"cooling box: z = {a.z}, Z = {a.metallicity} Z_sun, UV background {'on' if a.uvb else 'off'}; "
          "t in Myr; module = cool_gas with dt = t_cool(T0) / N (rate table), reference = solve_ivp Radau "
          "rtol 1e-10 (exact KWH96 formulas)")
    print(f"{'n_H':>8} {'T0':>8} {'T_end':>8} {'t_ref':>10} " + " ".join(f"{'N=' + format(n, 'g'):>18}"
                                                                       for n in a.steps_per_tcool)
          + " ".join(f"{'f=' + format(f, 'g'):>28}" for f in a.adaptive))
    for nH, T0, T_end in grid:
        tr = cooling_reference_time(nH, T0, T_end, a.z, Z, a.uvb, exact)
        cols = []
        for n in a.steps_per_tcool:
            tm, k = module_time(nH, T0, T_end, a.z, Z, a.uvb, n, tables)
            cols.append(f"{tm / SEC_PER_MEGAYEAR:9.4g} ({(tm / tr - 1) * 100:+5.2f}%)")
        for f in a.adaptive:
            tm, k = module_time(nH, T0, T_end, a.z, Z, a.uvb, 1.0, tables, adaptive=f)
            cols.append(f"{tm / SEC_PER_MEGAYEAR:9.4g} ({(tm / tr - 1) * 100:+5.2f}%, {k} steps)")
        print(f"{nH:8.0e} {T0:8.0e} {T_end:8.0e} {tr / SEC_PER_MEGAYEAR:10.5g} " + " ".join(f"{c:>18}" for c in cols),
              flush=True)


if __name__ == "__main__":
    main()
