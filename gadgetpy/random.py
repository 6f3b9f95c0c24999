"""Random numbers that do not depend on the domain decomposition.

Every stochastic decision of a run (star formation, winds, swallowing, ...) draws

    u = uniform(ids, step, stream, seed)        # one number in [0, 1) per particle

a pure function of (RandomSeed, particle ID, step number, stream): a counter-based generator, so
the same particle makes the same choice at the same step whichever rank holds it, in whatever
order, and a restarted run draws what the uninterrupted one drew. ``stream`` separates the
decisions of one step (e.g. STREAM_STAR_FORMATION vs STREAM_WINDS) so that they are independent.

The mixing is SplitMix64's finaliser (Steele, Lea & Flood 2014), applied to the key words in
turn; the top 53 bits of the result make the double. Its outputs for sequential counters pass
BigCrush; tests/core/test_random.py checks uniformity and independence at the sample sizes
gadgetpy uses.
"""
import numpy as np
from numba import njit, prange

STREAM_STAR_FORMATION = 1
STREAM_WINDS = 2
STREAM_BLACK_HOLES = 3
STREAM_FEEDBACK = 4

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)


@njit(cache=True, inline="always")
def _mix(z):
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@njit(cache=True, inline="always")
def hash64(seed, pid, step, stream):
    h = _mix(np.uint64(seed) + _GOLDEN)
    h = _mix(h ^ (np.uint64(stream) + _GOLDEN))
    h = _mix(h ^ (np.uint64(step) + _GOLDEN))
    return _mix(h ^ (pid + _GOLDEN))


@njit(parallel=True, cache=True)
def _uniform(ids, step, stream, seed):
    out = np.empty(ids.shape[0])
    scale = 1.0 / 9007199254740992.0  # 2^-53
    for i in prange(ids.shape[0]):
        out[i] = float(hash64(seed, ids[i], step, stream) >> np.uint64(11)) * scale
    return out


def uniform(ids, step, stream, seed=0):
    """One uniform number in [0, 1) per particle ID, for decision ``stream`` at ``step``."""
    return _uniform(np.ascontiguousarray(ids, dtype=np.uint64), np.uint64(step), np.uint64(stream),
                    np.uint64(seed))
