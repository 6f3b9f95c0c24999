"""Tree forces against direct summation, conservation, determinism, bad input."""
import numpy as np
import pytest

import gadgetpy.gravity as gravity
from gadgetpy.errors import UserError


def _errors(acc, ref):
    return np.linalg.norm(acc - ref, axis=1) / np.linalg.norm(ref, axis=1)


def test_direct_newton_third_law(plummer5k):
    pos, _, m = plummer5k
    # unequal masses and softenings: the pair force uses max(h_i, h_j), symmetric
    rng = np.random.default_rng(0)
    mass = m * rng.uniform(0.5, 2.0, len(m))
    eps = rng.uniform(0.005, 0.05, len(m))
    acc = gravity.direct_accelerations(pos, mass, eps)
    total = (mass[:, None] * acc).sum(axis=0)
    scale = (mass * np.linalg.norm(acc, axis=1)).sum()
    # round-off only: each pair cancels to ~1e-16 relative, N-sized sums of it
    assert np.linalg.norm(total) < 1e-13 * scale


def test_tree_vs_direct_geometric(plummer5k):
    pos, _, m = plummer5k
    acc = gravity.accelerations(pos, m, 0.01, criterion="geometric", theta=0.5)
    ref = gravity.direct_accelerations(pos, m, 0.01)
    err = _errors(acc, ref)
    # Bound: an accepted node satisfies l < theta r with r measured to the group's box; its
    # quadrupole expansion leaves the octupole term, ~ (d/r)^3 of the node's monopole force with
    # d <= (sqrt 3 / 2) l the largest particle offset, i.e. <= (0.43)^3 ~ 0.08 for the worst node
    # alone; node errors of different directions add incoherently and are a small part of the
    # total force, which gives typical errors ~ 1e-4 (measured: median 1.8e-4, p99 9.5e-4, max
    # 3e-3 for this setting). We assert p99 < 2e-3 and max < 1e-2: a factor 2-3 above the
    # measurement, so monopole-only nodes (p99 ~ 4e-3 at theta = 0.5) or a broken criterion fail.
    assert np.percentile(err, 50) < 5e-4
    assert np.percentile(err, 99) < 2e-3
    assert err.max() < 1e-2


def test_tree_vs_direct_relative(plummer5k):
    pos, _, m = plummer5k
    acc, nint = gravity.accelerations(pos, m, 0.01, criterion="relative", errtol=0.0025,
                                      return_interactions=True)
    ref = gravity.direct_accelerations(pos, m, 0.01)
    err = _errors(acc, ref)
    # Bound: the relative criterion accepts a node only if G M l^2 / r^4 <= alpha |a_old|, which
    # is the size of its quadrupole term; with the quadrupole included, the error left is the
    # octupole term, ~ (l/r) smaller, so each node's error is below alpha |a| theta_max and the
    # sum over ~100 accepted nodes of random directions is ~ alpha |a| (10 x (l/r)_typ ~ 0.3):
    # the force error should stay below alpha = 2.5e-3 for nearly all particles (measured p99
    # 7e-4, max 1e-3). We assert p99 < alpha and max < 4 alpha.
    assert np.percentile(err, 99) < 2.5e-3
    assert err.max() < 1e-2
    assert nint.min() > 0 and nint.mean() < len(m)  # a tree, not a direct sum


def test_tree_momentum_bounded(plummer5k):
    pos, _, m = plummer5k
    acc = gravity.accelerations(pos, m, 0.01)
    total = (m[:, None] * acc).sum(axis=0)
    scale = (m * np.linalg.norm(acc, axis=1)).sum()
    # the tree is not symmetric: its net force is the sum of force errors, ~ 1e-3 of |a| each,
    # partly cancelling; must stay far below the errors themselves
    assert np.linalg.norm(total) < 1e-3 * scale


def test_deterministic(plummer5k):
    pos, _, m = plummer5k
    a1, p1 = gravity.accelerations(pos, m, 0.01, potential=True)
    a2, p2 = gravity.accelerations(pos, m, 0.01, potential=True)
    assert np.array_equal(a1, a2) and np.array_equal(p1, p2)


def test_potential_vs_direct(plummer5k):
    pos, _, m = plummer5k
    _, pot = gravity.accelerations(pos, m, 0.01, potential=True)
    _, potd = gravity.direct_accelerations(pos, m, 0.01, potential=True)
    assert np.max(np.abs(pot - potd) / np.abs(potd)) < 1e-3


