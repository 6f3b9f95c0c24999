"""SPH density loop: smoothing lengths, densities, grad-h factors, div v and |curl v|.

For each active particle i (GADGET conventions: h is the support radius, W(r, h) = w(r/h)/h^3):

    N_i(h)  = (4 pi / 3) sum_j w(r_ij / h)             kernel-weighted neighbour number
    solve     N_i(h_i) = DesNumNgb  within +- MaxNumNgbDeviation   (GADGET-2/4 density.c;
              for equal masses this is (4 pi / 3) h^3 rho = DesNumNgb m)
    rho_i   = sum_j m_j W(r_ij, h_i)   (Wendland kernels: minus eps(N) m_i W(0, h_i), Dehnen & Aly 2012)
    f_i     = [1 + h_i / (3 rho_i) d rho_i / d h_i]^-1             (Springel & Hernquist 2002, eq. 7)
    div v_i = -(1 / rho_i) sum_j m_j (v_ij . x_ij) W'(r_ij, h_i) / r_ij
    |curl v_i| = (1 / rho_i) |sum_j m_j (v_ij x x_ij) W'(r_ij, h_i) / r_ij|
    pressure-entropy SPH (Hopkins 2013): y_i = sum_j m_j A_j^(1/gamma) W(r_ij, h_i) and dy_i/dh_i
              (Wendland kernels: minus eps(N) m_i A_i^(1/gamma) W(0, h_i)), and the number density's
              d n_i / d h_i, n_i = sum_j W(r_ij, h_i)

h is found per particle on one candidate list gathered once (all particles within a radius
R_i >= h_i): Newton-Raphson on N_i(h), falling back to bisection whenever a Newton step leaves the
bracket [lo, hi] known so far, which always terminates. A particle whose h would exceed its R_i
is returned with status NEED_RADIUS and a larger radius; the driver (module.py) gathers again.
"""
import math

import numpy as np
from numba import get_num_threads, njit, prange

from gadgetpy.sph.kernels import w_dw
from gadgetpy.sph.neighbours import alloc_buffers, alloc_segments, candidates_within, cell_boxes, gather_segments

OK, NEED_RADIUS, NO_CONVERGENCE = 0, 1, 2
MAX_ITER = 200
FOUR_PI_3 = 4.0 * math.pi / 3.0


@njit(cache=True, parallel=True)
def density_loop(tcells, crad, nc, cs, box, periodic, start, cellbox, x, y, z, vx, vy, vz, mass, weight, active,
                 hguess, rc, kid, ndes, dev, hmin, bias, want_y,
                 h_out, rho_out, f_out, divv_out, curl_out, nngb_out, y_out, dydh_out, dndh_out, status, rneed,
                 nthreads):
    # a thin parallel shell over blocks of target cells; the work is in the serial _density_block
    # (numba's parfor passes on the whole loop body cost three quarters of its compile time)
    nt = tcells.size
    nblocks = min(nt, 16 * nthreads)
    for b in prange(nblocks):
        _density_block(b * nt // nblocks, (b + 1) * nt // nblocks, tcells, crad, nc, cs, box, periodic, start, cellbox,
                       x, y, z, vx, vy, vz, mass, weight, active, hguess, rc, kid, ndes, dev, hmin, bias, want_y,
                       h_out, rho_out, f_out, divv_out, curl_out, nngb_out, y_out, dydh_out, dndh_out, status,
                       rneed)


