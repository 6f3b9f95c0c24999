"""Under mpiexec: the domain decomposition balances measured work, caps memory, keeps every
particle once and decomposes again when the work imbalance passes the limit. Prints
``check <name> <value>`` lines from rank 0."""
import numpy as np

from gadgetpy.parallel.comm import world
from gadgetpy.parallel.domain import Domain
from gadgetpy.particles import Particles


def share(comm, n, seed=4):
    rng = np.random.default_rng(seed)
    pos = rng.random((n, 3))
    lo, hi = comm.rank * n // comm.size, (comm.rank + 1) * n // comm.size
    npart = np.zeros(6, dtype=np.int64)
    npart[1] = hi - lo
    p = Particles(npart)
    p.pos[:] = pos[lo:hi]
    p.mass[:] = 1.0 / n
    p.ids[:] = np.arange(lo + 1, hi + 1, dtype=np.uint64)
    return p


def main():
    comm = world()
    n = 40000
    lines = []
    d = Domain(comm, np.ones(3))
    p = d.decompose(share(comm, n))
    # work 10x higher in the x < 0.5 half: the cut must balance work, not particles
    work = np.where(p.pos[:, 0] < 0.5, 10.0, 1.0)
    p2 = d.decompose(p, work)
    w2 = np.where(p2.pos[:, 0] < 0.5, 10.0, 1.0)
    per_rank = comm.allgather(float(w2.sum()))
    counts = comm.allgather(p2.n)
    lines.append(f"check work_balance {max(per_rank) / (sum(per_rank) / len(per_rank)):.4f}")
    lines.append(f"check count_ratio {max(counts) / (sum(counts) / len(counts)):.4f}")
    ids = np.sort(comm.allgatherv(p2.ids))
    lines.append(f"check exactly_once {int(np.array_equal(ids, np.arange(1, n + 1, dtype=np.uint64)))}")
    # work 1000x higher in a small corner: the memory cap takes over
    w3 = np.where((p2.pos < 0.2).all(axis=1), 1000.0, 1.0)
    p3 = d.decompose(p2, w3)
    counts3 = comm.allgather(p3.n)
    lines.append(f"check memory_capped {max(counts3) / (sum(counts3) / len(counts3)):.4f}")
    # update: an imbalance above the limit decomposes again, a balanced state does not
    before = d.decompositions
    p4 = d.update(p3, np.ones(p3.n))
    lines.append(f"check redecomposed_on_imbalance {d.decompositions - before}")
    before = d.decompositions
    d.update(p4, np.ones(p4.n))
    lines.append(f"check kept_when_balanced {d.decompositions - before}")
    if comm.is_root:
        print("\n".join(lines), flush=True)


if __name__ == "__main__":
    main()
