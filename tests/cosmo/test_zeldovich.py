"""Zel'dovich pancake ICs against the analytic solution (Zel'dovich 1970): the IC is the
solution at a_start; the solution's velocity is its own time derivative (finite differences in
a, with dt = da / (a H), H = H0 a^-3/2 in EdS); mass conservation dx/dq = rho_mean / rho."""
import argparse
import math

import numpy as np
import pytest

from gadgetpy.ic import zeldovich
from gadgetpy.units import Units
from gadgetpy.ic.lattice import lattice_positions


def _make(*words):
    parser = argparse.ArgumentParser()
    zeldovich.add_arguments(parser)
    return zeldovich.make(parser.parse_args(list(words)))


def test_ics_are_the_analytic_solution():
    data = _make("--n", "8")
    box, a = 64000.0, 1.0 / 101.0
    q = lattice_positions(8, box, offset=0.5)
    h0 = Units(3.085678e21, 1.989e43, 1e5).H0  # 100 km/s/Mpc in km/s per kpc, GADGET-4's constant
    x, v, density = zeldovich.analytic(q[:, 0], a, box, 1.0, h0)
    part = data.particles[0]
    np.testing.assert_array_equal(part["Coordinates"][:, 0], x)
    np.testing.assert_array_equal(part["Coordinates"][:, 1:], q[:, 1:])
    np.testing.assert_array_equal(part["Velocities"][:, 0], v)
    assert np.all(part["Velocities"][:, 1:] == 0)
    u = part["InternalEnergy"]
    # adiabatic: u ~ rho^(2/3); the density extremes are 1 / (1 -+ a / a_c)
    np.testing.assert_allclose(u / u.min(), (density / density.min()) ** (2 / 3), rtol=1e-13)
    assert data.header["Time"] == a and data.parameters["Omega0"] == 1.0 and data.parameters["OmegaLambda"] == 0.0
    assert _make("--n", "4", "--dark-matter").types() == [1]


def test_analytic_velocity_is_the_time_derivative():
    box, zc, h0 = 64000.0, 1.0, 0.1
    q = np.linspace(0, box, 50, endpoint=False)
    k = 2 * math.pi / box
    for a in (0.01, 0.1, 0.4):
        eps = 1e-3 * a  # x is linear in a: central differences are exact up to round-off
        xp = q - (a + eps) * (1 + zc) * np.sin(k * q) / k  # unwrapped
        xm = q - (a - eps) * (1 + zc) * np.sin(k * q) / k
        dx_da = (xp - xm) / (2 * eps)  # exact for x linear in a
        hubble = h0 * a**-1.5
        expected = math.sqrt(a) * a * hubble * dx_da  # sqrt(a) dx/dt, dx/dt = a H dx/da
        _, v, density = zeldovich.analytic(q, a, box, zc, h0)
        np.testing.assert_allclose(v, expected, rtol=1e-8, atol=1e-12 * np.abs(v).max())
        # mass conservation: rho / rho_mean = 1 / (dx/dq)
        dxdq = 1 - a * (1 + zc) * np.cos(k * q)
        np.testing.assert_allclose(density, 1 / dxdq, rtol=1e-14)
    with pytest.raises(ValueError):
        zeldovich.analytic(q, 0.6, box, zc, h0)
