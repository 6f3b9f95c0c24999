"""SPH across ranks: ghost particles for the neighbour loops.

Each rank describes, per top leaf it owns, the box of its active (target) gas particles and the
radius its loops reach from them (one allgather of 8 numbers per such top leaf). Every rank then
sends, to each other rank, its gas particles within that reach of one of the other rank's boxes
(nearest periodic image) -- for the symmetric force loop, within max(reach, h_j) -- with the
fields the loop needs (one Alltoallv per exchange, numpy rows, no pickling). The receiving rank
appends them to its own gas for the neighbour search; they are never targets.

The density loop's reach grows while smoothing lengths converge: ``SPHModule`` runs it with the
ghost layer it has, and the targets whose search went beyond their top leaf's layer are run again
from their first guess with a layer wide enough (``Ghosts.widen``): every target's iteration then
sees exactly the neighbours it sees on one rank. With the neighbour grid's cells ordered by
particle ID (``sph.neighbours.Grid(ids=...)``) and its geometry fixed globally, the sums run in
the same order as on one rank, so densities and forces come out with the same bits.

Selection cost: local gas x boxes of the other ranks (a numba loop). The boxes are few per rank
(top leaves with active gas), but their number grows with the ranks; beyond some hundred ranks a
tree over the boxes (or over the top leaves) would replace the flat loop.
"""
import numpy as np
from numba import njit


@njit(cache=True)
def _leaf_boxes(leaf, pos, active, reach, nleaf):
    """Per top leaf: (lo xyz, hi xyz, max reach) over its active particles, and their count."""
    box = np.empty((nleaf, 7))
    box[:, 0:3] = np.inf
    box[:, 3:6] = -np.inf
    box[:, 6] = 0.0
    cnt = np.zeros(nleaf, dtype=np.int64)
    for i in range(pos.shape[0]):
        if not active[i]:
            continue
        t = leaf[i]
        cnt[t] += 1
        for d in range(3):
            box[t, d] = min(box[t, d], pos[i, d])
            box[t, 3 + d] = max(box[t, 3 + d], pos[i, d])
        box[t, 6] = max(box[t, 6], reach[i])
    return box, cnt


@njit(cache=True, inline="always")
def _box_gap2(lo_a, hi_a, lo_b, hi_b, periodic, L):
    """Squared distance between two axis-aligned boxes (nearest periodic image)."""
    d2 = 0.0
    for d in range(3):
        ca = 0.5 * (lo_a[d] + hi_a[d])
        cb = 0.5 * (lo_b[d] + hi_b[d])
        x = ca - cb
        if periodic:
            x -= L[d] * np.floor(x / L[d] + 0.5)
        g = abs(x) - 0.5 * (hi_a[d] - lo_a[d]) - 0.5 * (hi_b[d] - lo_b[d])
        if g > 0.0:
            d2 += g * g
    return d2


@njit(cache=True)
def _select(pos, h, use_h, leaf, nleaf, boxes, owners, periodic, L, nranks, me):
    """mark[i, r]: gas particle i is needed by rank r. First per own top leaf (the box of its
    particles and their largest h): the other ranks' boxes it can reach at all; then particle
    by particle against those only."""
    n = pos.shape[0]
    mark = np.zeros((n, nranks), dtype=np.bool_)
    nb = boxes.shape[0]
    lo = np.full((nleaf, 3), np.inf)
    hi = np.full((nleaf, 3), -np.inf)
    hmax = np.zeros(nleaf)
    for i in range(n):
        t = leaf[i]
        for d in range(3):
            lo[t, d] = min(lo[t, d], pos[i, d])
            hi[t, d] = max(hi[t, d], pos[i, d])
        if use_h:
            hmax[t] = max(hmax[t], h[i])
    near = np.zeros((nleaf, nb), dtype=np.bool_)
    for t in range(nleaf):
        if lo[t, 0] > hi[t, 0]:
            continue
        for b in range(nb):
            if owners[b] == me:
                continue
            reach = max(boxes[b, 6], hmax[t])
            near[t, b] = _box_gap2(lo[t], hi[t], boxes[b, 0:3], boxes[b, 3:6], periodic, L) < reach * reach
    for i in range(n):
        t = leaf[i]
        for b in range(nb):
            if not near[t, b]:
                continue
            r = owners[b]
            if mark[i, r]:
                continue
            reach = boxes[b, 6]
            if use_h:
                reach = max(reach, h[i])
            d2 = 0.0
            for d in range(3):
                c = 0.5 * (boxes[b, d] + boxes[b, 3 + d])
                w = 0.5 * (boxes[b, 3 + d] - boxes[b, d])
                x = pos[i, d] - c
                if periodic:
                    x -= L[d] * np.floor(x / L[d] + 0.5)
                g = abs(x) - w
                if g > 0.0:
                    d2 += g * g
            if d2 < reach * reach:
                mark[i, r] = True
    return mark