def test_clustered_and_mixed_softening():
    rng = np.random.default_rng(7)
    # a dense clump inside a diffuse halo, and per-particle softenings
    pos = np.concatenate([rng.normal(size=(3000, 3)), 0.01 * rng.normal(size=(1000, 3)) + 0.5])
    m = np.full(len(pos), 1.0 / len(pos))
    eps = np.where(np.arange(len(pos)) % 2 == 0, 0.002, 0.02)
    acc = gravity.accelerations(pos, m, eps, criterion="relative", errtol=0.0025)
    ref = gravity.direct_accelerations(pos, m, eps)
    err = _errors(acc, ref)
    assert np.percentile(err, 99) < 2.5e-3  # same bound as test_tree_vs_direct_relative


def test_n0_and_n1():
    acc = gravity.accelerations(np.zeros((0, 3)), np.zeros(0), 0.1)
    assert acc.shape == (0, 3)
    acc, pot = gravity.accelerations(np.zeros((1, 3)), [2.0], 0.1, potential=True)
    assert np.array_equal(acc, np.zeros((1, 3))) and np.array_equal(pot, np.zeros(1))
    acc = gravity.accelerations([[0.3, 0.2, 0.1]], 1.0, 0.0, boxsize=1.0)
    assert np.all(np.isfinite(acc)) and np.allclose(acc, 0.0, atol=1e-12)


def test_zero_softening_is_newtonian():
    pos = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0]])
    acc = gravity.accelerations(pos, [1.0, 1.0], 0.0, G=1.0)
    assert acc[0, 0] == pytest.approx(4.0, rel=1e-14)


@pytest.mark.parametrize("kwargs, word", [
    (dict(softening=-0.1), "softening"),
    (dict(softening=np.nan), "softening"),
    (dict(mass=-1.0), "mass"),
    (dict(G=0.0), "G"),
    (dict(theta=-1.0), "theta"),
    (dict(errtol=0.0), "errtol"),
    (dict(criterion="bh"), "criterion"),
    (dict(boxsize=[1.0, 1.0]), "boxsize"),
    (dict(boxsize=-1.0), "boxsize"),
])
def test_bad_input_names_argument(kwargs, word):
    args = dict(pos=np.random.default_rng(1).random((10, 3)), mass=1.0, softening=0.01)
    args.update(kwargs)
    with pytest.raises(UserError, match=word):
        gravity.accelerations(**args)


def test_bad_positions():
    with pytest.raises(UserError, match="pos"):
        gravity.accelerations(np.zeros((4, 2)), 1.0, 0.1)
    p = np.zeros((4, 3))
    p[2, 1] = np.inf
    with pytest.raises(UserError, match="pos"):
        gravity.accelerations(p, 1.0, 0.1)


def test_coincident_at_zero_softening():
    pos = np.array([[0.1, 0.2, 0.3], [0.1, 0.2, 0.3], [0.5, 0.5, 0.5]])
    with pytest.raises(UserError, match="softening"):
        gravity.accelerations(pos, 1.0, 0.0)
    with pytest.raises(UserError, match="softening"):
        gravity.direct_accelerations(pos, 1.0, 0.0)
    # with softening it is well defined: no NaN, zero mutual force
    acc = gravity.accelerations(pos, 1.0, 0.01)
    assert np.all(np.isfinite(acc))
    assert np.allclose(acc[0], acc[1])


@pytest.mark.parametrize("n", [3, 13])
def test_coincident_pairs_counted_once_with_padded_targets(n):
    """The walk pads a group's targets to a multiple of walk.LANES with copies of its first target
    (softening > 0): they must add no pair at zero distance and zero softening. Two of n particles
    coincide at zero softening: each sees the other once, so the tree reports 2 pairs, as the
    direct sum does (the count is exact: integers)."""
    pos = np.random.default_rng(5).random((n, 3))
    pos[1] = pos[0]
    with pytest.raises(UserError, match=r"^gravity: 2 pairs"):
        gravity.accelerations(pos, 1.0, 0.0, criterion="geometric")
    with pytest.raises(UserError, match=r"^gravity: 2 pairs"):
        gravity.direct_accelerations(pos, 1.0, 0.0)
    with pytest.raises(UserError, match=r"^gravity: 2 pairs"):  # the TreePM short-range walk
        gravity.accelerations(pos, 1.0, 0.0, criterion="geometric", boxsize=1.0, pmgrid=16)


def test_same_bits_on_one_and_two_threads(plummer5k):
    import numba

    pos, _, m = plummer5k
    a2, p2 = gravity.accelerations(pos, m, 0.01, potential=True)
    old = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        a1, p1 = gravity.accelerations(pos, m, 0.01, potential=True)
    finally:
        numba.set_num_threads(old)
    assert np.array_equal(a1, a2) and np.array_equal(p1, p2)
