"""Friends-of-friends groups across ranks, with the bits of the one-rank catalogue.

    catalogue, group_nr = distributed_groups(comm, domain, pos, vel, mass, ids, ptype, box,
                                             b=0.2, min_len=32, types=(1,), time=1.0, comoving=False)

Every rank passes its own particles (any order; ``vel`` in the snapshot convention, as
``analysis.fof.group_catalogue`` reads it). ``catalogue`` (on rank 0, None elsewhere) is the dict
``group_catalogue`` returns for the same particles on one rank, bit for bit, without
ParticleGroupNr and with MergeRounds and GroupsAcrossRanks (for the log); ``group_nr`` (every
rank) is the group number of each local particle (-1: none), which on-the-fly users
(black-hole seeding) need where the particles are. No particle data are
gathered: a rank holds its own particles, a layer of ghosts and its share of the group members
(rank 0 also the group rows and the member IDs).

Algorithm (linking length ll = b (V / N_link)^(1/3), N_link the global number of linking-type
particles; ``box`` None or 0: open boundaries, V the bounding box of the linking particles and
the links made, as on one rank, on the positions less the corner of all particles in the
vacuum box of ``analysis.fof.open_box``, both from the global extents):
1. Ghosts: every rank receives the other ranks' linking-type particles within ll of the boxes
   of its top leaves (``parallel.ghosts.Ghosts`` with a fixed reach, padded by 1e-6 ll so that no
   rounding of the box distances can drop a pair the link test would accept; with open
   boundaries the ghosts are selected on the positions in the run's frame).
2. Local union-find over own + ghost linking particles (``analysis.fof`` kernels on the code's
   cell grid, ``sph.neighbours.Grid``). The grid covers only the part of the box the rank's
   points occupy (``Grid(window=...)``): a grid over the whole box would cost O(N) memory per
   rank. Each component is labelled with the smallest particle ID in it.
3. Merge: each ghost's component label goes back to the ghost's owner, which lowers the label of
   the component holding the original; then the owners' labels go out to the ghost copies again.
   Repeated until no label changes anywhere (one allreduce a round): at the fixed point, every
   link between two ranks joins components of equal label, so each FOF group carries its
   smallest linking-particle ID everywhere. It takes about as many rounds as the longest chain
   of domains a group crosses.
4. Secondary types join the nearest linking particle within ll (own or ghost; the ghosts hold
   every candidate): ties go to the smaller ID, on one rank as here.
5. Properties: the labels' member counts go to rank (label mod P) first (one row of 16 bytes
   per label and rank), so that only the members of groups of at least min_len travel (80
   bytes each; particles in no group or a small one, nearly all of them at high redshift, stay
   where they are). The members (label, ID, type, mass, position, velocity) go there and that
   rank computes the properties with ``analysis.fof.group_properties``, members in increasing
   ID within each group -- the order the one-rank code sums in, so the same bits.
6. The group rows and the member IDs (O(N_grouped), not the particle data) are gathered on
   rank 0, which numbers the groups (longest first, ties by the smallest member ID) and
   assembles the catalogue; the numbers travel back to the members' ranks.

Cost per rank: the ghost selection (local particles x nearby top-leaf boxes) and a union-find over
own + ghost particles (O(n), as on one rank); 2 Alltoallv of the ghosts' labels per merge round,
one of the label counts and two of the grouped members (there, and their group numbers back).
The ghost selection keeps a mark per (particle, rank), so its memory grows with the number of
ranks (see ``Ghosts``). Rank 0 gathers the group rows and the member IDs for the single fof_tab
file.
"""
import numpy as np

from gadgetpy.analysis.fof import (NTYPES, CellGrid, assemble_catalogue, check_box, group_properties, open_box,
                                   velocity_factor)
from gadgetpy.errors import UserError
from gadgetpy.parallel.ghosts import Ghosts

REACH_PAD = 1e-6  # relative margin of the ghost layer over the linking length

MEMBER = np.dtype([("label", "i8"), ("id", "u8"), ("type", "i8"), ("mass", "f8"), ("pos", "f8", 3),
                   ("vel", "f8", 3)])
GROUP = np.dtype([("min_id", "i8"), ("len", "i8"), ("len_type", "i8", NTYPES), ("mass", "f8"),
                  ("mass_type", "f8", NTYPES), ("pos", "f8", 3), ("vel", "f8", 3)])
MEMBER_ID = np.dtype([("id", "u8"), ("type", "i8")])
GROUP_FIELDS = (("len", "GroupLen"), ("len_type", "GroupLenType"), ("mass", "GroupMass"),
                ("mass_type", "GroupMassType"), ("pos", "GroupPos"), ("vel", "GroupVel"))


