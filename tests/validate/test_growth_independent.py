"""The linear growth factor D(a) and rate f = d ln D / d ln a of gadgetpy.cosmology against an
independent method (issue 16, item 5): a direct integration of the linear growth equation

    D'' + (2 + d ln H / d ln a) D' - 3/2 Omega_m(a) D = 0      (' = d / d ln a)

with scipy's solve_ivp (DOP853, rtol 1e-12) from a = 1e-5, where the growing mode is D = a
(matter domination: Lambda and curvature are 1e-15 of the matter there), instead of the Heath
(1977) integral D ~ E(a) int da / (a E)^3 that the code evaluates with quad. The two are
mathematically the same solution, computed by unrelated numerics: they must agree to the ODE's
accuracy (1e-8 here; bound 1e-6). Published anchors as a second check: the EdS D = a, f = 1
exactly, and for flat Omega_m = 0.3 Linder's (2005) f = Omega_m(a)^0.55, stated to 0.05%
... 0.5% over 0 < z < 10 for LCDM (bound 1%).
"""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gadgetpy.cosmology import Cosmology

A_START = 1e-5
A_OUT = np.array([0.02, 0.1, 0.25, 0.5, 0.8, 1.0, 1.5])


def _ode_growth(omega0, omega_lambda, a_out):
    omega_k = 1.0 - omega0 - omega_lambda

    def e2(a):
        return omega0 / a**3 + omega_k / a**2 + omega_lambda

    def rhs(x, y):
        a = np.exp(x)
        dlnh = (-3 * omega0 / a**3 - 2 * omega_k / a**2) / (2 * e2(a))
        om = omega0 / a**3 / e2(a)
        return [y[1], -(2 + dlnh) * y[1] + 1.5 * om * y[0]]

    xs = np.log(np.concatenate([a_out, [1.0]]))
    sol = solve_ivp(rhs, (np.log(A_START), xs.max()), [A_START, A_START], method="DOP853", rtol=1e-12,
                    atol=1e-30, dense_output=True)
    d, dp = sol.sol(xs)
    return d[:-1] / d[-1], dp[:-1] / d[:-1]  # D normalised to D(1) = 1, and f


@pytest.mark.parametrize("omega0, omega_lambda", [(1.0, 0.0), (0.3, 0.7), (0.3, 0.0), (0.25, 0.85)])
def test_growth_factor_and_rate_against_direct_ode_integration(omega0, omega_lambda):
    cosmo = Cosmology(omega0, omega_lambda, 0.1)
    d_ref, f_ref = _ode_growth(omega0, omega_lambda, A_OUT)
    d = np.array([cosmo.growth_factor(a) for a in A_OUT])
    f = np.array([cosmo.growth_rate(a) for a in A_OUT])
    assert np.abs(d / d_ref - 1).max() < 1e-6
    assert np.abs(f / f_ref - 1).max() < 1e-6
    if omega0 == 1.0:
        assert np.allclose(d, A_OUT, rtol=1e-9) and np.allclose(f, 1.0, rtol=1e-9)


def test_growth_rate_against_linders_fit():
    """Linder (2005, PRD 72, 043529): f = Omega_m(a)^gamma, gamma = 0.55 for LCDM, to better than
    0.5% (bound 1%)."""
    cosmo = Cosmology(0.3, 0.7, 0.1)
    for a in (0.1, 0.5, 1.0):
        om = 0.3 / a**3 / (0.3 / a**3 + 0.7)
        assert abs(cosmo.growth_rate(a) / om**0.55 - 1) < 0.01
