"""Friends-of-friends groups (Davis et al. 1985) in a periodic box, as GADGET-4's FOF does them.

    gid = find_groups(pos, box, linking_length, min_members=32, ids=None)
    cat = group_catalogue(snapshot_data, b=0.2, min_len=32, types=(1,))
    write_fof_tab(cat, "fof_tab_010.hdf5", header)
    gadgetpy fof SNAPSHOT [-b 0.2] [--min-len 32] [-o fof_tab_NNN.hdf5]     (add_arguments, main)

Linking: two particles of the linking ("primary") types are friends when their periodic
separation is at most the linking length b * (V / N_link)^(1/3), the mean interparticle spacing
of the linking types (GADGET-4's FOF_LINKLENGTH with FOF_PRIMARY_LINK_TYPES). Particles of the
other types ("secondary", GADGET-4's FOF_SECONDARY_LINK_TYPES) join the group of their nearest
primary particle if one lies within a linking length (GADGET-4 searches further out; a secondary
particle farther than that from every primary one is left ungrouped here). Groups with fewer than
min_len members in all (GADGET-4's FOF_GROUP_MIN_LEN, default 32) are dropped.

The search is grid-based: cells at least one linking length wide, the 27 neighbouring cells of
each, union-find with path halving; O(N) for a near-uniform distribution. Deterministic: groups
are numbered by length, longest first, ties by the smallest member ID (GADGET-4's order); the
catalogue lists each group's member IDs in increasing order.

Catalogue (GADGET-4 fof_tab names): GroupLen, GroupLenType, GroupMass, GroupMassType,
GroupPos (= GroupCM, the centre of mass, found around the group's smallest-ID particle, so correct
across the periodic boundary, then wrapped into the box: GADGET-4 without SUBFIND also writes the
centre of mass as GroupPos; with SUBFIND it is the potential minimum), GroupVel (mass-weighted
mean of GADGET-4's internal velocity a^2 dx/dt = a^1.5 * snapshot Velocities in comoving runs;
divide by a for the peculiar velocity), GroupAscale, GroupOffsetType (the group's first member
in the IDs of its type, ordered by group). Our snapshots are not reordered by group as GADGET-4's
are, so the catalogue also carries the member IDs: IDs/ID in the file, type by type (type 0
members of group 0, 1, ...; then type 1 ...): the type-t members of group g are
ID[TypeStart[t] + GroupOffsetType[g, t] : ... + GroupLenType[g, t]], TypeStart = cumulative sum
of the per-type totals. ParticleGroupNr ({type: group number per particle, -1 for none}) is
returned for use during a run and is not written.
"""
import math
import os

import numba
import numpy as np

from gadgetpy.errors import UserError
from gadgetpy.io.atomic import AtomicFiles

NTYPES = 6
MAX_CELLS_PER_SIDE = 256


# ------------------------------------------------------------------------- numba kernels
@numba.njit(cache=True)
def _find(parent, i):
    while parent[i] != i:
        parent[i] = parent[parent[i]]  # path halving
        i = parent[i]
    return i


