"""Glass maker: SPH density scatter (64-neighbour cubic spline) and wall time against the
number of relaxation iterations; a random set and a lattice for comparison.

    python scripts/glass_check.py [--n 16] [--iterations 0 30 60 100 200]
"""
import argparse
import time

import numpy as np


def main():
    from gadgetpy.ic.glass import density_scatter, glass_positions
    from gadgetpy.ic.lattice import lattice_positions

    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=16, help="n^3 particles (default 16)")
    ap.add_argument("--iterations", type=int, nargs="+", default=[0, 30, 60, 100, 200])
    args = ap.parse_args()
    box = np.ones(3)
    npart = args.n**3
    glass_positions(64, box, iterations=1)  # compile outside the timings
    print(f"{npart} particles, unit periodic box")
    print("| set | iterations | std(rho)/mean | wall [s] | us/particle/iteration |")
    print("|---|---|---|---|---|")
    print(f"| lattice | - | {density_scatter(lattice_positions(args.n, 1.0), box)[0]:.2e} | | |")
    for it in args.iterations:
        t0 = time.perf_counter()
        pos = glass_positions(npart, box, iterations=it)
        wall = time.perf_counter() - t0
        per = 1e6 * wall / (npart * it) if it else float("nan")
        print(f"| {'random' if it == 0 else 'glass'} | {it} | {density_scatter(pos, box)[0]:.2e} | {wall:.2f} | "
              f"{per:.2f} |", flush=True)


if __name__ == "__main__":
    main()
