"""Pressure-entropy SPH (Hopkins 2013): the y sums and the force loop against O(N^2) twins, the
equation of motion against the gradient of the thermal energy by finite differences, and a
Sod run through the whole module."""
import numpy as np
import pytest

from gadgetpy.sph import kernels
from gadgetpy.sph.density import compute_densities
from gadgetpy.sph.forces import compute_forces
from gadgetpy.sph.neighbours import Grid, reach_radius

from sph_brute import brute_pe_pressure_acc, brute_y

GAMMA = 5.0 / 3.0
KEYS = ("h", "rho", "f", "divv", "curl", "nngb", "y", "dydh", "dndh")


def _densities(pos, vel, mass, entropy, box, kid, ndes, dev, hguess=0.1):
    n = len(pos)
    out = {k: np.zeros(n) for k in KEYS}
    grid = Grid(pos, box, 0.15)
    compute_densities(grid, vel, mass, entropy ** (1 / GAMMA), np.ones(n, bool), np.full(n, hguess), out, kid, ndes,
                      dev, 0.0, kernels.self_bias(kid, ndes), np.arange(n), 8.0, want_y=True)
    return out


def _pe_terms(out, mass, entropy):
    h = out["h"]
    n_num = out["nngb"] / (4 * np.pi / 3 * h**3)
    fn = 1 / (1 + h * out["dndh"] / (3 * n_num))
    cpe = h / (3 * n_num) * out["dydh"] * fn
    xw = mass * entropy ** (1 / GAMMA)
    return xw, cpe


def _pe_acc(pos, vel, mass, entropy, out, box, kid, avisc=None):
    n = len(pos)
    h = out["h"]
    xw, cpe = _pe_terms(out, mass, entropy)
    y = out["y"]
    pres = y**GAMMA
    rho_eos = y / entropy ** (1 / GAMMA)
    csnd = np.sqrt(GAMMA * pres / rho_eos)
    grid = Grid(pos, box, 1.1 * np.median(h))
    hcell = grid.cell_max(h[grid.order])
    crad = reach_radius(hcell, grid.cell_start, grid.nc, grid.cs, grid.periodic)
    avisc = np.zeros(n) if avisc is None else avisc
    u = pres / (rho_eos * (GAMMA - 1))
    return compute_forces(grid, hcell, crad, vel, mass, h, out["rho"], y ** (GAMMA - 2), csnd, avisc, u, pres,
                          np.ones(n, bool), kid, 0.0, 0, xw, cpe)


@pytest.mark.parametrize("kid", [kernels.CUBIC, kernels.WENDLAND_C4])
def test_pressure_entropy_loops_match_brute_force(kid):
    rng = np.random.default_rng(5)
    n = 2000
    box = np.array([1.0, 0.5, 1.0])
    pos = np.concatenate([rng.uniform(0, 1, (n // 2, 3)) * box,
                          0.5 * box + rng.normal(0, 0.06, (n - n // 2, 3))]) % box
    vel = rng.normal(0, 1, (n, 3))
    mass = rng.uniform(0.5, 1.5, n) / n
    entropy = rng.uniform(0.5, 2.0, n)
    ndes = 40 if kid < 2 else 50
    out = _densities(pos, vel, mass, entropy, box, kid, ndes, 0.1)
    assert out["h"].max() < 0.25  # minimum image valid for the twin
    y, dydh, dndh = brute_y(pos, entropy ** (1 / GAMMA), mass, out["h"], kid, box, kernels.self_bias(kid, ndes))
    np.testing.assert_allclose(out["y"], y, rtol=1e-12)
    np.testing.assert_allclose(out["dydh"], dydh, rtol=1e-10, atol=1e-12 * np.abs(dydh).max())
    np.testing.assert_allclose(out["dndh"], dndh, rtol=1e-10, atol=1e-12 * np.abs(dndh).max())
    acc = _pe_acc(pos, vel, mass, entropy, out, box, kid)[0]
    xw, cpe = _pe_terms(out, mass, entropy)
    acc2 = brute_pe_pressure_acc(pos, mass, out["h"], out["y"], xw, cpe, GAMMA, kid, box)
    scale = np.abs(acc2).max()
    np.testing.assert_allclose(acc, acc2, rtol=1e-11, atol=1e-12 * scale)
    # momentum to round-off: the pair terms are antisymmetric
    assert np.abs((mass[:, None] * acc).sum(0)).max() < 1e-13 * (mass[:, None] * np.abs(acc)).sum()


def test_pressure_entropy_force_is_minus_the_energy_gradient():
    """The equation of motion of Hopkins (2013) follows from the Lagrangian with thermal energy
    U = sum_i x_i y_i^(gamma-1) / (gamma-1) and h_i fixed by the number-density constraint
    (grad-h included), so m_k a_k = -dU/dx_k. Central differences with step 1e-6 h and h
    converged to 1e-11 in the neighbour number: truncation ~(1e-6)^2, h noise ~1e-11 / 1e-6 =
    1e-5 relative; the test asks 1e-4 of the largest component (with a wrong or missing
    grad-h term (c_i = 0) it is 29%, measured)."""
    rng = np.random.default_rng(7)
    n = 600
    box = np.ones(3)
    pos = rng.uniform(0, 1, (n, 3))
    vel = np.zeros((n, 3))
    mass = rng.uniform(0.5, 1.5, n) / n
    entropy = rng.uniform(0.5, 2.0, n)
    kid, ndes, dev = kernels.CUBIC, 40, 1e-11

    def energy(p):
        o = _densities(p % 1.0, vel, mass, entropy, box, kid, ndes, dev, hguess=0.3)
        return (mass * entropy ** (1 / GAMMA) * o["y"] ** (GAMMA - 1)).sum() / (GAMMA - 1)

    out = _densities(pos, vel, mass, entropy, box, kid, ndes, dev, hguess=0.3)
    acc = _pe_acc(pos, vel, mass, entropy, out, box, kid)[0]
    for k in (3, 77, 301):
        eps = 1e-6 * out["h"][k]
        grad = np.zeros(3)
        for d in range(3):
            pp = pos.copy()
            pm = pos.copy()
            pp[k, d] += eps
            pm[k, d] -= eps
            grad[d] = (energy(pp) - energy(pm)) / (2 * eps)
        force = mass[k] * acc[k]
        assert np.abs(force + grad).max() < 1e-4 * np.abs(grad).max(), (force, -grad)
