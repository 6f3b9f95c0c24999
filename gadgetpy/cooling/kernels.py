"""Numba kernels of the cooling module: physical cgs units throughout.

Rates: Katz, Weinberg & Hernquist 1996, ApJS 105, 19 (KWH96), Table 2 (with the Cen 1992
(1 + sqrt(T / 1e5))^-1 factors it contains); free-free Gaunt factor of KWH96 Table 2 note
(Spitzer & Hart 1979 fit); inverse Compton off the CMB (Ikeuchi & Ostriker 1986 form, KWH96 eq. 3 of
section 2). Ionisation equilibrium: KWH96 eqs. 33-38, solved for the electron abundance with a
bracketed root finder that cannot fail (the electron abundance the equations return decreases with
the one put in, so [x, F(x)] always brackets the root). Energy update: backward Euler
u_new = u_old + dt (Lambda_net(u_new) / rho + du_hydro), the root bracketed next to u_old by
geometric steps (GADGET's scheme) and then refined by secant steps kept inside the bracket (Dekker's
method, with regula falsi and bisection as fallbacks), taken on Q(T) = ln u(T) - ln(u_old + dt f(T)),
which has the roots and signs of the residual R but is nearly linear in ln T (see cool_one).

Layout of the parameter vector ``par`` (see tables.CoolingTables.parameters):
0 X, 1 y = n_He / n_H, 2 gamma, 3-5 Gamma_HI, Gamma_HeI, Gamma_HeII [s^-1],
6-8 eps_HI, eps_HeI, eps_HeII [erg s^-1], 9 Rahmati self-shielding density n_H,SSh [cm^-3] (0: off),
10 T_CMB(z) [K], 11 Compton coefficient 4 sigma_T a T_CMB^4 k / (m_e c) [erg s^-1 K^-1].
``mtab`` is log10(Lambda_Z / n_H^2) at solar metallicity on the grid ``mg`` = (log10 n_H of the
first row, its step, log10 T of the first column, its step).

The small helpers (coefficient interpolation, abundances, rates, particle set-up, the secant step)
are inlined by numba (inline="always"): 13% fewer instructions per update on the cooling box's
state (docs/cooling.md, "Session 8") for a few seconds more of cold compile.
"""
import math

import numpy as np
from numba import njit, prange

# (numba's cache keys on this file's time stamp only: a change of these two (sph/thermal.py) needs a
# change here too, or a cache of the old kernels is loaded; last: the A / 2 floor for lag > 0 only)
from gadgetpy.sph.thermal import entropy_for_u, entropy_state
from gadgetpy.units import BOLTZMANN, PROTONMASS

# KWH96 Table 2 thresholds [K]
T_H0 = 157809.1
T_HE0 = 285335.4
T_HEP = 631515.0
TINY_X = 1e-200  # electron abundance used in place of 0 where it divides a photoionisation rate
BRACKET_FACTOR = 1.1  # geometric bracketing step of the implicit solve (GADGET's factor)
TOL_X = 1e-11  # relative tolerance of the electron abundance
TOL_LNT = 1e-12  # tolerance in ln T of the temperature at given u and of the implicit solve
MAX_IT = 200
FIRST_PROBE = 0.1  # largest first bracketing step in T (then factors BRACKET_FACTOR)
TOL_CHANGE = 1e-4  # tolerance of the implicit solve: |R| below this fraction of the explicit change
TOL_H = 1e-11  # |ln u(T) - ln u| at which the temperature of given u is accepted
INV_LN10 = 1.0 / math.log(10.0)
LN_FIRST_PROBE = math.log(1.0 + FIRST_PROBE)


@njit(cache=True, error_model="numpy")
def coefficients(T):
    """KWH96 Table 2 at temperature T [K].

    Returns (aHp, aHep, ad, aHepp, GeH0, GeHe0, GeHep,  [cm^3 s^-1]
             cH0, cHe0, cHep, cHp, cHepp, cff)          [erg cm^3 s^-1]
    with the cooling per electron and per ion of that species: cH0 = collisional excitation +
    ionisation of H0; cHe0 = collisional ionisation of He0; cHep = collisional excitation and
    ionisation of He+, recombination to He+ and dielectronic recombination; cHp = recombination to
    H+; cHepp = recombination to He++; cff = free-free per electron per (n_H+ + n_He+ + 4 n_He++).
    """
    lt = math.log(T)
    sq = math.sqrt(T)
    cen = 1.0 / (1.0 + math.sqrt(T * 1e-5))  # Cen (1992) factor of KWH96
    t3 = math.exp(-0.2 * (lt - 6.907755278982137))  # (T / 1e3)^-0.2
    t6 = 1.0 / (1.0 + math.exp(0.7 * (lt - 13.815510557964274)))  # 1 / (1 + (T / 1e6)^0.7)
    e_h0 = math.exp(-T_H0 / T)
    e_he0 = math.exp(-T_HE0 / T)
    e_hep = math.exp(-T_HEP / T)
    diel = math.exp(-1.5 * lt) * math.exp(-470000.0 / T) * (1.0 + 0.3 * math.exp(-94000.0 / T))
    # recombination [cm^3 s^-1]
    aHp = 8.4e-11 / sq * t3 * t6
    aHep = 1.5e-10 * math.exp(-0.6353 * lt)
    ad = 1.9e-3 * diel
    aHepp = 3.36e-10 / sq * t3 * t6
    # collisional ionisation [cm^3 s^-1]
    GeH0 = 5.85e-11 * sq * e_h0 * cen
    GeHe0 = 2.38e-11 * sq * e_he0 * cen
    GeHep = 5.68e-12 * sq * e_hep * cen
    # cooling [erg cm^3 s^-1]
    cH0 = 7.5e-19 * math.exp(-118348.0 / T) * cen + 1.27e-21 * sq * e_h0 * cen
    cHe0 = 9.38e-22 * sq * e_he0 * cen
    cHep = (5.54e-17 * math.exp(-0.397 * lt) * math.exp(-473638.0 / T) * cen  # excitation
            + 4.95e-22 * sq * e_hep * cen  # ionisation
            + 1.55e-26 * math.exp(0.3647 * lt)  # recombination to He+
            + 1.24e-13 * diel)  # dielectronic
    cHp = 8.70e-27 * sq * t3 * t6
    cHepp = 3.48e-26 * sq * t3 * t6
    lg = lt / 2.302585092994046
    gff = 1.1 + 0.34 * math.exp(-(5.5 - lg) ** 2 / 3.0)
    cff = 1.42e-27 * gff * sq
    return aHp, aHep, ad, aHepp, GeH0, GeHe0, GeHep, cH0, cHe0, cHep, cHp, cHepp, cff


