"""Linear theory: the Eisenstein & Hu (1998) transfer function, the linear power spectrum
normalised to sigma8, and the top-hat variance sigma(R).

Eisenstein D. J., Hu W., 1998, ApJ 496, 605 (EH98). Two fits are provided:

- ``"eh98"``: the full fit with baryon acoustic oscillations (EH98 eqs. 2-24),
- ``"eh98-nowiggle"``: the zero-baryon-wiggle shape fit (EH98 eqs. 26-31).

With Omega_b = 0 both reduce to the CDM-only form (EH98 eq. 29 with Gamma = Omega0 h). Wave
numbers here are in h/Mpc and P(k) in (Mpc/h)^3, as GADGET's IC generators (N-GenIC) use them.
Radiation, massive neutrinos and curvature are not in the fit.
"""
import math

import numpy as np

T_CMB = 2.7255  # K (Fixsen 2009); EH98 used 2.728, the fits take Theta_2.7 = T_CMB / 2.7


def _theta(t_cmb):
    return t_cmb / 2.7


def eh98_nowiggle(k, omega0, omega_b, h, t_cmb=T_CMB):
    """EH98 zero-baryon-wiggle transfer function (eqs. 26-31), k in h/Mpc."""
    k = np.asarray(k, dtype=np.float64)
    th = _theta(t_cmb)
    om_h2 = omega0 * h * h
    ob_h2 = omega_b * h * h
    fb = omega_b / omega0
    s = 44.5 * math.log(9.83 / om_h2) / math.sqrt(1.0 + 10.0 * ob_h2**0.75)  # eq. 26, Mpc
    alpha_gamma = 1.0 - 0.328 * math.log(431.0 * om_h2) * fb + 0.38 * math.log(22.3 * om_h2) * fb * fb  # eq. 31
    k_mpc = k * h
    gamma_eff = omega0 * h * (alpha_gamma + (1.0 - alpha_gamma) / (1.0 + (0.43 * k_mpc * s) ** 4))  # eq. 30
    q = k * th * th / gamma_eff  # eq. 28
    l0 = np.log(2.0 * math.e + 1.8 * q)  # eq. 29
    c0 = 14.2 + 731.0 / (1.0 + 62.5 * q)
    return l0 / (l0 + c0 * q * q)


def _t0_tilde(q, alpha_c, beta_c):
    """EH98 eqs. 19-20."""
    lg = np.log(math.e + 1.8 * beta_c * q)
    c = 14.2 / alpha_c + 386.0 / (1.0 + 69.9 * q**1.08)
    return lg / (lg + c * q * q)


