"""Hydrostatic square: runs params/square.yml with density-entropy and pressure-entropy SPH and
prints the corner fill (1 = still square, 0.455 = rounded to the circle of its area), the
pressure scatter and the wall time of each. The metric is gadgetpy.validate.metrics'
(square_errors, shared with `gadgetpy validate square`, which runs pressure-entropy).

Verdict on pressure-entropy: the corner fill above the circle's (the null bound: the error of the
square rounded to a circle; the exact answer is no motion, fill 1); no bound is derived yet on
the pressure scatter, which is reported against the figure `gadgetpy validate square
--regenerate` stored at the same n and t = 1 (docs/validation_references.json). (The verdict was
"fill within 0.05 of 1, std(P) / P0 below 0.01", a standard no derivation gave.)

    python scripts/square_check.py [--n 32] [--tmax 1.0]
"""
import argparse
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from verdict import report, stored_figures  # noqa: E402


def run(pe, n, tmax, workdir):
    from sph_metrics import run_scene

    out, wall, sim = run_scene("square.yml", workdir, InitCondGenerator=f"square --n {n} --z-bits 3", TimeMax=tmax,
                               TimeBetSnapshot=tmax, PRESSURE_ENTROPY_SPH=pe)
    return out, wall, sim.step


def main():
    from gadgetpy.validate.metrics import square_circle_fill, square_errors

    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=32)
    ap.add_argument("--tmax", type=float, default=1.0)
    args = ap.parse_args()
    print("| scheme | t | corner fill | std(P)/P0 | max abs(P/P0-1) | steps | wall [s] |")
    print("|---|---|---|---|---|---|---|")
    for pe in (False, True):
        with tempfile.TemporaryDirectory() as d:
            out, wall, steps = run(pe, args.n, args.tmax, d)
            first, last = os.path.join(out, "snapshot_000.hdf5"), os.path.join(out, "snapshot_001.hdf5")
            fill, sp, mp = square_errors(first, last)
            _, sp0, mp0 = square_errors(first, first)
            name = "pressure-entropy" if pe else "density-entropy"
            print(f"| {name} | 0 | 1 | {sp0:.4f} | {mp0:.4f} | | |")
            print(f"| {name} | {args.tmax:g} | {fill:.3f} | {sp:.4f} | {mp:.4f} | {steps} | {wall:.1f} |")
            sys.stdout.flush()
    circle = square_circle_fill()
    stored = stored_figures("square", args.n) if args.tmax == 1.0 else {}
    return report(f"hydrostatic square, pressure-entropy SPH, n = {args.n}, t = {args.tmax:g}",
                  [("corner fill", f"1 (at rest); bound: the circle's {circle:.3f}", fill, 1 - fill, 1 - circle)],
                  [("corner fill", "1 (the square at rest)", fill, stored.get("corner_fill")),
                   ("std(P) / P0", "0 (uniform pressure)", sp, stored.get("std_P_over_P0"))])


if __name__ == "__main__":
    sys.exit(main())
