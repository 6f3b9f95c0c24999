"""The numba neighbour pass of the timestep limiter against an O(N^2) twin."""
import numpy as np
import pytest

from gadgetpy.limiter import NO_STEP, shortest_neighbour_step

from sph_brute import min_image


def brute_shortest(pos, h, step, active, box):
    dx = min_image(pos[:, None, :] - pos[None, :, :], box)
    r = np.sqrt((dx**2).sum(-1))
    near = (r < np.maximum(h[:, None], h[None, :])) & active[None, :]
    cand = np.where(near, step[None, :], NO_STEP)
    return cand.min(1)


@pytest.mark.parametrize("box", [np.array([1.0, 0.5, 0.25]), None])
@pytest.mark.parametrize("clustered", [False, True])
def test_shortest_active_neighbour_step_matches_brute_force(box, clustered):
    rng = np.random.default_rng(11)
    n = 3000
    ext = box if box is not None else np.array([1.0, 0.5, 0.25])
    pos = rng.uniform(0, 1, (n, 3)) * ext
    if clustered:
        pos[: n // 2] = 0.5 * ext + rng.normal(0, 0.02, (n // 2, 3))
        if box is not None:
            pos %= box
    # h from 0.01 to 0.12 (< box/2 so that the minimum image is the only image)
    h = np.exp(rng.uniform(np.log(0.01), np.log(0.12), n))
    step = np.left_shift(1, rng.integers(3, 20, n)).astype(np.int64)
    active = rng.uniform(size=n) < 0.2
    got = shortest_neighbour_step(pos, h, step, active, box)
    want = brute_shortest(pos, h, step, active, box)
    np.testing.assert_array_equal(got, want)
    assert (got < NO_STEP).sum() > n // 4  # the test exercises real neighbours
    # the pruned pass (the limiter's: no distance loop for particles that no cap can reach)
    # gives the same minimum wherever it caps a step, and NO_STEP only where nothing is capped
    factor = 4
    pruned = shortest_neighbour_step(pos, h, step, active, box, factor)
    capped = step > np.where(want < NO_STEP, want * factor, NO_STEP)
    assert capped.sum() > n // 10
    np.testing.assert_array_equal(pruned[capped], want[capped])
    assert np.all((pruned == want) | (pruned == NO_STEP))
    assert not np.any(step[pruned != want] > factor * want[pruned != want])


def test_no_active_particle_means_no_cap():
    rng = np.random.default_rng(1)
    pos = rng.uniform(0, 1, (100, 3))
    got = shortest_neighbour_step(pos, np.full(100, 0.3), np.ones(100, np.int64), np.zeros(100, bool), None)
    assert np.all(got == NO_STEP)


@pytest.mark.parametrize("box", [np.array([1.0, 1.0, 1.0]), None])
def test_diffuse_particles_with_huge_h_around_a_dense_clump(box):
    """A galaxy merger's gas: a dense clump (h ~ 0.003) and diffuse particles (winds, escaped gas)
    with h up to 0.45 of the box, hundreds of cells: their reach spans more cells than hold active
    particles, so the target cells scan the list of active cells instead of the cube of cells
    (limiter._gather_listed). The minimum is the brute-force one, periodic images included."""
    rng = np.random.default_rng(3)
    n_clump, n_diffuse = 2000, 300
    pos = np.concatenate((0.5 + rng.normal(0, 0.01, (n_clump, 3)), rng.uniform(0, 1, (n_diffuse, 3))))
    h = np.concatenate((np.full(n_clump, 0.003) * np.exp(rng.uniform(0, 1, n_clump)),
                        np.exp(rng.uniform(np.log(0.05), np.log(0.45), n_diffuse))))
    n = len(pos)
    step = np.left_shift(1, rng.integers(3, 20, n)).astype(np.int64)
    active = rng.uniform(size=n) < 0.3
    want = brute_shortest(pos, h, step, active, box)
    np.testing.assert_array_equal(shortest_neighbour_step(pos, h, step, active, box), want)
    factor = 2
    pruned = shortest_neighbour_step(pos, h, step, active, box, factor)
    capped = step > np.where(want < NO_STEP, want * factor, NO_STEP)
    assert capped.sum() > n // 10
    np.testing.assert_array_equal(pruned[capped], want[capped])
