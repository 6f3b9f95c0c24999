"""Octree built from the Morton-sorted particle order (numba).

Particles are sorted by their 63-bit Morton key (21 bits per axis); every tree node is then a
contiguous range of the sorted order, and its children are found by binary search on the key
bits of its level. Nodes are stored in depth-first preorder, so a node's first child is the next
node and ``next[node]`` skips its subtree: the walk needs no stack. The geometry is GADGET's: a
node is a cube of side ``length`` around ``center``; its moments (mass, centre of mass and the
traceless quadrupole about it, Q_ij = sum m (3 x_i x_j - r^2 delta_ij)) and the largest spline
support ``hmax`` of its particles are computed directly from its particle range, in parallel.
A node with at most ``leafsize`` particles (or at the maximum depth) is a leaf bucket.
"""
import numpy as np
from numba import njit, prange

BITS = 21
MAXLEVEL = BITS


@njit(cache=True)
def _spread(v):
    # insert two zero bits between the 21 low bits of v
    v &= np.uint64(0x1FFFFF)
    v = (v | (v << np.uint64(32))) & np.uint64(0x1F00000000FFFF)
    v = (v | (v << np.uint64(16))) & np.uint64(0x1F0000FF0000FF)
    v = (v | (v << np.uint64(8))) & np.uint64(0x100F00F00F00F00F)
    v = (v | (v << np.uint64(4))) & np.uint64(0x10C30C30C30C30C3)
    v = (v | (v << np.uint64(2))) & np.uint64(0x1249249249249249)
    return v


@njit(parallel=True, cache=True)
def morton_keys(pos, origin, side):
    n = pos.shape[0]
    keys = np.empty(n, dtype=np.uint64)
    scale = (1 << BITS) / side
    top = (1 << BITS) - 1
    for i in prange(n):
        ix = min(max(int((pos[i, 0] - origin[0]) * scale), 0), top)
        iy = min(max(int((pos[i, 1] - origin[1]) * scale), 0), top)
        iz = min(max(int((pos[i, 2] - origin[2]) * scale), 0), top)
        keys[i] = (_spread(np.uint64(ix)) << np.uint64(2)) | (_spread(np.uint64(iy)) << np.uint64(1)) \
            | _spread(np.uint64(iz))
    return keys


@njit(cache=True)
def _lower_bound(keys, lo, hi, value):
    while lo < hi:
        mid = (lo + hi) >> 1
        if keys[mid] < value:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(cache=True)
