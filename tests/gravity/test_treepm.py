"""TreePM (PMGRID, ASMTH, RCUT) against the Ewald sum.

Where the error comes from, and the bounds used here. The mesh part is linear in the masses and
has no self-force (CIC assignment and interpolation with a symmetric Green's function and
spectral gradient: zero to round-off, asserted below), so the TreePM error on a target is the sum
over sources of the per-pair mesh errors, plus the short-range tree error (the tree's usual
multipole error, a few 1e-4 at theta 0.5, see test_tree.py), plus the truncation at RCUT.
The per-pair mesh error is CIC aliasing/anisotropy around the split scale: for ASMTH 1.25 it is
~1% of the pair force at 2-4 cells (GADGET-2 paper, Springel 2005, sect. 3.3 and fig. 2, "of
order 1-2%"), measured here by the pair test. A random (Poisson) distribution is the hardest
case: its forces are weak (Holtsmark, dominated by the nearest neighbours) and the 1-2% pair
errors of the ~N (r_s/L)^3 x 100 sources at the transition scale add up. So the random-
distribution bound is derived per target from the pair errors, added in quadrature (the
sources sit at independent random places relative to the mesh),
    |a_treepm - a_ewald| <~ sqrt(sum_j (G m_j E(r_ij))^2) + tree error,
with E(r) the envelope (max over 64 random positions and orientations x 1.5) of the absolute
pair error measured at that separation; at most 5% of the targets may exceed it, and the
stated median / p99 relative errors are asserted below the median / p99 of this bound over |a|.
"""
import numpy as np
import pytest
from scipy.special import erfc

from gadgetpy.errors import ParameterError, UserError
from gadgetpy.gravity import accelerations, direct_accelerations, ewald, pm

SQRTPI = np.sqrt(np.pi)


def _ewald_pair(d, L):
    """Ewald acceleration (G = m = 1) at displacement d (M,3) from a unit mass."""
    d = np.atleast_2d(d)
    r = np.linalg.norm(d, axis=1)
    return -d / r[:, None] ** 3 + ewald.correction(d, L)[:, :3]


def _pair_error_envelope(ng, L, radii, rng, samples=64):
    """Largest |a_mesh + a_short_exact - a_ewald| for a unit pair at each separation (G = m = 1)."""
    rs = 1.25 * L / ng
    out = []
    for r in radii:
        worst = 0.0
        for _ in range(samples):
            x0 = rng.random(3) * L
            d = rng.normal(size=3)
            d *= r / np.linalg.norm(d)
            pos = np.mod(np.array([x0, x0 + d]), L)
            a, _ = pm.pm_forces(pos, np.ones(2), 1.0, np.full(3, L), ng)
            u = r / (2 * rs)
            fs = erfc(u) + 2 * u / SQRTPI * np.exp(-u * u)
            err = a[1] - fs * d / r**3 - _ewald_pair(d, np.full(3, L))[0]
            worst = max(worst, np.linalg.norm(err))
        out.append(worst)
    return np.array(out)


def test_pm_has_no_self_force_and_conserves_momentum():
    rng = np.random.default_rng(4)
    ng, L = 32, 1.0
    for _ in range(10):
        a, _ = pm.pm_forces(rng.random((1, 3)), np.ones(1), 1.0, np.full(3, L), ng)
        assert np.linalg.norm(a) < 1e-12 * ng**2  # vs the pair force G m / h^2 at one cell
    pos = rng.random((3000, 3))
    m = rng.uniform(0.5, 1.5, 3000)
    a, _ = pm.pm_forces(pos, m, 1.0, np.full(3, L), ng)
    total = np.abs(m[:, None] * a).sum(axis=0)
    # sum of m a: CIC with a symmetric Green's function conserves momentum exactly: round-off
    assert np.all(np.abs((m[:, None] * a).sum(axis=0)) < 1e-12 * total)


def test_two_particles_across_the_box_match_ewald():
    """Full TreePM (tree short range + mesh) for a pair, at separations from inside a cell to
    across the periodic boundary; the pair error is the mesh's CIC anisotropy, largest at 2-4
    cells: GADGET-2 quotes 1-2% there for ASMTH 1.25. Bound: 3% of the pair force at r <= 4 r_s
    (measured max 2.3%), 1.5% of the Newtonian 1/r^2 beyond (where the Ewald force itself
    tends to zero near L/2, a relative error would be meaningless)."""
    rng = np.random.default_rng(5)
    L, ng = 1.0, 32
    rs = 1.25 * L / ng
    worst_near = worst_far = 0.0
    for r in (0.3, 1.0, 2.0, 3.0, 4.0, 6.0, 10.0, 14.0):
        for _ in range(12):
            x0 = np.array([0.99, 0.01, 0.5]) + 0.01 * rng.random(3)  # the pair straddles the faces
            d = rng.normal(size=3)
            d *= r * rs / np.linalg.norm(d)
            pos = np.mod(np.array([x0, x0 + d]), L)
            a = accelerations(pos, np.ones(2), 0.0, boxsize=L, pmgrid=ng, criterion="geometric")
            ref = _ewald_pair(d, np.full(3, L))[0]
            err = np.linalg.norm(a[1] - ref)
            assert np.allclose(a[0], -a[1], rtol=0, atol=1e-12 * np.linalg.norm(ref))
            if r <= 4.0:
                worst_near = max(worst_near, err / np.linalg.norm(ref))
            else:
                worst_far = max(worst_far, err * (r * rs) ** 2)
    print("pair: max relative error r <= 4 r_s", worst_near, "; beyond, x r^2", worst_far)
    assert worst_near < 0.03
    assert worst_far < 0.015


