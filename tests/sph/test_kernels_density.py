"""Kernels, neighbour search and the density loop against analytic values and brute force."""
import numpy as np
import pytest
from scipy.integrate import quad

from gadgetpy.errors import UserError
from gadgetpy.ic.lattice import lattice_positions
from gadgetpy.sph import kernels
from gadgetpy.sph.density import compute_densities
from gadgetpy.sph.neighbours import Grid

from sph_brute import brute_density, brute_y

KIDS = list(kernels.NAMES)


@pytest.mark.parametrize("kid", KIDS)
def test_kernel_normalised(kid):
    # 4 pi int_0^1 w(q) q^2 dq = 1: quadrature with the pieces' break points, error ~1e-14
    f = lambda q: 4 * np.pi * q * q * kernels.kernel_values(kid, np.array([q]))[0][0]  # noqa: E731
    total = quad(f, 0, 1, points=[1 / 3, 0.5, 2 / 3], epsabs=1e-13, epsrel=1e-13, limit=200)[0]
    assert abs(total - 1.0) < 1e-12


@pytest.mark.parametrize("kid", KIDS)
def test_kernel_gradient_matches_finite_differences(kid):
    q = np.linspace(0.003, 1.2, 400)
    w, dw = kernels.kernel_values(kid, q)
    eps = 1e-6
    fd = (kernels.kernel_values(kid, q + eps)[0] - kernels.kernel_values(kid, q - eps)[0]) / (2 * eps)
    # central differences: error ~ eps^2 w''' ~ 1e-10 (the kernels are C2 at least, C1 for the
    # cubic spline's w'' jump at 1/2, where the difference is still O(eps) ~ 1e-5 relative)
    assert np.allclose(dw, fd, rtol=0, atol=2e-5 * np.abs(dw).max())
    assert np.all(w[q >= 1] == 0) and np.all(dw[q >= 1] == 0)


def _density(pos, mass, vel, box, kid, ndes, dev=0.01, hguess=None, hmin=0.0, bias=None):
    n = len(pos)
    if bias is None:
        bias = kernels.self_bias(kid, ndes)
    vol = np.prod(box) if box is not None else np.prod(np.ptp(pos, axis=0))
    h0 = (3 * ndes * vol / (4 * np.pi * n)) ** (1 / 3)
    grid = Grid(pos, box, 1.1 * h0)
    out = {k: np.zeros(n) for k in ("h", "rho", "f", "divv", "curl", "nngb", "y", "dydh")}
    hg = np.full(n, 0.7 * h0) if hguess is None else hguess
    hmax = 8 * np.max(box) if box is not None else 2 * np.linalg.norm(np.ptp(pos, axis=0))
    compute_densities(grid, vel, mass, None, np.ones(n, bool), hg, out, kid, ndes, dev, hmin, bias,
                      np.arange(1, n + 1), hmax)
    return out


@pytest.mark.parametrize("kid", KIDS)
def test_lattice_density(kid):
    """A uniform lattice (rho = 1) at the kernel's default neighbour number: |rho - 1| < 1e-3.
    The cubic spline at 64 neighbours misses it (the kernel's discretisation error on a cubic
    lattice; 57-63 neighbours give < 1e-3). Its reference is the exact lattice sum: every
    particle of a periodic lattice sees the same neighbours, so rho = m sum_j W(|j| dx, h) / h^3
    (less the self-bias term) over the lattice vectors j within h, summed here independently of
    the code's neighbour search, at the code's h; equal to round-off (1e-12). (The measured
    deviation, 1.112e-3, is stored in docs/validation_references.json, "pinned_figures".)"""
    ndes = kernels.DEFAULT_NGB[kid]
    pos = lattice_positions(12, 1.0)
    n = len(pos)
    mass = np.full(n, 1.0 / n)
    out = _density(pos, mass, np.zeros((n, 3)), np.ones(3), kid, ndes)
    assert np.all(np.abs(out["nngb"] - ndes) <= 0.01)
    err = np.abs(out["rho"] - 1.0).max()
    h = out["h"][0]
    assert np.allclose(out["h"], h, rtol=1e-12, atol=0)  # all particles are equivalent
    spacing = 1.0 / 12
    j = np.arange(-int(h / spacing) - 1, int(h / spacing) + 2)
    r = spacing * np.sqrt((np.stack(np.meshgrid(j, j, j, indexing="ij")) ** 2).sum(0)).ravel()
    w = kernels.kernel_values(kid, r[r < h] / h)[0]
    w0 = kernels.kernel_values(kid, np.zeros(1))[0][0]
    rho_lattice = mass[0] * (w.sum() - kernels.self_bias(kid, ndes) * w0) / h**3
    assert np.abs(out["rho"] - rho_lattice).max() < 1e-12
    if kid == kernels.CUBIC:
        assert abs(rho_lattice - 1.0) > 1e-3  # the exact lattice sum misses 1e-3 at 64 neighbours
        out60 = _density(pos, mass, np.zeros((n, 3)), np.ones(3), kid, 60)
        assert np.abs(out60["rho"] - 1.0).max() < 1e-3
    else:
        assert err < 1e-3


