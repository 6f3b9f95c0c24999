"""GADGET's integer timeline.

Time is an integer ``ti`` in [0, TIMEBASE]: the run's span [TimeBegin, TimeMax] (or
[ln a_begin, ln a_max] in comoving runs) is cut into TIMEBASE = 2^TIMEBINS ticks, and every
timestep is a power of two of ticks. Sums of steps are then exact, timestep bins nest, and a run
resumed from a restart file meets the same times to the bit.
"""
import math

import numpy as np

from gadgetpy.errors import ParameterError

TIMEBINS = 29  # as GADGET-4
TIMEBASE = 1 << TIMEBINS


class Timeline:
    def __init__(self, time_begin, time_max, comoving=False):
        self.comoving = comoving
        self.time_begin = float(time_begin)
        self.time_max = float(time_max)
        if comoving:
            self.interval = (math.log(time_max) - math.log(time_begin)) / TIMEBASE
        else:
            self.interval = (time_max - time_begin) / TIMEBASE

    def time(self, ti):
        """Code time (scale factor in comoving runs) at integer time ti."""
        if self.comoving:
            return self.time_begin * math.exp(ti * self.interval)
        return self.time_begin + ti * self.interval

    def ti_of(self, time):
        """Integer time nearest to ``time`` (outputs land on the timeline)."""
        if self.comoving:
            x = (math.log(time) - math.log(self.time_begin)) / self.interval
        else:
            x = (time - self.time_begin) / self.interval
        return int(round(x))

    def step_ticks(self, max_size):
        """Largest power-of-two number of ticks not longer than ``max_size`` (code time, or
        d ln a in comoving runs), as GADGET rounds the timestep."""
        ticks = int(max_size / self.interval) if max_size > 0 else TIMEBASE
        if ticks <= 0:
            raise ParameterError(f"MaxSizeTimestep = {max_size} is below the timeline resolution "
                                 f"{self.interval:.3g} (TimeMax - TimeBegin over 2^{TIMEBINS})")
        ticks = min(ticks, TIMEBASE)
        return 1 << (ticks.bit_length() - 1)

    def dt(self, ti0, ti1):
        """Code-time length of [ti0, ti1] (non-comoving runs)."""
        return self.time(ti1) - self.time(ti0)


def output_ticks(timeline, params, source):
    """Sorted integer times of the snapshots, from TimeOfFirstSnapshot/TimeBetSnapshot or from
    OutputListFilename, restricted to [TimeBegin, TimeMax], and always one at TimeMax."""
    begin, end = timeline.time_begin, timeline.time_max

    def inside(t):  # [begin, end] up to round-off of the output times
        if timeline.comoving:
            return begin * (1 - 1e-12) <= t <= end * (1 + 1e-12)
        tol = 1e-12 * abs(end - begin)
        return begin - tol <= t <= end + tol

    times = []
    if params["OutputListOn"]:
        name = params["OutputListFilename"]
        try:
            with open(name) as f:
                lines = f.readlines()
        except OSError as err:
            raise ParameterError(f"{source}: OutputListFilename {name!r} cannot be read ({err.strerror})") from None
        for number, line in enumerate(lines, 1):
            text = line.split("#", 1)[0].split("%", 1)[0].strip()
            if text:
                try:
                    times.append(float(text.split()[0]))
                except ValueError:
                    raise ParameterError(f"{name}:{number}: output time {text!r} is not a number") from None
    else:
        first, between = params["TimeOfFirstSnapshot"], params["TimeBetSnapshot"]
        if between > 0:
            if timeline.comoving and between <= 1.0:
                raise ParameterError(f"{source}: TimeBetSnapshot = {between}: in comoving runs it is the factor "
                                     "between output scale factors and must be > 1")
            for k in range(1_000_001):
                t = first * between**k if timeline.comoving else first + k * between
                if t > end and not inside(t):
                    break
                times.append(t)
            else:
                raise ParameterError(f"{source}: TimeBetSnapshot = {between} asks for more than a million snapshots")
    ticks = {min(max(timeline.ti_of(t), 0), TIMEBASE) for t in times if inside(t)}
    # a snapshot at TimeMax when none falls there (GADGET-2 and GADGET-4 write one at the end)
    ticks.add(TIMEBASE)
    return np.array(sorted(ticks), dtype=np.int64)