@njit(cache=True, error_model="numpy")
def coefficient_table(l0, dl, n):
    """coefficients() at log10 T = l0 + i dl, i < n: rows of 13 values (linear interpolation in log T of
    these is what the update kernels use; docs/cooling.md gives its error)."""
    tab = np.empty((n, 13))
    for i in range(n):
        c = coefficients(10.0 ** (l0 + i * dl))
        for k in range(13):
            tab[i, k] = c[k]
    return tab


@njit(cache=True, error_model="numpy", inline="always")
def coefficients_at(T, lg, ctab, cg):
    """The KWH96 coefficients at T (lg = log10 T): linear interpolation in log10 T of the table ctab
    (grid cg = (log10 T of row 0, step)), or coefficients(T) itself outside the table or when ctab has
    fewer than 2 rows."""
    n = ctab.shape[0]
    if n < 2:
        return coefficients(T)
    f = (lg - cg[0]) / cg[1]
    if not (f >= 0.0 and f < n - 1.0):
        return coefficients(T)
    i = int(f)
    d = f - i
    a = ctab[i]
    b = ctab[i + 1]
    return (a[0] + d * (b[0] - a[0]), a[1] + d * (b[1] - a[1]), a[2] + d * (b[2] - a[2]), a[3] + d * (b[3] - a[3]),
            a[4] + d * (b[4] - a[4]), a[5] + d * (b[5] - a[5]), a[6] + d * (b[6] - a[6]), a[7] + d * (b[7] - a[7]),
            a[8] + d * (b[8] - a[8]), a[9] + d * (b[9] - a[9]), a[10] + d * (b[10] - a[10]),
            a[11] + d * (b[11] - a[11]), a[12] + d * (b[12] - a[12]))


@njit(cache=True, error_model="numpy", inline="always")
def coefficients_slopes_at(T, lg, ctab, cg):
    """coefficients_at and the derivatives of its interpolant with respect to ln T (the slope of the
    table's segment: exact for the interpolant, which is what the kernels solve with). Returns
    (c, dc, ok); ok is False (dc zero) where the formulas are used instead of the table (the update
    then brackets without the derivative)."""
    n = ctab.shape[0]
    f = (lg - cg[0]) / cg[1] if n >= 2 else -1.0
    if not (f >= 0.0 and f < n - 1.0):
        c = coefficients(T)
        z = 0.0
        return c, (z, z, z, z, z, z, z, z, z, z, z, z, z), False
    i = int(f)
    d = f - i
    a = ctab[i]
    b = ctab[i + 1]
    s = 1.0 / (cg[1] * 2.302585092994046)  # d(table index) / d ln T
    e0, e1, e2, e3 = b[0] - a[0], b[1] - a[1], b[2] - a[2], b[3] - a[3]
    e4, e5, e6 = b[4] - a[4], b[5] - a[5], b[6] - a[6]
    e7, e8, e9, e10, e11, e12 = b[7] - a[7], b[8] - a[8], b[9] - a[9], b[10] - a[10], b[11] - a[11], b[12] - a[12]
    c = (a[0] + d * e0, a[1] + d * e1, a[2] + d * e2, a[3] + d * e3, a[4] + d * e4, a[5] + d * e5, a[6] + d * e6,
         a[7] + d * e7, a[8] + d * e8, a[9] + d * e9, a[10] + d * e10, a[11] + d * e11, a[12] + d * e12)
    dc = (e0 * s, e1 * s, e2 * s, e3 * s, e4 * s, e5 * s, e6 * s, e7 * s, e8 * s, e9 * s, e10 * s, e11 * s, e12 * s)
    return c, dc, True


@njit(cache=True, error_model="numpy", inline="always")
def fractions(x, nH, y, c, p0, p1, p2):
    """KWH96 eqs. 33-38 for a given electron abundance x = n_e / n_H.

    Returns (F, fH0, fHp, fHe0, fHep, fHepp): F the electron abundance these abundances give,
    fH* = n / n_H, fHe* = n / n_He (each set sums to 1 by construction)."""
    inv_ne = 1.0 / (max(x, TINY_X) * nH)
    ion = c[4] + p0 * inv_ne  # (collisional + photo) ionisation of H0 per electron
    d = 1.0 / (c[0] + ion)
    fH0 = c[0] * d
    fHp = ion * d
    r1 = (c[5] + p1 * inv_ne) / (c[1] + c[2])  # n_He+ / n_He0
    r2 = (c[6] + p2 * inv_ne) / c[3]  # n_He++ / n_He+
    r12 = r1 * r2 if (r1 > 0.0 and r2 > 0.0) else 0.0
    D = 1.0 + r1 + r12
    if D < 1e300:
        e = 1.0 / D
        fHe0 = e
        fHep = r1 * e
        fHepp = r12 * e
    else:  # r12 (or r1) overflows: the limits, with 1 / inf = 0
        fHe0 = 1.0 / D
        fHep = 1.0 / (1.0 / r1 + 1.0 + r2)
        fHepp = 1.0 / (1.0 / r12 + 1.0 / r2 + 1.0) if r12 > 0.0 else 0.0
    F = fHp + y * (fHep + 2.0 * fHepp)
    return F, fH0, fHp, fHe0, fHep, fHepp


