"""Under mpiexec: the distributed FOF (gadgetpy.parallel.fof) against the one-rank catalogue.

Every rank makes the same scene (seeded): a uniform background, clumps on the mid-planes of the
box (where a 2-rank decomposition cuts) and on its faces, edges and corners (across the periodic
boundary), a filament that crosses the box, secondary-type particles near the clumps and far from
them, and a secondary exactly halfway between two linking particles of different groups (a tie).
IDs are shuffled against the storage order and the masses are random, so that an order of
summation other than the members' IDs would show in the bits.

Rank 0 compares, dataset by dataset and bit for bit, the catalogue of ``analysis.fof.
group_catalogue`` (the one-rank finder, as `gadgetpy fof` runs it) of the whole scene with the
distributed one on all ranks and on a one-rank communicator; every rank compares its particles'
group numbers with the one-rank ones (by ID). Prints ``check <name> <values...>`` lines from
rank 0."""
import sys

import numpy as np

from gadgetpy.analysis.fof import GROUP_DATASETS, group_catalogue
from gadgetpy.io.snapdata import SnapshotData
from gadgetpy.parallel.comm import world
from gadgetpy.parallel.domain import Domain
from gadgetpy.parallel.fof import distributed_groups
from gadgetpy.particles import Particles

BOX = 5.0
B = 0.2
TIME = 0.5  # comoving: GroupVel = a^1.5 x the mass-weighted snapshot velocity
SECONDARY = 4