@pytest.mark.parametrize("kid", KIDS)
def test_density_matches_brute_force(kid):
    rng = np.random.default_rng(kid)
    n = 1500
    box = np.array([1.0, 1.0, 0.5])  # a stretched periodic box
    pos = rng.uniform(0, 1, (n, 3)) * box
    vel = rng.normal(0, 1, (n, 3))
    mass = rng.uniform(0.5, 1.5, n) / n
    ndes = 40 if kid < 2 else 50
    out = _density(pos, mass, vel, box, kid, ndes, dev=0.1)
    assert out["h"].max() < 0.25  # minimum image of the twin valid
    rho, f, divv, curl, nngb = brute_density(pos, vel, mass, out["h"], kid, box, kernels.self_bias(kid, ndes))
    assert np.allclose(out["rho"], rho, rtol=1e-12)
    assert np.allclose(out["f"], f, rtol=1e-11)
    assert np.allclose(out["divv"], divv, rtol=1e-10, atol=1e-10 * np.abs(divv).max())
    assert np.allclose(out["curl"], curl, rtol=1e-10, atol=1e-10 * np.abs(curl).max())
    assert np.allclose(out["nngb"], nngb, rtol=1e-12)
    assert np.all(np.abs(nngb - ndes) <= 0.1)


def test_h_converges_on_clustered_set_open_boundaries():
    """A Plummer-like cluster (density contrast ~1e6 between centre and edge), no box: every
    particle's weighted neighbour number within MaxNumNgbDeviation, and equal to the brute force."""
    rng = np.random.default_rng(5)
    n = 3000
    x = rng.uniform(0, 1, n)
    r = 0.1 / np.sqrt(x ** (-2 / 3) - 1 + 1e-12)
    r = np.minimum(r, 20.0)
    d = rng.normal(size=(n, 3))
    pos = d / np.linalg.norm(d, axis=1)[:, None] * r[:, None]
    mass = np.full(n, 1.0 / n)
    out = _density(pos, mass, np.zeros((n, 3)), None, kernels.CUBIC, 64, dev=1.0)
    assert np.all(np.abs(out["nngb"] - 64) <= 1.0)
    assert out["rho"].max() / out["rho"].min() > 1e5
    rho, f, _, _, nngb = brute_density(pos, np.zeros((n, 3)), mass, out["h"], kernels.CUBIC, None)
    assert np.allclose(out["rho"], rho, rtol=1e-12)
    assert np.allclose(out["nngb"], nngb, rtol=1e-12)


def test_h_converges_from_bad_guesses_and_is_deterministic():
    rng = np.random.default_rng(2)
    pos = lattice_positions(10, 1.0) + rng.normal(0, 0.02, (1000, 3))
    pos %= 1.0
    mass = np.full(1000, 1e-3)
    hg = rng.uniform(0.001, 2.0, 1000)  # guesses off by up to a factor 100
    a = _density(pos, mass, np.zeros((1000, 3)), np.ones(3), kernels.WENDLAND_C2, 100, dev=0.5, hguess=hg)
    b = _density(pos, mass, np.zeros((1000, 3)), np.ones(3), kernels.WENDLAND_C2, 100, dev=0.5, hguess=hg)
    assert np.all(np.abs(a["nngb"] - 100) <= 0.5)
    assert all(np.array_equal(a[k], b[k]) for k in a)


def test_min_hsml_floor():
    pos = lattice_positions(8, 1.0)
    mass = np.full(512, 1 / 512)
    out = _density(pos, mass, np.zeros((512, 3)), np.ones(3), kernels.CUBIC, 64, hmin=0.5)
    assert np.all(out["h"] == 0.5)


def test_tiny_periodic_box_sees_its_images():
    """8 particles in a periodic box with 64 desired neighbours: h grows over the periodic images."""
    pos = lattice_positions(2, 1.0)
    mass = np.full(8, 1 / 8)
    out = _density(pos, mass, np.zeros((8, 3)), np.ones(3), kernels.CUBIC, 64, dev=0.5)
    assert np.all(np.abs(out["nngb"] - 64) <= 0.5)
    assert abs(out["rho"].mean() - 1.0) < 0.05