@njit(cache=True, error_model="numpy", inline="always")
def _fraction_derivatives(c, dc, inv_ne, dinv, p0, p1, p2, fH0, fHep, fHepp, y):
    """Derivatives of fractions() along one direction: dc the change of the coefficients, dinv that of
    1 / n_e. Returns (dfH0, dfHe0, dfHep, dfHepp, dF) (dfHp = -dfH0)."""
    ion = c[4] + p0 * inv_ne
    dion = dc[4] + p0 * dinv
    d = 1.0 / (c[0] + ion)
    dfH0 = (dc[0] * ion - c[0] * dion) * d * d
    D1 = c[1] + c[2]
    r1 = (c[5] + p1 * inv_ne) / D1
    dr1 = (dc[5] + p1 * dinv - r1 * (dc[1] + dc[2])) / D1
    r2 = (c[6] + p2 * inv_ne) / c[3]
    dr2 = (dc[6] + p2 * dinv - r2 * dc[3]) / c[3]
    dr12 = dr1 * r2 + r1 * dr2
    D = 1.0 + r1 + r1 * r2
    dD = dr1 + dr12
    dfHe0 = -dD / (D * D)
    dfHep = (dr1 - fHep * dD) / D
    dfHepp = (dr12 - fHepp * dD) / D
    return dfH0, dfHe0, dfHep, dfHepp, -dfH0 + y * (dfHep + 2.0 * dfHepp)


@njit(cache=True, error_model="numpy", inline="always")
def solve_x(nH, y, c, p0, p1, p2, x0):
    """Electron abundance in ionisation equilibrium at fixed T (rates c): the root of
    g(x) = F(x) - x on [0, 1 + 2y]. F decreases with x (more electrons: more recombinations per
    photoionisation), so g has one root, |x - root| <= |g(x)|, and [x0, F(x0)] brackets it; secant
    steps with a bisection every fourth step converge whatever the start. Accepts x once
    |g(x)| <= TOL_X x (or the bracket is that narrow). Without photoionisation F does not depend on
    x: one evaluation gives the root. Returns (x, fH0, fHp, fHe0, fHep, fHepp)."""
    xmax = 1.0 + 2.0 * y
    if p0 == 0.0 and p1 == 0.0 and p2 == 0.0:
        # collisional ionisation equilibrium (no photoionisation): the abundances do not depend on
        # the electron abundance (KWH96 eqs. 33-38 with Gamma_gamma = 0), so F(x) is the root
        r = fractions(1.0, nH, y, c, p0, p1, p2)
        return r[0], r[1], r[2], r[3], r[4], r[5]
    x0 = min(max(x0, 0.0), xmax)
    r = fractions(x0, nH, y, c, p0, p1, p2)
    g0 = r[0] - x0
    if abs(g0) <= TOL_X * x0 or g0 == 0.0:
        return x0, r[1], r[2], r[3], r[4], r[5]
    xf = min(max(r[0], 0.0), xmax)
    rf = fractions(xf, nH, y, c, p0, p1, p2)
    gf = rf[0] - xf
    if abs(gf) <= TOL_X * xf or gf == 0.0:
        return xf, rf[1], rf[2], rf[3], rf[4], rf[5]
    if g0 > 0.0:
        a, ga, b, gb = x0, g0, xf, gf
        if gb > 0.0:  # not expected (F monotone); fall back to the full interval
            b = xmax
            gb = fractions(b, nH, y, c, p0, p1, p2)[0] - b
    else:
        a, ga, b, gb = xf, gf, x0, g0
        if ga < 0.0:
            a = 0.0
            ga = fractions(a, nH, y, c, p0, p1, p2)[0] - a
    bx, br, bg = xf, rf, abs(gf)
    if abs(g0) < bg:
        bx, br, bg = x0, r, abs(g0)
    q0, gq0, q1, gq1 = x0, g0, xf, gf  # older, newer: secant while inside the bracket (Dekker)
    for it in range(MAX_IT):
        if b - a <= TOL_X * b or bg <= TOL_X * bx:
            break
        xc = q1 - gq1 * (q1 - q0) / (gq1 - gq0) if gq1 != gq0 else 0.5 * (a + b)
        if it % 4 == 3 or not (xc > a and xc < b):
            xc = b - gb * (b - a) / (gb - ga)
            if it % 4 == 3 or not (xc > a and xc < b):
                xc = math.sqrt(a * b) if (a > 0.0 and b > 10.0 * a) else 0.5 * (a + b)
        rc = fractions(xc, nH, y, c, p0, p1, p2)
        gc = rc[0] - xc
        if abs(gc) <= bg:
            bx, br, bg = xc, rc, abs(gc)
        if gc == 0.0:
            break
        q0, gq0, q1, gq1 = q1, gq1, xc, gc
        if gc > 0.0:
            a, ga = xc, gc
        else:
            b, gb = xc, gc
    return bx, br[1], br[2], br[3], br[4], br[5]


@njit(cache=True, error_model="numpy", inline="always")
def metal_lambda_slope(lognH, logT, mtab, mg):
    """metal_lambda and its derivative with respect to ln T (that of the bilinear interpolant; zero
    where log T is clamped at the table's edge)."""
    n0 = mtab.shape[0]
    n1 = mtab.shape[1]
    fi = (lognH - mg[0]) / mg[1]
    fj0 = (logT - mg[2]) / mg[3]
    fi = min(max(fi, 0.0), n0 - 1.0)
    fj = min(max(fj0, 0.0), n1 - 1.0)
    i = min(int(fi), n0 - 2)
    j = min(int(fj), n1 - 2)
    di = fi - i
    dj = fj - j
    v = ((1 - di) * ((1 - dj) * mtab[i, j] + dj * mtab[i, j + 1])
         + di * ((1 - dj) * mtab[i + 1, j] + dj * mtab[i + 1, j + 1]))
    lam = math.exp(2.302585092994046 * v)
    dv = 0.0
    if fj0 > 0.0 and fj0 < n1 - 1.0:
        dv = ((1 - di) * (mtab[i, j + 1] - mtab[i, j]) + di * (mtab[i + 1, j + 1] - mtab[i + 1, j])) / mg[3]
    return lam, lam * dv  # d 10^v / d ln T = 10^v dv / d log10 T


@njit(cache=True, error_model="numpy", inline="always")
def metal_lambda(lognH, logT, mtab, mg):
    """Lambda_Z / n_H^2 [erg cm^3 s^-1] at solar metallicity: bilinear in (log n_H, log T) of the
    log10 table, clamped at the table's edges (Grackle's Cloudy table, Smith et al. 2017)."""
    return metal_lambda_slope(lognH, logT, mtab, mg)[0]