def _counts_back(comm, counts):
    """How many rows each rank sends me, given how many I send each (counts)."""
    counts = np.asarray(counts, dtype=np.int64).reshape(-1, 1)
    return comm.alltoallv(counts, np.ones(comm.size, dtype=np.int64)).reshape(-1)


class _Route:
    """Rows sent to the ranks ``dest`` (one Alltoallv), and answers sent back the same way."""

    def __init__(self, comm, dest):
        self.comm = comm
        self.order = np.argsort(dest, kind="stable")
        self.send_counts = np.bincount(dest, minlength=comm.size)
        self.recv_counts = _counts_back(comm, self.send_counts)

    def go(self, rows):
        """The rows of every rank sent to me (by source rank, each in its order)."""
        return self.comm.alltoallv(rows[self.order], self.send_counts)

    def back(self, answers):
        """One answer per row received by ``go`` -> the answers to my rows, in their order."""
        got = self.comm.alltoallv(answers, self.recv_counts)
        out = np.empty_like(got)
        out[self.order] = got
        return out


def _linking_length(comm, pos, ptype, box, b, types):
    """(linking length, linking types, corner, box): in a periodic box the
    corner is 0; with open boundaries (box None) the corner and the box of the one-rank finder
    (``analysis.fof.open_box``) from the global extents (exact: minima and maxima)."""
    npart = comm.sum(np.bincount(ptype, minlength=NTYPES).astype(np.int64))
    present = [t for t in range(NTYPES) if npart[t] > 0]
    link_types = [t for t in types if t in present]
    if not link_types:
        raise UserError(f"FOF: no particles of the linking type(s) {list(types)} (the snapshot has types {present})")
    n_link = int(sum(int(npart[t]) for t in link_types))
    corner = np.zeros(3)
    if box is not None:
        ll = b * box / n_link ** (1.0 / 3.0)
    else:
        def extent(points):
            lo = comm.min(points.min(axis=0) if len(points) else np.full(3, np.inf))
            hi = comm.max(points.max(axis=0) if len(points) else np.full(3, -np.inf))
            return lo, hi

        ll, corner, box = open_box(extent(pos), extent(pos[np.isin(ptype, link_types)]), b, n_link)
    check_box(box, ll)
    return ll, link_types, corner, box


def _labels(comm, domain, pos, ids, is_link, box, ll, shifted=None):
    """Steps 1-4: the FOF label (smallest linking-particle ID of the group) of each local
    particle, -1 for a secondary particle with no linking particle within ll; and the number of
    merge rounds. shifted: with open boundaries, the positions less the corner in the box of
    ``open_box`` (the links are made on them, as on one rank; ``pos`` then selects the ghosts
    with open boundaries)."""
    n = len(pos)
    ghosts = Ghosts(comm, domain, None if shifted is not None else np.full(3, box))
    ghosts.describe(pos, np.ones(n, dtype=np.bool_), np.full(n, ll * (1.0 + REACH_PAD)))
    ghosts.select(pos, send=is_link)
    if shifted is not None:
        pos = shifted
    ghost_pos, ghost_ids = ghosts.send(pos, ids)
    link_idx = np.flatnonzero(is_link)
    sec_idx = np.flatnonzero(~is_link)
    nlink = len(link_idx)
    points = np.concatenate((pos[link_idx], ghost_pos))
    point_ids = np.concatenate((ids[link_idx], ghost_ids))
    grid = CellGrid(points, box, ll, ids=point_ids, window_of=np.concatenate((points, pos[sec_idx])))
    roots = grid.roots()  # in sorted order, each set's root its smallest index: number the roots
    comp = np.empty(len(points), dtype=np.int64)
    comp[grid.order] = (np.cumsum(roots == np.arange(len(roots))) - 1)[roots]
    label = np.full(int(comp.max()) + 1 if len(comp) else 0, np.iinfo(np.int64).max, dtype=np.int64)
    np.minimum.at(label, comp, point_ids.astype(np.int64))

    # merge rounds: ghosts' labels back to their owners, the owners' labels out to the ghosts
    ghost_recv = _counts_back(comm, ghosts.counts)
    where = np.full(n, -1, dtype=np.int64)
    where[link_idx] = np.arange(nlink)
    sent_comp = comp[where[ghosts.order]]
    local_comp, ghost_comp = comp[:nlink], comp[nlink:]
    out = np.zeros(n, dtype=np.int64)
    rounds = 0
    while True:
        before = label.copy()
        np.minimum.at(label, sent_comp, comm.alltoallv(label[ghost_comp], ghost_recv))
        out[link_idx] = label[local_comp]
        (fresh,) = ghosts.send(out)
        np.minimum.at(label, ghost_comp, fresh)
        rounds += 1
        if not comm.max(int(np.any(label != before))):
            break

    out[link_idx] = label[local_comp]
    out[sec_idx] = -1
    if len(sec_idx):
        nearest = grid.nearest(pos[sec_idx])
        found = nearest >= 0
        out[sec_idx[found]] = label[comp[nearest[found]]]
    return out, rounds


