"""Tree walk over groups of targets (numba, parallel over groups, deterministic).

For each group of targets (a tree node with at most ``groupsize`` particles) the tree is walked
once, producing one interaction list: accepted nodes (monopole + quadrupole, Newtonian) and
opened leaf buckets (particle ranges, spline-softened). Every active target of the group then
sums over that list in a tight loop, in a fixed order, by one thread: the same input gives the
same bits whatever the number of threads.

Opening criteria (tested for the group as a whole, conservatively: r is the distance from the
node's centre of mass to the group's bounding box, |a_old| the smallest in the group):
- geometric (Barnes & Hut 1986): open if l > theta r;
- relative (GADGET-2 paper, Springel 2005, eq. 18): open if G M l^2 / r^4 > alpha |a_old|,
  and (GADGET-4's ErrTolThetaMax) if l > theta_max r.
A node is always opened
- when the group's bounding box reaches into the node's cube extended to 0.6 l in each
  dimension (GADGET's box-overlap safeguard, Springel 2005 sect. 3.1);
- when any of its particles may lie within the spline support max(h_target, h_node) of a
  target (distance between the group box and the node cube below that support), so accepted
  nodes are exactly Newtonian and softening is applied only pairwise, with max(h_i, h_j);
- in periodic boxes, when l > 0.35 of the shortest box length, so that the tabulated Ewald
  correction, applied at the node's nearest image, stays in its smooth domain.
Periodic boxes use the nearest image plus the Ewald correction (``ewald.py``) for every node
and particle interaction, like GADGET-2.
"""
import math

import numpy as np
from numba import njit, prange

from gadgetpy.gravity.ewald import interpolate
from gadgetpy.gravity.softening import spline_kernel


@njit(cache=True)
def make_groups(count, nxt, groupsize):
    """Tree nodes that form the target groups: the largest nodes with <= groupsize particles
    (or leaves), in preorder; they partition the particles."""
    nn = count.shape[0]
    out = np.empty(nn, dtype=np.int64)
    ng = 0
    i = 0
    while i < nn:
        if count[i] <= groupsize or nxt[i] == i + 1:
            out[ng] = i
            ng += 1
            i = nxt[i]
        else:
            i += 1
    return out[:ng].copy()


@njit(cache=True)
def _grow(a, cap):
    b = np.empty(cap, dtype=a.dtype)
    b[: a.shape[0]] = a
    return b


@njit(cache=True, inline="always")
def _wrap(d, L, half, periodic):
    if periodic:
        if d > half:
            d -= L
        elif d < -half:
            d += L
    return d


@njit(cache=True)
def _walk_group(gc, gw, hg, amin, geo, mode, theta2, alpha_over_G, thetamax2, periodic, L, half,
                lopen, nodegeo, nodemass, start, count, nxt, nlist, rlist):
    """Interaction list of one group: (node list, nnodes, leaf-node list, nleaves)."""
    nn = nxt.shape[0]
    nnod = 0
    nleaf = 0
    i = 0
    while i < nn:
        l = nodegeo[i, 3]
        m = nodemass[i]
        opened = False
        if m == 0.0:  # empty of mass: skip it entirely
            i = nxt[i]
            continue
        # box-overlap safeguard (extended node box) and distance group box <-> node cube
        inside = True
        rb2 = 0.0
        for k in range(3):
            d = abs(_wrap(nodegeo[i, k] - gc[k], L[k], half[k], periodic))
            if d >= 0.6 * l + gw[k]:
                inside = False
            e = d - 0.5 * l - gw[k]
            if e > 0.0:
                rb2 += e * e
        if inside:
            opened = True
        else:
            hmax = max(hg, nodegeo[i, 7])
            if rb2 < hmax * hmax:
                opened = True
            elif periodic and l > lopen:
                opened = True
            else:
                r2 = 0.0
                for k in range(3):
                    d = abs(_wrap(nodegeo[i, 4 + k] - gc[k], L[k], half[k], periodic)) - gw[k]
                    if d > 0.0:
                        r2 += d * d
                l2 = l * l
                if geo or mode == 0:
                    opened = l2 > theta2 * r2
                else:
                    # G M l^2 / r^4 > alpha |a_old|  <=>  M l^2 > (alpha / G) |a_old| r^4
                    opened = m * l2 > alpha_over_G * amin * r2 * r2 or l2 > thetamax2 * r2
        if opened:
            if nxt[i] == i + 1:  # leaf bucket: its particles
                if nleaf == rlist.shape[0]:
                    rlist = _grow(rlist, 2 * rlist.shape[0])
                rlist[nleaf] = i
                nleaf += 1
                i = nxt[i]
            else:
                i += 1
        else:
            if nnod == nlist.shape[0]:
                nlist = _grow(nlist, 2 * nlist.shape[0])
            nlist[nnod] = i
            nnod += 1
            i = nxt[i]
    return nlist, nnod, rlist, nleaf