@njit(cache=True, error_model="numpy", inline="always")
def _primordial(T, nH, y, c, x, fH0, fHp, fHe0, fHep, fHepp, ss, par):
    """The primordial rates of KWH96 at abundances x, fH*, fHe*: returns (B, cooling, heating), B the
    cooling per electron (cooling = n_e B + inverse Compton) [erg s^-1 cm^-3]."""
    ne = x * nH
    nHe = y * nH
    B = (nH * (c[7] * fH0 + c[10] * fHp)
         + nHe * (c[8] * fHe0 + c[9] * fHep + c[11] * fHepp)
         + c[12] * (nH * fHp + nHe * (fHep + 4.0 * fHepp)))
    cool = ne * B
    cool += par[11] * (T - par[10]) * ne  # inverse Compton off the CMB (heating below T_CMB)
    heat = ss * (par[6] * fH0 * nH + par[7] * fHe0 * nHe + par[8] * fHep * nHe)
    return B, cool, heat


@njit(cache=True, error_model="numpy")
def state_T_slopes(T, nH, lognH, zfac, mLcmb, ss, par, mtab, mg, ctab, cg, x0):
    """state_T (the same values, computed the same way) and the derivatives with respect to ln T of
    u(T) and of the net rate (of the rate table's interpolant, through the equilibrium abundances:
    dx/dlnT = F_T / (1 - F_x) at the root x = F(x)). Returns (u, net, x, n_HI / n_H, primordial
    cooling, metal cooling, du/dlnT, dnet/dlnT); the two derivatives are nan where the table is not
    used (exact rates, T outside 1 K .. 1e10 K) or the helium fractions overflow."""
    y = par[1]
    lg = math.log10(T)
    c, dc, ok = coefficients_slopes_at(T, lg, ctab, cg)
    p0 = par[3] * ss
    p1 = par[4] * ss
    p2 = par[5] * ss
    x, fH0, fHp, fHe0, fHep, fHepp = solve_x(nH, y, c, p0, p1, p2, x0)
    ne = x * nH
    nHe = y * nH
    B, cool, heat = _primordial(T, nH, y, c, x, fH0, fHp, fHe0, fHep, fHepp, ss, par)
    cz = 0.0
    dcz = 0.0
    if zfac > 0.0:
        lam, dlam = metal_lambda_slope(lognH, lg, mtab, mg)
        cz = zfac * nH * nH * (lam - mLcmb)
        dcz = zfac * nH * nH * dlam
    Ku = BOLTZMANN * par[0] / ((par[2] - 1.0) * PROTONMASS)
    u = BOLTZMANN * T * (1.0 + y + x) * par[0] / ((par[2] - 1.0) * PROTONMASS)
    inv_ne = 1.0 / (max(x, TINY_X) * nH)
    r1 = (c[5] + p1 * inv_ne) / (c[1] + c[2])
    if not ok or not (1.0 + r1 + r1 * (c[6] + p2 * inv_ne) / c[3] < 1e300):  # (fractions' overflow branch)
        return u, heat - cool - cz, x, fH0, cool, cz, math.nan, math.nan
    # the abundances' derivatives along T (coefficients' slopes) and along x (through 1 / n_e)
    tH0, tHe0, tHep, tHepp, tF = _fraction_derivatives(c, dc, inv_ne, 0.0, p0, p1, p2, fH0, fHep, fHepp, y)
    s = tF  # dx / dlnT
    if (p0 != 0.0 or p1 != 0.0 or p2 != 0.0) and x > TINY_X:
        z13 = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        xH0, xHe0, xHep, xHepp, xF = _fraction_derivatives(c, z13, inv_ne, -inv_ne / x, p0, p1, p2, fH0, fHep,
                                                           fHepp, y)
        s = tF / (1.0 - xF)  # F decreases with x: 1 - F_x >= 1
        tH0 += s * xH0
        tHe0 += s * xHe0
        tHep += s * xHep
        tHepp += s * xHepp
    dfHp = -tH0
    dB = (nH * (dc[7] * fH0 + c[7] * tH0 + dc[10] * fHp + c[10] * dfHp)
          + nHe * (dc[8] * fHe0 + c[8] * tHe0 + dc[9] * fHep + c[9] * tHep + dc[11] * fHepp + c[11] * tHepp)
          + dc[12] * (nH * fHp + nHe * (fHep + 4.0 * fHepp)) + c[12] * (nH * dfHp + nHe * (tHep + 4.0 * tHepp)))
    dne = s * nH
    dcool = dne * B + ne * dB + par[11] * (T * ne + (T - par[10]) * dne)
    dheat = ss * (par[6] * tH0 * nH + par[7] * tHe0 * nHe + par[8] * tHep * nHe)
    du = u + Ku * T * s
    return u, heat - cool - cz, x, fH0, cool, cz, du, dheat - dcool - dcz


@njit(cache=True, error_model="numpy")
def state_T(T, nH, lognH, zfac, mLcmb, ss, par, mtab, mg, ctab, cg, x0):
    """Equilibrium state at temperature T: returns (u [erg/g], heating - cooling [erg s^-1 cm^-3],
    x = n_e / n_H, n_HI / n_H, primordial cooling, metal cooling [erg s^-1 cm^-3])."""
    return state_T_at(T, math.log10(T), nH, lognH, zfac, mLcmb, ss, par, mtab, mg, ctab, cg, x0)


@njit(cache=True, error_model="numpy")
def state_T_at(T, lg, nH, lognH, zfac, mLcmb, ss, par, mtab, mg, ctab, cg, x0):
    """state_T with lg = log10 T given (the implicit solve has ln T: lg = ln T / ln 10, one logarithm
    less per probe than log10(exp(ln T)), equal to it to an ulp or two)."""
    y = par[1]
    c = coefficients_at(T, lg, ctab, cg)
    p0 = par[3] * ss
    p1 = par[4] * ss
    p2 = par[5] * ss
    x, fH0, fHp, fHe0, fHep, fHepp = solve_x(nH, y, c, p0, p1, p2, x0)
    _, cool, heat = _primordial(T, nH, y, c, x, fH0, fHp, fHe0, fHep, fHepp, ss, par)
    cz = 0.0
    if zfac > 0.0:
        # metal cooling relative to the CMB temperature (Grackle's convention), scaled with Z / Z_sun
        cz = zfac * nH * nH * (metal_lambda(lognH, lg, mtab, mg) - mLcmb)
    u = BOLTZMANN * T * (1.0 + y + x) * par[0] / ((par[2] - 1.0) * PROTONMASS)
    return u, heat - cool - cz, x, fH0, cool, cz