def test_too_few_particles_stops_with_id_and_h():
    # 5 particles in open space: even h -> infinity gives only (4 pi / 3) w(0) 5 = 53 < 64
    # weighted neighbours, so no h exists; the iteration must stop, not hang
    pos = np.random.default_rng(1).uniform(0, 1, (5, 3))
    mass = np.full(5, 0.2)
    with pytest.raises(UserError, match=r"gas particle ID \d+ .*cannot find its neighbours: smoothing length h ="):
        _density(pos, mass, np.zeros((5, 3)), None, kernels.CUBIC, 64, dev=1.0)


def test_final_pass_is_one_newton_step_onto_the_constraint():
    """With a +-1 window (MaxNumNgbDeviation of params/kelvin_helmholtz.yml) the final kernel pass is taken one Newton
    step further (sph/density.py), and every output of that pass (the pressure-entropy call:
    rho, f, N, y, dy/dh, dn/dh) must belong to the one h returned. Perturbed lattice, cubic
    spline, DesNumNgb 64, masses and weights varying by particle; the twins (sph_brute) evaluate
    the defining sums at the returned h independently (rounding: 1e-12).

    Bound on the residual: the iteration stops at some h0 with |g0| = |N(h0) - DesNumNgb| <= dev,
    and the step to h1 = h0 - g0 / N'(h0) leaves, by Taylor's theorem, g1 = N''(xi) d^2 / 2 with
    d = g0 / N'(h0) and xi between h0 and h1: |g1| <= max|N''| (dev / min N')^2 / 2 over
    |h - h1| <= dev / min N'. N' and N'' are taken here from the brute-force N(h) on a fine
    stencil over that interval (N ~ h^3 gives ~dev^2 / (3 N) = 0.005 against the window's 1;
    without the step the residuals fill the window)."""
    rng = np.random.default_rng(11)
    box = np.ones(3)
    pos = (lattice_positions(8, 1.0) + rng.normal(0.0, 0.025, (512, 3))) % 1.0
    n = len(pos)
    vel = rng.normal(0, 1, (n, 3))
    mass = rng.uniform(0.5, 1.5, n) / n
    weight = rng.uniform(0.5, 2.0, n)
    kid, ndes, dev = kernels.CUBIC, 64, 1.0
    h0 = (3 * ndes / (4 * np.pi * n)) ** (1 / 3)
    out = {k: np.zeros(n) for k in ("h", "rho", "f", "divv", "curl", "nngb", "y", "dydh", "dndh")}
    compute_densities(Grid(pos, box, 1.1 * h0), vel, mass, weight, np.ones(n, bool), np.full(n, 0.8 * h0), out,
                      kid, ndes, dev, 0.0, 0.0, np.arange(1, n + 1), 8.0, want_y=True)
    h = out["h"]
    assert h.max() < 0.45  # minimum image valid for the twins
    rho, f, _, _, nngb = brute_density(pos, vel, mass, h, kid, box)
    y, dydh, dndh = brute_y(pos, weight, mass, h, kid, box)
    for key, ref in (("rho", rho), ("f", f), ("nngb", nngb), ("y", y), ("dydh", dydh), ("dndh", dndh)):
        np.testing.assert_allclose(out[key], ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max(), err_msg=key)
    # dN/dh = (4 pi / 3) h^3 dn/dh + 3 N / h; its spread over the interval from N(h) on a stencil
    dn1 = 4 * np.pi / 3 * h**3 * dndh + 3 * nngb / h
    span = 1.5 * dev / dn1
    steps = np.linspace(-1.0, 1.0, 7)
    dx = pos[:, None, :] - pos[None, :, :]
    r = np.sqrt(((dx - np.round(dx)) ** 2).sum(-1))
    near = r < 0.45
    nvals = []
    for s in steps:
        q = np.where(near, r / (h + s * span)[:, None], 2.0)
        nvals.append(4 * np.pi / 3 * kernels.kernel_values(kid, q.ravel())[0].reshape(n, n).sum(1))
    nvals = np.array(nvals)
    ds = span * (steps[1] - steps[0])
    d1 = np.diff(nvals, axis=0) / ds
    d2 = np.diff(nvals, 2, axis=0) / ds**2
    bound = 0.5 * np.abs(d2).max(0) * (dev / d1.min(0)) ** 2
    g = np.abs(out["nngb"] - ndes)
    assert np.all(g <= bound), (g.max(), bound[np.argmax(g - bound)])
