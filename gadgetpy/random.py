"""Random numbers that do not depend on the domain decomposition.

Every stochastic decision of a run (star formation, winds, swallowing, ...) draws

    u = uniform(seed, ti, stream, ids[, ids2])     # one number in [0, 1) per particle (or pair)

a pure function of (RandomSeed, integer time ti, stream, particle ID, and for pair decisions a
second ID): a counter-based generator, so the same particle makes the same choice at the same
time whichever rank holds it, in whatever order, and a restarted run draws what the
uninterrupted one drew. A stream separates the decisions of one step (star formation, winds,
...); modules register theirs by name (``register_stream``), which gives a fixed number (the
CRC-32 of the name), so a stream's numbers do not depend on which other modules are on.

The mixing is SplitMix64's finaliser (Steele, Lea & Flood 2014), applied to the key words in
turn; the top 53 bits of the result make the double. Its outputs for sequential counters pass
BigCrush; tests/core/test_random.py checks uniformity and independence at the sample sizes
gadgetpy uses, and pins reference values.
"""
import zlib

import numpy as np
from numba import njit

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_STREAMS = {}


def register_stream(name):
    """The stream number of ``name`` (the same in every run and gadgetpy version)."""
    number = zlib.crc32(name.encode()) & 0xFFFFFFFF
    other = _STREAMS.get(number)
    if other is not None and other != name:
        raise RuntimeError(f"random streams {name!r} and {other!r} have the same number")
    _STREAMS[number] = name
    return number


@njit(cache=True, inline="always")
def _mix(z):
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@njit(cache=True, inline="always")
def hash64(seed, ti, stream, pid, pid2):
    h = _mix(np.uint64(seed) + _GOLDEN)
    h = _mix(h ^ (np.uint64(stream) + _GOLDEN))
    h = _mix(h ^ (np.uint64(ti) + _GOLDEN))
    h = _mix(h ^ (pid + _GOLDEN))
    return _mix(h ^ (pid2 + _GOLDEN))


# serial: a hash per particle is cheaper than starting numba's thread pool for it (that start cost
# ~57 ms a call on the loaded 2-core machine, a third of the black-hole module's time)
@njit(cache=True)
def _uniform(seed, ti, stream, ids, ids2):
    out = np.empty(ids.shape[0])
    scale = 1.0 / 9007199254740992.0  # 2^-53
    for i in range(ids.shape[0]):
        out[i] = float(hash64(seed, ti, stream, ids[i], ids2[i]) >> np.uint64(11)) * scale
    return out


def uniform(seed, ti, stream, ids, ids2=None):
    """One uniform number in [0, 1) per particle ID (per pair with ``ids2``), for decision
    ``stream`` at integer time ``ti``."""
    ids = np.ascontiguousarray(ids, dtype=np.uint64)
    ids2 = np.zeros_like(ids) if ids2 is None else np.ascontiguousarray(ids2, dtype=np.uint64)
    if ids2.shape != ids.shape:
        raise ValueError("uniform: ids and ids2 must have the same length")
    return _uniform(np.uint64(seed), np.uint64(ti), np.uint64(stream), ids, ids2)
