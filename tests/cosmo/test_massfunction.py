"""Mass-function fits against an independent implementation (colossus 1.4.0
``colossus.lss.mass_function.modelJenkins01`` / ``modelSheth99`` with delta_c = 1.68647, values
computed once and written below), the Sheth-Tormen normalisation, and dn/dlnM for a power-law
spectrum where dln sigma / dln M is known exactly."""
import math

import numpy as np
from scipy import integrate, special

from gadgetpy.analysis import massfunction as mf

SIGMA = np.array([0.4, 0.7, 1.0, 1.5, 2.5])
JENKINS_REF = [0.0021506637102580036, 0.13076698799471317, 0.2703525604926858, 0.3142436813677715,
               0.31150698802151106]
ST_REF = [0.002496697235977307, 0.11072844507501943, 0.24155149222328925, 0.3162348217037661,
          0.29861321979846706]


def test_fits_match_independent_implementation():
    np.testing.assert_allclose(mf.f_jenkins01(SIGMA), JENKINS_REF, rtol=1e-12)
    np.testing.assert_allclose(mf.f_sheth_tormen99(SIGMA, delta_c=1.68647), ST_REF, rtol=1e-12)


def test_sheth_tormen_normalisation():
    # int f dln(nu) = 1 when A = 1 / (1 + 2^-p Gamma(1/2 - p) / sqrt(pi)) = 0.322184 for p = 0.3;
    # the published A = 0.3222 is that value rounded: the integral is 0.3222 / 0.322184 (the tail
    # below nu = e^-80 holds ~ nu^(1 - 2p) = e^-32 of it)
    a_exact = 1.0 / (1.0 + 2**-0.3 * special.gamma(0.2) / math.sqrt(math.pi))
    total = integrate.quad(lambda lnnu: float(mf.f_sheth_tormen99(mf.DELTA_C / math.exp(lnnu))), -80, 5,
                           epsabs=0, epsrel=1e-12, limit=400)[0]
    assert abs(total - 0.3222 / a_exact) < 1e-9


def test_dn_dlnm_for_a_power_law_spectrum():
    # P ~ k^n gives sigma ~ M^-(n+3)/6 exactly, so |dln sigma/dln M| = (n + 3) / 6
    n, omega0 = -2.0, 0.3
    power = lambda k: 1e3 * np.asarray(k) ** n  # noqa: E731
    masses = np.array([1e11, 1e13, 1e15])
    s = mf.sigma_of_mass(power, masses, omega0)
    expected = mf.f_jenkins01(s) * mf.mean_density(omega0) / masses * (n + 3) / 6
    np.testing.assert_allclose(mf.dn_dlnm(power, masses, omega0), expected, rtol=1e-6)
    np.testing.assert_allclose(s[1:] / s[:-1], 100.0 ** (-(n + 3) / 6), rtol=1e-8)


def test_binned_mass_function_counts():
    masses = np.array([1.5e12, 2.5e12, 3e12, 2e13])
    centres, dn, err, counts = mf.binned_mass_function(masses, 1e3, [1e12, 1e13, 1e14])
    np.testing.assert_array_equal(counts, [3, 1])
    np.testing.assert_allclose(dn, np.array([3, 1]) / (1e3 * math.log(10)), rtol=1e-14)
    np.testing.assert_allclose(err, np.sqrt([3, 1]) / (1e3 * math.log(10)), rtol=1e-14)
    np.testing.assert_allclose(centres, [math.sqrt(1e25), math.sqrt(1e27)], rtol=1e-14)
