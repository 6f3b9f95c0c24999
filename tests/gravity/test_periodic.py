"""Periodic boxes: perfect lattices feel no force; a pair matches an independent Ewald sum.

The reference Ewald sum here is plain numpy (real + Fourier space, Hernquist, Bouchet & Suto
1991 eq. 2.8-2.9) with its own splitting parameter and per-axis image/wave-vector ranges; it
does not use gadgetpy/gravity/ewald.py.
"""
import numpy as np
import pytest
from scipy.special import erfc

import gadgetpy.gravity as gravity


def ewald_reference(d, L):
    """Periodic acceleration at displacement d from a unit mass (G = 1), box lengths L."""
    L = np.asarray(L, float)
    V = L.prod()
    alpha = 3.0 / L.min()
    nr = np.ceil(6.0 / (alpha * L)).astype(int) + 1
    n = np.stack(np.meshgrid(*[np.arange(-k, k + 1) for k in nr], indexing="ij"), -1).reshape(-1, 3) * L
    x = d[None, :] - n
    r = np.linalg.norm(x, axis=1)
    f = (erfc(alpha * r) + 2 * alpha * r / np.sqrt(np.pi) * np.exp(-alpha ** 2 * r ** 2)) / r ** 3
    a = -(f[:, None] * x).sum(0)
    nk = np.ceil(2 * alpha * 6 * L / (2 * np.pi)).astype(int)
    k = np.stack(np.meshgrid(*[np.arange(-q, q + 1) for q in nk], indexing="ij"), -1).reshape(-1, 3)
    k = k[np.any(k != 0, axis=1)] * 2 * np.pi / L
    k2 = (k * k).sum(1)
    c = 4 * np.pi / V * np.exp(-k2 / (4 * alpha ** 2)) / k2
    return a - ((c * np.sin(k @ d))[:, None] * k).sum(0)


@pytest.mark.parametrize("L", [[1.0, 1.0, 1.0], [2.0, 1.0, 0.7]])
def test_pair_matches_ewald_sum(L):
    L = np.asarray(L)
    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(20):
        p = rng.random((2, 3)) * L
        m = np.array([1.0, 0.5])
        acc = gravity.accelerations(p, m, 0.0, G=1.0, boxsize=L)
        d = p[0] - p[1]
        d -= L * np.round(d / L)
        ref = m[1] * ewald_reference(p[0] - p[1], L)
        newton = m[1] / (d @ d)
        worst = max(worst, np.linalg.norm(acc[0] - ref) / max(np.linalg.norm(ref), newton))
        assert np.allclose(m[0] * acc[0], -m[1] * acc[1], rtol=1e-12, atol=1e-15)
    # Bound: the trilinear interpolation of the 64^3-cell correction table errs by ~ dx^2/8 |f''|
    # with dx = L/128: measured worst 2e-4 (cube) and 4e-4 (stretched box) of the force scale
    # max(|a|, G m / r^2); asserted 1e-3. The exact (summed) correction agrees to 1e-13.
    assert worst < 1e-3


def test_exact_correction_matches_ewald_sum():
    from gadgetpy.gravity import ewald

    rng = np.random.default_rng(1)
    for L in ([1.0, 1.0, 1.0], [2.0, 1.0, 0.7], [1.0, 1.0, 4.0]):
        L = np.asarray(L)
        d = (rng.random(3) - 0.5) * L
        a = -d / np.linalg.norm(d) ** 3 + ewald.correction(d, L)[0, :3]
        assert np.allclose(a, ewald_reference(d, L), rtol=1e-11, atol=1e-12)
    # the self-image potential of a unit cube, Madelung-like constant 2.8372975 (GADGET-2)
    assert ewald.correction([0.0, 0.0, 0.0], [1.0, 1.0, 1.0])[0, 3] == pytest.approx(2.8372975, abs=1e-7)


def _lattice(counts, L, shift):
    axes = [(np.arange(k) + 0.5) / k * l for k, l in zip(counts, L)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    return grid + shift


LATTICES = [((8, 8, 8), (1.0, 1.0, 1.0)), ((8, 8, 16), (1.0, 1.0, 2.0)), ((7, 5, 9), (1.0, 1.0, 1.0))]


@pytest.mark.parametrize("counts, L", LATTICES)
def test_lattice_feels_no_force(counts, L):
    L = np.asarray(L)
    pos = _lattice(counts, L, 0.0131)
    n = len(pos)
    m = np.full(n, 1.0 / n)
    d = (L.prod() / n) ** (1 / 3)
    scale = m[0] / d ** 2  # force of one neighbour
    ref = gravity.direct_accelerations(pos, m, 0.0, boxsize=L)
    # Direct sum with the tabulated correction: table-aligned lattices (spacing a multiple of the
    # table cell) cancel to round-off; the odd 7x5x9 lattice has no pair at exactly L/2 and the
    # table is exactly odd, so pairs cancel to round-off as well (measured ~3e-14).
    assert np.abs(ref).max() < 1e-12 * scale
    # Relative criterion (default): |a_old| from the geometric pass is ~round-off, so every node
    # is opened, as in GADGET: round-off again (measured ~5e-14).
    acc = gravity.accelerations(pos, m, 0.0, boxsize=L)
    assert np.abs(acc).max() < 1e-12 * scale


@pytest.mark.parametrize("counts, L", LATTICES[:2])
def test_lattice_geometric_tree(counts, L):
    # The geometric criterion accepts nodes: on lattices aligned with the tree, the accepted
    # nodes sit symmetrically and their multipole errors cancel except for the quadrupole
    # truncation of nodes cut by the nearest-image boundary (measured 4e-4 and 6e-4 of one
    # neighbour's force); bound 2e-3. (On a lattice not aligned with the tree, 7x5x9, the
    # geometric errors do not cancel: ~0.13 of a neighbour's force, i.e. ~1e-2 G M / L^2, which
    # is why GADGET recommends the relative criterion for near-homogeneous periodic runs.)
    L = np.asarray(L)
    pos = _lattice(counts, L, 0.0131)
    n = len(pos)
    m = np.full(n, 1.0 / n)
    scale = m[0] / (L.prod() / n) ** (2 / 3)
    acc = gravity.accelerations(pos, m, 0.0, boxsize=L, criterion="geometric", theta=0.5)
    assert np.abs(acc).max() < 2e-3 * scale


def test_periodic_tree_vs_direct():
    rng = np.random.default_rng(11)
    L = np.array([1.0, 1.0, 2.0])
    pos = np.concatenate([rng.random((2000, 3)) * L, 0.05 * rng.normal(size=(500, 3)) + [0.9, 0.1, 1.9]])
    m = np.full(len(pos), 1.0 / len(pos))
    acc = gravity.accelerations(pos, m, 0.005, boxsize=L, errtol=0.0025)
    ref = gravity.direct_accelerations(pos, m, 0.005, boxsize=L)
    err = np.linalg.norm(acc - ref, axis=1) / np.linalg.norm(ref, axis=1)
    # same bound as the vacuum relative criterion test (the Ewald correction is applied to
    # every interaction identically in both, so tree-vs-direct measures the tree alone)
    assert np.percentile(err, 99) < 2.5e-3