@njit(parallel=True, cache=True)
def tree_walk(pos, mass, hsoft, active, aold, geo, mode, theta, alpha, thetamax, G,
              periodic, L, ewtable, ewen, psi0,
              groups, nodegeo, nodemass, nodequad, start, count, nxt, nchunks):
    """Accelerations, potentials and interaction counts of the active particles (sorted order).

    nodegeo (nn, 8): centre xyz, side length, centre of mass xyz, hmax; nodemass (nn,);
    nodequad (nn, 6) traceless quadrupole xx, yy, zz, xy, xz, yz.
    Returns acc (n,3), pot (n,), nint (n,), nbad (number of coincident pairs at zero softening).
    """
    n = pos.shape[0]
    acc = np.zeros((n, 3))
    pot = np.zeros(n)
    nint = np.zeros(n, dtype=np.int64)
    bad = np.zeros(nchunks, dtype=np.int64)
    half = 0.5 * L
    halfinv = 2.0 / L
    lopen = 0.35 * L.min()
    theta2 = theta * theta
    thetamax2 = thetamax * thetamax
    alpha_over_G = alpha / G
    ngroups = groups.shape[0]
    for c in prange(nchunks):
        nlist = np.empty(1024, dtype=np.int64)
        rlist = np.empty(256, dtype=np.int64)
        gc = np.empty(3)
        gw = np.empty(3)
        for g in range(c, ngroups, nchunks):
            nd = groups[g]
            s = start[nd]
            e = s + count[nd]
            lo0 = np.inf
            lo1 = np.inf
            lo2 = np.inf
            hi0 = -np.inf
            hi1 = -np.inf
            hi2 = -np.inf
            amin = np.inf
            hg = 0.0
            nact = 0
            for t in range(s, e):
                if active[t]:
                    nact += 1
                    lo0 = min(lo0, pos[t, 0])
                    lo1 = min(lo1, pos[t, 1])
                    lo2 = min(lo2, pos[t, 2])
                    hi0 = max(hi0, pos[t, 0])
                    hi1 = max(hi1, pos[t, 1])
                    hi2 = max(hi2, pos[t, 2])
                    amin = min(amin, aold[t])
                    hg = max(hg, hsoft[t])
            if nact == 0:
                continue
            gc[0] = 0.5 * (lo0 + hi0)
            gc[1] = 0.5 * (lo1 + hi1)
            gc[2] = 0.5 * (lo2 + hi2)
            gw[0] = 0.5 * (hi0 - lo0)
            gw[1] = 0.5 * (hi1 - lo1)
            gw[2] = 0.5 * (hi2 - lo2)
            nlist, nnod, rlist, nleaf = _walk_group(
                gc, gw, hg, amin, geo, mode, theta2, alpha_over_G, thetamax2, periodic, L, half,
                lopen, nodegeo, nodemass, start, count, nxt, nlist, rlist)
            npart = 0
            for q in range(nleaf):
                npart += count[rlist[q]]
            for t in range(s, e):
                if not active[t]:
                    continue
                xi = pos[t, 0]
                yi = pos[t, 1]
                zi = pos[t, 2]
                hi = hsoft[t]
                ax = 0.0
                ay = 0.0
                az = 0.0
                ph = 0.0
                # particles of opened leaves: spline-softened with max(h_i, h_j)
                for q in range(nleaf):
                    lf = rlist[q]
                    js = start[lf]
                    for j in range(js, js + count[lf]):
                        dx = _wrap(xi - pos[j, 0], L[0], half[0], periodic)
                        dy = _wrap(yi - pos[j, 1], L[1], half[1], periodic)
                        dz = _wrap(zi - pos[j, 2], L[2], half[2], periodic)
                        r2 = dx * dx + dy * dy + dz * dz
                        mj = mass[j]
                        h = max(hi, hsoft[j])
                        if r2 == 0.0:
                            if j == t:
                                continue
                            if h == 0.0:
                                bad[c] += 1
                                continue
                        gk, wk = spline_kernel(math.sqrt(r2), h)
                        ax -= mj * gk * dx
                        ay -= mj * gk * dy
                        az -= mj * gk * dz
                        ph += mj * wk
                        if periodic:
                            cx, cy, cz, cp = interpolate(dx, dy, dz, ewtable, halfinv, ewen)
                            ax += mj * cx
                            ay += mj * cy
                            az += mj * cz
                            ph += mj * cp
                # accepted nodes: monopole + quadrupole
                for q in range(nnod):
                    k = nlist[q]
                    dx = _wrap(xi - nodegeo[k, 4], L[0], half[0], periodic)
                    dy = _wrap(yi - nodegeo[k, 5], L[1], half[1], periodic)
                    dz = _wrap(zi - nodegeo[k, 6], L[2], half[2], periodic)
                    r2 = dx * dx + dy * dy + dz * dz
                    rinv = 1.0 / math.sqrt(r2)
                    rinv2 = rinv * rinv
                    m = nodemass[k]
                    qxx = nodequad[k, 0]
                    qyy = nodequad[k, 1]
                    qzz = nodequad[k, 2]
                    qxy = nodequad[k, 3]
                    qxz = nodequad[k, 4]
                    qyz = nodequad[k, 5]
                    qrx = qxx * dx + qxy * dy + qxz * dz
                    qry = qxy * dx + qyy * dy + qyz * dz
                    qrz = qxz * dx + qyz * dy + qzz * dz
                    rqr = dx * qrx + dy * qry + dz * qrz
                    rinv3 = rinv * rinv2
                    rinv5 = rinv3 * rinv2
                    # phi = -M/r - (1/2) r.Q.r / r^5 ; a = -M r/r^3 + Q r / r^5 - (5/2) (r.Q.r) r / r^7
                    fm = m * rinv3 + 2.5 * rqr * rinv5 * rinv2
                    ax += qrx * rinv5 - fm * dx
                    ay += qry * rinv5 - fm * dy
                    az += qrz * rinv5 - fm * dz
                    ph -= m * rinv + 0.5 * rqr * rinv5
                    if periodic:
                        cx, cy, cz, cp = interpolate(dx, dy, dz, ewtable, halfinv, ewen)
                        ax += m * cx
                        ay += m * cy
                        az += m * cz
                        ph += m * cp
                if periodic:
                    ph += mass[t] * psi0  # the particle's own periodic images
                acc[t, 0] = G * ax
                acc[t, 1] = G * ay
                acc[t, 2] = G * az
                pot[t] = G * ph
                nint[t] = npart + nnod - 1
    return acc, pot, nint, bad.sum()