@njit(cache=True, error_model="numpy")
def _state(T, nH, lognH, zfac, mLcmb, ss, par, mtab, mg, ctab, cg, x0, want_d):
    """state_T_slopes if want_d, else state_T with nan derivatives (the same values either way)."""
    if want_d:
        return state_T_slopes(T, nH, lognH, zfac, mLcmb, ss, par, mtab, mg, ctab, cg, x0)
    s = state_T(T, nH, lognH, zfac, mLcmb, ss, par, mtab, mg, ctab, cg, x0)
    return s[0], s[1], s[2], s[3], s[4], s[5], math.nan, math.nan


@njit(cache=True, error_model="numpy", inline="always")
def particle_setup(rho, zfac, par, mtab, mg):
    """n_H, log10 n_H (only the metal table uses it: 0 where zfac is not positive), the Rahmati et al.
    (2013, eq. 14) self-shielding factor of the photo rates, and the metal cooling at T_CMB."""
    nH = max(par[0] * rho / PROTONMASS, 1e-30)  # (guards log and 1 / n_e against rho = 0)
    lognH = math.log10(nH) if zfac > 0.0 else 0.0
    ss = 1.0
    if par[9] > 0.0:
        q = nH / par[9]
        ss = 0.98 * (1.0 + q ** 1.64) ** -2.28 + 0.02 * (1.0 + q) ** -0.84
    mLcmb = 0.0
    if zfac > 0.0:
        mLcmb = metal_lambda(lognH, math.log10(par[10]), mtab, mg)
    return nH, lognH, ss, mLcmb


@njit(cache=True, error_model="numpy")
def state_u(u, nH, lognH, zfac, mLcmb, ss, par, mtab, mg, ctab, cg, x0, want_d=False):
    """Equilibrium state at specific energy u [erg/g]: the root in ln T of ln u(T) = ln u, bracketed
    by the temperatures of fully neutral and fully ionised gas. Returns (T, u(T), net rate, x, n_HI / n_H,
    du/dlnT, dnet/dlnT); the derivatives (state_T_slopes) only if want_d, else nan."""
    y = par[1]
    xmax = 1.0 + 2.0 * y
    K = (par[2] - 1.0) * PROTONMASS / (BOLTZMANN * par[0])
    x0 = min(max(x0, 0.0), xmax)
    T0 = K * u / (1.0 + y + x0)
    s0 = _state(T0, nH, lognH, zfac, mLcmb, ss, par, mtab, mg, ctab, cg, x0, want_d)
    if abs(s0[0] - u) < TOL_H * u:  # |ln u(T) - ln u| < TOL_H (to 1e-22), without the logarithms
        return T0, s0[0], s0[1], s0[2], s0[3], s0[6], s0[7]
    t0 = math.log(T0)
    lu = math.log(u)
    lo = math.log(K * u / (1.0 + y + xmax))
    hi = math.log(K * u / (1.0 + y))
    h0 = math.log(s0[0]) - lu
    t1 = min(max(t0 - h0, lo), hi)
    s1 = _state(math.exp(t1), nH, lognH, zfac, mLcmb, ss, par, mtab, mg, ctab, cg, s0[2], want_d)
    h1 = math.log(s1[0]) - lu
    if (h1 > 0.0) == (h0 > 0.0) and h1 != 0.0:
        t1 = lo if h0 > 0.0 else hi
        s1 = _state(math.exp(t1), nH, lognH, zfac, mLcmb, ss, par, mtab, mg, ctab, cg, s0[2], want_d)
        h1 = math.log(s1[0]) - lu
    if h0 < h1:
        a, ha, b, hb = t0, h0, t1, h1
    else:
        a, ha, b, hb = t1, h1, t0, h0
    best_t, best_h, best = t1, h1, s1
    if abs(h0) < abs(h1):
        best_t, best_h, best = t0, h0, s0
    side = 0
    xg = best[2]
    for it in range(MAX_IT):
        if abs(best_h) < TOL_H or abs(b - a) < TOL_LNT:
            break
        if it % 4 == 3:
            tc = 0.5 * (a + b)
        else:
            tc = b - hb * (b - a) / (hb - ha)
            if not ((tc - a) * (tc - b) < 0.0):
                tc = 0.5 * (a + b)
        sc = _state(math.exp(tc), nH, lognH, zfac, mLcmb, ss, par, mtab, mg, ctab, cg, xg, want_d)
        hc = math.log(sc[0]) - lu
        xg = sc[2]
        if abs(hc) <= abs(best_h):
            best_t, best_h, best = tc, hc, sc
        if hc == 0.0:
            break
        if hc < 0.0:
            a, ha = tc, hc
            if side == 1:
                hb *= 0.5
            side = 1
        else:
            b, hb = tc, hc
            if side == -1:
                ha *= 0.5
            side = -1
    return math.exp(best_t), best[0], best[1], best[2], best[3], best[6], best[7]


@njit(cache=True, error_model="numpy", inline="always")
def _log_ratio(u, w):
    """ln(u / w) for the implicit solve's Q; nan where the target w is not positive (R is used there)."""
    return math.log(u / w) if w > 0.0 else math.nan


@njit(cache=True, error_model="numpy", inline="always")
def _secant(t0, R0, Q0, t1, R1, Q1, fallback):
    """Root of the line through (t0, Q0) and (t1, Q1), or through the R values where a Q is nan
    (the fallback where the two values are equal)."""
    if Q0 == Q0 and Q1 == Q1:
        return t1 - Q1 * (t1 - t0) / (Q1 - Q0) if Q1 != Q0 else fallback
    return t1 - R1 * (t1 - t0) / (R1 - R0) if R1 != R0 else fallback


