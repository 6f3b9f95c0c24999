"""Cell-grid neighbour search for SPH, periodic (with stretched boxes) or open.

The grid: cells of side ``cs[d]`` (about the typical smoothing length; GADGET's h is the kernel
support radius), particles sorted by cell with a stable counting sort every rebuild (so the
sorted order is deterministic, and each cell's particles are contiguous in the sorted copies of
the particle data: the locality the Peano-Hilbert order gives the tree codes). A target cell scans
the cells within +-K[d] of itself, K[d] = ceil(R / cs[d]) for its search radius R; in a periodic
box the cell offsets wrap, and the shift of the periodic image is applied while the candidate
positions are copied into one contiguous buffer per target cell (docs/reference/DESIGN.md). Offsets that run
round the box more than once give further periodic images, which is correct for any h (a tiny
box of few particles sees its own images as neighbours, as it physically should).

A candidate cell is skipped when the gap between its box and the target cell's box exceeds
max(R_target, hmax of the candidate cell): the cell analogue of GADGET's tree test with the
per-node maximum smoothing length, which keeps the symmetric search r < max(h_i, h_j) local in
strongly clustered sets.

This is the one cell-grid machinery of the code: SPH's density and force loops, the timestep
limiter, the glass maker, the neighbour service (``gadgetpy.neighbours``: targets of any type over
the sources of a type, ``candidate_pairs``) and the FOF group finder (``gadgetpy.analysis.fof``,
``gadgetpy.parallel.fof``: ``link_roots``, ``nearest_within``) all sort their points with ``Grid``
and gather candidates with ``gather_cells``. SPH needs the grid's geometry fixed globally (its sums
run in cell order); the others do not (their answers are sets, minima or pairs in canonical order,
with distances recomputed from the original positions), so they may use a grid that covers only
the window of a periodic box their points occupy (``Grid(..., window=R)``): its memory then follows
one rank's points rather than the box.
"""
import math

import numpy as np
from numba import njit


