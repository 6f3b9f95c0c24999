"""Blastwave feedback of Stinson et al. 2006, MNRAS 373, 1074 (S06) as array functions: the
supernova II energy a simple stellar population releases by a given age, and the blast radius and
the cooling shut-off time of McKee & Ostriker 1977 (MO77) that S06 eqs. 9-10 quote.

Units here: masses in Msun, ages and times in yr, energies in erg, densities in cm^-3, pressures as
P/k in K cm^-3. The run's module (module.py) converts from and to code units.

- IMF (dN/dm, number of stars per unit mass interval), normalised to one Msun of stars:
    Kroupa93  Kroupa, Tout & Gilmore 1993: m^-1.3 (0.08-0.5), m^-2.2 (0.5-1), m^-2.7 (1-100 Msun)
              (GASOLINE/ChaNGa's default; Raiteri, Villata & Navarro 1996 eq. 2)
    Kroupa01  Kroupa 2001: m^-1.3 (0.08-0.5), m^-2.3 (0.5-100 Msun)
    Chabrier  Chabrier 2003 (PASP 115, 763, Table 1, disc): per unit log10 m,
              0.158 exp(-(log m - log 0.079)^2 / (2 0.69^2)) for 0.1 <= m <= 1, 4.43e-2 m^-1.3 above, to 100
  All three are one power law above 1 Msun, dN/dm = c m^-alpha, so the number of stars in
  [m1, m2] within the SN II range is analytic: c (m1^(1-alpha) - m2^(1-alpha)) / (alpha - 1).
- Stellar lifetimes: Raiteri, Villata & Navarro 1996 (A&A 315, 105) eq. 3, a fit to the Padova
  tracks, as GASOLINE/ChaNGa use them:
    log10 t[yr] = a0(Z) + a1(Z) log10 m + a2(Z) (log10 m)^2,
    a0 = 10.13 + 0.07547 log Z - 0.008084 (log Z)^2
    a1 = -4.424 - 0.7939 log Z - 0.1187 (log Z)^2
    a2 = 1.262 + 0.3385 log Z + 0.05417 (log Z)^2,     Z clipped to [7e-5, 0.03]
  and its inverse, the mass m(t) of the stars that die at age t (the smaller root in log m).
- The energy released by age t: E(t) = M_* E_SN n_SN f(t), n_SN the SN II (m_min..m_max) per Msun
  of stars, f(t) the fraction of them with m > m(t):
    f = (m1^(1-alpha) - m_max^(1-alpha)) / (m_min^(1-alpha) - m_max^(1-alpha)),  m1 = clip(m(t), m_min, m_max)
  (f is exactly 1.0 once m(t) <= m_min: the numerator is the denominator's expression).
- S06 eqs. 9-10 (MO77), E51 the energy of the event in 1e51 erg, n0 the ambient density in cm^-3,
  P04 = (P/k) / 1e4 K cm^-3:
    R_E = 10^1.74 E51^0.32 n0^-0.16 P04^-0.20 pc,      t_E = 10^5.92 E51^0.31 n0^0.27 P04^-0.64 yr
"""
import math

import numpy as np

IMF_NAMES = ("Kroupa93", "Kroupa01", "Chabrier")
_LN10 = math.log(10.0)