@njit(cache=True, error_model="numpy")
def cool_one(u_old, rho, du, dt, zfac, x0, u_floor, T_floor, par, mtab, mg, ctab, cg):
    """Backward-Euler energy update of one particle [cgs]. Returns (u_new, x, n_HI / n_H).

    R(T) = u(T) - u_old - dt (Lambda_net(T) / rho + du). R(T_old) = -dt f_old has the sign opposite
    to f_old = the net du/dt at u_old; stepping T away from T_old (towards cooling or heating) by at
    most a factor 1.1 per step, the first probe where R changes sign brackets the root that lies
    between u_old and the first equilibrium (f = 0) in that direction, since R(u_eq) = u_eq - u_old
    has the sign of the step. The floor, the larger of u_floor and the equilibrium u at T_floor (0: none),
    stops a cooling search (the result is then the floor if R > 0 there); gas that starts below it is
    raised to it."""
    rho = max(rho, 1e-30 * PROTONMASS / par[0])  # the n_H floor of particle_setup
    nH, lognH, ss, mLcmb = particle_setup(rho, zfac, par, mtab, mg)
    u_old = max(u_old, u_floor)
    T0, u0, lam0, x, fH0, du0, dlam0 = state_u(u_old, nH, lognH, zfac, mLcmb, ss, par, mtab, mg, ctab, cg, x0, True)
    if T0 < T_floor:
        sF = state_T(T_floor, nH, lognH, zfac, mLcmb, ss, par, mtab, mg, ctab, cg, x)
        u_old = max(u_old, sF[0])
        T0, u0, lam0, x, fH0, du0, dlam0 = state_u(u_old, nH, lognH, zfac, mLcmb, ss, par, mtab, mg, ctab, cg,
                                                   sF[2], True)
    if not dt > 0.0:  # no time passes (or bad input): no change
        return u_old, x, fH0
    f0 = lam0 / rho + du
    step = dt * f0
    if abs(step) <= 1e-13 * u_old:
        return max(u_old + step, u_floor), x, fH0
    sgn = 1.0 if f0 > 0.0 else -1.0
    tp = math.log(T0)
    # R and Q at T_old exactly as they are by definition (R = -dt f_old / u_old), not from u(T0): state_u
    # finds T0 with |u(T0) - u_old| up to ~1e-11 u_old, and a step smaller than that (a tiny heating rate
    # in very thin gas) would otherwise start the bracket with the wrong sign of R, so that no sign change
    # is ever found (seen: u = 54 (km/s)^2 at n_H = 2e-8 cm^-3 and dt f / u = 2.6e-12 returned 7e26)
    Rp = -step / u_old
    Qp = _log_ratio(u_old, u_old + step)
    r = min(FIRST_PROBE, 2.0 * abs(step) / u_old)
    tol_R = max(TOL_CHANGE * abs(step) / u_old, 1e-12)
    # Newton: the first probe at the root of Q's tangent at T_old (R's where u_old + dt f_old <= 0), with
    # the analytic derivatives of state_T_slopes; Q' (R') > 0 on the way to the root between u_old and
    # the equilibrium. A small step's Newton root meets the tolerance at once (2 rate evaluations per
    # update instead of 3); if it does not, it is an ordinary probe: a sign change there brackets the
    # root, else the bracketing goes on from it. Without derivatives (exact rates) or with the root
    # farther than a factor 1 + FIRST_PROBE in T: the probe above.
    newton = False
    tn = tp
    if du0 == du0 and dlam0 == dlam0:
        w0 = u_old + step
        if w0 > 0.0:
            dQ = du0 / u0 - dt * dlam0 / (rho * w0)
            tn = tp - Qp / dQ if dQ > 0.0 else tp
        else:
            dR = (du0 - dt * dlam0 / rho) / u_old
            tn = tp - Rp / dR if dR > 0.0 else tp
        if sgn * (tn - tp) > 0.0 and abs(tn - tp) < LN_FIRST_PROBE:
            newton = True
    t1 = tn if newton else tp + sgn * math.log(1.0 + r)  # (the logarithm only where it is the probe)
    xg = x
    found = False
    R1 = 0.0
    Q1 = math.nan
    lu, lx, lh = u0, x, fH0  # state at the latest probe
    pu, px, ph = u0, x, fH0  # state at the probe before it (tp)
    for k in range(600):
        T1 = math.exp(t1)
        s1 = state_T_at(T1, t1 * INV_LN10, nH, lognH, zfac, mLcmb, ss, par, mtab, mg, ctab, cg, xg)
        xg = s1[2]
        pu, px, ph = lu, lx, lh
        lu, lx, lh = s1[0], s1[2], s1[3]
        if sgn < 0.0 and (s1[0] <= u_floor or T1 <= T_floor):
            Tf, uf, lamf, xf, fH0f = T_floor, 0.0, 0.0, xg, 0.0
            if T_floor > 0.0:
                sF = state_T(T_floor, nH, lognH, zfac, mLcmb, ss, par, mtab, mg, ctab, cg, xg)
                uf, lamf, xf, fH0f = sF[0], sF[1], sF[2], sF[3]
            if uf < u_floor:
                Tf, uf, lamf, xf, fH0f, _, _ = state_u(u_floor, nH, lognH, zfac, mLcmb, ss, par, mtab, mg, ctab, cg, xg)
                uf = u_floor  # (state_u's u(T) equals it to 1e-11)
            wf = u_old + dt * (lamf / rho + du)
            Rf = (uf - wf) / u_old
            if Rf >= 0.0:
                return uf, xf, fH0f
            t1 = math.log(Tf)
            R1 = Rf
            Q1 = _log_ratio(uf, wf)
            lu, lx, lh = uf, xf, fH0f
            found = True
            break
        w1 = u_old + dt * (s1[1] / rho + du)
        R1 = (s1[0] - w1) / u_old
        Q1 = _log_ratio(s1[0], w1)
        if R1 == 0.0:
            return max(s1[0], u_floor), s1[2], s1[3]
        if newton and k == 0 and abs(R1) < min(tol_R, max(TOL_CHANGE * abs(s1[0] - u_old) / u_old, 1e-12)):
            return max(s1[0], u_floor), s1[2], s1[3]  # the Newton root meets the tolerance (as below)
        if (R1 > 0.0) != (Rp > 0.0):
            found = True
            break
        tp, Rp, Qp = t1, R1, Q1
        t1 = t1 + sgn * (math.log(1.0 + r) if (newton and k == 0) else math.log(BRACKET_FACTOR))
    if not found:  # no sign change within 1.1^600 of T_old (never seen since): the explicit step, not a probe
        return max(u_old + step, u_floor), x, fH0
    if R1 < Rp:
        a, Ra, Qa, b, Rb, Qb = t1, R1, Q1, tp, Rp, Qp
    else:
        a, Ra, Qa, b, Rb, Qb = tp, Rp, Qp, t1, R1, Q1
    # secant through the two points of smallest |R| (extrapolating when both lie on one side) while it
    # stays inside the bracket [a, b]; regula falsi on the bracket otherwise; bisection when the bracket
    # has not halved in three steps (so it converges whatever R does). The secant and regula falsi
    # interpolate Q = ln(u / w), w = u_old + dt f (the target of u), where w > 0 at both points (else R):
    # Q has R's roots and signs, and R'' ~ u (the e^(ln T) in u(T)) is gone from it, so on a bracket of
    # width D the secant root errs by ~ |Q''| D^2 / 8 instead of ~ D^2 / 8 (350 times less for the
    # cooling box's steps of t_cool / 141 at 1e6 K: one evaluation inside the bracket meets the
    # tolerance instead of three). Tolerance: |R| < TOL_CHANGE min(|dt f_old|, |u - u_old|) / u_old,
    # i.e. the result errs by < 1e-4 of its change (R' >= ~u on the way to a stable equilibrium), far
    # below backward Euler's own first-order error (~ dt / (2 t_cool) of the change); a point beyond
    # the equilibrium u_eq has |R| > |u_eq - u_old| / u_old and is not accepted unless u_eq lies
    # within 1e-4 of that point's change from u_old.
    # the better bracket end is the answer if the bracket is already narrower than the tolerance
    best_R = min(abs(R1), abs(Rp))
    bu, bx, bf = (lu, lx, lh) if abs(R1) <= abs(Rp) else (pu, px, ph)
    if abs(R1) <= abs(Rp):
        q0, Rq0, Qq0, q1, Rq1, Qq1 = tp, Rp, Qp, t1, R1, Q1  # second best, best
    else:
        q0, Rq0, Qq0, q1, Rq1, Qq1 = t1, R1, Q1, tp, Rp, Qp
    w_ref = abs(b - a)
    slow = 0
    for it in range(MAX_IT):
        if abs(b - a) < TOL_LNT:
            break
        if slow >= 3:
            tc = 0.5 * (a + b)
            slow = 0
            w_ref = 0.5 * abs(b - a)
        else:
            tc = _secant(q0, Rq0, Qq0, q1, Rq1, Qq1, 0.5 * (a + b))
            if not ((tc - a) * (tc - b) < 0.0):
                tc = _secant(b, Rb, Qb, a, Ra, Qa, 0.5 * (a + b))
                if not ((tc - a) * (tc - b) < 0.0):
                    tc = 0.5 * (a + b)
        sc = state_T_at(math.exp(tc), tc * INV_LN10, nH, lognH, zfac, mLcmb, ss, par, mtab, mg, ctab, cg, xg)
        xg = sc[2]
        wc = u_old + dt * (sc[1] / rho + du)
        Rc = (sc[0] - wc) / u_old
        Qc = _log_ratio(sc[0], wc)
        if abs(Rc) <= best_R:
            best_R = abs(Rc)
            bu, bx, bf = sc[0], sc[2], sc[3]
        if Rc == 0.0 or best_R < min(tol_R, max(TOL_CHANGE * abs(bu - u_old) / u_old, 1e-12)):
            break
        if abs(Rc) < abs(Rq1):
            q0, Rq0, Qq0, q1, Rq1, Qq1 = q1, Rq1, Qq1, tc, Rc, Qc
        elif abs(Rc) < abs(Rq0):
            q0, Rq0, Qq0 = tc, Rc, Qc
        if Rc < 0.0:
            a, Ra, Qa = tc, Rc, Qc
        else:
            b, Rb, Qb = tc, Rc, Qc
        if abs(b - a) <= 0.5 * w_ref:
            w_ref = abs(b - a)
            slow = 0
        else:
            slow += 1
    return max(bu, u_floor), bx, bf