class Ghosts:
    """The ghost layer of one neighbour loop: who gets which of my gas particles."""

    def __init__(self, comm, domain, box):
        self.comm = comm
        self.domain = domain
        self.box = None if box is None else np.asarray(box, dtype=np.float64).reshape(3)
        self.order = None
        self.counts = None
        self.boxes = None
        self.my_leaf = None

    def leaf_of(self, pos):
        return self.domain.top_leaf_of(self.domain.keys(pos))

    def describe(self, pos, active, reach):
        """Share the target boxes: per own top leaf with active particles, their box and the
        largest reach. Returns the per-particle top leaf (for ``widen``)."""
        leaf = self.leaf_of(pos)
        nleaf = len(self.domain.top_key)
        box, cnt = _leaf_boxes(leaf, np.ascontiguousarray(pos), np.ascontiguousarray(active),
                               np.ascontiguousarray(reach, dtype=np.float64), nleaf)
        keep = np.flatnonzero(cnt > 0)
        rows = np.column_stack((box[keep], keep.astype(np.float64), np.full(len(keep), float(self.comm.rank))))
        self.boxes = self.comm.allgatherv(rows)
        self.my_leaf = leaf
        return leaf

    def select(self, pos, h=None, send=None):
        """Decide the ghosts to send (particles within the reach of another rank's boxes; with h,
        within max(reach, h_j), the symmetric criterion r < max(h_i, h_j)); call it right after
        ``describe`` on the same positions. send: mask of the particles that may go (default all)."""
        comm = self.comm
        periodic = self.box is not None
        L = self.box if periodic else np.ones(3)
        boxes = np.ascontiguousarray(self.boxes[:, :7]) if self.boxes is not None and len(self.boxes) else \
            np.zeros((0, 7))
        owners = self.boxes[:, 8].astype(np.int64) if len(boxes) else np.zeros(0, dtype=np.int64)
        hh = np.zeros(len(pos)) if h is None else np.ascontiguousarray(h, dtype=np.float64)
        leaf = self.my_leaf  # select follows describe on the same positions
        mark = _select(np.ascontiguousarray(pos), hh, h is not None, leaf, len(self.domain.top_key), boxes, owners,
                       periodic, L, comm.size, comm.rank)
        if send is not None:
            mark[~np.asarray(send, dtype=np.bool_)] = False
        dest_rows, dest_rank = np.nonzero(mark)  # row-major: particle by particle
        by_rank = np.argsort(dest_rank, kind="stable")
        self.order = dest_rows[by_rank]
        self.counts = np.bincount(dest_rank, minlength=comm.size)
        return int(self.counts.sum())

    def send(self, *arrays):
        """The ghosts' values of each array (aligned with my gas), in the receiving order: by
        source rank, then the source's own order. All arrays travel in one Alltoallv: packed as
        8-byte columns (integers by their bits, booleans as 0/1), unpacked to their dtypes."""
        cols, layout = [], []
        for a in arrays:
            a = np.asarray(a)
            sel = a[self.order]
            width = int(np.prod(a.shape[1:], dtype=np.int64))
            if a.dtype == np.bool_:
                sel = sel.astype(np.float64)
            elif a.dtype.itemsize == 8 and a.dtype != np.float64:
                sel = sel.view(np.float64)
            else:
                sel = sel.astype(np.float64, copy=False)
            cols.append(sel.reshape(len(sel), width))
            layout.append((a.dtype, a.shape[1:], width))
        packed = np.ascontiguousarray(np.hstack(cols)) if cols else np.zeros((len(self.order), 0))
        got = self.comm.alltoallv(packed, self.counts)
        out, k = [], 0
        for dtype, shape, width in layout:
            block = np.ascontiguousarray(got[:, k:k + width])
            k += width
            if dtype == np.bool_:
                block = block != 0.0
            elif dtype.itemsize == 8 and dtype != np.float64:
                block = block.view(dtype)
            else:
                block = block.astype(dtype)
            out.append(block.reshape((len(got),) + tuple(shape)))
        return out

    def widen(self, reach_needed, reach_had):
        """Collective: do any targets need a larger layer than they had? Returns the bool mask
        of my targets to run again (all ranks agree whether anyone must)."""
        again = reach_needed > reach_had
        return again, bool(self.comm.max(int(again.any())))