class IMF:
    """An IMF dN/dm normalised to one Msun of stars over [m_low, m_up]: ``number(m1, m2)`` stars
    per Msun between m1 and m2 (both >= ``tail_from``, where the IMF is c m^-alpha)."""

    def __init__(self, name):
        from scipy.integrate import quad

        self.name = name
        if name == "Kroupa93":
            pieces, self.m_low, self.m_up = ((0.08, 0.5, 1.3), (0.5, 1.0, 2.2), (1.0, 100.0, 2.7)), 0.08, 100.0
        elif name == "Kroupa01":
            pieces, self.m_low, self.m_up = ((0.08, 0.5, 1.3), (0.5, 100.0, 2.3)), 0.08, 100.0
        elif name == "Chabrier":
            pieces, self.m_low, self.m_up = None, 0.1, 100.0
        else:
            raise ValueError(f"unknown IMF {name!r} (one of {', '.join(IMF_NAMES)})")
        if pieces is None:  # Chabrier 2003: xi(log m) per unit log10 m; dN/dm = xi / (m ln 10)
            self.alpha, self.tail_from = 2.3, 1.0
            c_tail = 4.43e-2 / _LN10

            def dndm(m):
                if m <= 1.0:
                    return 0.158 * math.exp(-(math.log10(m) - math.log10(0.079)) ** 2 / (2 * 0.69**2)) / (m * _LN10)
                return c_tail * m**-2.3
            mass = quad(lambda m: m * dndm(m), self.m_low, 1.0, epsabs=0, epsrel=1e-13, limit=200)[0] \
                + c_tail * (1.0 - self.m_up ** (2 - 2.3)) / (2.3 - 2)
        else:  # continuous broken power law, 1 at m = m_low
            coef, c = [], 1.0
            for k, (a, b, alpha) in enumerate(pieces):
                if k:
                    c *= a ** (alpha - pieces[k - 1][2])  # continuity at the break a
                coef.append(c)
            mass = sum(c * (b ** (2 - al) - a ** (2 - al)) / (2 - al) for c, (a, b, al) in zip(coef, pieces))
            c_tail = coef[-1]
            self.alpha, self.tail_from = pieces[-1][2], pieces[-1][0]
        self.c = c_tail / mass  # dN/dm = c m^-alpha per Msun of stars above tail_from

    def number(self, m1, m2):
        """Stars per Msun of the population with m1 < m < m2 (arrays; m1, m2 >= tail_from)."""
        x = 1.0 - self.alpha
        return self.c * (np.power(m1, x) - np.power(m2, x)) / (self.alpha - 1.0)


def lifetime_coefficients(metallicity):
    """(a0, a1, a2) of Raiteri et al. 1996 eq. 3 for metal mass fractions Z (clipped to the fit's
    [7e-5, 0.03])."""
    lz = np.log10(np.clip(np.asarray(metallicity, dtype=np.float64), 7e-5, 0.03))
    a0 = 10.13 + 0.07547 * lz - 0.008084 * lz * lz
    a1 = -4.424 - 0.7939 * lz - 0.1187 * lz * lz
    a2 = 1.262 + 0.3385 * lz + 0.05417 * lz * lz
    return a0, a1, a2


def lifetime(mass, metallicity):
    """Main-sequence lifetime [yr] of stars of ``mass`` [Msun] (Raiteri et al. 1996 eq. 3)."""
    a0, a1, a2 = lifetime_coefficients(metallicity)
    lm = np.log10(mass)
    return 10.0 ** (a0 + a1 * lm + a2 * lm * lm)


def dying_mass(age, metallicity):
    """Mass [Msun] of the stars that die at ``age`` [yr]: the inverse of ``lifetime`` (the smaller
    root in log m, as ChaNGa's Padova::StarMass); inf before the fit's shortest lifetime (~3 Myr)
    and for age <= 0."""
    a0, a1, a2 = lifetime_coefficients(metallicity)
    age = np.asarray(age, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        c = a0 - np.log10(np.where(age > 0, age, 1.0))
        disc = a1 * a1 - 4.0 * a2 * c
        lm = (-a1 - np.sqrt(np.maximum(disc, 0.0))) / (2.0 * a2)
    return np.where((age > 0) & (disc >= 0), 10.0**lm, np.inf)


class SupernovaII:
    """SN II of a stellar population: n_SN per Msun with m_min < m < m_max and the fraction
    released by an age."""

    def __init__(self, imf, m_min=8.0, m_max=40.0):
        if not imf.tail_from <= m_min < m_max <= imf.m_up:
            raise ValueError(f"the SN II mass range [{m_min}, {m_max}] Msun must lie within [{imf.tail_from}, "
                             f"{imf.m_up}] (the power-law tail of the {imf.name} IMF)")
        self.imf, self.m_min, self.m_max = imf, float(m_min), float(m_max)
        self.per_msun = float(imf.number(self.m_min, self.m_max))

    def fraction_released(self, age, metallicity):
        """f(age): the fraction of the population's SN II that have gone off by ``age`` [yr]."""
        x = 1.0 - self.imf.alpha
        m1 = np.clip(dying_mass(age, metallicity), self.m_min, self.m_max)
        return (np.power(m1, x) - self.m_max**x) / (self.m_min**x - self.m_max**x)


def blast_radius_pc(e51, n0, p04):
    """R_E [pc], S06 eq. 9 (MO77)."""
    return 10.0**1.74 * np.power(e51, 0.32) * np.power(n0, -0.16) * np.power(p04, -0.20)


def shutoff_time_yr(e51, n0, p04):
    """t_E [yr], S06 eq. 10 (MO77): the end of the snowplow phase."""
    return 10.0**5.92 * np.power(e51, 0.31) * np.power(n0, 0.27) * np.power(p04, -0.64)
