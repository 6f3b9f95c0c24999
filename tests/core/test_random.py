"""The decomposition-independent random numbers (gadgetpy.random)."""
import numpy as np
from scipy import stats

from gadgetpy.random import STREAM_STAR_FORMATION, STREAM_WINDS, uniform

N = 200_000


def test_same_particle_same_number_whatever_the_order_or_split():
    ids = np.arange(1, N + 1, dtype=np.uint64)
    u = uniform(ids, 17, STREAM_STAR_FORMATION, seed=42)
    perm = np.random.default_rng(0).permutation(N)
    assert np.array_equal(uniform(ids[perm], 17, STREAM_STAR_FORMATION, seed=42), u[perm])
    # two "ranks" holding halves draw what one rank draws
    halves = np.concatenate([uniform(ids[: N // 2], 17, 1, 42), uniform(ids[N // 2:], 17, 1, 42)])
    assert np.array_equal(halves, u)
    assert np.all((u >= 0.0) & (u < 1.0))


def test_uniform_and_independent():
    ids = np.arange(1, N + 1, dtype=np.uint64)
    u = uniform(ids, 3, STREAM_STAR_FORMATION, seed=1)
    # Kolmogorov-Smirnov against U(0, 1): a correct generator fails at the 0.1% level once in 1000
    # seeds; this seed is fixed, so the test is deterministic
    assert stats.kstest(u, "uniform").pvalue > 1e-3
    # different steps, streams and seeds are uncorrelated: |r| of independent samples is
    # ~ N(0, 1/N); 5 sigma = 5 / sqrt(N) = 0.011
    others = (uniform(ids, 4, STREAM_STAR_FORMATION, 1), uniform(ids, 3, STREAM_WINDS, 1),
              uniform(ids, 3, STREAM_STAR_FORMATION, 2), uniform(ids + np.uint64(1), 3, STREAM_STAR_FORMATION, 1))
    for v in others:
        assert abs(np.corrcoef(u, v)[0, 1]) < 5 / np.sqrt(N)
    # neighbouring IDs are not correlated either (lag-1 serial correlation)
    assert abs(np.corrcoef(u[:-1], u[1:])[0, 1]) < 5 / np.sqrt(N)
    # the mean of 2e5 uniforms is 1/2 +- 0.00065 (1 sigma = 1/sqrt(12 N)); 5 sigma
    assert abs(u.mean() - 0.5) < 5 / np.sqrt(12 * N)
