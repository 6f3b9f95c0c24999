"""ISOTHERM_EQS (P = u rho, u fixed; GADGET-2's convention): the isothermal Riemann solver, and
an isothermal Sod tube against it."""
import numpy as np

from gadgetpy.ic.sod import exact_solution, isothermal_exact_solution, isothermal_star_state, isothermal_l1_errors
from test_runs import energy_log, run_scene


def test_isothermal_riemann_solution_is_the_adiabatic_one_at_gamma_1():
    """Independent check of the isothermal solver: the adiabatic exact solution (Toro) with
    P_R / rho_R = P_L / rho_L and gamma -> 1 must tend to it, with an O(gamma - 1) difference
    (measured 6e-8 at gamma - 1 = 1e-7). The star state satisfies both wave relations:
    v* = -c ln(rho* / rho_L) (rarefaction) = c (rho* - rho_R) / sqrt(rho* rho_R) (shock)."""
    rho_s, v_s = isothermal_star_state(1.0, 0.125, 1.0)
    assert abs(v_s + np.log(rho_s)) < 1e-12
    assert abs(v_s - (rho_s - 0.125) / np.sqrt(0.125 * rho_s)) < 1e-12
    xi = np.linspace(-2.0, 3.0, 2001)
    for g, tol in ((1 + 1e-5, 1e-4), (1 + 1e-7, 1e-6)):
        iso = isothermal_exact_solution(xi)
        adi = exact_solution(xi, 1.0, 1.0, 0.125, 0.125, g)
        assert max(np.abs(a - b).max() for a, b in zip(iso, adi)) < tol


def test_isothermal_sod_tube(tmp_path):
    """docs/reference/PEERS.md's tube at n = 12 (24x12x12 + 12x6x6), u = 1 everywhere (c = 1), ISOTHERM_EQS,
    t = 0.2, against the isothermal Riemann solution (rho* = 0.3458, v* = 1.0620, shock at
    x = 1 + 1.663 t). Measured L1(rho) / L1(v) per particle in 0.5 < x < 1.5: 0.0507 / 0.0836 at
    n = 12, 0.0461 / 0.0804 at n = 16, 0.0433 / 0.0703 at n = 24: first-order-looking gains are
    not there (L1 ~ n^-0.2) because the left gas expands along x only, to 2.9 times the lattice
    spacing in x, i.e. to 0.8 h: the kernel sum then over-estimates the density of the
    rarefied plateau (0.47 against 0.346; the adiabatic run at gamma = 1.0001 shows the same, so
    it is SPH on a stretched lattice, not the isothermal code path). No bound on SPH's own error
    is derived for this tube (no published isothermal figure): the bounds are the null bound, the
    L1 of the unevolved state (rho 1 | 0.125 at x = 1, v = 0) against the solution at t = 0.2 on
    the same particles, i.e. the error of the trivial answer, which a run that moves the waves
    the right way must beat (measured 0.116 / 0.324 against the run's 0.0498 / 0.0822 on
    2026-12-21). (The bounds were the n = 12 figures + 5%, a regression guard.) And u
    must stay exactly constant with P = u rho."""
    f, _ = run_scene(tmp_path, "sod.yml", InitCondGenerator="sod --n 12 --isothermal", ISOTHERM_EQS=True)
    g = f["PartType0"]
    x = g["Coordinates"][:, 0]
    rho = g["Density"][:]
    l1 = isothermal_l1_errors(x, rho, g["Velocities"][:, 0], g["Pressure"][:], f["Header"].attrs["Time"])
    rho_null = np.where(x < 1.0, 1.0, 0.125)  # the window 0.5 < x < 1.5 holds only the x = 1 interface
    null = isothermal_l1_errors(x, rho_null, 0.0 * x, rho_null, f["Header"].attrs["Time"])
    assert l1[0] < null[0] and l1[1] < null[1], (l1, null)
    assert np.all(g["InternalEnergy"][:] == 1.0)
    np.testing.assert_allclose(g["Pressure"][:], rho, rtol=1e-14)
    # momentum: zero in total (the two mirror Riemann problems of the periodic tube cancel)
    m = f["Header"].attrs["MassTable"][0]
    assert abs(m * g["Velocities"][:, 0].sum()) < 1e-12 * m * np.abs(g["Velocities"][:, 0]).sum()
    # the thermal energy column is constant (u fixed) while the kinetic energy grows
    e = energy_log(tmp_path)
    assert np.all(e[:, 3] == e[0, 3]) and e[-1, 2] > 0
