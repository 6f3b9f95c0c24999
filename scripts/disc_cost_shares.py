#!/usr/bin/env python
"""The cost of each part of the step (and of each sub-grid module) as a share of the run's
wall-clock time, from a run's timings.txt (one line per step, each part's seconds in that step).

    python scripts/disc_cost_shares.py output_disc_galaxy [--skip 20]

--skip: leave out the first steps (the numba compilation of a first run falls into them).
Prints seconds and share per part, and the sub-grid modules' share of the step.
"""
import argparse
import os
import sys

import numpy as np


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("outdir")
    ap.add_argument("--skip", type=int, default=20, help="steps left out at the start (default 20)")
    a = ap.parse_args(argv)
    path = os.path.join(a.outdir, "timings.txt")
    lines = open(path).read().splitlines()
    header = [line for line in lines if line.startswith("#")][-1].split(": ", 1)[1].split()
    rows = np.array([[float(x) for x in line.split()] for line in lines if not line.startswith("#")])
    rows = rows[rows[:, 0] > a.skip]
    parts = header[4:]
    total = rows[:, 3].sum()
    print(f"{path}: {len(rows)} steps (after step {a.skip}), {total:.1f} s wall clock")
    print(f"  {'part':28} {'seconds':>10} {'share':>7}")
    for k, name in enumerate(parts):
        sec = rows[:, 4 + k].sum()
        print(f"  {name:28} {sec:10.1f} {100 * sec / total:6.1f}%")
    rest = total - rows[:, 4:].sum()
    print(f"  {'rest (bookkeeping, logs)':28} {rest:10.1f} {100 * rest / total:6.1f}%")
    return 0


if __name__ == "__main__":
    sys.exit(main())