@njit(cache=True, error_model="numpy")  # as numba compiles a prange body (no ZeroDivisionError checks)
def _density_block(t_begin, t_end, tcells, crad, nc, cs, box, periodic, start, cellbox, x, y, z, vx, vy, vz, mass,
                   weight, active, hguess, rc, kid, ndes, dev, hmin, bias, want_y,
                   h_out, rho_out, f_out, divv_out, curl_out, nngb_out, y_out, dydh_out, dndh_out, status, rneed):
    """The density loop over the target cells tcells[t_begin:t_end] (one thread's block)."""
    w0 = w_dw(kid, 0.0)[0]
    # np.int64(2048), not 2048: a literal argument compiles the callee once more (Literal[int])
    buffers = alloc_buffers(np.int64(2048))
    segments = alloc_segments(np.int64(2048))
    ck = np.empty(2048, dtype=np.int64)  # the final pass's list
    dummy = np.zeros(1)
    for t in range(t_begin, t_end):
        c = tcells[t]
        m, nseg, buffers, segments = gather_segments(c, crad[t], crad[t], dummy, False, nc, cs, box, periodic, start,
                                                     cellbox, x, y, z, dummy, buffers, segments)
        bx, by, bz, bidx, cj, cr = buffers
        if ck.size < cj.size:
            ck = np.empty(cj.size, dtype=np.int64)
        for i in range(start[c], start[c + 1]):
            if not active[i]:
                continue
            xi = x[i]
            yi = y[i]
            zi = z[i]
            r_c = rc[i]
            nn = candidates_within(xi, yi, zi, r_c, False, nseg, segments, buffers, cj, cr)
            for k in range(nn):  # r^2 -> r, once for all passes below
                cr[k] = math.sqrt(cr[k])
            # --- h iteration on the candidate list
            h = min(max(hguess[i], hmin), r_c)
            lo = 0.0
            hi = r_c
            hi_known = False
            st = NO_CONVERGENCE
            need = 0.0
            for it in range(MAX_ITER):
                hinv = 1.0 / h
                s = 0.0
                sd = 0.0
                for k in range(nn):
                    q = cr[k] * hinv
                    w, dw = w_dw(kid, q)
                    s += w
                    sd += q * dw
                nh = FOUR_PI_3 * s
                dndh = -FOUR_PI_3 * sd * hinv
                g = nh - ndes
                if abs(g) <= dev or (g > 0.0 and h <= hmin):
                    st = OK
                    break
                if g < 0.0:
                    lo = h
                else:
                    hi = h
                    hi_known = True
                if not hi_known and h >= r_c:
                    # the solution lies beyond the candidate radius: extrapolate with
                    # N ~ h^3 and ask for a new gather
                    est = h * (ndes / max(nh, 1.0)) ** (1.0 / 3.0)
                    need = min(max(1.15 * est, 1.26 * r_c), 4.0 * r_c)
                    st = NEED_RADIUS
                    break
                hn = h - g / dndh if dndh > 0.0 else -1.0
                if not (hn > lo and hn < hi):
                    if hi_known:
                        hn = 0.5 * (lo + hi)
                    else:
                        hn = min(1.26 * h, r_c)
                hn = max(hn, hmin)
                if hi_known and hi - lo <= 1e-15 * hi:
                    break
                h = hn
            # --- one more Newton step, free of charge: the final sums below are a kernel pass anyway,
            # so they are taken at h - g / (dN/dh) when h is inside the window. Newton converges
            # quadratically, so N(h) then meets DesNumNgb to O(g^2) instead of anywhere in +- dev:
            # the grad-h equations conserve energy only for h on the constraint (Springel &
            # Hernquist 2002; Sedov 24^3 loses 0.36 of its 1.19% energy error to a +-2 window,
            # docs/benchmarks.md). Should the step land farther from DesNumNgb than h was
            # (0.8% of the targets of Sod n=24, 2.5% of Sedov 24^3's), the sums are taken again at h.
            h_try = h
            if st == OK and g != 0.0 and dndh > 0.0 and h > hmin:
                hp = h - g / dndh
                if hp > hmin and hp <= r_c and hp > lo and (hp < hi or not hi_known):
                    h_try = hp
            for attempt in range(2):
                h_use = h_try if attempt == 0 else h
                hinv = 1.0 / h_use
                hinv3 = hinv * hinv * hinv
                hinv4 = hinv3 * hinv
                rho = 0.0
                drho = 0.0
                nsum = 0.0
                dnsum = 0.0
                dvx = 0.0
                cx = 0.0
                cy = 0.0
                cz = 0.0
                ysum = 0.0
                dysum = 0.0
                vxi = vx[i]
                vyi = vy[i]
                vzi = vz[i]
                # a candidate with q >= 1 adds exact zeros (w = dw = 0, and x + 0 = x: the sums start
                # at +0, so none is ever -0): the pass runs over the others, in the same order
                nk = 0
                for k in range(nn):
                    ck[nk] = k
                    nk += cr[k] * hinv < 1.0
                for kq in range(nk):
                    k = ck[kq]
                    r = cr[k]
                    q = r * hinv
                    w, dw = w_dw(kid, q)
                    kk = cj[k]
                    j = bidx[kk]
                    mj = mass[j]
                    rho += mj * w
                    dwh = -(3.0 * w + q * dw)  # h^4 dW/dh
                    drho += mj * dwh
                    nsum += w
                    dnsum += dwh
                    if want_y:
                        ysum += mj * weight[j] * w
                        dysum += mj * weight[j] * dwh
                    rinv = 1.0 / r if r > 0.0 else 0.0
                    fac = mj * dw * rinv  # * hinv4 later
                    dx = xi - bx[kk]
                    dy = yi - by[kk]
                    dz = zi - bz[kk]
                    ux = vxi - vx[j]
                    uy = vyi - vy[j]
                    uz = vzi - vz[j]
                    dvx += fac * (dx * ux + dy * uy + dz * uz)
                    cx += fac * (dz * uy - dy * uz)
                    cy += fac * (dx * uz - dz * ux)
                    cz += fac * (dy * ux - dx * uy)
                rho *= hinv3
                drho *= hinv4
                # Dehnen & Aly (2012) self-contribution correction (bias = 0 for the splines)
                rho -= bias * mass[i] * w0 * hinv3
                drho += 3.0 * bias * mass[i] * w0 * hinv4
                if attempt == 0 and h_try != h and abs(FOUR_PI_3 * nsum - ndes) > abs(g):
                    continue
                h = h_use
                break
            h_out[i] = h
            rho_out[i] = rho
            f_out[i] = 1.0 / (1.0 + h * drho / (3.0 * rho)) if rho > 0.0 else 1.0
            divv_out[i] = -dvx * hinv4 / rho
            curl_out[i] = math.sqrt(cx * cx + cy * cy + cz * cz) * hinv4 / rho
            nngb_out[i] = FOUR_PI_3 * nsum
            if want_y:
                # the same self-contribution correction as the density's
                ysum -= bias * mass[i] * weight[i] * w0
                dysum += 3.0 * bias * mass[i] * weight[i] * w0
            y_out[i] = ysum * hinv3
            dydh_out[i] = dysum * hinv4
            dndh_out[i] = dnsum * hinv4
            status[i] = st
            rneed[i] = need