def eh98_full(k, omega0, omega_b, h, t_cmb=T_CMB):
    """EH98 transfer function with baryon oscillations (eqs. 2-24), k in h/Mpc."""
    if omega_b <= 0.0:
        return eh98_nowiggle(k, omega0, 0.0, h, t_cmb)
    k = np.asarray(k, dtype=np.float64)
    th = _theta(t_cmb)
    om_h2 = omega0 * h * h
    ob_h2 = omega_b * h * h
    fb = omega_b / omega0
    fc = (omega0 - omega_b) / omega0
    z_eq = 2.50e4 * om_h2 / th**4  # eq. 2
    k_eq = 7.46e-2 * om_h2 / th**2  # eq. 3, 1/Mpc
    b1 = 0.313 * om_h2**-0.419 * (1.0 + 0.607 * om_h2**0.674)  # eq. 4
    b2 = 0.238 * om_h2**0.223
    z_d = 1291.0 * om_h2**0.251 / (1.0 + 0.659 * om_h2**0.828) * (1.0 + b1 * ob_h2**b2)
    r_d = 31.5 * ob_h2 / th**4 * (1.0e3 / z_d)  # eq. 5
    r_eq = 31.5 * ob_h2 / th**4 * (1.0e3 / z_eq)
    s = (2.0 / (3.0 * k_eq) * math.sqrt(6.0 / r_eq)
         * math.log((math.sqrt(1.0 + r_d) + math.sqrt(r_d + r_eq)) / (1.0 + math.sqrt(r_eq))))  # eq. 6, Mpc
    k_silk = 1.6 * ob_h2**0.52 * om_h2**0.73 * (1.0 + (10.4 * om_h2) ** -0.95)  # eq. 7, 1/Mpc
    a1 = (46.9 * om_h2) ** 0.670 * (1.0 + (32.1 * om_h2) ** -0.532)  # eq. 11
    a2 = (12.0 * om_h2) ** 0.424 * (1.0 + (45.0 * om_h2) ** -0.582)
    alpha_c = a1**-fb * a2 ** (-fb**3)
    bb1 = 0.944 / (1.0 + (458.0 * om_h2) ** -0.708)  # eq. 12
    bb2 = (0.395 * om_h2) ** -0.0266
    beta_c = 1.0 / (1.0 + bb1 * (fc**bb2 - 1.0))
    y = (1.0 + z_eq) / (1.0 + z_d)  # eq. 15
    sq = math.sqrt(1.0 + y)
    g_y = y * (-6.0 * sq + (2.0 + 3.0 * y) * math.log((sq + 1.0) / (sq - 1.0)))
    alpha_b = 2.07 * k_eq * s * (1.0 + r_d) ** -0.75 * g_y  # eq. 14
    beta_node = 8.41 * om_h2**0.435  # eq. 23
    beta_b = 0.5 + fb + (3.0 - 2.0 * fb) * math.sqrt((17.2 * om_h2) ** 2 + 1.0)  # eq. 24

    k_mpc = k * h
    q = k_mpc / (13.41 * k_eq)  # eq. 10
    ks = k_mpc * s
    f = 1.0 / (1.0 + (ks / 5.4) ** 4)  # eq. 18
    t_c = f * _t0_tilde(q, 1.0, beta_c) + (1.0 - f) * _t0_tilde(q, alpha_c, beta_c)  # eq. 17
    with np.errstate(divide="ignore", invalid="ignore"):
        s_tilde = s / np.cbrt(1.0 + (beta_node / ks) ** 3)  # eq. 22
        x = k_mpc * s_tilde
        j0 = np.where(x > 0, np.sin(x) / np.where(x > 0, x, 1.0), 1.0)
        t_b = (_t0_tilde(q, 1.0, 1.0) / (1.0 + (ks / 5.2) ** 2)
               + alpha_b / (1.0 + (beta_b / ks) ** 3) * np.exp(-((k_mpc / k_silk) ** 1.4))) * j0  # eq. 21
    t_b = np.where(k_mpc > 0, t_b, 1.0)
    t_c = np.where(k_mpc > 0, t_c, 1.0)
    return fb * t_b + fc * t_c  # eq. 16


TRANSFER_FITS = {"eh98": eh98_full, "eh98-nowiggle": eh98_nowiggle}


def tophat_window(x):
    """Fourier transform of a top-hat sphere, W(x) = 3 (sin x - x cos x) / x^3, series below 1e-3."""
    x = np.asarray(x, dtype=np.float64)
    small = np.abs(x) < 1e-3
    xs = np.where(small, 1.0, x)
    w = 3.0 * (np.sin(xs) - xs * np.cos(xs)) / xs**3
    return np.where(small, 1.0 - x * x / 10.0, w)


def _simpson(y, dx):
    return dx / 3.0 * (y[0] + y[-1] + 4.0 * y[1:-1:2].sum() + 2.0 * y[2:-1:2].sum())


# sigma^2(R) = 1/(2 pi^2) int k^3 P(k) W^2(kR) dln k, by Simpson's rule in ln x, x = kR, on the
# same x nodes for every R (so that the discretisation error varies smoothly with R and
# dln sigma / dln M by differences is accurate), in two parts: x = 1e-7 to X_SPLIT = 100 with
# 2^13 intervals (>= 12 points per oscillation of W^2 at the top end), and the tail beyond with
# W^2 replaced by its average over an oscillation, 4.5 / x^4 (W ~ -3 cos x / x^2; the error of
# that is O(1/x) of a tail that is < 1e-6 of sigma^2 for CDM spectra), up to x = 1e6.
# Checked against adaptive quadrature for EH98: relative error of sigma < 1e-8 for 0.05 <= R <= 30.
X_SPLIT = 100.0
_LNX_MAIN = np.linspace(math.log(1e-7), math.log(X_SPLIT), 2**13 + 1)
_LNX_TAIL = np.linspace(math.log(X_SPLIT), math.log(1e6), 2**10 + 1)
_W2_MAIN = tophat_window(np.exp(_LNX_MAIN)) ** 2
_W2_TAIL = 4.5 / np.exp(_LNX_TAIL) ** 4


def sigma_of_r(pk, radius):
    """Top-hat rms fluctuation sigma(R) = [1/(2 pi^2) int k^3 P(k) W^2(kR) dln k]^(1/2); R in Mpc/h,
    pk a callable of k in h/Mpc. radius may be an array."""
    r = np.atleast_1d(np.asarray(radius, dtype=np.float64))
    out = np.empty(len(r))
    for i, ri in enumerate(r):
        total = 0.0
        for lnx, w2 in ((_LNX_MAIN, _W2_MAIN), (_LNX_TAIL, _W2_TAIL)):
            k = np.exp(lnx) / ri
            total += _simpson(k**3 * pk(k) * w2, lnx[1] - lnx[0])
        out[i] = math.sqrt(total / (2.0 * math.pi**2))
    return out if np.ndim(radius) else float(out[0])