@numba.njit(cache=True)
def _cell_of(x, box, ncell):
    c = int(math.floor(x / box * ncell))
    if c < 0:
        c += ncell * (1 + (-c) // ncell)
    return c % ncell


@numba.njit(cache=True)
def _cells(pos, box, ncell):
    out = np.empty(pos.shape[0], dtype=np.int64)
    for p in range(pos.shape[0]):
        ix = _cell_of(pos[p, 0], box, ncell)
        iy = _cell_of(pos[p, 1], box, ncell)
        iz = _cell_of(pos[p, 2], box, ncell)
        out[p] = (ix * ncell + iy) * ncell + iz
    return out


@numba.njit(cache=True)
def _periodic_d2(a, b, box):
    d2 = 0.0
    for k in range(3):
        dx = a[k] - b[k]
        dx -= box * np.rint(dx / box)
        d2 += dx * dx
    return d2


@numba.njit(cache=True)
def _neighbour_offsets(ncell):
    """Distinct neighbour-cell offsets (-1, 0, 1 per axis; only 0 when one cell spans the box)."""
    span = 1 if ncell >= 3 else 0
    n = (2 * span + 1) ** 3
    out = np.empty((n, 3), dtype=np.int64)
    m = 0
    for a in range(-span, span + 1):
        for b in range(-span, span + 1):
            for c in range(-span, span + 1):
                out[m, 0], out[m, 1], out[m, 2] = a, b, c
                m += 1
    return out


@numba.njit(cache=True)
def _link(spos, box, ll, ncell, start):
    """Union-find over the particles spos (sorted by cell; cell c holds start[c]:start[c+1]).
    Returns the root (smallest sorted index of its set) of every particle."""
    n = spos.shape[0]
    parent = np.arange(n)
    ll2 = ll * ll
    offsets = _neighbour_offsets(ncell)
    for cx in range(ncell):
        for cy in range(ncell):
            for cz in range(ncell):
                c = (cx * ncell + cy) * ncell + cz
                if start[c] == start[c + 1]:
                    continue
                for o in range(offsets.shape[0]):
                    nx = (cx + offsets[o, 0]) % ncell
                    ny = (cy + offsets[o, 1]) % ncell
                    nz = (cz + offsets[o, 2]) % ncell
                    d = (nx * ncell + ny) * ncell + nz
                    if d < c:  # each pair of cells once (and each cell with itself)
                        continue
                    for i in range(start[c], start[c + 1]):
                        jlo = i + 1 if d == c else start[d]
                        for j in range(jlo, start[d + 1]):
                            if _periodic_d2(spos[i], spos[j], box) <= ll2:
                                ri = _find(parent, i)
                                rj = _find(parent, j)
                                if ri != rj:
                                    if ri < rj:
                                        parent[rj] = ri
                                    else:
                                        parent[ri] = rj
    for i in range(n):
        parent[i] = _find(parent, i)
    return parent


@numba.njit(cache=True)
def _nearest(qpos, spos, box, ll, ncell, start):
    """Index (into spos) of the nearest point within ll of each query point, -1 if none; ties
    go to the smaller index."""
    out = np.full(qpos.shape[0], -1, dtype=np.int64)
    ll2 = ll * ll
    offsets = _neighbour_offsets(ncell)
    for q in range(qpos.shape[0]):
        cx = _cell_of(qpos[q, 0], box, ncell)
        cy = _cell_of(qpos[q, 1], box, ncell)
        cz = _cell_of(qpos[q, 2], box, ncell)
        best = ll2
        for o in range(offsets.shape[0]):
            d = (((cx + offsets[o, 0]) % ncell) * ncell + (cy + offsets[o, 1]) % ncell) * ncell \
                + (cz + offsets[o, 2]) % ncell
            for j in range(start[d], start[d + 1]):
                d2 = _periodic_d2(qpos[q], spos[j], box)
                if d2 < best or (d2 == best and (out[q] < 0 or j < out[q])):
                    best = d2
                    out[q] = j
    return out


# ------------------------------------------------------------------------------ python API
class _Grid:
    """Points sorted into cells at least ll wide."""

    def __init__(self, pos, box, ll):
        pos = np.ascontiguousarray(pos, dtype=np.float64)
        n = len(pos)
        by_size = int(box // ll) if ll > 0 else 1
        by_count = max(1, int(round((2.0 * n) ** (1.0 / 3.0))))  # ~ half a point per cell on average
        ncell = max(1, min(by_size, by_count, MAX_CELLS_PER_SIDE))
        if ncell < 3:
            ncell = 1  # with fewer than 3 cells a side the 27 neighbours would repeat
        cells = _cells(pos, float(box), ncell)
        self.order = np.argsort(cells, kind="stable")
        self.pos = np.ascontiguousarray(pos[self.order])
        self.start = np.zeros(ncell**3 + 1, dtype=np.int64)
        np.cumsum(np.bincount(cells, minlength=ncell**3), out=self.start[1:])
        self.ncell, self.box, self.ll = ncell, float(box), float(ll)


def _check_box(box, linking_length):
    if not box > 0:
        raise UserError(f"FOF: the box size must be > 0 (periodic box), got {box}")
    if not 0 < linking_length < 0.5 * box:
        raise UserError(f"FOF: linking length {linking_length} must be > 0 and below half the box {box}")


def _roots(pos, box, linking_length):
    """Set label of each particle (the smallest input index of its FOF set)."""
    grid = _Grid(pos, box, linking_length)
    root_sorted = _link(grid.pos, grid.box, grid.ll, grid.ncell, grid.start)
    # back to input order; relabel each set by its smallest input index
    roots = np.empty(len(pos), dtype=np.int64)
    roots[grid.order] = grid.order[root_sorted]
    smallest = np.full(len(pos), len(pos), dtype=np.int64)
    np.minimum.at(smallest, roots, np.arange(len(pos)))
    return smallest[roots]


def _number_groups(labels, min_members, ids):
    """Group number per particle (-1: none) from set labels: sets of >= min_members members,
    longest first, ties by smallest ID."""
    n = len(labels)
    gid = np.full(n, -1, dtype=np.int64)
    valid = labels >= 0
    if not valid.any():
        return gid
    uniq, inverse, counts = np.unique(labels[valid], return_inverse=True, return_counts=True)
    min_id = np.full(len(uniq), np.iinfo(np.int64).max, dtype=np.int64)
    np.minimum.at(min_id, inverse, ids[valid].astype(np.int64))
    keep = counts >= min_members
    order = np.lexsort((min_id[keep], -counts[keep]))
    number = np.full(len(uniq), -1, dtype=np.int64)
    number[np.flatnonzero(keep)[order]] = np.arange(len(order))
    gid[valid] = number[inverse]
    return gid


def find_groups(pos, box, linking_length, min_members=32, ids=None):
    """FOF group number of each particle (int64, -1 for none) in a periodic box of side ``box``:
    groups of at least min_members particles, numbered longest first, ties by the smallest ID
    (``ids``, default the particle index)."""
    pos = np.asarray(pos, dtype=np.float64)
    _check_box(box, linking_length)
    ids = np.arange(len(pos)) if ids is None else np.asarray(ids)
    if len(pos) == 0:
        return np.zeros(0, dtype=np.int64)
    return _number_groups(_roots(pos, box, linking_length), min_members, ids)


def _masses(data, ptype):
    mt = float(data.header["MassTable"][ptype])
    n = int(data.npart()[ptype])
    sets = data.particles[ptype]
    if "Masses" in sets and mt == 0:
        return np.asarray(sets["Masses"], dtype=np.float64)
    return np.full(n, mt)


def group_catalogue(snapshot_data, b=0.2, min_len=32, types=(1,)):
    """FOF catalogue of a SnapshotData (see the module docstring): dict of arrays with GADGET-4's
    names, plus "IDs", "ParticleGroupNr", "LinkingLength" and "Nids"."""
    data = snapshot_data
    box = float(data.header["BoxSize"])
    present = data.types()
    link_types = [t for t in types if t in present]
    if not link_types:
        raise UserError(f"FOF: no particles of the linking type(s) {list(types)} (the snapshot has types {present})")
    other_types = [t for t in present if t not in link_types]
    n_link = int(sum(data.npart()[t] for t in link_types))
    ll = b * box / n_link ** (1.0 / 3.0) if box > 0 else 0.0
    _check_box(box, ll)

    ptype = np.concatenate([np.full(data.npart()[t], t, dtype=np.int64) for t in present])
    pos = np.concatenate([np.asarray(data.particles[t]["Coordinates"], dtype=np.float64) for t in present])
    vel = np.concatenate([np.asarray(data.particles[t]["Velocities"], dtype=np.float64) for t in present])
    ids = np.concatenate([np.asarray(data.particles[t]["ParticleIDs"]) for t in present])
    mass = np.concatenate([_masses(data, t) for t in present])
    is_link = np.isin(ptype, link_types)
    link_idx = np.flatnonzero(is_link)

    labels = np.full(len(pos), -1, dtype=np.int64)
    labels[link_idx] = link_idx[_roots(pos[link_idx], box, ll)]
    if other_types:
        sec_idx = np.flatnonzero(~is_link)
        grid = _Grid(pos[link_idx], box, ll)
        nearest = _nearest(np.ascontiguousarray(pos[sec_idx]), grid.pos, grid.box, grid.ll, grid.ncell, grid.start)
        found = nearest >= 0
        labels[sec_idx[found]] = labels[link_idx[grid.order[nearest[found]]]]
    gid = _number_groups(labels, min_len, ids)
    ngroups = int(gid.max()) + 1 if len(gid) else 0

    member = np.flatnonzero(gid >= 0)
    g, t, m = gid[member], ptype[member], mass[member]
    len_type = np.zeros((ngroups, NTYPES), dtype=np.int64)
    np.add.at(len_type, (g, t), 1)
    mass_type = np.zeros((ngroups, NTYPES))
    np.add.at(mass_type, (g, t), m)
    group_mass = mass_type.sum(axis=1)
    # centre of mass around the smallest-ID member (GADGET-4 uses the first particle of the group)
    ref = np.full(ngroups, -1, dtype=np.int64)
    by_id = member[np.lexsort((ids[member], g))]
    first = np.ones(len(by_id), dtype=bool)
    first[1:] = gid[by_id][1:] != gid[by_id][:-1]
    ref[gid[by_id[first]]] = by_id[first]
    rel = pos[member] - pos[ref[g]]
    rel -= box * np.rint(rel / box)
    cm = np.zeros((ngroups, 3))
    np.add.at(cm, g, m[:, None] * rel)
    cm = pos[ref] + cm / group_mass[:, None] if ngroups else np.zeros((0, 3))
    cm = np.mod(cm, box)
    cm[cm >= box] -= box
    comoving = int(data.parameters.get("ComovingIntegrationOn", 0)) == 1
    time = float(data.header.get("Time", 0.0))
    vfac = time**1.5 if comoving else 1.0  # snapshot sqrt(a) dx/dt -> GADGET-4 internal a^2 dx/dt
    gvel = np.zeros((ngroups, 3))
    np.add.at(gvel, g, m[:, None] * vel[member])
    gvel = vfac * gvel / group_mass[:, None] if ngroups else np.zeros((0, 3))

    # member IDs: type by type, group by group, increasing ID within a group
    id_order = member[np.lexsort((ids[member], g, t))]
    offset_type = np.zeros((ngroups, NTYPES), dtype=np.int64)
    if ngroups:
        offset_type[1:] = np.cumsum(len_type, axis=0)[:-1]
    group_nr = {tt: gid[ptype == tt] for tt in present}
    return {
        "GroupLen": len_type.sum(axis=1), "GroupLenType": len_type, "GroupMass": group_mass,
        "GroupMassType": mass_type, "GroupPos": cm, "GroupCM": cm.copy(), "GroupVel": gvel,
        "GroupAscale": np.full(ngroups, time), "GroupOffsetType": offset_type,
        "IDs": ids[id_order], "Nids": len(member), "ParticleGroupNr": group_nr, "LinkingLength": ll,
        "LinkTypes": tuple(link_types),
    }


# ---------------------------------------------------------------------------------- output
GROUP_DATASETS = {  # name: file dtype (GADGET-4: lengths int, offsets int64, the rest MyOutputFloat)
    "GroupLen": np.int32, "GroupLenType": np.int32, "GroupMass": np.float32, "GroupMassType": np.float32,
    "GroupPos": np.float32, "GroupVel": np.float32, "GroupAscale": np.float32, "GroupOffsetType": np.int64,
}


def write_fof_tab(catalogue, path, header, double=False, parameters=None):
    """Write a catalogue as one GADGET-4 fof_tab_NNN.hdf5 file (atomically).

    header: at least Time, Redshift, BoxSize (a snapshot's header will do). parameters: written
    to /Parameters (units and cosmology make the file self-describing)."""
    import h5py

    path = os.fspath(path)
    ngroups = len(catalogue["GroupLen"])
    nids = int(catalogue["Nids"])
    with AtomicFiles([path]) as (tmp,):
        with h5py.File(tmp, "w") as f:
            h = f.create_group("Header")
            for key, value in (("Ngroups_ThisFile", ngroups), ("Nsubhalos_ThisFile", 0), ("Nids_ThisFile", nids),
                               ("Ngroups_Total", ngroups), ("Nsubhalos_Total", 0), ("Nids_Total", nids)):
                h.attrs[key] = np.uint64(value)
            h.attrs["NumFiles"] = np.int32(1)
            for key in ("Time", "Redshift", "BoxSize"):
                h.attrs[key] = np.float64(header.get(key, 0.0))
            for key in ("Omega0", "OmegaLambda", "HubbleParam"):  # as GADGET-3's tab files (yt reads them)
                if key in header:
                    h.attrs[key] = np.float64(header[key])
            h.attrs["Git_commit"] = np.bytes_(b"gadgetpy")
            h.attrs["LinkingLength"] = np.float64(catalogue["LinkingLength"])
            p = f.create_group("Parameters")
            for key, value in (parameters or {}).items():
                if isinstance(value, str):
                    p.attrs[key] = np.bytes_(value.encode())
                elif isinstance(value, (int, np.integer)) and not isinstance(value, bool):
                    p.attrs[key] = np.int32(value)
                elif isinstance(value, (float, np.floating)):
                    p.attrs[key] = np.float64(value)
            f.create_group("Config").attrs["FOF"] = np.int32(1)
            grp = f.create_group("Group")
            if ngroups:  # GADGET-4 writes no dataset for an empty block
                for name, dtype in GROUP_DATASETS.items():
                    if double and dtype is np.float32:
                        dtype = np.float64
                    grp.create_dataset(name, data=np.asarray(catalogue[name]).astype(dtype))
            f.create_group("Subhalo")
            ids = f.create_group("IDs")
            if nids:
                ids.create_dataset("ID", data=np.asarray(catalogue["IDs"]))
    return path


def read_fof_tab(path):
    """The Header attributes and Group/IDs datasets of a fof_tab file, as plain arrays."""
    import h5py

    try:
        with h5py.File(path, "r") as f:
            header = {k: (v.item() if np.ndim(v) == 0 and hasattr(v, "item") else v) for k, v in f["Header"].attrs.items()}
            out = {name: f["Group"][name][...] for name in f["Group"]}
            if "ID" in f["IDs"]:
                out["IDs"] = f["IDs/ID"][...]
    except (OSError, KeyError) as err:
        raise UserError(f"{path}: not a readable fof_tab file ({err})") from None
    return header, out


# --------------------------------------------------------------------------------- command
def add_arguments(parser):
    parser.add_argument("snapshot", help="snapshot or IC file (any format gadgetpy reads)")
    parser.add_argument("-b", "--linking-length", type=float, default=0.2, dest="b",
                        help="linking length in units of the mean interparticle spacing (default 0.2)")
    parser.add_argument("--min-len", type=int, default=32, help="minimum group size (default 32)")
    parser.add_argument("--types", type=int, nargs="+", default=[1], help="linking particle types (default 1)")
    parser.add_argument("-o", "--output", default=None,
                        help="output file (default fof_tab_NNN.hdf5 beside the snapshot, NNN from its name)")
    parser.add_argument("--double", action="store_true", help="write float datasets in double precision")


def default_output(snapshot):
    import re

    base = os.path.basename(os.fspath(snapshot))
    match = re.search(r"_(\d{3,})(?:\.\d+)?(?:\.hdf5)?$", base)
    num = match.group(1) if match else "000"
    return os.path.join(os.path.dirname(os.fspath(snapshot)), f"fof_tab_{num}.hdf5")


def main(args):
    from gadgetpy.io import formats

    if not args.b > 0:
        raise UserError(f"fof: -b must be > 0, got {args.b}")
    if args.min_len < 1:
        raise UserError(f"fof: --min-len must be >= 1, got {args.min_len}")
    data = formats.read_file(args.snapshot)
    cat = group_catalogue(data, b=args.b, min_len=args.min_len, types=tuple(args.types))
    out = args.output or default_output(args.snapshot)
    write_fof_tab(cat, out, data.header, double=args.double, parameters=data.parameters)
    largest = int(cat["GroupLen"][0]) if len(cat["GroupLen"]) else 0
    print(f"gadgetpy: wrote {out} ({len(cat['GroupLen'])} groups, {cat['Nids']} particles in groups, "
          f"largest {largest}; linking length {cat['LinkingLength']:.6g})")
    return 0
