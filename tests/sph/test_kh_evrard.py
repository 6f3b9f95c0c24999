"""Kelvin-Helmholtz linear theory against the sharp-interface limit; Evrard collapse energy."""
import math
import os

import numpy as np
import pytest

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


def _run_evrard(tmp_path, n, tmax):
    """params/evrard.yml with n particles to tmax (one snapshot there); returns energy.txt."""
    import yaml

    from gadgetpy.simulation import Simulation

    with open(os.path.join(ROOT, "params", "evrard.yml")) as f:
        params = yaml.safe_load(f)
    params.update({"InitCondFile": str(tmp_path / "ics.hdf5"), "OutputDir": str(tmp_path / "out"),
                   "InitCondGenerator": f"evrard --n {n}", "TimeMax": tmax, "TimeBetSnapshot": tmax})
    with open(tmp_path / "p.yml", "w") as f:
        yaml.safe_dump(params, f)
    Simulation.from_file(str(tmp_path / "p.yml"), progress=False).run()
    return np.loadtxt(tmp_path / "out" / "energy.txt")


def test_evrard_infall_conserves_energy(tmp_path):
    """2000 particles to t = 0.3 (a quarter of the free-fall time, before the bounce): gravity
    (relative criterion 0.005) plus SPH, hierarchical steps. Measured |dE / E0| = 6e-6 at
    t = 0.2; bound 1e-4 (the tree's force error does not enter the energy at first order: the
    opening criterion is applied the same way every step)."""
    e = _run_evrard(tmp_path, 2000, 0.3)
    assert abs(e[0, 1] - (-0.617)) < 0.02  # W0 of the discrete sphere (softened) near -2/3
    assert np.abs(e[:, 1] / e[0, 1] - 1).max() < 1e-4
    assert e[-1, 2] > 0.01  # it is falling


def test_evrard_reference_conserves_energy_and_converges():
    """The 1D spherical Lagrangian reference (gadgetpy.ic.evrard.reference_profiles): E0 =
    -2/3 + 0.05 exactly; total energy conserved to 5e-4 up to t = 0.8 (measured 2.3e-4 / 2.8e-4 /
    3.0e-4 with 1000 / 2000 / 4000 shells); profiles converged (1000 against 2000 shells, away from
    the shock at r = 0.137: measured at most 0.97% in rho (at r = 0.03), 0.38% in v, 0.12% in A;
    bounds 1.5 times those; 2000 against 4000: below 0.5%), and the energy extrema
    of the bounce where another 1D code puts them (E_kin max 0.450 at t = 0.88, E_th max 1.758 at
    t = 1.07: measured 0.4496 at 0.878, 1.757 at 1.068 with 2000 shells)."""
    from gadgetpy.ic.evrard import reference_profiles

    lo = reference_profiles(0.8, 1000)
    hi = reference_profiles(0.8, 2000)
    for ref in (lo, hi):
        e = ref["log"][:, 1:].sum(1)
        assert abs(e[0] - (-2.0 / 3.0 + 0.05)) < 1e-3  # the discrete W of equal-width shells
        assert np.abs(e / e[0] - 1).max() < 5e-4
    rr = np.exp(np.linspace(np.log(0.03), np.log(0.9), 12))
    rr = rr[np.abs(rr - 0.137) > 0.02]
    for key, tol in (("rho", 0.015), ("v", 0.006), ("A", 0.002)):
        a = np.interp(rr, lo["r"], lo[key])
        b = np.interp(rr, hi["r"], hi[key])
        assert np.abs(a / b - 1).max() < tol


@pytest.mark.slow
def test_evrard_profiles_at_t08_against_the_1d_reference(tmp_path):
    """3000 particles (glass sphere), gravity + SPH to t = 0.8, through `gadgetpy validate evrard`:
    radial profiles in 12 log bins 0.05 < r < 0.8 against the 1D reference. The bounds this test
    had were its own N = 3000 figures + 10% (L1(ln rho) 0.397, L1(v_r) 0.279, L1(ln A) 0.346,
    shock 0.188; energy 5e-4 against 2.8e-4 measured): a regression guard, not a bound. Those
    figures now live in docs/validation_references.json ("evrard", "3000", rewritten by
    `gadgetpy validate evrard --regenerate`, where a review sees every figure that moved). What is
    asserted is what follows from a reference: the scene's derived check (L1 v_r below that of
    the gas at rest, the null bound) and the reference's shock inside the profile window. Slow (~40 s)."""
    import shutil

    from gadgetpy.validate import references_path, validate

    refs = tmp_path / "refs.json"
    shutil.copy(references_path(ROOT), refs)
    (r,) = validate(["evrard"], resolutions=[3000], out=str(tmp_path / "report"), references=str(refs), root=ROOT)
    assert r.passed, r.checks
    assert 0.05 < r.metrics["r_shock_ref"] < 0.8


def test_kh_linear_initial_value_problem():
    """McNally's seed evolved by the linear incompressible equations (linear_mode_amplitude):
    M(0) = 0.01 (the seed 0.01 sin(4 pi x) has mode amplitude 2 x 0.01 / 2), and once the
    growing eigenmode dominates ln M grows at the eigenvalue's rate (3.0265; measured slope over
    1.3-1.5: 3.033, 0.2%; bound 1%); before that the non-modal part makes M dip (0.0090 at
    t = 0.3), which is why a fit over 0.3-0.9 gives 2.94 even in linear theory."""
    ts = np.arange(0.0, 1.5001, 0.05)
    m = kh.linear_mode_amplitude(ts)
    assert abs(m[0] - 0.01) < 1e-12
    assert abs(np.log(m[-1] / m[-5]) / 0.2 / 3.0265 - 1) < 0.01
    assert m[6] < 0.0095 and abs(kh.growth_rate_fit(ts, m, 0.3, 0.9) - 2.94) < 0.02