def scene(n_background, seed=7):
    """(pos, type, ids, mass, vel) of the whole scene."""
    rng = np.random.default_rng(seed)
    ll = B * BOX / (n_background + 1500) ** (1 / 3)  # about the linking length (N_link ~ this)
    h = 0.5 * BOX
    centres = [(h, 0.3 * BOX, 0.6 * BOX), (0.7 * BOX, h, 0.2 * BOX), (0.4 * BOX, 0.8 * BOX, h),  # mid-planes
               (h, h, h), (0.0, 0.35 * BOX, 0.55 * BOX), (0.0, 0.0, 0.7 * BOX), (0.0, 0.0, 0.0),  # face, edge, corner
               (h, 0.0, 0.9 * BOX)]
    sizes = [120, 90, 70, 150, 80, 60, 100, 40]
    pieces = [c + rng.normal(0.0, 0.6 * ll, (s, 3)) for c, s in zip(np.array(centres), sizes)]
    t = np.linspace(0.0, 1.0, 400, endpoint=False)  # a filament once around the box in x (wiggling)
    filament = np.column_stack((t * BOX, 0.25 * BOX + 0.1 * BOX * np.sin(6 * np.pi * t), np.full(len(t), 0.25 * BOX)))
    t = np.linspace(0.0, 1.0, 700, endpoint=False)  # a ring around x that crosses x = BOX / 2 20 times
    curve = h + BOX * np.column_stack((0.05 * np.sin(20 * np.pi * t), 0.35 * np.cos(2 * np.pi * t),
                                       0.35 * np.sin(2 * np.pi * t)))
    link = np.mod(np.concatenate(pieces + [filament, curve, rng.uniform(0, BOX, (n_background, 3))]), BOX)
    # secondaries: one next to each of the first 300 clump members, 100 anywhere
    clumped = np.concatenate(pieces)
    near = clumped[rng.choice(len(clumped), 300, replace=False)] + rng.normal(0.0, 0.3 * ll, (300, 3))
    far = rng.uniform(0, BOX, (100, 3))
    # the tie: two 30-member lattices 2 x 0.75 ll apart (dyadic coordinates: exact distances),
    # and a secondary halfway between their facing corners
    step = 2.0 ** np.floor(np.log2(0.5 * ll))
    grid = np.array(np.meshgrid(np.arange(2), np.arange(3), np.arange(5), indexing="ij")).reshape(3, -1).T * step
    gap = 2.0 ** np.ceil(np.log2(ll))  # in (ll, 2 ll): separate groups, the secondary within ll of both
    a = np.array([0.6, 0.6, 0.1]) * BOX
    left = a - grid * np.array([1.0, 1.0, 1.0])
    right = a + np.array([gap, 0.0, 0.0]) + grid
    tie = a + np.array([0.5 * gap, 0.0, 0.0])
    link = np.concatenate((link, left, right))
    secondary = np.mod(np.concatenate((near, far, tie[None])), BOX)
    pos = np.concatenate((link, secondary))
    ptype = np.concatenate((np.full(len(link), 1), np.full(len(secondary), SECONDARY)))
    n = len(pos)
    ids = rng.permutation(np.arange(1, n + 1, dtype=np.uint64) * 3)  # storage order unrelated to IDs
    left_corner, right_corner = len(link) - 60, len(link) - 30
    start = sum(sizes) + len(filament)  # the curve's smallest ID on its point farthest along
    lowest = start + int(np.argmin(ids[start:start + len(curve)]))
    ids[[lowest, start + len(curve) // 2]] = ids[[start + len(curve) // 2, lowest]]
    if ids[left_corner] < ids[right_corner]:  # the tie must go to the later point (in x, storage, cells)
        ids[[left_corner, right_corner]] = ids[[right_corner, left_corner]]
    mass = rng.uniform(0.5, 1.5, n)
    vel = rng.normal(0.0, 1.0, (n, 3))
    return pos, ptype, ids, mass, vel


def particles_of(pos, ptype, ids, mass, vel):
    npart = np.bincount(ptype, minlength=6).astype(np.int64)
    order = np.argsort(ptype, kind="stable")
    p = Particles(npart)
    for name, values in (("pos", pos), ("ids", ids), ("mass", mass), ("vel", vel)):
        getattr(p, name)[:] = values[order]
    return p


def distributed(comm, whole, share, min_len):
    """Decompose the rank's share of the scene over comm and run the distributed FOF."""
    p = particles_of(*(a[share] for a in whole))
    domain = Domain(comm, np.full(3, BOX))
    p = domain.decompose(p)
    cat, group_nr = distributed_groups(comm, domain, p.pos, p.vel, p.mass, p.ids, p.ptype, BOX, b=B, min_len=min_len,
                                       types=(1,), time=TIME, comoving=True)
    return cat, group_nr, p


def same(a, b):
    names = list(GROUP_DATASETS) + ["GroupCM", "IDs"]
    bad = [k for k in names if not (np.asarray(a[k]).dtype == np.asarray(b[k]).dtype and np.array_equal(a[k], b[k]))]
    bad += [k for k in ("Nids", "LinkingLength", "LinkTypes") if a[k] != b[k]]
    return bad


def main():
    comm = world()
    report = []
    n_background = int(sys.argv[1])
    whole = scene(n_background)
    pos, ptype, ids, mass, vel = whole
    data = SnapshotData(header={"BoxSize": BOX, "Time": TIME, "Redshift": 1 / TIME - 1},
                        particles={t: {"Coordinates": pos[ptype == t], "Velocities": vel[ptype == t],
                                       "ParticleIDs": ids[ptype == t], "Masses": mass[ptype == t]}
                                   for t in (1, SECONDARY)},
                        parameters={"ComovingIntegrationOn": 1})
    for min_len in (20, 2):
        ref = group_catalogue(data, b=B, min_len=min_len, types=(1,))
        ref_nr = np.full(int(ids.max()) + 1, -1, dtype=np.int64)
        for t, nr in ref["ParticleGroupNr"].items():
            ref_nr[data.particles[t]["ParticleIDs"].astype(np.int64)] = nr
        n = len(pos)
        share = np.arange(comm.rank * n // comm.size, (comm.rank + 1) * n // comm.size)
        cat, group_nr, p = distributed(comm, whole, share, min_len)
        alone = comm.split(comm.rank)
        cat1, group_nr1, p1 = distributed(alone, whole, np.arange(n), min_len)
        nr_ok = np.array_equal(group_nr, ref_nr[p.ids.astype(np.int64)]) and \
            np.array_equal(group_nr1, ref_nr[p1.ids.astype(np.int64)])
        nr_ok = comm.min(int(nr_ok))
        # how many groups have members on more than one rank
        mine = np.unique(group_nr[group_nr >= 0])
        on_ranks = np.bincount(comm.allgatherv(mine), minlength=len(ref["GroupLen"]))
        if comm.is_root:
            ngroups = len(ref["GroupLen"])
            report.append(f"check groups_{min_len} {ngroups} {int(ref['GroupLen'].max()) if ngroups else 0} "
                          f"{int(ref['GroupLenType'][:, SECONDARY].sum())}")
            report.append(f"check across_ranks_{min_len} {int(np.sum(on_ranks > 1))} {cat['MergeRounds']}")
            grouped = ref_nr[ids.astype(np.int64)]
            lo = np.full((ngroups, 3), BOX)
            hi = np.zeros((ngroups, 3))
            np.minimum.at(lo, grouped[grouped >= 0], pos[grouped >= 0])
            np.maximum.at(hi, grouped[grouped >= 0], pos[grouped >= 0])
            wrapping = np.any((lo < 0.05 * BOX) & (hi > 0.95 * BOX), axis=1)
            report.append(f"check across_box_edge_{min_len} {int(wrapping.sum())}")
            report.append(f"check same_as_serial_{min_len} {int(not same(ref, cat))} {','.join(same(ref, cat))}")
            report.append(f"check one_rank_same_{min_len} {int(not same(ref, cat1))} {','.join(same(ref, cat1))}")
            report.append(f"check group_nr_{min_len} {nr_ok}")
            # the tie: the secondary halfway between the lattices joins the one with the smaller ID
            nlink = int(np.sum(ptype == 1))
            left, right = ids[nlink - 60], ids[nlink - 30]  # the facing corners of the two lattices
            tie = ref_nr[int(ids[-1])]
            report.append(f"check tie_{min_len} {int(tie == ref_nr[int(min(left, right))] >= 0)} "
                          f"{int(ref_nr[int(left)] != ref_nr[int(right)])}")
        alone.free()
    if comm.is_root:
        print("\n".join(report), flush=True)


if __name__ == "__main__":
    main()