def _kept(comm, label, min_len):
    """Step 5a: which local particles belong to a group of at least min_len members."""
    valid = np.flatnonzero(label >= 0)
    uniq, inverse, counts = np.unique(label[valid], return_inverse=True, return_counts=True)
    route = _Route(comm, uniq % comm.size)
    got = route.go(np.column_stack((uniq, counts)).astype(np.int64))
    labels, at = np.unique(got[:, 0], return_inverse=True)
    total = np.zeros(len(labels), dtype=np.int64)
    np.add.at(total, at.reshape(-1), got[:, 1])
    keep = route.back((total[at.reshape(-1)] >= min_len).astype(np.int64))
    return valid[keep[inverse.reshape(-1)] == 1]


def distributed_groups(comm, domain, pos, vel, mass, ids, ptype, box, b=0.2, min_len=32, types=(1,), time=1.0,
                       comoving=False):
    """The FOF catalogue of all ranks' particles (see the module docstring): (catalogue on rank 0,
    None on the others; group number of each local particle)."""
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    vel, mass, ids = np.asarray(vel, dtype=np.float64), np.asarray(mass, dtype=np.float64), np.asarray(ids)
    ptype = np.asarray(ptype, dtype=np.int64)
    box = None if box is None or not box > 0 else float(box)
    ll, link_types, corner, box_ = _linking_length(comm, pos, ptype, box, b, types)
    shifted = None if box is not None else pos - corner
    label, rounds = _labels(comm, domain, pos, ids, np.isin(ptype, link_types), box_, ll, shifted)
    if shifted is not None:
        pos = shifted
    box = box_
    member = _kept(comm, label, min_len)

    # 5b: the members to their group's rank; the properties there, members by ID within a group
    rows = np.empty(len(member), dtype=MEMBER)
    rows["label"], rows["id"], rows["type"] = label[member], ids[member], ptype[member]
    rows["mass"], rows["pos"], rows["vel"] = mass[member], pos[member], vel[member]
    route = _Route(comm, label[member] % comm.size)
    got = route.go(rows)
    by_id = np.lexsort((got["id"], got["label"]))
    got_sorted = got[by_id]
    _, first, group = np.unique(got_sorted["label"], return_index=True, return_inverse=True)
    group = group.reshape(-1)
    ngroups = len(first)
    props = group_properties(group, got_sorted["type"], got_sorted["mass"], got_sorted["pos"], got_sorted["vel"],
                             ngroups, box, velocity_factor(comoving, time))
    table = np.empty(ngroups, dtype=GROUP)
    table["min_id"] = got_sorted["id"][first].astype(np.int64)
    for field, name in GROUP_FIELDS:
        table[field] = props[name]
    member_ids = np.empty(len(got_sorted), dtype=MEMBER_ID)
    member_ids["id"], member_ids["type"] = got_sorted["id"], got_sorted["type"]

    # 6: number and assemble on rank 0; the numbers back to the groups' ranks, then to the members
    source = np.repeat(np.arange(comm.size), route.recv_counts)[by_id]  # members' ranks, group by group
    split = ngroups and np.count_nonzero(np.minimum.reduceat(source, first) != np.maximum.reduceat(source, first))
    across = int(comm.sum(int(split)))
    groups_per_rank = np.array(comm.allgather(ngroups), dtype=np.int64)
    all_groups = comm.gatherv(table)
    all_members = comm.gatherv(member_ids)
    catalogue = None
    number = np.zeros(0, dtype=np.int64)
    if comm.is_root:
        order = np.lexsort((all_groups["min_id"], -all_groups["len"]))
        number = np.empty(len(order), dtype=np.int64)
        number[order] = np.arange(len(order))
        props = {name: all_groups[field][order] for field, name in GROUP_FIELDS}
        props["GroupPos"] = props["GroupPos"] + corner  # back from the open-boundary box (0 if periodic)
        member_group = np.repeat(number, all_groups["len"])
        catalogue = assemble_catalogue(props, all_members["id"], all_members["type"], member_group, time, ll,
                                       link_types)
        catalogue["MergeRounds"], catalogue["GroupsAcrossRanks"] = rounds, across
    sizes = groups_per_rank if comm.is_root else np.zeros(comm.size, dtype=np.int64)
    my_numbers = comm.alltoallv(number, sizes)
    answer = np.empty(len(got), dtype=np.int64)
    answer[by_id] = my_numbers[group]
    group_nr = np.full(len(pos), -1, dtype=np.int64)
    group_nr[member] = route.back(answer)
    return catalogue, group_nr
