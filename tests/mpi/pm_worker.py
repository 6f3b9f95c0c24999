"""Under mpiexec -n 2: the distributed TreePM mesh force (each rank assigns onto and
interpolates from the box of mesh nodes its particles touch) against the one-rank mesh force on
all particles, bit for bit. Rank 0 holds the particles with x < 0.1 L or x > 0.9 L (its domain
crosses the periodic boundary), rank 1 the rest. Prints ``check <name> <rank> <values>`` (from rank 0)."""
import numpy as np

from gadgetpy.gravity import pm
from gadgetpy.parallel.comm import world


def main():
    comm = world()
    rng = np.random.default_rng(11)
    n, L, pmgrid = 20000, np.array([1.0, 1.0, 2.0]), 32
    pos = rng.random((n, 3)) * L
    pos[: n // 4] = 0.5 * L + 0.05 * rng.standard_normal((n // 4, 3))  # a clump, inside rank 1's part
    pos = np.mod(pos, L)
    mass = rng.uniform(0.5, 1.5, n) / n
    edge = (pos[:, 0] < 0.1) | (pos[:, 0] > 0.9)
    mine = edge if comm.rank == 0 else ~edge
    lines = []
    for order, interlace in ((3, True), (2, False)):
        acc, pot = pm.pm_forces(pos[mine], mass[mine], 1.0, L, pmgrid, order=order, interlace=interlace, comm=comm)
        acc1, pot1 = pm.pm_forces(pos, mass, 1.0, L, pmgrid, order=order, interlace=interlace)
        same = np.array_equal(acc, acc1[mine]) and np.array_equal(pot, pot1[mine])
        lines.append(f"check same_order{order} {comm.rank} {int(same)} {np.abs(acc - acc1[mine]).max():.3e}")
    shape, h = pm.mesh_shape(L, pmgrid)
    start, size = pm.local_box(pos[mine], 1.0 / h, (0.0, 0.5 * h), shape, 3)
    lines.append(f"check box {comm.rank} {' '.join(map(str, start))} {' '.join(map(str, size))} "
                 f"{' '.join(map(str, shape))}")
    for rank_lines in comm.allgather(lines):  # printed by rank 0 only: no interleaved lines
        if comm.is_root:
            print("\n".join(rank_lines), flush=True)


if __name__ == "__main__":
    main()