def _build_topology(keys, leafsize):
    """Nodes in depth-first preorder: (start, count, level, first key of the cube)."""
    n = keys.shape[0]
    cap = max(64, 4 * (n // max(leafsize, 1)) + 64)
    start = np.empty(cap, dtype=np.int64)
    count = np.empty(cap, dtype=np.int64)
    level = np.empty(cap, dtype=np.int64)
    kbase = np.empty(cap, dtype=np.uint64)
    parent = np.empty(cap, dtype=np.int64)
    # explicit stack of pending nodes
    sstart = np.empty(8 * MAXLEVEL + 16, dtype=np.int64)
    scount = np.empty(8 * MAXLEVEL + 16, dtype=np.int64)
    slevel = np.empty(8 * MAXLEVEL + 16, dtype=np.int64)
    skey = np.empty(8 * MAXLEVEL + 16, dtype=np.uint64)
    sparent = np.empty(8 * MAXLEVEL + 16, dtype=np.int64)
    sp = 0
    sstart[0] = 0
    scount[0] = n
    slevel[0] = 0
    skey[0] = np.uint64(0)
    sparent[0] = -1
    sp = 1
    nn = 0
    bstart = np.empty(9, dtype=np.int64)
    while sp > 0:
        sp -= 1
        if nn == cap:
            cap *= 2
            start = _grow(start, cap)
            count = _grow(count, cap)
            level = _grow(level, cap)
            kbase = _grow(kbase, cap)
            parent = _grow(parent, cap)
        s = sstart[sp]
        c = scount[sp]
        lev = slevel[sp]
        kb = skey[sp]
        start[nn] = s
        count[nn] = c
        level[nn] = lev
        kbase[nn] = kb
        parent[nn] = sparent[sp]
        me = nn
        nn += 1
        if c <= leafsize or lev >= MAXLEVEL:
            continue
        shift = np.uint64(3 * (MAXLEVEL - lev - 1))
        for ch in range(9):
            if ch == 8:
                bstart[8] = s + c
            else:
                bstart[ch] = _lower_bound(keys, s, s + c, kb | (np.uint64(ch) << shift))
        # push children in reverse so that the first child is popped (numbered) next
        for ch in range(7, -1, -1):
            cc = bstart[ch + 1] - bstart[ch]
            if cc > 0:
                sstart[sp] = bstart[ch]
                scount[sp] = cc
                slevel[sp] = lev + 1
                skey[sp] = kb | (np.uint64(ch) << shift)
                sparent[sp] = me
                sp += 1
    return start[:nn].copy(), count[:nn].copy(), level[:nn].copy(), kbase[:nn].copy(), parent[:nn].copy()


@njit(cache=True)
def _grow(a, cap):
    b = np.empty(cap, dtype=a.dtype)
    b[: a.shape[0]] = a
    return b


@njit(cache=True)
def _next_pointers(parent):
    nn = parent.shape[0]
    size = np.ones(nn, dtype=np.int64)
    for i in range(nn - 1, 0, -1):
        size[parent[i]] += size[i]
    nxt = np.arange(nn) + size
    return nxt


@njit(cache=True)
def _unspread(v):
    v &= np.uint64(0x1249249249249249)
    v = (v | (v >> np.uint64(2))) & np.uint64(0x10C30C30C30C30C3)
    v = (v | (v >> np.uint64(4))) & np.uint64(0x100F00F00F00F00F)
    v = (v | (v >> np.uint64(8))) & np.uint64(0x1F0000FF0000FF)
    v = (v | (v >> np.uint64(16))) & np.uint64(0x1F00000000FFFF)
    v = (v | (v >> np.uint64(32))) & np.uint64(0x1FFFFF)
    return v


@njit(parallel=True, cache=True)
def _moments(pos, mass, hsoft, start, count, level, kbase, origin, side):
    nn = start.shape[0]
    center = np.empty((nn, 3))
    length = np.empty(nn)
    com = np.empty((nn, 3))
    mtot = np.empty(nn)
    quad = np.zeros((nn, 6))  # xx, yy, zz, xy, xz, yz
    hmax = np.empty(nn)
    for nd in prange(nn):
        lev = level[nd]
        l = side / (1 << lev)
        length[nd] = l
        kb = kbase[nd]
        ix = _unspread(kb >> np.uint64(2))
        iy = _unspread(kb >> np.uint64(1))
        iz = _unspread(kb)
        cell = side / (1 << BITS)
        center[nd, 0] = origin[0] + ix * cell + 0.5 * l
        center[nd, 1] = origin[1] + iy * cell + 0.5 * l
        center[nd, 2] = origin[2] + iz * cell + 0.5 * l
        s = start[nd]
        e = s + count[nd]
        m = 0.0
        cx = 0.0
        cy = 0.0
        cz = 0.0
        hm = 0.0
        for i in range(s, e):
            mi = mass[i]
            m += mi
            cx += mi * pos[i, 0]
            cy += mi * pos[i, 1]
            cz += mi * pos[i, 2]
            hm = max(hm, hsoft[i])
        if m > 0.0:
            cx /= m
            cy /= m
            cz /= m
        else:  # massless node: put its "centre of mass" at its geometric centre
            cx = center[nd, 0]
            cy = center[nd, 1]
            cz = center[nd, 2]
        com[nd, 0] = cx
        com[nd, 1] = cy
        com[nd, 2] = cz
        mtot[nd] = m
        hmax[nd] = hm
        qxx = 0.0
        qyy = 0.0
        qzz = 0.0
        qxy = 0.0
        qxz = 0.0
        qyz = 0.0
        for i in range(s, e):
            mi = mass[i]
            dx = pos[i, 0] - cx
            dy = pos[i, 1] - cy
            dz = pos[i, 2] - cz
            r2 = dx * dx + dy * dy + dz * dz
            qxx += mi * (3.0 * dx * dx - r2)
            qyy += mi * (3.0 * dy * dy - r2)
            qzz += mi * (3.0 * dz * dz - r2)
            qxy += mi * 3.0 * dx * dy
            qxz += mi * 3.0 * dx * dz
            qyz += mi * 3.0 * dy * dz
        quad[nd, 0] = qxx
        quad[nd, 1] = qyy
        quad[nd, 2] = qzz
        quad[nd, 3] = qxy
        quad[nd, 4] = qxz
        quad[nd, 5] = qyz
    return center, length, com, mtot, quad, hmax


@njit(parallel=True, cache=True)
def _gather(order, pos, mass, hsoft):
    n = order.shape[0]
    p = np.empty((n, 3))
    m = np.empty(n)
    h = np.empty(n)
    for i in prange(n):
        j = order[i]
        p[i, 0] = pos[j, 0]
        p[i, 1] = pos[j, 1]
        p[i, 2] = pos[j, 2]
        m[i] = mass[j]
        h[i] = hsoft[j]
    return p, m, h


class Tree:
    """The octree of one particle set. Arrays are in the sorted order ``order`` (sorted[i] is
    particle ``order[i]`` of the input)."""

    def __init__(self, pos, mass, hsoft, leafsize=8, boxsize=None):
        pos = np.ascontiguousarray(pos, dtype=np.float64)
        n = pos.shape[0]
        if boxsize is not None:
            L = np.asarray(boxsize, dtype=np.float64)
            pos = pos - np.floor(pos / L) * L  # wrap into [0, L)
            pos = np.where(pos >= L, 0.0, pos)  # x = L - tiny can round up to L
            origin = np.zeros(3)
            side = float(L.max())
        else:
            lo = pos.min(axis=0)
            hi = pos.max(axis=0)
            side = float((hi - lo).max())
            if side <= 0.0:
                side = 1.0
            side *= 1.0 + 1e-6
            origin = 0.5 * (lo + hi) - 0.5 * side
        self.origin = origin
        self.side = side
        self.leafsize = int(leafsize)
        keys = morton_keys(pos, origin, side)
        self.order = np.argsort(keys, kind="stable")
        keys = keys[self.order]
        self.pos, self.mass, self.hsoft = _gather(self.order, pos, np.ascontiguousarray(mass, dtype=np.float64),
                                                  np.ascontiguousarray(hsoft, dtype=np.float64))
        start, count, level, kbase, parent = _build_topology(keys, self.leafsize)
        self.start = start
        self.count = count
        self.next = _next_pointers(parent)
        self.center, self.length, self.com, self.mtot, self.quad, self.hmax = _moments(
            self.pos, self.mass, self.hsoft, start, count, level, kbase, origin, side)
        self.n = n

    @property
    def nnodes(self):
        return self.start.shape[0]
