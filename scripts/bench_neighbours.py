"""Cost of the neighbour service's search and of the FOF finder, before against after, in one
sitting: each code tree given (a checkout of the old commit and the new one) runs in its own
process (one numba thread), the trees alternating; a first call in each process compiles.

Scenes (seeded, the same for every tree):
- search: 10^5 gas particles (a uniform periodic box of side 1 with a clustered half: Plummer
  clumps) and 10^4 star targets drawn from the gas positions, each with the radius that holds
  about 64 gas neighbours where it sits (h of the local density), as a feedback or black-hole
  loop would ask; ``NeighbourService.search(targets, h, fields=("mass",))`` on one rank.
- fof: ``analysis.fof.group_catalogue`` of 10^5 type-1 particles (the same clustered box),
  b = 0.2.

Prints, per scene and tree: the median wall-clock and CPU seconds of one call (over --repeats
calls in each of --rounds processes), and with --perf the user-space instructions of one call
(``perf stat -e instructions:u`` of a process making repeats + 1 calls less one making 1 call,
over the repeats: the setup, the compile and the first call cancel). And a digest of each
tree's answer (the pairs' targets, sources, distances; the group catalogue), which must agree.

    python scripts/bench_neighbours.py --trees /path/to/old /path/to/new [--repeats 5] [--rounds 3] [--perf]
"""
import argparse
import hashlib
import os
import re
import subprocess
import sys
import time

import numpy as np


def scene(seed=1, n=100_000, nt=10_000):
    rng = np.random.default_rng(seed)
    half = n // 2
    clumps = rng.uniform(0, 1, (20, 3))
    r = 0.03 / np.sqrt(rng.uniform(0.02, 1, half) ** (-2.0 / 3.0) - 1.0)  # Plummer radii, truncated
    v = rng.normal(size=(half, 3))
    clumped = clumps[rng.integers(0, 20, half)] + np.minimum(r, 0.3)[:, None] * v / np.linalg.norm(v, axis=1)[:, None]
    pos = np.mod(np.concatenate((rng.uniform(0, 1, (n - half, 3)), clumped)), 1.0)
    targets = pos[rng.choice(n, nt, replace=False)] + rng.normal(0, 1e-3, (nt, 3))
    return np.mod(pos, 1.0), np.mod(targets, 1.0), rng


def worker(what, calls):
    import types

    from gadgetpy.parallel.comm import SerialComm
    from gadgetpy.particles import Particles

    pos, tpos, rng = scene()
    n, nt = len(pos), len(tpos)
    if what == "search":
        from gadgetpy.neighbours import NeighbourService

        p = Particles([n, 0, 0, 0, nt, 0])
        p.pos[:n], p.pos[n:] = pos, tpos
        p.ids[:] = rng.permutation(np.arange(1, p.n + 1)).astype(np.uint64)
        p.mass[:] = 1.0 / n
        sim = types.SimpleNamespace(particles=p, comm=SerialComm(), boxsize=np.ones(3), domain=None)
        # h: the distance of the 64th nearest gas particle (a kernel holding ~64 neighbours)
        from scipy.spatial import cKDTree

        d, _ = cKDTree(pos, boxsize=1.0).query(tpos, k=64)
        h = d[:, -1] * 1.0001
        service = NeighbourService(sim)
        call = lambda: service.search(np.arange(n, n + nt), h, source_type=0, fields=("mass",))  # noqa: E731
        digest = lambda nb: hashlib.sha1(nb.offsets.tobytes() + nb.source.tobytes() + nb.r.tobytes()  # noqa: E731
                                         + nb.dx.tobytes()).hexdigest()[:12] + f" pairs {len(nb.source)}"
    else:
        from gadgetpy.analysis.fof import GROUP_DATASETS, group_catalogue
        from gadgetpy.io.snapdata import SnapshotData

        data = SnapshotData(header={"BoxSize": 1.0, "Time": 1.0, "Redshift": 0.0},
                            particles={1: {"Coordinates": pos, "Velocities": np.zeros((n, 3)),
                                           "ParticleIDs": np.arange(1, n + 1, dtype=np.uint64),
                                           "Masses": np.ones(n)}}, parameters={})
        call = lambda: group_catalogue(data, b=0.2, min_len=20)  # noqa: E731
        digest = lambda cat: hashlib.sha1(b"".join(np.asarray(cat[k]).tobytes() for k in  # noqa: E731
                                                   list(GROUP_DATASETS) + ["IDs"])).hexdigest()[:12] + \
            f" groups {len(cat['GroupLen'])}"
    out = call()  # compile
    wall, cpu = [], []
    for _ in range(calls - 1):
        t0, c0 = time.perf_counter(), time.process_time()
        out = call()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    print(f"RESULT {np.median(wall) if wall else 0:.6f} {np.median(cpu) if cpu else 0:.6f} {digest(out)}", flush=True)


def run(tree, what, calls, perf):
    env = dict(os.environ, PYTHONPATH=tree, NUMBA_NUM_THREADS="1")
    cmd = [sys.executable, os.path.abspath(__file__), "--worker", what, str(calls)]
    if perf:
        cmd = ["perf", "stat", "-x", ",", "-e", "instructions:u"] + cmd
    done = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(done.stderr)
    line = [x for x in done.stdout.splitlines() if x.startswith("RESULT")][-1].split(maxsplit=3)
    instr = None
    if perf:
        instr = int(re.search(r"^(\d+),", done.stderr, re.M).group(1))
    return float(line[1]), float(line[2]), line[3], instr


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trees", nargs="+")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--scenes", nargs="+", default=["search", "fof"])
    ap.add_argument("--perf", action="store_true")
    ap.add_argument("--worker", nargs=2)
    args = ap.parse_args()
    if args.worker:
        return worker(args.worker[0], int(args.worker[1]))
    print(f"load average {os.getloadavg()[0]:.1f} at the start")
    for what in args.scenes:
        res = {t: {"wall": [], "cpu": [], "instr": []} for t in args.trees}
        digests = {}
        for _ in range(args.rounds):
            for t in args.trees:
                w, c, d, i_many = run(t, what, args.repeats + 1, args.perf)
                res[t]["wall"].append(w)
                res[t]["cpu"].append(c)
                digests[t] = d
                if args.perf:
                    _, _, _, i_one = run(t, what, 1, True)
                    res[t]["instr"].append((i_many - i_one) / args.repeats)
        first = args.trees[0]
        for t in args.trees:
            r = res[t]
            line = (f"{what:7s} {t}: wall {np.median(r['wall']):.4f} s (x{np.median(r['wall']) / np.median(res[first]['wall']):.3f})"
                    f"  cpu {np.median(r['cpu']):.4f} s (x{np.median(r['cpu']) / np.median(res[first]['cpu']):.3f})")
            if args.perf:
                line += (f"  instructions {np.median(r['instr']):.4g}"
                         f" (x{np.median(r['instr']) / np.median(res[first]['instr']):.3f})")
            print(line + f"  answer {digests[t]}", flush=True)
    print(f"load average {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
