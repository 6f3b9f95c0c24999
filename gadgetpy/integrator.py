"""Time integration: kick and drift factors on the integer timeline, and timestep bins.

Every particle has a step of ``ti_step`` ticks (a power of two, at most the MaxSizeTimestep
bin) that began at ``ti_begin``; it is active when ``ti_begin + ti_step`` is the current time.
Steps nest: a particle may only move to a longer step at a time that the longer step divides,
as in GADGET. Kick-drift-kick leapfrog: active particles get the second half kick of the step
that ends and the first half kick of the next; everybody is drifted to every sync point.

Non-comoving runs: drift and kick factors are the time intervals. Comoving runs (time variable
ln a): drift = int dt / a^2, gravity kick = int dt / a and hydro kick = int dt / a^(3 (gamma - 1))
(gadgetpy.cosmology); timestep limits that modules give in physical time are turned into
d ln a = H(a) dt.
"""
import math

import numpy as np

from gadgetpy.cosmology import Cosmology


class Integrator:
    def __init__(self, timeline, max_step_ticks, cosmology=None):
        self.timeline = timeline
        self.max_step_ticks = int(max_step_ticks)
        self.cosmology = cosmology
        self.comoving = timeline.comoving
        self._cache = {}

    @classmethod
    def from_params(cls, timeline, params, units):
        max_ticks = timeline.step_ticks(params["MaxSizeTimestep"])
        cosmology = Cosmology.from_params(params, units) if timeline.comoving else None
        return cls(timeline, max_ticks, cosmology)

    # ------------------------------------------------------------------- factors
    def _factor(self, kind, ti0, ti1, gamma=None):
        if not self.comoving:
            return (ti1 - ti0) * self.timeline.interval
        key = (kind, gamma, ti0, ti1)
        value = self._cache.get(key)
        if value is None:
            a0, a1 = self.timeline.time(ti0), self.timeline.time(ti1)
            c = self.cosmology
            if kind == "hydrokick":
                value = c.hydrokick_factor(a0, a1, gamma)
            else:
                value = {"drift": c.drift_factor, "kick": c.gravkick_factor, "time": c.cosmic_time}[kind](a0, a1)
            if len(self._cache) > 100_000:
                self._cache.clear()
            self._cache[key] = value
        return value

    def drift_factor(self, ti0, ti1):
        """Multiplies the velocity variable in a drift from ti0 to ti1."""
        return self._factor("drift", ti0, ti1)

    def kick_factor(self, ti0, ti1):
        """Multiplies the acceleration in a kick from ti0 to ti1 (signed: ti1 < ti0 kicks back)."""
        return self._factor("kick", ti0, ti1)

    def hydrokick_factor(self, ti0, ti1, gamma):
        """Multiplies the comoving hydrodynamical acceleration (the SPH force of comoving
        positions, densities and pressures P = A rho_comoving^gamma) in a kick from ti0 to ti1:
        int dt / a^(3 (gamma - 1)) (GADGET-2's get_hydrokick_factor); the time interval in
        non-comoving runs."""
        return self._factor("hydrokick", ti0, ti1, float(gamma))

    def time_interval(self, ti0, ti1):
        """Physical (cosmic) time from ti0 to ti1."""
        return self._factor("time", ti0, ti1)

    def per_particle(self, kind, ti0, ti1, gamma=None):
        """Factors for arrays of start and end ticks (computed once per distinct pair); kind is
        "drift", "kick", "time" or "hydrokick" (which needs gamma)."""
        ti0 = np.asarray(ti0, dtype=np.int64)
        ti1 = np.asarray(ti1, dtype=np.int64)
        if kind == "hydrokick":
            gamma = float(gamma)
        if len(ti0) and ti0.min() == ti0.max() and ti1.min() == ti1.max():  # one bin: the common case
            return np.full(len(ti0), self._factor(kind, int(ti0[0]), int(ti1[0]), gamma))
        # a distinct pair of ticks is one integer: ticks are below 2^30, so ti0 * 2^31 + ti1 < 2^62
        pairs = ti0 * (1 << 31) + ti1
        if len(pairs) == 0:
            return np.zeros(0)
        out = np.empty(len(pairs))
        left = np.ones(len(pairs), dtype=np.bool_)
        for _ in range(8):  # a few distinct pairs (the usual case): one pass over the arrays each, no sort
            i = int(np.argmax(left))
            same = pairs == pairs[i]
            out[same] = self._factor(kind, int(ti0[i]), int(ti1[i]), gamma)
            left &= ~same
            if not left.any():
                return out
        keys, inverse = np.unique(pairs, return_inverse=True)
        values = np.array([self._factor(kind, int(k >> 31), int(k & ((1 << 31) - 1)), gamma) for k in keys],
                          dtype=np.float64)
        return values[inverse]

    def ticks_after(self, ti0, dt):
        """End ticks ti1 of intervals that begin at ``ti0`` (int array) and last the physical time
        ``dt`` (signed array; dt = time_interval(ti0, ti1) as the core hands it to Module.kick and
        Module.drift). Comoving runs: Newton's method on ln a with d t / d ln a = 1 / H(a), then the
        nearest tick: an interval of the timeline spans >= 1 tick = (ln a_max - ln a_begin) / 2^29,
        and the iteration is exact to ~1e-15 in ln a, so the rounding recovers the ticks exactly."""
        ti0 = np.asarray(ti0, dtype=np.int64)
        dt = np.asarray(dt, dtype=np.float64)
        interval = self.timeline.interval
        if not self.comoving:
            return ti0 + np.rint(dt / interval).astype(np.int64)
        keys, inverse = np.unique(np.stack([ti0.astype(np.float64), dt]), axis=1, return_inverse=True)
        c = self.cosmology
        ends = np.empty(keys.shape[1], dtype=np.int64)
        for k in range(keys.shape[1]):
            t0, d = int(keys[0, k]), float(keys[1, k])
            a0 = self.timeline.time(t0)
            x0 = math.log(a0)
            x = x0 + float(c.H(a0)) * d
            for _ in range(50 if d != 0.0 else 0):
                a1 = math.exp(x)
                step = (c.cosmic_time(a0, a1) - d) * float(c.H(a1))
                x -= step
                if abs(step) < 1e-3 * interval:
                    break
            ends[k] = t0 + int(round((x - x0) / interval))
        return ends[inverse.ravel()].reshape(ti0.shape)

    # ------------------------------------------------------------------- bins
    def ticks_for(self, dt, ti_now, a=1.0):
        """Power-of-two step in ticks for each particle's largest allowed physical step ``dt``,
        at most the MaxSizeTimestep bin (0 where the step is below one tick)."""
        dt = np.asarray(dt, dtype=np.float64)
        if self.comoving:
            dt = dt * float(self.cosmology.H(a))  # d ln a
        with np.errstate(divide="ignore", invalid="ignore"):
            ticks = np.floor(np.minimum(dt / self.timeline.interval, float(self.max_step_ticks)))
        ticks = np.where(np.isfinite(ticks), ticks, float(self.max_step_ticks)).astype(np.int64)
        ticks = np.maximum(ticks, 0)
        # round down to a power of two: 2^floor(log2(ticks))
        powers = np.zeros_like(ticks)
        positive = ticks > 0
        powers[positive] = np.left_shift(1, np.floor(np.log2(ticks[positive])).astype(np.int64))
        # log2 rounding can overshoot for huge values near powers of two; fix exactly
        too_big = powers > ticks
        powers[too_big] >>= 1
        return powers

    @staticmethod
    def align(ticks, ti_now):
        """Largest step not above ``ticks`` that the current time is a multiple of, so that steps
        nest as GADGET's do (a particle moves to a longer step only where that step begins)."""
        ticks = ticks.copy()
        while True:
            bad = (ticks > 1) & (ti_now % np.maximum(ticks, 1) != 0)
            if not bad.any():
                return ticks
            ticks[bad] >>= 1


