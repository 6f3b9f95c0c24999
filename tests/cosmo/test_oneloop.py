"""analysis/oneloop.py: one-loop P22 and P13 summed over a periodic box's modes.

Checked against what does not come from the same sums:
- the P13 kernel's closed form against its series where both hold (r = 0.02, 50: the series
  were derived separately by expanding the logarithm; a wrong coefficient shows at 1e-4);
- P13's two published limits (Bernardeau et al. 2002, Phys. Rep. 367, 1, sect. 4.2): power only
  at q >> k gives P13 / P_L = -(61/105) k^2 sigma_psi^2, power only at q << k gives
  -k^2 sigma_psi^2, sigma_psi^2 = (1 / 3V) sum_q P(q) / q^2 over the same modes. This fixes the
  1 / (504 V) normalisation of the discrete sum. The kernel's next order bounds the departure:
  96/488 r^-2 < 0.08% for r >= 16 (bound 0.2%; measured 0.04%), 928/840 r^2 < 0.45% for
  r <= 1/16 (bound 0.6%; measured 0.29%): a normalisation 1% off (500 for 504) fails both;
- P22 summed over a 64^3 box's modes against the continuous integral (Gauss-Legendre in the
  angle, fine trapezoid in q) for a smooth spectrum: the lattice sum is a midpoint rule with
  cell k_f on an integrand that varies over ~8 k_f (measured 0.29% off); bound 1%.
"""
import numpy as np
import pytest
from scipy.integrate import trapezoid

from gadgetpy.analysis import oneloop


def _closed_form(r):
    r = np.asarray(r, dtype=np.longdouble)
    return (12 / r**2 - 158 + 100 * r**2 - 42 * r**4
            + 3 / r**3 * (r**2 - 1) ** 3 * (7 * r**2 + 2) * np.log(np.abs((1 + r) / (1 - r))))


@pytest.mark.parametrize("r", [0.021, 0.05, 0.3, 0.999, 1.001, 3.0, 20.0, 49.0])
def test_p13_kernel_closed_form_and_series_meet(r):
    # extended-precision closed form on both sides of each switch point
    assert oneloop.f13(np.array([r]))[0] == pytest.approx(float(_closed_form(r)), rel=2e-7)
    for edge, delta in ((0.02, 1e-9), (50.0, 1e-7)):
        below, above = oneloop.f13(np.array([edge * (1 - delta), edge * (1 + delta)]))
        assert below == pytest.approx(above, rel=1e-6)
    assert oneloop.f13(np.array([1e-4]))[0] == pytest.approx(-168.0, rel=1e-6)
    assert oneloop.f13(np.array([1e4]))[0] == pytest.approx(-488.0 / 5.0, rel=1e-6)


def _band_power(qmin, qmax, k_probe):
    """1 in the band qmin..qmax; 1e-12 at |q| = k_probe, so that P_L(k) > 0 (P13 is proportional to
    it) while the probe's own modes add nothing measurable to the sums."""
    return lambda q: np.where((q >= qmin) & (q <= qmax), 1.0, 0.0) + np.where(np.abs(q - k_probe) < 1e-9 * k_probe,
                                                                               1e-12, 0.0)


@pytest.mark.parametrize("regime", ["short modes (q >> k)", "long modes (q << k)"])
def test_p13_limits_fix_the_normalisation(regime):
    box, n = 1.0, 64
    kf = 2 * np.pi / box
    if regime.startswith("short"):
        kvec, power, limit, bound = np.array([[1, 0, 0]]), _band_power(16 * kf, 28 * kf, kf), 61.0 / 105.0, 0.002
    else:
        kvec, power, limit, bound = np.array([[24, 0, 0]]), _band_power(0.5 * kf, 1.5 * kf, 24 * kf), 1.0, 0.006
    pl, _, p13 = oneloop.one_loop_terms(power, box, n, kvec)[0]
    modes = oneloop._box_modes(n) * kf
    q = np.sqrt(np.sum(modes * modes, axis=1))
    sigma2 = np.sum(power(q) / q**2) / (3 * box**3)
    k = np.linalg.norm(kvec[0]) * kf
    assert pl > 0
    assert p13 / pl == pytest.approx(-limit * k * k * sigma2, rel=bound)


def test_p22_box_sum_matches_the_continuous_integral():
    box, n = 1.0, 64
    kf = 2 * np.pi / box
    q0 = 8 * kf

    def power(q):
        return np.asarray(q) ** 2 * np.exp(-((np.asarray(q) / q0) ** 2))

    kvec = np.array([[4, 0, 0]])
    k = 4 * kf
    _, p22, _ = oneloop.one_loop_terms(power, box, n, kvec)[0]
    # P22 = 2 int d^3q/(2pi)^3 F2^2 P(q) P(|k-q|) = (1/(2 pi^2)) int q^2 dq int_{-1}^{1} dmu F2^2 P P
    x, w = np.polynomial.legendre.leggauss(64)
    q = np.linspace(1e-6, 5 * q0, 4001)
    qq, mu = np.meshgrid(q, x, indexing="ij")
    kq2 = k * k + qq * qq - 2 * k * qq * mu
    kq = np.sqrt(kq2)
    cos = (k * mu - qq) / kq  # angle between q and k - q
    f2 = 5 / 7 + 0.5 * cos * (qq / kq + kq / qq) + 2 / 7 * cos**2
    inner = np.sum(w[None, :] * f2**2 * power(qq) * power(kq), axis=1)
    continuous = trapezoid(q * q * inner, q) / (2 * np.pi**2)
    assert p22 == pytest.approx(continuous, rel=0.01)
