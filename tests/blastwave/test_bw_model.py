"""gadgetpy.blastwave.model against closed forms derived here: the SN II per Msun of each IMF,
the Raiteri et al. (1996) lifetimes and their inverse, the release fraction's end points, and
Stinson et al. (2006) eqs. 9-10."""
import math

import numpy as np
import pytest

from gadgetpy.blastwave.model import (IMF, SupernovaII, blast_radius_pc, dying_mass, lifetime,
                                      shutoff_time_yr)
from test_bw_cooling_shutoff import chabrier_sn_per_msun
from test_bw_energy import raiteri_lifetime_yr


def _power_law_sn_per_msun(pieces, m1, m2):
    """Continuous broken power law dN/dm = c_k m^-alpha_k over pieces (a, b, alpha): SN II in
    [m1, m2] (inside the last piece) per Msun of stars, the integrals written out."""
    c, mass = 1.0, 0.0
    for k, (a, b, al) in enumerate(pieces):
        if k:
            c = c * a ** (-pieces[k - 1][2]) / a ** (-al)  # c_k a^-alpha_k = c_{k-1} a^-alpha_{k-1}
        mass += c * (b ** (2 - al) - a ** (2 - al)) / (2 - al)
    al = pieces[-1][2]
    return c * (m1 ** (1 - al) - m2 ** (1 - al)) / (al - 1) / mass


@pytest.mark.parametrize("name, expected", [
    ("Kroupa01", _power_law_sn_per_msun(((0.08, 0.5, 1.3), (0.5, 100.0, 2.3)), 8.0, 40.0)),
    ("Kroupa93", _power_law_sn_per_msun(((0.08, 0.5, 1.3), (0.5, 1.0, 2.2), (1.0, 100.0, 2.7)), 8.0, 40.0)),
    ("Chabrier", chabrier_sn_per_msun(8.0, 40.0))])
def test_sn_ii_per_solar_mass(name, expected):
    got = SupernovaII(IMF(name), 8.0, 40.0).per_msun
    print(f"{name}: {got:.6g} SN II (8-40 Msun) per Msun")
    assert math.isclose(got, expected, rel_tol=1e-9)


def test_lifetimes_and_release_fraction():
    z = np.array([1e-5, 1e-3, 0.02, 0.05])
    for m in (1.0, 8.0, 20.0, 40.0):
        t = lifetime(m, z)
        assert np.allclose(t, [raiteri_lifetime_yr(m, zz) for zz in z], rtol=1e-12)
        assert np.allclose(dying_mass(t, z), m, rtol=1e-10)
    # Raiteri et al. 1996 at Z = 0.02: 8 Msun live 38 Myr, 40 Msun 4.6 Myr (their fig. 1 range)
    assert 35e6 < lifetime(8.0, 0.02) < 41e6 and 4e6 < lifetime(40.0, 0.02) < 5.5e6
    sn = SupernovaII(IMF("Chabrier"), 8.0, 40.0)
    t40, t8 = lifetime(40.0, 0.02), lifetime(8.0, 0.02)
    ages = np.array([0.0, 1e5, 0.999 * t40, 1.001 * t40, 0.5 * (t40 + t8), 0.999 * t8, 1.001 * t8, 1e10])
    f = sn.fraction_released(ages, np.full(len(ages), 0.02))
    assert f[0] == 0.0 and f[1] == 0.0 and f[2] == 0.0 and f[-2] == 1.0 and f[-1] == 1.0
    assert np.all(np.diff(f) >= 0) and 0 < f[3] < 0.01 and 0.99 < f[5] < 1


def test_stinson_blast_radius_and_shutoff_time():
    # eqs. 9-10 at E51 = n0 = P04 = 1, and their power laws
    assert math.isclose(blast_radius_pc(1.0, 1.0, 1.0), 10**1.74) and math.isclose(shutoff_time_yr(1.0, 1.0, 1.0),
                                                                                    10**5.92)
    assert math.isclose(blast_radius_pc(2.0, 3.0, 5.0), 10**1.74 * 2**0.32 * 3**-0.16 * 5**-0.2)
    assert math.isclose(shutoff_time_yr(2.0, 3.0, 5.0), 10**5.92 * 2**0.31 * 3**0.27 * 5**-0.64)
