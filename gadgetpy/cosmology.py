"""Friedmann background: expansion rate, drift and kick factors, linear growth.

Comoving integration as in GADGET (Springel 2005, section 3): positions are comoving, the
velocity variable is the canonical momentum per unit mass p = a^2 dx/dt, and over a step from
a0 to a1 the leapfrog uses

    drift:          x += p * int dt / a^2      = int da / (a^3 H)
    gravity kick:   p += g * int dt / a        = int da / (a^2 H)
    hydro kick:     p += h * int dt / a^(3 (gamma - 1)) = int da / (a^(3 gamma - 2) H)

with g the acceleration computed from comoving positions and h the SPH acceleration computed
from comoving positions, comoving densities and the comoving pressure A rho_comoving^gamma
(gadgetpy/sph/module.py derives it). Snapshots store sqrt(a) dx/dt =
p / a^1.5 (GADGET's convention). The integrals are done with fixed-order Gauss-Legendre
quadrature in ln a, which is exact to round-off on the short intervals of a step and gives the
same bits every time.
"""
import math

import numpy as np

_GL_X, _GL_W = np.polynomial.legendre.leggauss(24)


class Cosmology:
    def __init__(self, omega0, omega_lambda, hubble, omega_radiation=0.0):
        """hubble: H0 in code units (100 km/s/Mpc in code units when lengths are in 1/h units)."""
        self.omega0 = float(omega0)
        self.omega_lambda = float(omega_lambda)
        self.omega_radiation = float(omega_radiation)
        self.omega_curvature = 1.0 - self.omega0 - self.omega_lambda - self.omega_radiation
        self.H0 = float(hubble)

    @classmethod
    def from_params(cls, params, units):
        return cls(params["Omega0"], params["OmegaLambda"], units.H0)

    def E(self, a):
        """H(a) / H0."""
        a = np.asarray(a, dtype=np.float64)
        return np.sqrt(self.omega_radiation / a**4 + self.omega0 / a**3 + self.omega_curvature / a**2
                       + self.omega_lambda)

    def H(self, a):
        return self.H0 * self.E(a)

    def _integral_lna(self, a0, a1, power):
        """int_{a0}^{a1} da / (a^(power+1) H(a)) = int dln a / (a^power H(a))."""
        if a1 == a0:
            return 0.0
        x0, x1 = math.log(a0), math.log(a1)
        half = 0.5 * (x1 - x0)
        a = np.exp(x0 + half * (_GL_X + 1.0))
        return float(half * np.sum(_GL_W / (a**power * self.H(a))))

    def drift_factor(self, a0, a1):
        """int dt / a^2 from a0 to a1 (multiplies p in the drift)."""
        return self._integral_lna(a0, a1, 2)

    def gravkick_factor(self, a0, a1):
        """int dt / a from a0 to a1 (multiplies the comoving gravitational acceleration)."""
        return self._integral_lna(a0, a1, 1)

    def hydrokick_factor(self, a0, a1, gamma):
        """int dt / a^(3 (gamma - 1)) from a0 to a1 (GADGET-2's hydro kick for entropy SPH)."""
        return self._integral_lna(a0, a1, 3.0 * (gamma - 1.0))

    def cosmic_time(self, a0, a1):
        """int dt from a0 to a1, in code time units."""
        return self._integral_lna(a0, a1, 0)

    # ---------------------------------------------------------------- linear growth
    def _growth_integral(self, a):
        """int_0^a da' / (a' E(a'))^3, done in ln a from a tiny a where the integrand ~ a'^(3/2)."""
        a_min = 1e-8
        # below a_min, (a E)^-3 ~ a^(3/2) / Omega0^(3/2): integral a_min^(5/2) / (2.5 Omega0^1.5)
        head = a_min**2.5 / (2.5 * self.omega0**1.5) if self.omega0 > 0 else 0.0
        from scipy.integrate import quad

        def integrand(x):  # d a = a d ln a
            ax = math.exp(x)
            return ax / (ax * float(self.E(ax))) ** 3

        value, _ = quad(integrand, math.log(a_min), math.log(a), epsabs=0.0, epsrel=1e-13, limit=200)
        return head + value

    def growth_factor(self, a, normalise=True):
        """Linear growing mode D(a) for matter + curvature + Lambda (Heath 1977):
        D ~ E(a) int_0^a da / (a E)^3, normalised to D(1) = 1 (radiation neglected)."""
        if self.omega_radiation:
            raise ValueError("growth_factor: radiation is not included in the Heath integral")
        d = 2.5 * self.omega0 * float(self.E(a)) * self._growth_integral(a)
        if normalise:
            d /= 2.5 * self.omega0 * float(self.E(1.0)) * self._growth_integral(1.0)
        return d

    def growth_rate(self, a):
        """f = d ln D / d ln a."""
        e2 = float(self.E(a)) ** 2
        dlnE = (-3.0 * self.omega0 / a**3 - 2.0 * self.omega_curvature / a**2) / (2.0 * e2)
        return dlnE + 1.0 / (a**2 * float(self.E(a)) ** 3 * self._growth_integral(a))
