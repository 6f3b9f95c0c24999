#!/usr/bin/env python
"""MPI benchmark: 1 versus N ranks, the distributed tree's cost, communication and imbalance.

Run it once per rank count, with the same arguments (one numba thread per rank, as a batch job
would run: gadgetpy sets it under mpirun; set NUMBA_NUM_THREADS=1 for the one-rank run):

    NUMBA_NUM_THREADS=1 python scripts/bench_mpi.py gravity --n 1000000
    mpiexec -n 2 python scripts/bench_mpi.py gravity --n 1000000
    mpiexec -n 2 python scripts/bench_mpi.py traffic          # communication volume vs N / P

``gravity``: a Plummer sphere of N particles (seeded, the same on every rank count), shared out
as read_share would, decomposed, then ``--repeats`` full force computations with the relative
criterion (GADGET-4 defaults: ErrTolForceAcc 0.005, softening 0.01). Prints per rank count the
median force time (the slowest rank's), the parts (tree build and combination, LET export,
communication, walk: medians of the slowest rank), the imbalance (slowest / mean walk time) and
the bytes each rank sent. The speedup is the ratio of the two runs' medians, taken in the same
sitting (``--label`` and ``--append FILE`` collect the lines of several runs in one JSON file).

``traffic``: on the ranks given, the bytes sent per rank and force computation against the
particles per rank, for N from 1e4 to 1e6 (a fit of bytes ~ (N/P)^alpha).
"""
import argparse
import json
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))

from gadgetpy.ic.plummer import make_plummer  # noqa: E402
from gadgetpy.parallel.comm import world  # noqa: E402
from gadgetpy.parallel.domain import Domain  # noqa: E402
from gadgetpy.parallel.let import distributed_tree_forces  # noqa: E402
from gadgetpy.particles import Particles  # noqa: E402

EPS = 0.01
ERRTOL = 0.005


def plummer_share(comm, n, seed=1):
    pos, _, _ = make_plummer(n, seed=seed)
    lo, hi = comm.rank * n // comm.size, (comm.rank + 1) * n // comm.size
    npart = np.zeros(6, dtype=np.int64)
    npart[1] = hi - lo
    p = Particles(npart)
    p.pos[:] = pos[lo:hi]
    p.mass[:] = 1.0 / n
    p.ids[:] = np.arange(lo + 1, hi + 1, dtype=np.uint64)
    return p


def force_times(comm, p, domain, repeats):
    h = np.full(p.n, 2.8 * EPS)
    acc, _, nint = distributed_tree_forces(comm, domain, p.pos, p.mass, h, p.ids, 1.0, 0, 0.5, ERRTOL, 1.0, None,
                                           None, None)  # geometric first pass (and compile)
    aold = np.sqrt((acc ** 2).sum(1))
    rows = []
    for _ in range(repeats):
        comm.barrier()
        t0 = time.perf_counter()
        _, _, nint = distributed_tree_forces(comm, domain, p.pos, p.mass, h, p.ids, 1.0, 1, 0.5, ERRTOL, 1.0, aold,
                                             None, None)
        wall = time.perf_counter() - t0
        traffic = distributed_tree_forces.last_traffic
        rows.append([wall] + [traffic["seconds"][k] for k in ("build", "export", "communication", "walk")]
                    + [traffic["bytes_sent"], float(nint.mean())])
    return np.array(rows)


def gravity(args):
    comm = world()
    p = plummer_share(comm, args.n)
    domain = Domain(comm, None)
    t0 = time.perf_counter()
    p = domain.decompose(p)
    t_dec = time.perf_counter() - t0
    rows = force_times(comm, p, domain, args.repeats)
    every = comm.allgather(rows)
    if not comm.is_root:
        return
    every = np.array(every)  # (ranks, repeats, columns)
    slowest = every[:, :, 0].max(axis=0)
    med = lambda col: float(np.median(every[:, :, col].max(axis=0)))  # noqa: E731
    walk_mean = every[:, :, 4].mean(axis=0)
    result = {"label": args.label, "ranks": comm.size, "n": args.n, "repeats": args.repeats,
              "force_s": float(np.median(slowest)), "build_s": med(1), "export_s": med(2), "communication_s": med(3),
              "walk_s": med(4), "imbalance": float(np.median(every[:, :, 4].max(axis=0) / walk_mean)),
              "bytes_sent_per_rank": float(np.median(every[:, :, 5].mean(axis=0))),
              "interactions": float(np.median(every[:, :, 6])), "decompose_s": t_dec,
              "load": os.getloadavg()[0]}
    print(json.dumps(result))
    if args.append:
        with open(args.append, "a") as f:
            f.write(json.dumps(result) + "\n")


def traffic(args):
    comm = world()
    out = []
    for n in (10000, 30000, 100000, 300000, 1000000):
        p = plummer_share(comm, n)
        domain = Domain(comm, None)
        p = domain.decompose(p)
        rows = force_times(comm, p, domain, 1)
        sent = comm.allgather(float(rows[0, 5]))
        local = comm.allgather(p.n)
        if comm.is_root:
            out.append((n / comm.size, float(np.mean(sent)), float(np.mean(local))))
            print(f"N {n:8d}  particles/rank {np.mean(local):10.0f}  bytes sent/rank {np.mean(sent):12.0f}  "
                  f"per particle {np.mean(sent) / np.mean(local):8.1f}", flush=True)
    if comm.is_root:
        x = np.log([o[0] for o in out])
        y = np.log([o[1] for o in out])
        alpha = np.polyfit(x, y, 1)[0]
        print(f"fit: bytes sent per rank ~ (N/P)^{alpha:.2f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("what", choices=["gravity", "traffic"])
    ap.add_argument("--n", type=int, default=1000000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--label", default="")
    ap.add_argument("--append", default=None)
    args = ap.parse_args()
    {"gravity": gravity, "traffic": traffic}[args.what](args)


if __name__ == "__main__":
    main()
