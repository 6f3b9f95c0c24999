"""TreePM benchmark: force error against the direct Ewald sum (2000 random targets) and cost per
particle, for uniform and clustered periodic boxes, PMGRID = N^(1/3) and 2 N^(1/3), ASMTH 1.25,
RCUT 4.5, relative criterion ErrTolForceAcc 0.005 (the cosmological default), and tree + Ewald
in the same run for the ratio. Times: whole accelerations() call (tree build, geometric first
pass, relative pass, mesh), median of repeats, compile excluded (a warm-up call first); wall
and CPU time of the process (on a shared machine the CPU time is the fairer measure; with
NUMBA_NUM_THREADS=1 it is the one thread's time).

    python scripts/bench_treepm.py [--sizes 32 64] [--repeats 3] [--ewald-max 32]
    PYTHONPATH=/path/to/other/checkout python scripts/bench_treepm.py ...   (before/after)
"""
import argparse
import time

import numpy as np

from gadgetpy.gravity import accelerations, direct_accelerations


def uniform(n, rng):
    return rng.random((n, 3))


def clustered(n, rng):
    """Half the particles in 64 Gaussian clumps (width 0.01-0.04 L), half uniform."""
    nc = n // 2
    centres = rng.random((64, 3))
    widths = rng.uniform(0.01, 0.04, 64)
    k = rng.integers(0, 64, nc)
    clump = centres[k] + rng.normal(size=(nc, 3)) * widths[k, None]
    return np.mod(np.concatenate([clump, rng.random((n - nc, 3))]), 1.0)


def timed(fn, repeats):
    fn()
    ts = []
    cs = []
    for _ in range(repeats):
        t = time.perf_counter()
        c = time.process_time()
        out = fn()
        ts.append(time.perf_counter() - t)
        cs.append(time.process_time() - c)
    return float(np.median(ts)), float(np.median(cs)), out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="+", default=[32, 64])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--ewald-max", type=int, default=32, help="largest N^(1/3) also run with tree+Ewald")
    args = ap.parse_args()
    rng = np.random.default_rng(1)
    print("| N | scene | method | wall [s] | CPU [s] | CPU us/particle | median err | p99 err |")
    print("|---|---|---|---|---|---|---|---|")
    for s in args.sizes:
        n = s**3
        for name, maker in (("uniform", uniform), ("clustered", clustered)):
            pos = maker(n, rng)
            m = np.full(n, 1.0 / n)
            eps = 1.0 / s / 40
            tg = rng.choice(n, 2000, replace=False)
            ref = direct_accelerations(pos, m, eps, boxsize=1.0, targets=tg)
            runs = [(f"TreePM PMGRID {g}", dict(pmgrid=g)) for g in (s, 2 * s)]
            if s <= args.ewald_max:
                runs.append(("tree+Ewald", {}))
            for label, kw in runs:
                dt, ct, a = timed(lambda: accelerations(pos, m, eps, boxsize=1.0, errtol=0.005, **kw),
                              args.repeats)
                rel = np.linalg.norm(a[tg] - ref, axis=1) / np.linalg.norm(ref, axis=1)
                print(f"| {s}^3 | {name} | {label} | {dt:.3f} | {ct:.3f} | {1e6 * ct / n:.1f} | "
                      f"{np.median(rel):.2e} | {np.percentile(rel, 99):.2e} |", flush=True)


if __name__ == "__main__":
    main()
