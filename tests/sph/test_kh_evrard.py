"""Kelvin-Helmholtz linear theory against the sharp-interface limit; Evrard collapse energy."""
import math
import os

import numpy as np

from gadgetpy.ic import kelvin_helmholtz as kh

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_kh_linear_growth_rate_tends_to_the_sharp_interface_value():
    """Vortex sheet: sigma = k |U1 - U2| sqrt(rho1 rho2) / (rho1 + rho2) = 5.924. A layer of
    thickness L lowers sigma by a deficit proportional to k L for thin layers (measured deficits
    2.90, 1.41, 0.73, 0.30 at L = 0.025, 0.01, 0.005, 0.0025: halving L halves it), so the
    Richardson extrapolation 2 sigma(L/2) - sigma(L) from L = 0.01 must land on the sheet value
    up to the O((k L)^2) remainder: 2% (measured -0.7%). Ten grid points per L at least. And
    McNally's layer: 3.0265, the same to 1e-4 at ny = 400 and 2000."""
    sharp = kh.K_MODE * abs(kh.U1 - kh.U2) * math.sqrt(kh.RHO1 * kh.RHO2) / (kh.RHO1 + kh.RHO2)
    s1 = kh.linear_growth_rate(ny=1000, layer=0.01)
    s2 = kh.linear_growth_rate(ny=2000, layer=0.005)
    assert s1 < s2 < sharp
    assert abs((2 * s2 - s1) / sharp - 1) < 0.02
    assert abs(kh.linear_growth_rate() - 3.0265) < 1e-3


def test_evrard_infall_conserves_energy(tmp_path):
    """2000 particles to t = 0.3 (a quarter of the free-fall time, before the bounce): gravity
    (relative criterion 0.005) plus SPH, hierarchical steps. Measured |dE / E0| = 6e-6 at
    t = 0.2; bound 1e-4 (the tree's force error does not enter the energy at first order: the
    opening criterion is applied the same way every step)."""
    import yaml

    from gadgetpy.simulation import Simulation

    with open(os.path.join(ROOT, "params", "evrard.yml")) as f:
        params = yaml.safe_load(f)
    params.update({"InitCondFile": str(tmp_path / "ics.hdf5"), "OutputDir": str(tmp_path / "out"),
                   "InitCondGenerator": "evrard --n 2000", "TimeMax": 0.3, "TimeBetSnapshot": 0.3})
    with open(tmp_path / "p.yml", "w") as f:
        yaml.safe_dump(params, f)
    Simulation.from_file(str(tmp_path / "p.yml"), progress=False).run()
    e = np.loadtxt(tmp_path / "out" / "energy.txt")
    assert abs(e[0, 1] - (-0.617)) < 0.02  # W0 of the discrete sphere (softened) near -2/3
    assert np.abs(e[:, 1] / e[0, 1] - 1).max() < 1e-4
    assert e[-1, 2] > 0.01  # it is falling