class LinearPower:
    """Linear matter P(k) at z = 0 in (Mpc/h)^3, k in h/Mpc: A k^ns T^2(k) with A set by sigma8
    (top-hat R = 8 Mpc/h), or a tabulated spectrum (log-log interpolation, zero outside the table),
    optionally renormalised to sigma8."""

    def __init__(self, omega0, omega_b, h, sigma8=0.8, ns=0.96, fit="eh98", table=None, t_cmb=T_CMB):
        self.omega0, self.omega_b, self.h, self.ns = float(omega0), float(omega_b), float(h), float(ns)
        self.fit = fit if table is None else "table"
        self.t_cmb = t_cmb
        self.amplitude = 1.0
        if table is not None:
            k_tab, p_tab = (np.asarray(a, dtype=np.float64) for a in table)
            self._lnk_tab, self._lnp_tab = np.log(k_tab), np.log(p_tab)
            self.k_range = (float(k_tab[0]), float(k_tab[-1]))
        else:
            if fit not in TRANSFER_FITS:
                raise ValueError(f"unknown transfer function fit {fit!r}; known: {', '.join(TRANSFER_FITS)}")
            self._transfer = TRANSFER_FITS[fit]
            self.k_range = (0.0, math.inf)
        if sigma8 is not None and sigma8 > 0:
            self.amplitude = (sigma8 / sigma_of_r(self, 8.0)) ** 2
        self.sigma8 = sigma_of_r(self, 8.0)

    def transfer(self, k):
        return self._transfer(k, self.omega0, self.omega_b, self.h, self.t_cmb)

    def __call__(self, k):
        k = np.asarray(k, dtype=np.float64)
        if self.fit == "table":
            inside = (k >= self.k_range[0]) & (k <= self.k_range[1])
            lnk = np.log(np.where(inside, k, self.k_range[0]))
            p = np.exp(np.interp(lnk, self._lnk_tab, self._lnp_tab))
            return self.amplitude * np.where(inside, p, 0.0)
        with np.errstate(divide="ignore"):
            return self.amplitude * np.where(k > 0, k**self.ns * self.transfer(k) ** 2, 0.0)


def read_power_table(path):
    """Two columns k [h/Mpc], P(k) [(Mpc/h)^3]; '#' comments. Raises UserError on bad content."""
    from gadgetpy.errors import UserError

    try:
        data = np.loadtxt(path, comments="#", ndmin=2)
    except (OSError, ValueError) as err:
        raise UserError(f"{path}: cannot read the power spectrum table ({err})") from None
    if data.shape[1] < 2 or len(data) < 2:
        raise UserError(f"{path}: power spectrum table needs two columns (k [h/Mpc], P(k) [(Mpc/h)^3]) "
                        "and at least two rows")
    k, p = data[:, 0], data[:, 1]
    if not (np.all(np.isfinite(data[:, :2])) and np.all(k > 0) and np.all(p > 0) and np.all(np.diff(k) > 0)):
        raise UserError(f"{path}: power spectrum table must have finite, positive P and positive, "
                        "strictly increasing k")
    return k, p


def snapshot_cosmology(header, parameters):
    """What the analysis scripts need from a snapshot's (or fof_tab's) Header and /Parameters:
    dict with omega0, omega_lambda, omega_b, h, a (Time), growth D(a), mpch_per_length (Mpc/h per
    code length, taking code lengths in 1/h units as GADGET does) and msunh_per_mass."""
    from gadgetpy import units as u
    from gadgetpy.cosmology import Cosmology

    def get(key, default):
        return float(parameters.get(key, header.get(key, default)))

    omega0, omega_lambda = get("Omega0", 0.0), get("OmegaLambda", 0.0)
    a = float(header.get("Time", 1.0))
    growth = Cosmology(omega0, omega_lambda, 1.0).growth_factor(a) if omega0 > 0 else float("nan")
    return {"omega0": omega0, "omega_lambda": omega_lambda, "omega_b": get("OmegaBaryon", 0.0),
            "h": get("HubbleParam", 0.7), "a": a, "growth": growth,
            "mpch_per_length": get("UnitLength_in_cm", 3.085678e21) / u.CM_PER_MPC,
            "msunh_per_mass": get("UnitMass_in_g", 1.989e43) / u.SOLAR_MASS}