@pytest.mark.parametrize("counts, L, ng", [((8, 8, 8), 1.0, 16), ((16, 8, 8), (2.0, 1.0, 1.0), 32)])
def test_lattice_feels_no_force(counts, L, ng):
    """A perfect lattice (offset from the mesh) feels no force. The mesh part is the same for
    every particle (the lattice repeats every 2 cells) and sums to zero (momentum): zero to
    round-off. The tree part (relative criterion: |a_old| ~ 0 opens every node, no multipole
    error) is exact within the cut-off; what it drops are sources beyond RCUT r_s whose leaf
    cube is farther than that from the target's group box, not symmetric about each target.
    Bound: the sum of |short-range pair force| over all lattice sites beyond RCUT r_s (the only
    candidates for dropping), G m sum f_s(r)/r^2 (measured force: a few % of it)."""
    L = np.broadcast_to(np.asarray(L, dtype=float), (3,))
    grid = np.stack(np.meshgrid(*[np.arange(c) for c in counts], indexing="ij"), -1).reshape(-1, 3)
    pos = (grid + 0.3) * (L / np.array(counts))
    n = len(pos)
    a = accelerations(pos, 1.0 / n, 0.0, boxsize=L, pmgrid=ng)
    rs = 1.25 * L.max() / ng
    d = pos - pos[0]
    d -= np.rint(d / L) * L
    r = np.linalg.norm(d, axis=1)
    far = r >= 4.5 * rs
    u = r[far] / (2 * rs)
    bound = 1.0 / n * np.sum((erfc(u) + 2 * u / SQRTPI * np.exp(-u * u)) / r[far] ** 2)
    scale = 1.0 / n * (n / np.prod(L)) ** (2 / 3)  # G m / spacing^2
    print("lattice: max |a| / bound", np.abs(a).max() / bound, "bound / (G m / d^2)", bound / scale)
    assert np.linalg.norm(a, axis=1).max() < bound
    assert bound < 0.2 * scale


@pytest.fixture(scope="module")
def random_box():
    rng = np.random.default_rng(2)
    n, L = 4096, 1.0
    pos = rng.random((n, 3))
    m = np.full(n, 1.0 / n)
    eps = 1.0 / 16 / 40
    tg = rng.choice(n, 1000, replace=False)
    ref, potref = direct_accelerations(pos, m, eps, boxsize=L, targets=tg, potential=True)
    return pos, m, eps, L, tg, ref, potref


def test_random_box_matches_ewald(random_box):
    """4096 random particles, PMGRID 32 (2 N^(1/3)), relative criterion ErrTolForceAcc 0.0025:
    measured median 5.1e-3, p99 3.4e-2 (tree+Ewald: 1e-4, 7e-4, at ~3x the cost)."""
    pos, m, eps, L, tg, ref, potref = random_box
    ng = 32
    a, pot = accelerations(pos, m, eps, boxsize=L, pmgrid=ng, potential=True)
    err = np.linalg.norm(a[tg] - ref, axis=1)
    rel = err / np.linalg.norm(ref, axis=1)
    # the derived per-target bound (module docstring): pair-error envelope summed over sources
    rng = np.random.default_rng(9)
    radii = np.array([0.25, 0.5, 1, 1.5, 2, 3, 4, 5, 6, 8, 10, 13, 16, 20, 24, 28]) / ng
    env = 1.5 * _pair_error_envelope(ng, L, radii, rng)
    d = pos[tg][:, None, :] - pos[None, :, :]
    d -= np.rint(d / L) * L
    r = np.linalg.norm(d, axis=2)
    e_r = np.interp(r, radii, np.maximum.accumulate(env[::-1])[::-1])  # non-increasing envelope
    e_r[r == 0] = 0.0
    tree_err = 1e-3 * np.linalg.norm(ref, axis=1)  # tree, ErrTolForceAcc 0.0025 (test_tree: <1e-3)
    # the sources sit at independent random places relative to the mesh: their pair errors
    # have random directions and add in quadrature (the linear sum is a strict bound but ~1e3 x
    # larger than the errors: useless)
    bound = np.sqrt(((m[None, :] * e_r) ** 2).sum(axis=1)) + tree_err
    brel = bound / np.linalg.norm(ref, axis=1)
    print(f"TreePM vs Ewald, N 4096, PMGRID {ng}: median {np.median(rel):.2e} p99 "
          f"{np.percentile(rel, 99):.2e}; bound median {np.median(brel):.2e} p99 {np.percentile(brel, 99):.2e}; "
          f"targets above their bound {(err > bound).sum()}")
    assert np.mean(err > bound) <= 0.05
    assert np.median(rel) < np.median(brel)
    assert np.percentile(rel, 99) < np.percentile(brel, 99)
    # and the absolute statements of the docstring, with 30% margin for other seeds
    assert np.median(rel) < 6.6e-3
    assert np.percentile(rel, 99) < 4.4e-2
    # potentials with the Ewald conventions (k = 0 and self terms, see pm.py)
    # (measured rms 0.6%, max 2.9% of the rms potential: the mesh's potential has the same
    # 1-2% pair errors at the transition, and the self-potential of a particle on the mesh
    # varies by ~0.5 G m / L with its place in the cell)
    dphi = np.abs(pot[tg] - potref)
    rms = np.sqrt(np.mean(potref**2))
    print("potential: rms, max |dphi| / rms phi", np.sqrt(np.mean(dphi**2)) / rms, dphi.max() / rms)
    assert np.sqrt(np.mean(dphi**2)) < 0.01 * rms
    assert dphi.max() < 0.04 * rms


