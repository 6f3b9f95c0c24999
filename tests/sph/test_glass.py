"""The glass maker: uniform density without a lattice, deterministic, h converges on it."""
import numpy as np

from gadgetpy.ic.glass import density_scatter, glass_positions


def test_glass_relaxes_a_random_set_to_uniform_density():
    """Random 4096 points: SPH density scatter 32% (64 neighbours); the glass after 60
    iterations 0.67% (measured). Bound 1%: a factor 30 below the random set; a lattice gives
    ~0 but is anisotropic. The same bits twice (deterministic), h converged for every particle
    (compute_densities raises otherwise) at DesNumNgb 64 +- 0.01, in a stretched box too (which
    relaxes more slowly: 1.29% after 60 iterations, 0.73% after the default 100, measured;
    a cube of the same volume 0.64% / 0.40%)."""
    box = np.ones(3)
    pos = glass_positions(4096, box, iterations=60, seed=3)
    random = np.random.default_rng(3).uniform(0, 1, (4096, 3))
    s_glass, out = density_scatter(pos, box)
    s_random, _ = density_scatter(random, box)
    assert s_random > 0.25 and s_glass < 0.01
    assert np.array_equal(pos, glass_positions(4096, box, iterations=60, seed=3))
    assert np.all((pos >= 0) & (pos < 1))
    stretched = np.array([1.0, 0.5, 0.5])
    pos2 = glass_positions(2048, stretched, iterations=100, seed=4)
    assert np.all((pos2 >= 0) & (pos2 < stretched))
    assert density_scatter(pos2, stretched)[0] < 0.01
