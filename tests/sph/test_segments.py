"""The per-target run skipping of the SPH loops' candidate lists (neighbours.candidates_within)
against a scan of every gathered candidate: the same list, entry for entry, so the sums over it
keep their bits."""
import numpy as np
import pytest
from numba import njit

from gadgetpy.sph.neighbours import Grid, alloc_buffers, alloc_segments, candidates_within, cell_boxes, gather_segments


@njit(cache=True)
def _lists(grid_nc, cs, box, periodic, start, x, y, z, h, radius, use_h):
    """Every particle's list by run skipping (buffer entries and r^2, ranges ``lstart``) and every
    cell's gathered candidates (positions as shifted into the buffers and sorted indices, ranges
    ``gstart``), for the full scan in numpy."""
    buffers = alloc_buffers(64)  # small: the buffers must grow
    segments = alloc_segments(64)
    n = x.size
    ncell = start.size - 1
    cellbox = cell_boxes(start, x, y, z, h, use_h)
    hcell = np.zeros(ncell)
    for c in range(ncell):
        for s in range(start[c], start[c + 1]):
            hcell[c] = max(hcell[c], h[s])
    lidx = np.empty(n * 64, dtype=np.int64)
    lr2 = np.empty(n * 64)
    lstart = np.zeros(n + 1, dtype=np.int64)
    gpos = np.empty((n * 64, 3))
    gidx = np.empty(n * 64, dtype=np.int64)
    gstart = np.zeros(ncell + 1, dtype=np.int64)
    for c in range(ncell):
        g0 = gstart[c]
        gstart[c + 1] = g0
        if start[c + 1] == start[c]:
            continue
        m, nseg, buffers, segments = gather_segments(c, radius, hcell[c], hcell, use_h, grid_nc, cs, box, periodic,
                                                     start, cellbox, x, y, z, h, buffers, segments)
        bx, by, bz, bidx, idx, r2 = buffers  # (the loops' list buffers: as large as the gather)
        while g0 + m > gidx.size:
            gpos2 = np.empty((2 * gidx.size, 3))
            gidx2 = np.empty(2 * gidx.size, dtype=np.int64)
            gpos2[:g0] = gpos[:g0]
            gidx2[:g0] = gidx[:g0]
            gpos = gpos2
            gidx = gidx2
        for k in range(m):
            gpos[g0 + k, 0] = bx[k]
            gpos[g0 + k, 1] = by[k]
            gpos[g0 + k, 2] = bz[k]
            gidx[g0 + k] = bidx[k]
        gstart[c + 1] = g0 + m
        for i in range(start[c], start[c + 1]):
            lim = h[i] if use_h else radius
            nn = candidates_within(x[i], y[i], z[i], lim, use_h, nseg, segments, buffers, idx, r2)
            l0 = lstart[i]
            while l0 + nn > lidx.size:
                lidx2 = np.empty(2 * lidx.size, dtype=np.int64)
                lr22 = np.empty(2 * lidx.size)
                lidx2[:l0] = lidx[:l0]
                lr22[:l0] = lr2[:l0]
                lidx = lidx2
                lr2 = lr22
            for q in range(nn):
                lidx[l0 + q] = bidx[idx[q]]
                lr2[l0 + q] = r2[q]
            lstart[i + 1] = l0 + nn
    return lidx, lr2, lstart, gpos, gidx, gstart


@pytest.mark.parametrize("box", [np.array([1.0, 0.5, 0.25]), None])
@pytest.mark.parametrize("use_h", [False, True])
def test_run_skipping_keeps_every_candidate_in_order(box, use_h):
    rng = np.random.default_rng(5)
    n = 1500
    ext = np.array([1.0, 0.5, 0.25])
    pos = rng.uniform(0, 1, (n, 3)) * ext
    pos[: n // 2] = 0.5 * ext + rng.normal(0, 0.03, (n // 2, 3))  # clustered: h from 0.01 to 0.15
    if box is not None:
        pos %= box
    h = np.exp(rng.uniform(np.log(0.01), np.log(0.15), n))
    grid = Grid(pos, box, 0.06, ids=np.arange(n))
    h_s = np.ascontiguousarray(h[grid.order])
    radius = 0.08
    lidx, lr2, lstart, gpos, gidx, gstart = _lists(grid.nc, grid.cs, grid.box, grid.periodic, grid.cell_start,
                                                   grid.x, grid.y, grid.z, h_s, radius, use_h)
    total = 0
    for i in range(n):  # the full scan of the cell's candidates, with the loops' test
        c = grid.cell[i]
        p, j = gpos[gstart[c]:gstart[c + 1]], gidx[gstart[c]:gstart[c + 1]]
        dx, dy, dz = p[:, 0] - grid.x[i], p[:, 1] - grid.y[i], p[:, 2] - grid.z[i]
        d2 = dx * dx + dy * dy + dz * dz
        if use_h:
            hm = np.maximum(h_s[i], h_s[j])
            keep = (d2 < hm * hm) & (d2 > 0.0)
        else:
            keep = d2 < radius * radius
        got = slice(lstart[i], lstart[i + 1])
        np.testing.assert_array_equal(lidx[got], j[keep])
        assert lr2[got].tobytes() == d2[keep].tobytes()
        total += int(keep.sum())
    assert total > 20 * n  # the lists hold real neighbours (about 20 or more each)