def test_deterministic_and_thread_independent(random_box):
    import numba

    pos, m, eps, L, *_ = random_box
    a1 = accelerations(pos, m, eps, boxsize=L, pmgrid=32)
    a2 = accelerations(pos, m, eps, boxsize=L, pmgrid=32)
    old = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        a3 = accelerations(pos, m, eps, boxsize=L, pmgrid=32)
    finally:
        numba.set_num_threads(old)
    assert np.array_equal(a1, a2)
    assert np.array_equal(a1, a3)


def test_stretched_box_matches_ewald():
    """A 2 x 1 x 1 box (LONG_Y_BITS = LONG_Z_BITS = 1): 64 x 32 x 32 mesh of cubic cells."""
    rng = np.random.default_rng(3)
    L = np.array([2.0, 1.0, 1.0])
    n = 4000
    pos = rng.random((n, 3)) * L
    m = np.full(n, 1.0 / n)
    tg = rng.choice(n, 300, replace=False)
    ref = direct_accelerations(pos, m, 0.002, boxsize=L, targets=tg)
    a = accelerations(pos, m, 0.002, boxsize=L, pmgrid=64)
    rel = np.linalg.norm(a[tg] - ref, axis=1) / np.linalg.norm(ref, axis=1)
    print("stretched: median", np.median(rel), "p99", np.percentile(rel, 99))
    # the same error sources and mesh resolution per particle as the cubic test above
    assert np.median(rel) < 6.6e-3
    assert np.percentile(rel, 99) < 4.4e-2


def test_bad_meshes_are_parameter_errors():
    with pytest.raises(ParameterError, match="whole numbers"):
        pm.mesh_shape([1.0, 0.3, 1.0], 16)
    with pytest.raises(ParameterError, match="half the shortest"):
        pm.check_split([1.0, 1.0, 1.0], 8, 1.25, 4.5)
    with pytest.raises(UserError, match="PMGRID"):
        accelerations(np.random.default_rng(0).random((10, 3)), 1.0, 0.01, boxsize=1.0, pmgrid=8)


def test_split_factors_match_the_exact_erfc_split():
    """The short-range loops compute the split factors by polynomial arithmetic (walk.py):
    erfc by Abramowitz & Stegun 7.1.26 (|error| <= 1.5e-7), exp(-u^2) by a Taylor series and six
    squarings (relative error ~ 64 x 2.2e-16 x 13 terms); the factors combine erfc and
    2 u E / sqrt(pi) with coefficients 1, 2/3 u^2, 4/15 u^4 (all <= 1 times E u^n, bounded), so
    each factor's absolute error is the erfc error plus <= 1e-12. Bound 1.5e-7 + 1e-12 in units of
    the Newtonian factor 1, everywhere in u (beyond the clamp at u = 6 the exact factors are below
    6e-13)."""
    from gadgetpy.gravity.walk import split_factors

    u = np.linspace(0.0, 30.0, 300001)
    e = 2.0 / SQRTPI * u * np.exp(-u * u)
    fp = erfc(u)
    fs = fp + e
    fq = fs + 2.0 / 3.0 * u * u * e
    fo = fq + 4.0 / 15.0 * u**4 * e
    err = np.abs(split_factors(u) - np.array([fp, fs, fq, fo])).max(axis=1)
    print("split factors: max abs error", err)
    assert np.all(err < 1.5e-7 + 1e-12)