def target_cells(active_sorted, cell_sorted, values_sorted=None):
    """Cells holding active particles (ascending) and the max of ``values`` over their active ones
    (``cell_sorted``: the grid's cell of each particle in sorted order, nondecreasing); without
    ``values`` only the cells."""
    act = np.flatnonzero(active_sorted)
    if act.size == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    cells = cell_sorted[act]
    first = np.flatnonzero(np.concatenate(([True], cells[1:] != cells[:-1])))  # runs: no sort needed
    if values_sorted is None:
        return cells[first].astype(np.int64), None
    return cells[first].astype(np.int64), np.maximum.reduceat(values_sorted[act], first)


@njit(cache=True)
def scatter_active(dst, src, order, active_sorted):
    """dst[order[s]] = src[s] for the active s: results in sorted order back to the original
    order, in one pass and without the index temporaries of numpy's fancy indexing."""
    for s in range(order.size):
        if active_sorted[s]:
            dst[order[s]] = src[s]


def compute_densities(grid, vel, mass, weight, active, hguess, out, kid, ndes, dev, hmin, bias, ids,
                      hmax_allowed, want_y=False, first_radius=1.1):
    """Smoothing lengths and densities of the ``active`` (bool mask, original order) particles on
    ``grid``; results are written into the arrays of ``out`` (dict, original order: h, rho, f, divv,
    curl, nngb, y, dydh, dndh, and reach: the largest radius searched; any subset) at the active entries. Returns the number of gather rounds. A particle
    that cannot find its neighbours raises UserError naming its ID and h."""
    from gadgetpy.errors import UserError

    order = grid.order
    n = order.size
    s_active = active[order].copy()
    s_vx = np.ascontiguousarray(vel[order, 0])
    s_vy = np.ascontiguousarray(vel[order, 1])
    s_vz = np.ascontiguousarray(vel[order, 2])
    s_mass = np.ascontiguousarray(mass[order])
    s_weight = np.ascontiguousarray(weight[order]) if weight is not None else np.ones(n)
    s_h = np.ascontiguousarray(np.maximum(hguess[order], hmin))
    s_rc = np.maximum(first_radius * s_h, hmin * (1.0 + 1e-12))
    res = {k: np.zeros(n) for k in ("h", "rho", "f", "divv", "curl", "nngb", "y", "dydh", "dndh")}
    status = np.zeros(n, dtype=np.int64)
    rneed = np.zeros(n)
    done = np.zeros(n, dtype=np.bool_)
    rounds = 0
    cellbox = cell_boxes(grid.cell_start, grid.x, grid.y, grid.z, np.zeros(1), False)
    todo = s_active
    s_reach = np.zeros(n)  # the largest radius searched around each target
    while True:
        rounds += 1
        s_reach = np.where(todo, np.maximum(s_reach, s_rc), s_reach)
        tcells, crad = target_cells(todo, grid.cell, s_rc)
        if tcells.size == 0:
            break
        density_loop(tcells, crad, grid.nc, grid.cs, grid.box, grid.periodic, grid.cell_start, cellbox, grid.x,
                     grid.y, grid.z, s_vx, s_vy, s_vz, s_mass, s_weight, todo, s_h, s_rc, kid, float(ndes), float(dev),
                     float(hmin), float(bias), want_y, res["h"], res["rho"], res["f"], res["divv"], res["curl"],
                     res["nngb"], res["y"], res["dydh"], res["dndh"], status, rneed, get_num_threads())
        bad = todo & (status == NO_CONVERGENCE)
        if bad.any():
            s = int(np.flatnonzero(bad)[0])
            raise UserError(f"SPH density: the smoothing-length iteration of gas particle ID {int(ids[order[s]])} did "
                            f"not converge (h = {res['h'][s]:.6g}, weighted neighbour number "
                            f"{res['nngb'][s]:.6g}, DesNumNgb = {ndes} +- {dev})")
        done |= todo & (status == OK)
        again = todo & (status == NEED_RADIUS)
        if not again.any():
            break
        if (rneed[again] > hmax_allowed).any():
            s = int(np.flatnonzero(again & (rneed > hmax_allowed))[0])
            raise UserError(f"SPH density: gas particle ID {int(ids[order[s]])} at {grid_position(grid, s)} cannot "
                            f"find its neighbours: smoothing length h = {res['h'][s]:.6g} holds a weighted "
                            f"neighbour number of {res['nngb'][s]:.6g} < DesNumNgb = {ndes} - {dev}, and h may not "
                            f"grow beyond {hmax_allowed:.6g} (too few gas particles around it)")
        s_h[again] = res["h"][again]
        s_rc[again] = rneed[again]
        todo = again
    res["reach"] = s_reach
    for k, arr in out.items():
        scatter_active(arr, res[k], order, s_active)
    return rounds


def grid_position(grid, s):
    return [float(grid.x[s]), float(grid.y[s]), float(grid.z[s])]
