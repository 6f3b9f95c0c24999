"""Spline-softened two-body force and potential against the spline mass distribution.

Reference: GADGET's softened interaction is that of a point mass smeared with the cubic
spline kernel W(r, h) = 8/(pi h^3) [1 - 6u^2 + 6u^3] (u < 1/2), 16/(pi h^3)(1 - u)^3 (u < 1)
(Springel 2005, eq. 4; Springel, Yoshida & White 2001, eq. 71-72), h = 2.8 epsilon. The test
integrates that density numerically (scipy quad), independent of the polynomial forms in
softening.py: force = G m M(<r) / r^2, potential = -int_r^inf force dr.
"""
import numpy as np
import pytest
from scipy.integrate import quad

import gadgetpy.gravity as gravity


def _w(r, h):
    u = r / h
    if u < 0.5:
        return 8.0 / (np.pi * h ** 3) * (1 - 6 * u * u + 6 * u ** 3)
    if u < 1.0:
        return 16.0 / (np.pi * h ** 3) * (1 - u) ** 3
    return 0.0


def _menc(r, h):
    return quad(lambda s: 4 * np.pi * s * s * _w(s, h), 0.0, min(r, h), points=[0.5 * h])[0]


def _force(r, h):
    return _menc(r, h) / r ** 2


def _pot(r, h):
    # -int_r^inf M(<s)/s^2 ds = -1/max(r,h) - int_r^h M(<s)/s^2 ds
    if r >= h:
        return -1.0 / r
    return -1.0 / h - quad(lambda s: _menc(s, h) / s ** 2, r, h)[0]


@pytest.mark.parametrize("eps", [0.05, 0.3])
@pytest.mark.parametrize("frac", [0.0, 0.1, 0.3, 0.5, 0.7, 0.99, 1.0, 1.5, 4.0])
def test_two_body_against_spline_density(eps, frac):
    h = 2.8 * eps
    r = frac * h
    G, m1, m2 = 2.0, 0.7, 1.3
    pos = np.array([[0.1, -0.2, 0.3], [0.1 + r, -0.2, 0.3]])
    if r == 0.0:
        pos[1, 0] = 0.1  # coincident, softened: zero force, finite potential
    mass = np.array([m1, m2])
    acc, pot = gravity.accelerations(pos, mass, eps, G=G, potential=True)
    accd, potd = gravity.direct_accelerations(pos, mass, eps, G=G, potential=True)
    if r == 0.0:
        assert np.all(acc == 0.0)
        # Plummer-equivalent: phi(0) = -G m / epsilon
        assert pot[0] == pytest.approx(-G * m2 / eps, rel=1e-12)
        return
    f_ref = G * m2 * _force(r, h)
    assert acc[0, 0] == pytest.approx(f_ref, rel=1e-9)
    assert acc[1, 0] == pytest.approx(-G * m1 * _force(r, h), rel=1e-9)
    assert np.allclose(acc[:, 1:], 0.0, atol=1e-14 * abs(f_ref))
    assert pot[0] == pytest.approx(G * m2 * _pot(r, h), rel=1e-9)
    assert pot[1] == pytest.approx(G * m1 * _pot(r, h), rel=1e-9)
    assert np.allclose(acc, accd, rtol=1e-12) and np.allclose(pot, potd, rtol=1e-12)
    if frac >= 1.0:  # exactly Newtonian at and beyond h
        assert acc[0, 0] == pytest.approx(G * m2 / r ** 2, rel=1e-13)


def test_pair_uses_larger_softening():
    pos = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    a_mixed = gravity.direct_accelerations(pos, [1.0, 1.0], [0.01, 0.08])
    a_big = gravity.direct_accelerations(pos, [1.0, 1.0], [0.08, 0.08])
    assert np.array_equal(a_mixed, a_big)
    t_mixed = gravity.accelerations(pos, [1.0, 1.0], [0.01, 0.08])
    assert np.allclose(t_mixed, a_big, rtol=1e-14)
    # and it is really softened (Newtonian would be 100)
    assert a_big[0, 0] < 0.9 * 100.0