@njit(cache=True, error_model="numpy")
def cool_update(u, rho, du, dt, skip, zfac, x0, u_floor, T_floor, par, mtab, mg, ctab, cg):
    """cool_one, or for a skipped particle (cooling off) u + dt du (floored at u_floor) and the
    equilibrium abundances at that energy. Returns (u_new, x, n_HI / n_H)."""
    if skip:
        un = max(u + dt * du, u_floor)
        nH, lognH, ss, mLcmb = particle_setup(rho, zfac, par, mtab, mg)
        s = state_u(un, nH, lognH, zfac, mLcmb, ss, par, mtab, mg, ctab, cg, x0)
        return un, s[3], s[4]
    return cool_one(u, rho, du, dt, zfac, x0, u_floor, T_floor, par, mtab, mg, ctab, cg)


@njit(cache=True, error_model="numpy")
def cool_particle(i, u, rho, du, dt, skip, zfac, x0, u_floor, T_floor, par, mtab, mg, ctab, cg, out_u, out_x, out_h):
    """One particle of cool_kernel (cool_update on the i-th elements)."""
    out_u[i], out_x[i], out_h[i] = cool_update(u[i], rho[i], du[i], dt[i], skip[i], zfac[i], x0[i], u_floor, T_floor,
                                               par, mtab, mg, ctab, cg)


@njit(cache=True, error_model="numpy")
def cool_kernel(u, rho, du, dt, skip, zfac, x0, u_floor, T_floor, par, mtab, mg, ctab, cg, out_u, out_x, out_h):
    """cool_one over flat arrays (cgs), one thread."""
    for i in range(u.shape[0]):
        cool_particle(i, u, rho, du, dt, skip, zfac, x0, u_floor, T_floor, par, mtab, mg, ctab, cg, out_u, out_x,
                      out_h)