class Grid:
    """Cell structure of one set of positions. Attributes (all numpy arrays):
    origin(3), cs(3), nc(3) int64, periodic bool, box(3) (zeros when open),
    order (N) sorted position -> original index, cell_start (ncell+1), cell (N, sorted),
    x, y, z (sorted copies of the positions)."""

    def __init__(self, pos, box, cell_size, max_cells=None, ids=None, bounds=None, window=None, window_of=None):
        """ids: particle IDs, to order each cell's particles by ID (the sums over neighbours then
        run in an order that does not depend on how the particles are stored: the same bits on
        any number of ranks); bounds: (lo, hi) of an open region to cover (default: the
        particles' bounding box), and max_cells then counts for all ranks' particles.

        window (periodic boxes only): the largest search radius R the grid will serve. Along each
        axis where the points (and ``window_of``, e.g. the targets to be searched later) leave
        an empty stretch of at least 2 R, the grid covers only the occupied part: coordinates
        relative to its start, with a period of the part plus at least R (``local`` maps
        positions into these coordinates; ``x``, ``y``, ``z`` hold them). Pairs within R keep
        their separations (they cannot cross the empty stretch) and no image of the shortened
        period comes within R, so candidates within R are the same; distances should be
        recomputed from the original positions by the user (the shift rounds)."""
        pos = np.ascontiguousarray(pos, dtype=np.float64)
        n = len(pos)
        self.periodic = box is not None
        self.shift = None  # windowed axes: (start of the window per axis, period of the box)
        if self.periodic and window is not None:
            box, pos = self._window(pos, np.asarray(box, dtype=np.float64).reshape(3), float(window), window_of)
        if max_cells is None:
            max_cells = max(8 * n, 64)
        if self.periodic:
            self.box = np.asarray(box, dtype=np.float64).reshape(3).copy()
            self.origin = np.zeros(3)
            extent = self.box.copy()
        else:
            self.box = np.zeros(3)
            if bounds is not None:
                lo, hi = (np.asarray(b, dtype=np.float64) for b in bounds)
            else:
                lo = pos.min(axis=0) if n else np.zeros(3)
                hi = pos.max(axis=0) if n else np.ones(3)
            self.origin = lo.copy()
            extent = np.maximum(hi - lo, 1e-300) * (1.0 + 1e-12)
        cell_size = max(float(cell_size), 1e-300)
        nc = np.maximum(np.floor(extent / cell_size), 1).astype(np.int64)
        nc = np.minimum(nc, 1024)
        while int(np.prod(nc)) > max_cells:
            nc = np.maximum(nc // 2, 1)
        self.nc = nc
        self.cs = extent / nc
        if ids is not None and n > 1 and not np.all(ids[1:] > ids[:-1]):
            by_id = np.argsort(ids, kind="stable")
            self.cell, order, self.cell_start = _sort_by_cell(pos[by_id], self.origin, self.cs, self.nc)
            self.order = by_id[order]
        else:
            self.cell, self.order, self.cell_start = _sort_by_cell(pos, self.origin, self.cs, self.nc)
        self.x = pos[self.order, 0].copy()
        self.y = pos[self.order, 1].copy()
        self.z = pos[self.order, 2].copy()

    def _window(self, pos, box, reach, window_of):
        """The windowed box and the points' local coordinates (see __init__)."""
        pts = pos if window_of is None else np.concatenate((pos, np.asarray(window_of, dtype=np.float64).reshape(-1, 3)))
        start = np.zeros(3)
        period = box.copy()
        windowed = False
        for d in range(3):
            nb = int(min(max(box[d] // max(reach, 1e-300), 1), 4096))  # bins at least R wide
            if nb < 4 or len(pts) == 0:
                continue
            width = box[d] / nb
            used = np.bincount(np.minimum((np.mod(pts[:, d], box[d]) / width).astype(np.int64), nb - 1),
                               minlength=nb) > 0
            occupied = np.flatnonzero(used)
            if len(occupied) == nb:
                continue
            empty_after = np.diff(np.append(occupied, occupied[0] + nb)) - 1
            j = int(np.argmax(empty_after))
            if empty_after[j] < 2:  # an empty stretch of at least 2 bins (>= 2 R) is needed
                continue
            first = int(occupied[(j + 1) % len(occupied)])
            span = nb - int(empty_after[j])  # occupied bins, cyclically from ``first``
            start[d] = first * width
            period[d] = (span + 1) * width  # one empty bin (>= R) beyond the occupied ones
            windowed = True
        if not windowed:
            return box, pos
        self.shift = (start, box.copy())
        return period, self.local(pos)

    def local(self, pos):
        """Positions in the grid's coordinates (unchanged unless the grid is windowed)."""
        pos = np.ascontiguousarray(pos, dtype=np.float64)
        if self.shift is None:
            return pos
        start, box = self.shift
        return np.ascontiguousarray(np.mod(pos - start, box))

    def cell_of(self, local_pos):
        """Cell of each position (in the grid's coordinates, clamped to the grid)."""
        return _cell_index(np.ascontiguousarray(local_pos, dtype=np.float64).reshape(-1, 3), self.origin, self.cs,
                           self.nc)

    @property
    def ncell(self):
        return int(np.prod(self.nc))

    def cell_max(self, values_sorted):
        """Per-cell maximum of a per-particle quantity given in sorted order."""
        return _cell_max(values_sorted, self.cell_start)


@njit(cache=True)
def _cell_index(pos, origin, cs, nc):
    n = pos.shape[0]
    cell = np.empty(n, dtype=np.int64)
    for i in range(n):
        c = 0
        for d in range(3):
            k = int(math.floor((pos[i, d] - origin[d]) / cs[d]))
            k = min(max(k, 0), nc[d] - 1)
            c = c * nc[d] + k
        cell[i] = c
    return cell


@njit(cache=True)
def _sort_by_cell(pos, origin, cs, nc):
    n = pos.shape[0]
    ncell = nc[0] * nc[1] * nc[2]
    cell = _cell_index(pos, origin, cs, nc)
    start = np.zeros(ncell + 1, dtype=np.int64)
    for i in range(n):
        start[cell[i] + 1] += 1
    for c in range(ncell):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        c = cell[i]
        order[fill[c]] = i
        fill[c] += 1
    sorted_cell = np.empty(n, dtype=np.int64)
    for s in range(n):
        sorted_cell[s] = cell[order[s]]
    return sorted_cell, order, start


@njit(cache=True)
def _cell_max(values, start):
    ncell = start.size - 1
    out = np.zeros(ncell)
    for c in range(ncell):
        m = 0.0
        for s in range(start[c], start[c + 1]):
            m = max(m, values[s])
        out[c] = m
    return out


@njit(cache=True)
def reach_radius(hcell, start, nc, cs, periodic):
    """For each cell, the largest hmax of any non-empty cell whose +-ceil(hmax/cs) box covers it
    (at least its own hmax): the radius a target cell must search for r < max(h_i, h_j)."""
    ncell = hcell.size
    out = hcell.copy()
    for c in range(ncell):
        if start[c + 1] == start[c]:
            continue
        r = hcell[c]
        iz = c % nc[2]
        iy = (c // nc[2]) % nc[1]
        ix = c // (nc[1] * nc[2])
        kx = int(math.ceil(r / cs[0]))
        ky = int(math.ceil(r / cs[1]))
        kz = int(math.ceil(r / cs[2]))
        if periodic:
            kx = min(kx, nc[0] // 2)  # every cell reached once is enough for this bound
            ky = min(ky, nc[1] // 2)
            kz = min(kz, nc[2] // 2)
        for ox in range(-kx, kx + 1):
            jx, _, ok = _wrapped(ix + ox, nc[0], 0.0, periodic)
            if not ok:
                continue
            for oy in range(-ky, ky + 1):
                jy, _, ok = _wrapped(iy + oy, nc[1], 0.0, periodic)
                if not ok:
                    continue
                for oz in range(-kz, kz + 1):
                    jz, _, ok = _wrapped(iz + oz, nc[2], 0.0, periodic)
                    if not ok:
                        continue
                    j = (jx * nc[1] + jy) * nc[2] + jz
                    if out[j] < r:
                        out[j] = r
    return out


@njit(cache=True)
def _wrapped(j, n, length, periodic):
    """Cell index j along an axis of n cells: (index inside the grid, shift of the periodic image
    that brings cell j's particles there, whether j is a cell at all: an open grid has none outside
    [0, n)). The shift is k * length for the k whole periods between j and its image; counted by
    steps rather than by integer division (j is at most a few periods away, and a 64-bit division
    costs tens of cycles in the innermost cell loop); the same value as ((j - w) // n) * length."""
    if not periodic:
        return j, 0.0, j >= 0 and j < n
    k = 0
    while j < 0:
        j += n
        k -= 1
    while j >= n:
        j -= n
        k += 1
    return j, k * length, True


@njit(cache=True, inline="always")
def gather_cells(c, radius, rown, hcell, use_hcell, nc, cs, box, periodic, start, x, y, z, bx, by, bz, bidx):
    """Copy the particles of every cell that may hold a neighbour of cell c into the buffers
    (positions shifted to the periodic image nearest to cell c's own images); returns the count,
    or -needed when the buffers are too small. Cells within ``radius`` are scanned; with
    ``use_hcell`` a cell j is taken only if its gap to cell c is below max(rown, hcell[j])
    (rown: the largest h of cell c's targets; radius: the reach of any cell's h over cell c),
    otherwise if the gap is below ``radius``."""
    none2 = bx[:0].reshape((0, 1))  # the run records are not kept (never touched)
    return _gather_runs(c, radius, rown, hcell, use_hcell, nc, cs, box, periodic, start, none2, x, y, z, bx, bx, by,
                        bz, bidx, False, bidx, none2, bx)[0]


@njit(cache=True)
def alloc_buffers(cap):
    """Per-thread work buffers of a target cell: positions, sorted indices, and one int and one
    float list per target particle (its candidates or neighbours)."""
    return (np.empty(cap), np.empty(cap), np.empty(cap), np.empty(cap, dtype=np.int64),
            np.empty(cap, dtype=np.int64), np.empty(cap))


@njit(cache=True, inline="always")
def gather_within(c, radius, nc, cs, box, periodic, start, x, y, z, buffers):
    """gather_cells for all cells within ``radius`` of cell c (no per-cell h test), growing the
    buffers (``alloc_buffers``) when they are too small: returns (count, buffers)."""
    bx, by, bz, bidx = buffers[0], buffers[1], buffers[2], buffers[3]
    m = gather_cells(c, radius, radius, bx, False, nc, cs, box, periodic, start, x, y, z, bx, by, bz, bidx)
    if m < 0:
        buffers = alloc_buffers(-m + 64)
        bx, by, bz, bidx = buffers[0], buffers[1], buffers[2], buffers[3]
        m = gather_cells(c, radius, radius, bx, False, nc, cs, box, periodic, start, x, y, z, bx, by, bz, bidx)
    return m, buffers



@njit(cache=True)
def alloc_segments(cap):
    """Per-thread buffers of ``gather_segments`` for a gather of up to ``cap`` candidates: the
    start of each cell's run, each run's bounding box (lo x, y, z, hi x, y, z) and largest h, and
    each candidate's h."""
    return np.empty(cap + 1, dtype=np.int64), np.empty((cap, 7)), np.empty(cap)


@njit(cache=True)
def cell_boxes(start, x, y, z, h, use_h):
    """Per cell of the grid: the bounding box of its particles' positions (lo x, y, z, hi x, y, z;
    sorted order) and, with ``use_h``, their largest h (else 0): what ``gather_segments`` needs of
    each run, found once per loop rather than once per gather of a target cell. (Empty cells:
    zeros, never read.)"""
    ncell = start.size - 1
    out = np.zeros((ncell, 7))
    for c in range(ncell):
        s0 = start[c]
        s1 = start[c + 1]
        if s1 == s0:
            continue
        lx = hx = x[s0]
        ly = hy = y[s0]
        lz = hz = z[s0]
        hm = 0.0
        for s in range(s0, s1):
            lx = min(lx, x[s])
            ly = min(ly, y[s])
            lz = min(lz, z[s])
            hx = max(hx, x[s])
            hy = max(hy, y[s])
            hz = max(hz, z[s])
            if use_h:
                hm = max(hm, h[s])
        out[c, 0] = lx
        out[c, 1] = ly
        out[c, 2] = lz
        out[c, 3] = hx
        out[c, 4] = hy
        out[c, 5] = hz
        out[c, 6] = hm
    return out


@njit(cache=True, inline="always")
def _gather_runs(c, radius, rown, hcell, use_hcell, nc, cs, box, periodic, start, cellbox, x, y, z, h, bx, by, bz,
                 bidx, runs, sstart, sbox, bh):
    """gather_cells, and with ``runs`` each gathered cell's run: its start in the buffers, its
    bounding box shifted with its positions (``cellbox`` + the shift: rounding is monotonic, so the
    min and max of the shifted positions are the shifted min and max, to the bit) and its largest
    h; with ``runs`` and ``use_hcell`` each candidate's h in ``bh``. Returns (count, runs), the
    count -needed when the buffers are too small."""
    iz = c % nc[2]
    iy = (c // nc[2]) % nc[1]
    ix = c // (nc[1] * nc[2])
    kx = int(math.ceil(radius / cs[0]))
    ky = int(math.ceil(radius / cs[1]))
    kz = int(math.ceil(radius / cs[2]))
    cap = bx.size
    m = 0
    nseg = 0
    for ox in range(-kx, kx + 1):
        jx, sx, ok = _wrapped(ix + ox, nc[0], box[0], periodic)
        if not ok:
            continue
        gx = max(abs(ox) - 1, 0) * cs[0]
        for oy in range(-ky, ky + 1):
            jy, sy, ok = _wrapped(iy + oy, nc[1], box[1], periodic)
            if not ok:
                continue
            gy = max(abs(oy) - 1, 0) * cs[1]
            for oz in range(-kz, kz + 1):
                jz, sz, ok = _wrapped(iz + oz, nc[2], box[2], periodic)
                if not ok:
                    continue
                gz = max(abs(oz) - 1, 0) * cs[2]
                j = (jx * nc[1] + jy) * nc[2] + jz
                s0 = start[j]
                s1 = start[j + 1]
                if s1 == s0:
                    continue
                lim = radius
                if use_hcell:
                    lim = max(rown, hcell[j])
                if gx * gx + gy * gy + gz * gz >= lim * lim:
                    continue
                if m + (s1 - s0) > cap:
                    m += s1 - s0
                    cap = -1
                    continue
                if runs:
                    sstart[nseg] = m
                    sbox[nseg, 0] = cellbox[j, 0] + sx
                    sbox[nseg, 1] = cellbox[j, 1] + sy
                    sbox[nseg, 2] = cellbox[j, 2] + sz
                    sbox[nseg, 3] = cellbox[j, 3] + sx
                    sbox[nseg, 4] = cellbox[j, 4] + sy
                    sbox[nseg, 5] = cellbox[j, 5] + sz
                    sbox[nseg, 6] = cellbox[j, 6]
                    nseg += 1
                for s in range(s0, s1):
                    bx[m] = x[s] + sx
                    by[m] = y[s] + sy
                    bz[m] = z[s] + sz
                    bidx[m] = s
                    if runs and use_hcell:
                        bh[m] = h[s]
                    m += 1
    if cap < 0:
        return -m, nseg
    if runs:
        sstart[nseg] = m
    return m, nseg


@njit(cache=True, inline="always")
def gather_segments(c, radius, rown, hcell, use_hcell, nc, cs, box, periodic, start, cellbox, x, y, z, h, buffers,
                    segments):
    """gather_cells (growing the buffers when they are too small), with the candidates split into
    runs of one cell's particles, each with the bounding box of its gathered (shifted) positions
    (``cellbox``: ``cell_boxes`` of the grid); with ``use_hcell`` also each candidate's h (``h``,
    sorted order) and each run's largest. Returns (count, runs, buffers, segments).
    ``candidates_within`` skips a whole run for a target whose distance to the run's box rules
    out every particle in it: a particle's own test of the candidates, at the cost of a few runs
    rather than of all candidates of the target cell."""
    bx, by, bz, bidx = buffers[0], buffers[1], buffers[2], buffers[3]
    sstart, sbox, bh = segments[0], segments[1], segments[2]
    m, nseg = _gather_runs(c, radius, rown, hcell, use_hcell, nc, cs, box, periodic, start, cellbox, x, y, z, h, bx,
                           by, bz, bidx, True, sstart, sbox, bh)
    if m < 0:
        buffers = alloc_buffers(-m + 64)
        segments = alloc_segments(-m + 64)
        bx, by, bz, bidx = buffers[0], buffers[1], buffers[2], buffers[3]
        sstart, sbox, bh = segments[0], segments[1], segments[2]
        m, nseg = _gather_runs(c, radius, rown, hcell, use_hcell, nc, cs, box, periodic, start, cellbox, x, y, z, h,
                               bx, by, bz, bidx, True, sstart, sbox, bh)
    return m, nseg, buffers, segments


@njit(cache=True, inline="always")
def candidates_within(xi, yi, zi, lim, use_h, nseg, segments, buffers, idx, r2out):
    """The gathered candidates k (gather_segments) of a target at (xi, yi, zi) with r^2 < lim^2,
    or with ``use_h`` 0 < r^2 < max(lim, h_k)^2, in gather order: their indices into the buffers
    in ``idx``, their r^2 in ``r2out``; returns the count. Branch-free within a run (every index
    is written, the count advances by the test). A run is skipped when the squared distance g^2
    from the target to its bounding box is at least lim^2 (or max(lim, the run's largest h)^2):
    rounding is monotonic, so every r^2 of the run, summed in the same order, is >= g^2 and
    would fail the test; the list is the same, entry for entry, as that of a scan of all."""
    bx, by, bz = buffers[0], buffers[1], buffers[2]
    sstart, sbox, bh = segments[0], segments[1], segments[2]
    lim2 = lim * lim
    nn = 0
    for g in range(nseg):
        gx = max(sbox[g, 0] - xi, xi - sbox[g, 3], 0.0)
        gy = max(sbox[g, 1] - yi, yi - sbox[g, 4], 0.0)
        gz = max(sbox[g, 2] - zi, zi - sbox[g, 5], 0.0)
        lg = max(lim, sbox[g, 6]) if use_h else lim
        if gx * gx + gy * gy + gz * gz >= lg * lg:
            continue
        for k in range(sstart[g], sstart[g + 1]):
            dx = bx[k] - xi
            dy = by[k] - yi
            dz = bz[k] - zi
            r2 = dx * dx + dy * dy + dz * dz
            idx[nn] = k
            r2out[nn] = r2
            if use_h:
                hm = max(lim, bh[k])
                nn += (r2 < hm * hm) & (r2 > 0.0)
            else:
                nn += r2 < lim2
    return nn

# ------------------------------------------------------------------- targets over sources
@njit(cache=True)
def _candidates(ucell, ustart, torder, tx, ty, tz, trad, nc, cs, box, periodic, start, x, y, z):
    """(target, sorted source) of every source within trad[target] of a target (grid coordinates),
    the targets grouped by the grid cell they lie in (``ucell``, their ``torder`` ranges
    ``ustart``). Branch-free: every candidate is written, the count advances by the test."""
    cap = max(1024, 16 * torder.size)
    pt = np.empty(cap, dtype=np.int64)
    ps = np.empty(cap, dtype=np.int64)
    npairs = 0
    buffers = alloc_buffers(np.int64(1024))  # not a literal: see density._density_block
    for u in range(ucell.size):
        c = ucell[u]
        rmax = 0.0
        for q in range(ustart[u], ustart[u + 1]):
            rmax = max(rmax, trad[torder[q]])
        m, buffers = gather_within(c, rmax, nc, cs, box, periodic, start, x, y, z, buffers)
        bx, by, bz, bidx = buffers[0], buffers[1], buffers[2], buffers[3]
        for q in range(ustart[u], ustart[u + 1]):
            t = torder[q]
            if npairs + m > cap:
                while npairs + m > cap:
                    cap *= 2
                pt2 = np.empty(cap, dtype=np.int64)
                ps2 = np.empty(cap, dtype=np.int64)
                pt2[:npairs] = pt[:npairs]
                ps2[:npairs] = ps[:npairs]
                pt = pt2
                ps = ps2
            xt = tx[t]
            yt = ty[t]
            zt = tz[t]
            r2max = trad[t] * trad[t]
            for k in range(m):
                dx = bx[k] - xt
                dy = by[k] - yt
                dz = bz[k] - zt
                pt[npairs] = t
                ps[npairs] = bidx[k]
                npairs += dx * dx + dy * dy + dz * dz < r2max
    return pt[:npairs], ps[:npairs]


def candidate_pairs(grid, targets, radius):
    """Every (target, source) with the source within ``radius`` (per target) of the target, found
    on ``grid`` (the sources' grid; ``targets``: positions, of any particles, in the original
    coordinates -- with an open grid its bounds must include them, with a windowed one its
    ``window_of``). Returns (target index, source index into the grid's input), unordered; a
    source appears more than once for a target when several periodic images are within reach
    (radius over half the box). The test uses the grid's coordinates: callers that need an exact
    r < radius pass a radius with a margin and test again on their own distances."""
    tpos = grid.local(np.asarray(targets, dtype=np.float64).reshape(-1, 3))
    if grid.periodic and grid.shift is None:
        tpos = np.mod(tpos, grid.box)  # the images the cells' shifts refer to
    radius = np.ascontiguousarray(np.broadcast_to(np.asarray(radius, dtype=np.float64), (len(tpos),)))
    if len(tpos) == 0 or len(grid.order) == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    tcell = grid.cell_of(tpos)
    torder = np.argsort(tcell, kind="stable")
    ucell, ustart = np.unique(tcell[torder], return_index=True)
    ustart = np.append(ustart, len(torder)).astype(np.int64)
    pt, ps = _candidates(ucell.astype(np.int64), ustart, torder.astype(np.int64), np.ascontiguousarray(tpos[:, 0]),
                         np.ascontiguousarray(tpos[:, 1]), np.ascontiguousarray(tpos[:, 2]), radius, grid.nc,
                         grid.cs, grid.box, grid.periodic, grid.cell_start, grid.x, grid.y, grid.z)
    return pt, grid.order[ps]
