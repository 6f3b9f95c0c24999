"""Halo mass functions: sigma(M) from the linear P(k), published fits, and the binned FOF mass
function of a catalogue with Poisson errors.

Masses in Msun/h, lengths in Mpc/h. The multiplicity function f(sigma) gives
    dn / dln M = f(sigma) * rho_m / M * |dln sigma / dln M|
with rho_m = Omega0 rho_crit the comoving mean matter density.

Fits:
- Jenkins et al. 2001 (MNRAS 321, 372), eq. B4, for FOF(0.2) haloes in LambdaCDM:
  f = 0.315 exp(-|ln(1/sigma) + 0.61|^3.8), valid for -1.2 <= ln(1/sigma) <= 1.05.
- Sheth & Tormen 1999 (MNRAS 308, 119): f = A sqrt(2a/pi) [1 + (a nu^2)^-p] nu exp(-a nu^2 / 2),
  nu = delta_c / sigma, A = 0.3222, a = 0.707, p = 0.3, delta_c = 1.686.
"""
import math

import numpy as np

from gadgetpy import units as _u
from gadgetpy.analysis.linear import sigma_of_r

# 3 H0^2 / (8 pi G) in Msun/h per (Mpc/h)^3 (H0 = 100 h km/s/Mpc), with GADGET-4's constants
RHO_CRIT_H2 = 3.0 * _u.HUBBLE**2 / (8.0 * math.pi * _u.GRAVITY) * _u.CM_PER_MPC**3 / _u.SOLAR_MASS
DELTA_C = 1.686
JENKINS01_RANGE = (-1.2, 1.05)  # ln(1/sigma) over which eq. B4 was fitted


def mean_density(omega0):
    """Comoving mean matter density in Msun/h per (Mpc/h)^3."""
    return omega0 * RHO_CRIT_H2


def lagrangian_radius(mass, omega0):
    """R [Mpc/h] of the sphere holding mass [Msun/h] at the mean density."""
    return np.cbrt(3.0 * np.asarray(mass, dtype=np.float64) / (4.0 * math.pi * mean_density(omega0)))


def sigma_of_mass(power, mass, omega0, growth=1.0):
    """sigma(M) of the linear field (power: z = 0 P(k) callable), times the growth factor D(a)."""
    return growth * np.asarray(sigma_of_r(power, lagrangian_radius(np.atleast_1d(mass), omega0)))


def f_jenkins01(sigma):
    return 0.315 * np.exp(-np.abs(np.log(1.0 / np.asarray(sigma)) + 0.61) ** 3.8)


def f_sheth_tormen99(sigma, a=0.707, p=0.3, big_a=0.3222, delta_c=DELTA_C):
    nu = delta_c / np.asarray(sigma)
    return big_a * math.sqrt(2.0 * a / math.pi) * (1.0 + (a * nu * nu) ** -p) * nu * np.exp(-a * nu * nu / 2.0)


FITS = {"jenkins01": f_jenkins01, "sheth-tormen99": f_sheth_tormen99}


def dn_dlnm(power, mass, omega0, growth=1.0, fit="jenkins01"):
    """dn/dln M [(Mpc/h)^-3] at masses [Msun/h]; dln sigma/dln M by central differences in ln M
    (step 1e-3: relative error ~ 1e-7 for the smooth sigma(M))."""
    mass = np.atleast_1d(np.asarray(mass, dtype=np.float64))
    eps = 1e-3
    s = sigma_of_mass(power, mass, omega0, growth)
    s_hi = sigma_of_mass(power, mass * math.exp(eps), omega0, growth)
    s_lo = sigma_of_mass(power, mass * math.exp(-eps), omega0, growth)
    dlns_dlnm = (np.log(s_hi) - np.log(s_lo)) / (2.0 * eps)
    return FITS[fit](s) * mean_density(omega0) / mass * np.abs(dlns_dlnm)


def binned_mass_function(masses, volume, edges):
    """dn/dln M of a halo catalogue (masses [Msun/h], volume [(Mpc/h)^3]) in bins with the given
    mass edges: (geometric bin centres, dn/dlnM, Poisson 1-sigma error, counts)."""
    masses = np.asarray(masses, dtype=np.float64)
    edges = np.asarray(edges, dtype=np.float64)
    counts = np.histogram(masses, bins=edges)[0]
    dlnm = np.diff(np.log(edges))
    centres = np.sqrt(edges[1:] * edges[:-1])
    return centres, counts / (volume * dlnm), np.sqrt(counts) / (volume * dlnm), counts