@njit(cache=True, parallel=True, error_model="numpy")
def cool_kernel_threads(u, rho, du, dt, skip, zfac, x0, u_floor, T_floor, par, mtab, mg, ctab, cg, out_u, out_x,
                        out_h):
    """cool_kernel over numba's threads. Each particle is independent, so the result does not depend on
    the thread count (or on how the particles are split over ranks)."""
    for i in prange(u.shape[0]):
        cool_particle(i, u, rho, du, dt, skip, zfac, x0, u_floor, T_floor, par, mtab, mg, ctab, cg, out_u, out_x,
                      out_h)


@njit(cache=True, error_model="numpy")
def cool_field_particle(k, gas, rho, rg, entropy, dAdt, lag, u_field, no_cool_until, ti, g1, dt, h, units, metals,
                        metallicity, solar, ne, nhi, u_floor, T_floor, par, mtab, mg, ctab, cg):
    """The module's update of gas particle gas[k] on SPH's fields (cool_field_kernel): the operations, in
    order, of CoolingModule.subgrid's array path (Thermal.state, the split, cool_gas's conversions,
    cool_update, Thermal.set_u), so the same bits."""
    i = gas[k]
    u_end, du = entropy_state(entropy[i], dAdt[i], lag[i], rg[k], g1)
    du = du * h
    dtk = dt[k] / h
    u_start = u_end - du * dtk
    if u_start <= 0.0:  # heated by more than its energy: keep the heating, cool from the end state
        u_start = u_end
        du = 0.0
    zfac = 0.0
    if metals:
        z = metallicity[i]
        zfac = (0.0 if z < 0.0 else z) / solar  # (np.maximum(Z, 0): nan stays nan)
    su = units[0]
    un, x, fh = cool_update(u_start * su, rho[k] * units[1] * units[3], du * units[2], dtk * units[4],
                            not (no_cool_until[i] <= ti), zfac, ne[i], u_floor, T_floor, par, mtab, mg, ctab, cg)
    entropy[i], u_field[i] = entropy_for_u(un / su, dAdt[i], lag[i], rg[k], g1)
    ne[i] = x
    nhi[i] = fh


@njit(cache=True, error_model="numpy")
def cool_field_kernel(gas, rho, rg, entropy, dAdt, lag, u_field, no_cool_until, ti, g1, dt, h, units, metals,
                      metallicity, solar, ne, nhi, u_floor, T_floor, par, mtab, mg, ctab, cg):
    """The cooling module's step on SPH's fields in one pass, one thread: for each active gas particle
    gas[k] (type-relative), the energy and du/dt from the entropy (gadgetpy.sph.thermal.entropy_state;
    rho, rg = rho^(gamma-1) aligned with gas), the implicit update (cool_update, cgs), the new entropy
    and u written back (entropy_for_u), the electron and neutral hydrogen abundances stored in ne and nhi
    (ne holds the previous step's on entry: the solve's start). dt: the steps of gas (code time); h:
    HubbleParam of comoving runs' code units (else 1); units = (specific energy, h^2, specific energy /
    time, density, time) [cgs per code unit]; metallicity (with metals) the Metallicity field, solar
    the table's solar metal fraction."""
    for k in range(gas.shape[0]):
        cool_field_particle(k, gas, rho, rg, entropy, dAdt, lag, u_field, no_cool_until, ti, g1, dt, h, units,
                            metals, metallicity, solar, ne, nhi, u_floor, T_floor, par, mtab, mg, ctab, cg)


@njit(cache=True, parallel=True, error_model="numpy")
def cool_field_kernel_threads(gas, rho, rg, entropy, dAdt, lag, u_field, no_cool_until, ti, g1, dt, h, units, metals,
                              metallicity, solar, ne, nhi, u_floor, T_floor, par, mtab, mg, ctab, cg):
    """cool_field_kernel over numba's threads (each particle independent: the same bits)."""
    for k in prange(gas.shape[0]):
        cool_field_particle(k, gas, rho, rg, entropy, dAdt, lag, u_field, no_cool_until, ti, g1, dt, h, units,
                            metals, metallicity, solar, ne, nhi, u_floor, T_floor, par, mtab, mg, ctab, cg)


@njit(cache=True, error_model="numpy")
def state_u_kernel(u, rho, zfac, x0, par, mtab, mg, ctab, cg, out):
    """Per particle at specific energy u [erg/g]: out[:, 0..5] = T, net rate [erg s^-1 cm^-3], x,
    n_HI / n_H, n_H, net du/dt [erg g^-1 s^-1]."""
    for i in range(u.shape[0]):
        nH, lognH, ss, mLcmb = particle_setup(rho[i], zfac[i], par, mtab, mg)
        T, uu, lam, x, fH0, _, _ = state_u(u[i], nH, lognH, zfac[i], mLcmb, ss, par, mtab, mg, ctab, cg, x0[i])
        out[i, 0] = T
        out[i, 1] = lam
        out[i, 2] = x
        out[i, 3] = fH0
        out[i, 4] = nH
        out[i, 5] = lam / max(rho[i], 1e-30 * PROTONMASS / par[0])


@njit(cache=True, error_model="numpy")
def state_T_kernel(T, nH, zfac, par, mtab, mg, ctab, cg, out):
    """Per point at temperature T [K] and n_H [cm^-3]: out[:, 0..10] = x, n_HI, n_HII (per n_H),
    n_HeI, n_HeII, n_HeIII (per n_He), heating, primordial cooling, metal cooling
    [erg s^-1 cm^-3], u [erg/g], net rate."""
    y = par[1]
    for i in range(T.shape[0]):
        rho = nH[i] * PROTONMASS / par[0]
        n, lognH, ss, mLcmb = particle_setup(rho, zfac[i], par, mtab, mg)
        c = coefficients_at(T[i], math.log10(T[i]), ctab, cg)
        fr = solve_x(n, y, c, par[3] * ss, par[4] * ss, par[5] * ss, 1.0)
        s = state_T(T[i], n, lognH, zfac[i], mLcmb, ss, par, mtab, mg, ctab, cg, fr[0])
        for k in range(6):
            out[i, k] = fr[k]
        out[i, 6] = s[1] + s[4] + s[5]
        out[i, 7] = s[4]
        out[i, 8] = s[5]
        out[i, 9] = s[0]
        out[i, 10] = s[1]
    return out
