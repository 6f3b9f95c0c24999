"""The force loop against its O(N^2) twin; pair antisymmetry (momentum) to round-off."""
import numpy as np
import pytest

from gadgetpy.sph import kernels
from gadgetpy.sph.density import compute_densities
from gadgetpy.sph.forces import compute_forces
from gadgetpy.sph.neighbours import Grid, reach_radius

from sph_brute import brute_forces


def _setup(kid, n=2500, box=np.array([1.0, 0.5, 1.0]), seed=3, clustered=False):
    rng = np.random.default_rng(seed)
    if clustered:
        pos = np.concatenate([rng.uniform(0, 1, (n // 2, 3)) * box,
                              0.5 * box + rng.normal(0, 0.06, (n - n // 2, 3))]) % box
    else:
        pos = rng.uniform(0, 1, (n, 3)) * box
    vel = rng.normal(0, 1, (n, 3))
    mass = rng.uniform(0.5, 1.5, n) / n
    ndes = 40 if kid < 2 else 50
    grid = Grid(pos, box, 0.15)
    out = {k: np.zeros(n) for k in ("h", "rho", "f", "divv", "curl", "nngb", "y", "dydh")}
    compute_densities(grid, vel, mass, None, np.ones(n, bool), np.full(n, 0.1), out, kid, ndes, 0.1, 0.0,
                      kernels.self_bias(kid, ndes), np.arange(n), 8.0)
    entropy = rng.uniform(0.5, 2.0, n)
    gamma = 5 / 3
    pres = entropy * out["rho"] ** gamma
    csnd = np.sqrt(gamma * pres / out["rho"])
    pterm = out["f"] * pres / out["rho"] ** 2
    avisc = rng.uniform(0.1, 1.0, n)
    u = pres / (out["rho"] * (gamma - 1))
    return pos, vel, mass, out, pres, csnd, pterm, avisc, u, box


def _loop(pos, vel, mass, out, pres, csnd, pterm, avisc, u, box, kid, active, cond_alpha=0.0, cond_mode=0):
    h = out["h"]
    grid = Grid(pos, box, 1.1 * np.median(h))
    hcell = grid.cell_max(h[grid.order])
    crad = reach_radius(hcell, grid.cell_start, grid.nc, grid.cs, grid.periodic)
    return compute_forces(grid, hcell, crad, vel, mass, h, out["rho"], pterm, csnd, avisc, u, pres, active, kid,
                          cond_alpha, cond_mode)


@pytest.mark.parametrize("kid", [kernels.CUBIC, kernels.WENDLAND_C4])
@pytest.mark.parametrize("cond_mode", [0, 1])
def test_forces_match_brute_force(kid, cond_mode):
    pos, vel, mass, out, pres, csnd, pterm, avisc, u, box = _setup(kid, clustered=True)
    assert out["h"].max() < 0.25
    n = len(pos)
    acc, dvisc, dcond, vsig, nngb = _loop(pos, vel, mass, out, pres, csnd, pterm, avisc, u, box, kid,
                                          np.ones(n, bool), 0.7, cond_mode)
    a2, v2, c2, s2 = brute_forces(pos, vel, mass, out["h"], out["rho"], pterm, csnd, avisc, u, pres, kid, box, 0.7,
                                  cond_mode)
    scale = np.abs(a2).max()
    assert np.allclose(acc, a2, rtol=1e-11, atol=1e-12 * scale)
    assert np.allclose(dvisc, v2, rtol=1e-11, atol=1e-12 * np.abs(v2).max())
    assert np.allclose(dcond, c2, rtol=1e-11, atol=1e-12 * np.abs(c2).max())
    assert np.allclose(vsig, s2, rtol=1e-13)
    # momentum: sum m a = 0 and sum m du/dt|cond = 0 to round-off (antisymmetric pairs)
    p_scale = (mass[:, None] * np.abs(acc)).sum()
    assert np.abs((mass[:, None] * acc).sum(0)).max() < 1e-13 * p_scale
    assert abs((mass * dcond).sum()) < 1e-13 * (mass * np.abs(dcond)).sum()
    # viscosity only heats, and what it takes from the kinetic energy it gives to heat:
    # sum m_i v_i . a_visc,i + sum m_i du_visc,i = 0
    assert np.all(dvisc >= 0)
    zero = np.zeros(n)
    acc_p, *_ = _loop(pos, vel, mass, out, pres, csnd, pterm, zero, u, box, kid, np.ones(n, bool))
    work = (mass[:, None] * vel * (acc - acc_p)).sum()
    assert abs(work + (mass * dvisc).sum()) < 1e-12 * (mass * dvisc).sum()


def test_active_subset_equals_full_loop():
    pos, vel, mass, out, pres, csnd, pterm, avisc, u, box = _setup(kernels.CUBIC)
    n = len(pos)
    full = _loop(pos, vel, mass, out, pres, csnd, pterm, avisc, u, box, 0, np.ones(n, bool))
    act = np.zeros(n, bool)
    act[::7] = True
    part = _loop(pos, vel, mass, out, pres, csnd, pterm, avisc, u, box, 0, act)
    assert np.array_equal(part[0][act], full[0][act])
    assert np.all(part[0][~act] == 0)