def bin_of(ticks):
    """Timestep bin (log2 of the step in ticks) for reporting."""
    return np.where(ticks > 0, np.floor(np.log2(np.maximum(ticks, 1))).astype(np.int64), -1)


def hms(seconds):
    if not math.isfinite(seconds):
        return "--:--:--"
    s = int(seconds)
    return f"{s // 3600:02d}:{s % 3600 // 60:02d}:{s % 60:02d}"


class Interval:
    """An interval of the integer timeline, the same object for the core's kicks and drifts and
    for the modules: ``ti0``, ``ti1`` (ticks: int64 arrays aligned with a set of particles, or
    ints for one interval of everybody, e.g. a drift), and its factors, computed on first use:

        dt            physical (cosmic) time        kick     gravity kick factor (int dt / a)
        drift         drift factor (int dt / a^2)   hydrokick(gamma)   int dt / a^(3 (gamma - 1))

    In non-comoving runs every factor is the time interval."""

    def __init__(self, integrator, ti0, ti1):
        self.integrator = integrator
        self.scalar = np.ndim(ti0) == 0 and np.ndim(ti1) == 0
        if self.scalar:
            self.ti0, self.ti1 = int(ti0), int(ti1)
        else:
            self.ti0 = np.asarray(ti0, dtype=np.int64)
            self.ti1 = np.broadcast_to(np.asarray(ti1, dtype=np.int64), self.ti0.shape)
        self._cache = {}

    def __len__(self):
        return 1 if self.scalar else len(self.ti0)

    def _get(self, kind, gamma=None):
        key = (kind, gamma)
        value = self._cache.get(key)
        if value is None:
            integ = self.integrator
            if self.scalar:
                value = integ._factor(kind, self.ti0, self.ti1, gamma)
            else:
                value = integ.per_particle(kind, self.ti0, self.ti1, gamma)
            self._cache[key] = value
        return value

    @property
    def dt(self):
        return self._get("kick" if not self.integrator.comoving else "time")

    @property
    def kick(self):
        return self._get("kick")

    @property
    def drift(self):
        return self._get("drift")

    def hydrokick(self, gamma):
        return self._get("hydrokick", float(gamma))

    def subset(self, sel):
        """The interval of some of the particles (sel: indices or a mask into this one's)."""
        if self.scalar:
            return self
        out = Interval(self.integrator, self.ti0[sel], self.ti1[sel])
        for key, value in self._cache.items():
            out._cache[key] = value[sel]
        return out


class ActiveSet:
    """The active particles of a step (indices into all particles, increasing), with per-type
    views, kept by the core and rebuilt after every change of the particle set."""

    def __init__(self, particles, index):
        self.index = np.asarray(index, dtype=np.int64)
        self.offsets = particles.offsets.copy()
        self.all = len(self.index) == particles.n
        self._bounds = np.searchsorted(self.index, self.offsets)
        self._n_total = particles.n

    def __len__(self):
        return len(self.index)

    def range_of(self, ptype):
        """The positions in ``index`` of the active particles of type ``ptype`` (a slice)."""
        return slice(int(self._bounds[ptype]), int(self._bounds[ptype + 1]))

    def of_type(self, ptype):
        """Type-relative indices of the active particles of type ``ptype``."""
        return self.index[self.range_of(ptype)] - self.offsets[ptype]

    def mask_of_type(self, ptype):
        """Boolean mask over the particles of type ``ptype``: active or not."""
        mask = np.zeros(int(self.offsets[ptype + 1] - self.offsets[ptype]), dtype=np.bool_)
        mask[self.of_type(ptype)] = True
        return mask

    def mask(self):
        mask = np.zeros(self._n_total, dtype=np.bool_)
        mask[self.index] = True
        return mask
