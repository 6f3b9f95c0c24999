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
and particle interaction, like GADGET-2. The TreePM short-range mode (``rsplit`` > 0) instead
multiplies every interaction by the erfc split factors (nearest image, no Ewald correction) and
skips nodes beyond the cut-off ``rcut``; the long range comes from the mesh (``pm.py``).

Speed: the sources of a group are copied into contiguous buffers and the loop over the group's
targets is the innermost one, with branch-free arithmetic, so LLVM vectorises it (AVX2/512)
without reassociating any sum (fastmath stays off); error_model="numpy" removes numba's
division-by-zero checks, and no array is reassigned inside the walk loop (reference counting).
"""
import math

import numpy as np
from numba import njit, prange

from gadgetpy.gravity.ewald import interpolate


#: the source loops over a group's targets run over a multiple of this many targets (padded): LLVM
#: vectorises them 8 doubles wide (AVX-512) and leaves the remainder to scalar code at ~4x the cost
#: per pair (15 ns against 4 ns for the TreePM point masses), which groups with few active
#: targets were made of almost entirely. 8 is also a multiple of the AVX2 width (4).
LANES = 8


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


@njit(cache=True, inline="always")
def _wrap(d, L, half, periodic):
    if periodic:
        if d > half:
            d -= L
        elif d < -half:
            d += L
    return d


SKIP, ACCEPT, OPEN, OPEN_LEAF_FAR, OPEN_LEAF_NEAR = 0, 1, 2, 3, 4


@njit(cache=True, error_model="numpy", inline="always")
def node_decision(i, nodes, gcx, gcy, gcz, gwx, gwy, gwz, hg, amin, relative, theta2, alpha_over_G, thetamax2,
                  periodic, L, half, lopen, rcut2):
    """What the walk of a group (box centre gc, half-widths gw, largest softening hg, smallest
    |a_old| amin) does with node i: SKIP it (massless, or beyond the TreePM cut), ACCEPT its
    multipole, OPEN it (its children follow it in preorder), or open a leaf bucket whose
    particles are far (point masses) or near (softened pairs). Every test is monotonic in the
    group: a larger box, a larger hg or a smaller amin never opens fewer nodes, which is what
    lets a domain decide which of its nodes another domain's walks can open
    (``gadgetpy.gravity.let``)."""
    m = nodes[i, 7]
    if m == 0.0:  # no mass: nothing to add
        return SKIP
    l = nodes[i, 3]
    l2 = l * l
    if rcut2 < np.inf:
        cx = max(abs(_wrap(nodes[i, 0] - gcx, L[0], half[0], periodic)) - 0.5 * l - gwx, 0.0)
        cy = max(abs(_wrap(nodes[i, 1] - gcy, L[1], half[1], periodic)) - 0.5 * l - gwy, 0.0)
        cz = max(abs(_wrap(nodes[i, 2] - gcz, L[2], half[2], periodic)) - 0.5 * l - gwz, 0.0)
        if cx * cx + cy * cy + cz * cz > rcut2:
            return SKIP
    # distance from the centre of mass to the group box (nearest image)
    dx = max(abs(_wrap(nodes[i, 4] - gcx, L[0], half[0], periodic)) - gwx, 0.0)
    dy = max(abs(_wrap(nodes[i, 5] - gcy, L[1], half[1], periodic)) - gwy, 0.0)
    dz = max(abs(_wrap(nodes[i, 6] - gcz, L[2], half[2], periodic)) - gwz, 0.0)
    r2 = dx * dx + dy * dy + dz * dz
    if relative:
        # G M l^2 / r^4 > alpha |a_old|  <=>  M l^2 > (alpha / G) |a_old| r^4
        opened = m * l2 > alpha_over_G * amin * r2 * r2 or l2 > thetamax2 * r2
    else:
        opened = l2 > theta2 * r2
    leaf = int(nodes[i, 9]) == i + 1
    hmax = max(hg, nodes[i, 8])
    near = False
    # The safeguards can only trigger for a node whose centre of mass is within 1.1 l (per
    # axis) of the group box (overlap of the 0.6 l extended cube) or within hmax + sqrt(3) l
    # (softening reach of the cube): skip the test for the many nodes farther away.
    if (not opened or leaf) and (r2 < 3.63 * l2 or r2 <= (hmax + 1.7320508075688772 * l) ** 2):
        # box overlap (node cube extended to 0.6 l) and softening reach
        ex = abs(_wrap(nodes[i, 0] - gcx, L[0], half[0], periodic))
        ey = abs(_wrap(nodes[i, 1] - gcy, L[1], half[1], periodic))
        ez = abs(_wrap(nodes[i, 2] - gcz, L[2], half[2], periodic))
        inside = ex < 0.6 * l + gwx and ey < 0.6 * l + gwy and ez < 0.6 * l + gwz
        bx = max(ex - 0.5 * l - gwx, 0.0)
        by = max(ey - 0.5 * l - gwy, 0.0)
        bz = max(ez - 0.5 * l - gwz, 0.0)
        near = bx * bx + by * by + bz * bz <= hmax * hmax
        if inside or near:
            opened = True
    if periodic and l > lopen:
        opened = True
    if not opened:
        return ACCEPT
    if not leaf:
        return OPEN
    return OPEN_LEAF_NEAR if near else OPEN_LEAF_FAR


@njit(cache=True, error_model="numpy")
def _walk_group(gc, gw, hg, amin, geo, mode, theta2, alpha_over_G, thetamax2, periodic, L, half,
                lopen, rcut2, nodes, nlist, rlist, rnear):
    """Interaction list of one group into nlist (nodes) and rlist/rnear (leaves, near flags);
    returns (nnodes, nleaves), -1 for a list that is full (no arrays are reassigned in the loop:
    that would cost reference counting at every step).

    nodes (nn, 10): centre xyz, side l, centre of mass xyz, mass, hmax, next (as float).
    A leaf is "near" when its cube comes within the spline support of the group box (or holds
    targets): its pairs are softened; the particles of far leaves are exact point masses.
    TreePM short-range walk (rcut2 finite): nodes whose cube lies farther than sqrt(rcut2) from
    the group box are skipped with their whole subtree (GADGET's RCUT)."""
    nn = nodes.shape[0]
    nnod = 0
    nleaf = 0
    relative = mode == 1 and not geo
    i = 0
    while i < nn:
        d = node_decision(i, nodes, gc[0], gc[1], gc[2], gw[0], gw[1], gw[2], hg, amin, relative, theta2,
                          alpha_over_G, thetamax2, periodic, L, half, lopen, rcut2)
        if d == OPEN:
            i += 1
        elif d == SKIP:
            i = int(nodes[i, 9])
        elif d == ACCEPT:
            if nnod == nlist.shape[0]:
                return -1, nleaf
            nlist[nnod] = i
            nnod += 1
            i = int(nodes[i, 9])
        else:  # leaf bucket: its particles
            if nleaf == rlist.shape[0]:
                return nnod, -1  # list full: the caller enlarges it and walks again
            rlist[nleaf] = i
            rnear[nleaf] = d == OPEN_LEAF_NEAR
            nleaf += 1
            i = int(nodes[i, 9])
    return nnod, nleaf


@njit(cache=True, error_model="numpy")
def mark_opened(gc, gw, hg, amin, geo, mode, theta2, alpha_over_G, thetamax2, periodic, L, half, lopen, rcut2,
                nodes, opened):
    """The walk of one group without its lists: flag every node it opens (children needed) or
    every leaf whose particles it needs, in ``opened`` (or-ed in)."""
    nn = nodes.shape[0]
    relative = mode == 1 and not geo
    i = 0
    while i < nn:
        d = node_decision(i, nodes, gc[0], gc[1], gc[2], gw[0], gw[1], gw[2], hg, amin, relative, theta2,
                          alpha_over_G, thetamax2, periodic, L, half, lopen, rcut2)
        if d == OPEN:
            opened[i] = True
            i += 1
        else:
            if d == OPEN_LEAF_FAR or d == OPEN_LEAF_NEAR:
                opened[i] = True
            i = int(nodes[i, 9])


@njit(cache=True, error_model="numpy")
def _wrapv(d, L, half):
    # branch-free nearest image for |d| < L
    return d - L * (d > half) + L * (d < -half)


@njit(cache=True, error_model="numpy", inline="always")
def _ewald_add(tb, t, sx, sy, sz, m, L, half, ewtable, halfinv, ewen):
    """Nearest-image displacement of target t from a source, after adding the source's Ewald
    correction (force and potential) to the target's sums."""
    dx = _wrapv(tb[0, t] - sx, L[0], half[0])
    dy = _wrapv(tb[1, t] - sy, L[1], half[1])
    dz = _wrapv(tb[2, t] - sz, L[2], half[2])
    cx, cy, cz, cp = interpolate(dx, dy, dz, ewtable, halfinv, ewen)
    tb[4, t] += m * cx
    tb[5, t] += m * cy
    tb[6, t] += m * cz
    tb[7, t] += m * cp
    return dx, dy, dz


@njit(cache=True, error_model="numpy")
def _quad_sources(nt, tb, src, ns, periodic, L, half, ewtable, halfinv, ewen):
    """Accelerations/potentials from point masses with quadrupoles src (ns, 10): com xyz, M,
    Q xx yy zz xy xz yz. The loop over targets is innermost: no reduction, so it vectorises
    without reassociation (every target still sums its sources in list order)."""
    for j in range(ns):
        sx = src[j, 0]
        sy = src[j, 1]
        sz = src[j, 2]
        m = src[j, 3]
        qxx = src[j, 4]
        qyy = src[j, 5]
        qzz = src[j, 6]
        qxy = src[j, 7]
        qxz = src[j, 8]
        qyz = src[j, 9]
        if periodic:
            for t in range(nt):
                dx, dy, dz = _ewald_add(tb, t, sx, sy, sz, m, L, half, ewtable, halfinv, ewen)
                _quad_one(tb, t, dx, dy, dz, m, qxx, qyy, qzz, qxy, qxz, qyz)
        else:
            for t in range(nt):
                _quad_one(tb, t, tb[0, t] - sx, tb[1, t] - sy, tb[2, t] - sz,
                          m, qxx, qyy, qzz, qxy, qxz, qyz)


@njit(cache=True, error_model="numpy", inline="always")
def _quad_one(tb, t, dx, dy, dz, m, qxx, qyy, qzz, qxy, qxz, qyz):
    # phi = -M/r - (1/2) r.Q.r / r^5 ; a = -M r/r^3 + Q r / r^5 - (5/2) (r.Q.r) r / r^7
    r2 = dx * dx + dy * dy + dz * dz
    rinv = 1.0 / math.sqrt(r2)
    rinv2 = rinv * rinv
    qrx = qxx * dx + qxy * dy + qxz * dz
    qry = qxy * dx + qyy * dy + qyz * dz
    qrz = qxz * dx + qyz * dy + qzz * dz
    rqr = dx * qrx + dy * qry + dz * qrz
    rinv3 = rinv * rinv2
    rinv5 = rinv3 * rinv2
    fm = m * rinv3 + 2.5 * rqr * rinv5 * rinv2
    tb[4, t] += qrx * rinv5 - fm * dx
    tb[5, t] += qry * rinv5 - fm * dy
    tb[6, t] += qrz * rinv5 - fm * dz
    tb[7, t] -= m * rinv + 0.5 * rqr * rinv5


@njit(cache=True, error_model="numpy")
def _point_sources(nt, tb, src, ns, periodic, L, half, ewtable, halfinv, ewen):
    """Exact Newtonian point masses src (ns, 4): xyz, m (particles of far leaves)."""
    for j in range(ns):
        sx = src[j, 0]
        sy = src[j, 1]
        sz = src[j, 2]
        m = src[j, 3]
        if periodic:
            for t in range(nt):
                dx, dy, dz = _ewald_add(tb, t, sx, sy, sz, m, L, half, ewtable, halfinv, ewen)
                _point_one(tb, t, dx, dy, dz, m)
        else:
            for t in range(nt):
                _point_one(tb, t, tb[0, t] - sx, tb[1, t] - sy, tb[2, t] - sz, m)


@njit(cache=True, error_model="numpy", inline="always")
def _point_one(tb, t, dx, dy, dz, m):
    r2 = dx * dx + dy * dy + dz * dz
    rinv = 1.0 / math.sqrt(r2)
    mr3 = m * rinv * rinv * rinv
    tb[4, t] -= mr3 * dx
    tb[5, t] -= mr3 * dy
    tb[6, t] -= mr3 * dz
    tb[7, t] -= m * rinv


@njit(cache=True, error_model="numpy")
def _soft_sources(nt, tb, src, ns, periodic, L, half, ewtable, halfinv, ewen):
    """Spline-softened pairs (h = max(h_i, h_j)) with the particles src (ns, 5): xyz, m, h, of
    near leaves. Branch-free (selects) so that the loop over targets vectorises. The target's
    own particle is included: zero force, potential m w(0) (removed by the caller, as GADGET
    does). Returns the number of pairs at distance 0 with zero softening (incl. self pairs)."""
    nzero = 0
    for j in range(ns):
        sx = src[j, 0]
        sy = src[j, 1]
        sz = src[j, 2]
        m = src[j, 3]
        hj = src[j, 4]
        if periodic:
            for t in range(nt):
                dx, dy, dz = _ewald_add(tb, t, sx, sy, sz, m, L, half, ewtable, halfinv, ewen)
                nzero += _soft_one(tb, t, dx, dy, dz, m, max(tb[3, t], hj))
        else:
            for t in range(nt):
                nzero += _soft_one(tb, t, tb[0, t] - sx, tb[1, t] - sy, tb[2, t] - sz, m,
                                   max(tb[3, t], hj))
    return nzero


@njit(cache=True, error_model="numpy", inline="always")
def _soft_one(tb, t, dx, dy, dz, m, h, fs=1.0, fp=1.0):
    # the cubic-spline kernel of softening.spline_kernel, written with selects
    r2 = dx * dx + dy * dy + dz * dz
    r = math.sqrt(r2)
    rinv = 1.0 / r
    hinv = 1.0 / h
    u = r * hinv
    u2 = u * u
    h3inv = hinv * hinv * hinv
    g1 = h3inv * (10.666666666666666 + u2 * (32.0 * u - 38.4))
    w1 = hinv * (-2.8 + u2 * (5.333333333333333 + u2 * (6.4 * u - 9.6)))
    g2 = h3inv * (21.333333333333333 - 48.0 * u + 38.4 * u2 - 10.666666666666666 * u2 * u
                  - 0.06666666666666667 / (u2 * u))
    w2 = hinv * (-3.2 + 0.06666666666666667 / u
                 + u2 * (10.666666666666666 + u * (-16.0 + u * (9.6 - 2.1333333333333333 * u))))
    gs = g1 if u < 0.5 else g2
    ws = w1 if u < 0.5 else w2
    newton = r >= h
    g = rinv * rinv * rinv if newton else gs
    w = -rinv if newton else ws
    zero = r2 == 0.0 and h == 0.0
    g = 0.0 if r2 == 0.0 else g
    w = 0.0 if zero else w
    mg = m * g * fs
    tb[4, t] -= mg * dx
    tb[5, t] -= mg * dy
    tb[6, t] -= mg * dz
    tb[7, t] += m * w * fp
    return 1 if zero else 0


# --- TreePM short-range interactions: nearest image, no Ewald correction, the Newtonian
# kernel g(r) = 1/r replaced by erfc(r / 2 r_s) / r (GADGET-2 paper eq. 20-21). With
# u = r / (2 r_s), E = exp(-u^2), the radial derivatives give the factors
#   potential        f_p = erfc(u)
#   monopole force   f_s = erfc(u) + 2 u E / sqrt(pi)
#   quadrupole       f_q = f_s + 4 u^3 E / (3 sqrt(pi))           (Q r / r^5 and r.Q.r / r^5 terms)
#                    f_o = f_q + 8 u^5 E / (15 sqrt(pi))          (r.Q.r r / r^7 term)
# so that phi = -M f_p / r - (1/2) f_q r.Q.r / r^5 and
# a = -M f_s r / r^3 + f_q Q r / r^5 - (5/2) f_o (r.Q.r) r / r^7 (f = 1: the Newtonian formulas).
# (The trace of the quadrupole, which the tree does not store, would multiply the Laplacian of
# the short-range kernel, a Gaussian of width r_s: neglected, like the octupole.)

_TWO_SQRTPI = 1.1283791670955126  # 2 / sqrt(pi)

# The split factors are computed with branch-free polynomial arithmetic that LLVM vectorises
# (math.erfc and math.exp are library calls it cannot vectorise: with them the short-range
# sources cost 7-10 ns per pair against 1.5-3 ns for the Newtonian ones, ~90% of the TreePM
# walk). A table lookup (GADGET's shortrange_table) was tried too: LLVM does not vectorise
# the gathers here (AVX2 code), 10-17 ns per pair. The box lengths are read into scalars
# before the loops: read from the array inside, they are reloaded every iteration (tb may
# alias them) and that alone cost 3.5x on the point-mass loop.
#   E = exp(-u^2): exp(y)^64 with y = -u^2 / 64 in [-0.5625, 0] by its Taylor series to
#       degree 13 (relative error 4e-13 for u <= 6; u is clamped at 6, where the factors are
#       below 6e-13 of the Newtonian ones: beyond RCUT = 4.5 r_s, u = 2.25, nothing matters);
#   erfc(u) = t P5(t) E, t = 1 / (1 + p u) (Abramowitz & Stegun 7.1.26): absolute error
#       <= 1.5e-7 (measured 1.4e-7; test_treepm checks both against scipy).
# So the pair forces differ from the exact split by <= 1.5e-7 of the Newtonian pair force,
# three orders below the tree's opening error.
SPLIT_UCLAMP = 6.0


@njit(cache=True, error_model="numpy", inline="always")
def _exp_mu2(u):
    uc = min(u, SPLIT_UCLAMP)
    y = uc * uc * -0.015625
    p = 1.6059043836821613e-10
    p = p * y + 2.08767569878681e-09
    p = p * y + 2.505210838544172e-08
    p = p * y + 2.755731922398589e-07
    p = p * y + 2.7557319223985893e-06
    p = p * y + 2.48015873015873e-05
    p = p * y + 0.0001984126984126984
    p = p * y + 0.001388888888888889
    p = p * y + 0.008333333333333333
    p = p * y + 0.041666666666666664
    p = p * y + 0.16666666666666666
    p = p * y + 0.5
    p = p * y + 1.0
    p = p * y + 1.0
    p = p * p
    p = p * p
    p = p * p
    p = p * p
    p = p * p
    return p * p


@njit(cache=True, error_model="numpy", inline="always")
def _split2(u):
    """(f_p, 2 u E / sqrt(pi)) at u = r / (2 r_s): f_p = erfc(u) and f_s = f_p + the second."""
    e = _exp_mu2(u)
    t = 1.0 / (1.0 + 0.3275911 * u)
    fp = t * (0.254829592 + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027
                                                                       + t * 1.061405429)))) * e
    return fp, _TWO_SQRTPI * u * e


@njit(cache=True, error_model="numpy")
def split_factors(u):
    """(f_p, f_s, f_q, f_o) at the values u (1D array) as the short-range loops compute them
    (for tests)."""
    out = np.empty((4, u.shape[0]))
    for k in range(u.shape[0]):
        fp, e = _split2(u[k])
        u2 = u[k] * u[k]
        fs = fp + e
        fq = fs + 0.6666666666666666 * u2 * e
        out[0, k] = fp
        out[1, k] = fs
        out[2, k] = fq
        out[3, k] = fq + 0.26666666666666666 * u2 * u2 * e
    return out


@njit(cache=True, error_model="numpy", inline="always")
def _wraps(d, L, half):
    # nearest image for |d| < L (selects; scalars, not array reads, inside the loops)
    d = d - L if d > half else d
    return d + L if d < -half else d


@njit(cache=True, error_model="numpy", inline="always")
def _box_scalars(L, half):
    return L[0], L[1], L[2], half[0], half[1], half[2]


@njit(cache=True, error_model="numpy")
def _quad_sources_short(nt, tb, src, ns, L, half, inv2rs):
    Lx, Ly, Lz, hx, hy, hz = _box_scalars(L, half)
    for j in range(ns):
        sx = src[j, 0]
        sy = src[j, 1]
        sz = src[j, 2]
        m = src[j, 3]
        qxx = src[j, 4]
        qyy = src[j, 5]
        qzz = src[j, 6]
        qxy = src[j, 7]
        qxz = src[j, 8]
        qyz = src[j, 9]
        for t in range(nt):
            dx = _wraps(tb[0, t] - sx, Lx, hx)
            dy = _wraps(tb[1, t] - sy, Ly, hy)
            dz = _wraps(tb[2, t] - sz, Lz, hz)
            r2 = dx * dx + dy * dy + dz * dz
            rinv = 1.0 / math.sqrt(r2)
            u = r2 * rinv * inv2rs
            u2 = u * u
            fp, e = _split2(u)
            fs = fp + e
            fq = fs + 0.6666666666666666 * u2 * e
            fo = fq + 0.26666666666666666 * u2 * u2 * e
            rinv2 = rinv * rinv
            qrx = qxx * dx + qxy * dy + qxz * dz
            qry = qxy * dx + qyy * dy + qyz * dz
            qrz = qxz * dx + qyz * dy + qzz * dz
            rqr = dx * qrx + dy * qry + dz * qrz
            rinv3 = rinv * rinv2
            rinv5 = rinv3 * rinv2
            fm = m * fs * rinv3 + 2.5 * fo * rqr * rinv5 * rinv2
            fqr5 = fq * rinv5
            tb[4, t] += qrx * fqr5 - fm * dx
            tb[5, t] += qry * fqr5 - fm * dy
            tb[6, t] += qrz * fqr5 - fm * dz
            tb[7, t] -= m * fp * rinv + 0.5 * rqr * fqr5


@njit(cache=True, error_model="numpy")
def _point_sources_short(nt, tb, src, ns, L, half, inv2rs):
    Lx, Ly, Lz, hx, hy, hz = _box_scalars(L, half)
    for j in range(ns):
        sx = src[j, 0]
        sy = src[j, 1]
        sz = src[j, 2]
        m = src[j, 3]
        for t in range(nt):
            dx = _wraps(tb[0, t] - sx, Lx, hx)
            dy = _wraps(tb[1, t] - sy, Ly, hy)
            dz = _wraps(tb[2, t] - sz, Lz, hz)
            r2 = dx * dx + dy * dy + dz * dz
            rinv = 1.0 / math.sqrt(r2)
            fp, e = _split2(r2 * rinv * inv2rs)
            mr3 = m * (fp + e) * rinv * rinv * rinv
            tb[4, t] -= mr3 * dx
            tb[5, t] -= mr3 * dy
            tb[6, t] -= mr3 * dz
            tb[7, t] -= m * fp * rinv


@njit(cache=True, error_model="numpy")
def _soft_sources_short(nt, tb, src, ns, L, half, inv2rs):
    """Spline-softened pairs times the split factors (force f_s, potential f_p), as GADGET-2's
    short-range walk multiplies its softened pair force by the tabulated factor."""
    Lx, Ly, Lz, hx, hy, hz = _box_scalars(L, half)
    nzero = 0
    for j in range(ns):
        sx = src[j, 0]
        sy = src[j, 1]
        sz = src[j, 2]
        m = src[j, 3]
        hj = src[j, 4]
        for t in range(nt):
            dx = _wraps(tb[0, t] - sx, Lx, hx)
            dy = _wraps(tb[1, t] - sy, Ly, hy)
            dz = _wraps(tb[2, t] - sz, Lz, hz)
            fp, e = _split2(math.sqrt(dx * dx + dy * dy + dz * dz) * inv2rs)
            nzero += _soft_one(tb, t, dx, dy, dz, m, max(tb[3, t], hj), fp + e, fp)
    return nzero


@njit(cache=True)
def _grow2(a, cap):
    # element loops, not b[: a.shape[0]] = a: a slice assignment from an array makes numba
    # compile its shape-mismatch message formatting (string code, ~6 s per array rank)
    b = np.empty((cap, a.shape[1]), dtype=a.dtype)
    for i in range(a.shape[0]):
        for k in range(a.shape[1]):
            b[i, k] = a[i, k]
    return b


def walk_kind(ewtable, rsplit, rcut):
    """tree_walk's (ewtable, split) arguments: (ewtable, None) for Newtonian forces (rsplit <= 0),
    else (None, (split scale, cut-off) as floats) for the TreePM short range."""
    return (ewtable, None) if not rsplit > 0.0 else (None, (float(rsplit), float(rcut)))


@njit(parallel=True, cache=True, error_model="numpy")
def tree_walk(pos, mass, hsoft, active, aold, geo, mode, theta, alpha, thetamax, G,
              periodic, L, ewtable, ewen, psi0,
              groups, nodes, nodequad, start, count, chunk_order, maxgroup, split):
    """Accelerations, potentials and interaction counts of the active particles (sorted order).

    nodes (nn, 10): centre xyz, side length, centre of mass xyz, mass, hmax, next;
    nodequad (nn, 6) traceless quadrupole xx, yy, zz, xy, xz, yz. Groups are processed in
    nchunks chunks of consecutive groups (neighbours in space: the walks of one chunk reuse the
    cached top of the tree), taken in the order chunk_order (a permutation of the chunks).
    Exactly one of ewtable and split is None (``walk_kind``): split None: Newtonian forces,
    nearest image + the Ewald correction of ewtable when periodic; ewtable None: TreePM
    short-range forces (periodic only) with split = (r_s, rcut), split scale r_s > 0 and cut-off
    rcut (absolute length): erfc split factors, nearest image, no Ewald correction.
    The kind is chosen at compile time: numba's dead-branch pruning resolves "x is None" and
    "x is not None" for an argument x typed None (and only for that) before typing, so each
    kind's source loops sit under a test of the other kind's None argument and a scene compiles
    only the loops it uses (one specialisation of this kernel per kind).
    Returns acc (n,3), pot (n,), nint (n,), nbad (number of coincident pairs at zero softening),
    nmissing (opened nodes whose particles are not in the arrays: count < 0, a distributed tree
    whose owner's export was incomplete; zero on one rank).
    """
    n = pos.shape[0]
    acc = np.zeros((n, 3))
    pot = np.zeros(n)
    nint = np.zeros(n, dtype=np.int64)
    nchunks = chunk_order.shape[0]
    bad = np.zeros(nchunks, dtype=np.int64)
    missing = np.zeros(nchunks, dtype=np.int64)
    half = 0.5 * L
    halfinv = 2.0 / L
    lopen = 0.35 * L.min()
    theta2 = theta * theta
    thetamax2 = thetamax * thetamax
    alpha_over_G = alpha / G
    # tests of the arguments themselves (not of a copy): the form numba's pruning resolves
    if split is None:
        inv2rs = 0.0
        rcut2 = np.inf
    else:
        inv2rs = 0.5 / split[0]
        rcut2 = split[1] * split[1]
    ngroups = groups.shape[0]
    for ic in prange(nchunks):
        c = chunk_order[ic]
        nlist = np.empty(1024, dtype=np.int64)
        rlist = np.empty(256, dtype=np.int64)
        rnear = np.empty(256, dtype=np.bool_)
        srcn = np.empty((1024, 10))
        srcp = np.empty((1024, 4))
        srcs = np.empty((1024, 5))
        tb = np.empty((8, maxgroup + LANES))
        tidx = np.empty(maxgroup, dtype=np.int64)
        gc = np.empty(3)
        gw = np.empty(3)
        per = (ngroups + nchunks - 1) // nchunks
        for g in range(c * per, min((c + 1) * per, ngroups)):
            nd = groups[g]
            s = start[nd]
            e = s + count[nd]
            # counts start as np.int64(0), not 0: a literal 0 would be typed Literal[int](0) at
            # the source loops' call sites first and compile each of them once more
            nt = np.int64(0)
            amin = np.inf
            hg = 0.0
            for t in range(s, e):
                if active[t]:
                    tidx[nt] = t
                    tb[0, nt] = pos[t, 0]
                    tb[1, nt] = pos[t, 1]
                    tb[2, nt] = pos[t, 2]
                    tb[3, nt] = hsoft[t]
                    amin = min(amin, aold[t])
                    hg = max(hg, hsoft[t])
                    nt += 1
            if nt == 0:
                continue
            for k in range(3):
                lo = tb[k, 0]
                hi = tb[k, 0]
                for t in range(1, nt):
                    lo = min(lo, tb[k, t])
                    hi = max(hi, tb[k, t])
                gc[k] = 0.5 * (lo + hi)
                gw[k] = 0.5 * (hi - lo)
            # the source loops run over nv >= nt targets, a multiple of LANES: padding targets
            # (copies of the first one, with a softening > 0 so that they count no zero-distance
            # pair) whose sums are dropped. Every real target's sums are the same operations in
            # the same order either way (no fastmath: a vector lane rounds as the scalar code).
            nv = (nt + LANES - 1) // LANES * LANES
            for t in range(nt, nv):
                tb[0, t] = tb[0, 0]
                tb[1, t] = tb[1, 0]
                tb[2, t] = tb[2, 0]
                tb[3, t] = 1.0 if tb[3, 0] == 0.0 else tb[3, 0]
            for t in range(nv):
                tb[4, t] = 0.0
                tb[5, t] = 0.0
                tb[6, t] = 0.0
                tb[7, t] = 0.0
            while True:
                nnod, nleaf = _walk_group(
                    gc, gw, hg, amin, geo, mode, theta2, alpha_over_G, thetamax2, periodic, L,
                    half, lopen, rcut2, nodes, nlist, rlist, rnear)
                if nnod >= 0 and nleaf >= 0:
                    break
                if nnod < 0:
                    nlist = np.empty(2 * nlist.shape[0], dtype=np.int64)
                if nleaf < 0:
                    rlist = np.empty(2 * rlist.shape[0], dtype=np.int64)
                    rnear = np.empty(2 * rnear.shape[0], dtype=np.bool_)
            # gather the sources into contiguous buffers
            if srcn.shape[0] < nnod:
                srcn = _grow2(srcn, 2 * nnod)
            for q in range(nnod):
                k = nlist[q]
                srcn[q, 0] = nodes[k, 4]
                srcn[q, 1] = nodes[k, 5]
                srcn[q, 2] = nodes[k, 6]
                srcn[q, 3] = nodes[k, 7]
                for w in range(6):
                    srcn[q, 4 + w] = nodequad[k, w]
            npart = np.int64(0)
            nfar = np.int64(0)
            for q in range(nleaf):
                cnt = count[rlist[q]]
                if cnt < 0:  # a pruned node of a distributed tree: its owner did not send it
                    missing[c] += 1
                    cnt = 0
                npart += cnt
                if not rnear[q]:
                    nfar += cnt
            if srcp.shape[0] < nfar:
                srcp = _grow2(srcp, 2 * nfar)
            if srcs.shape[0] < npart - nfar:
                srcs = _grow2(srcs, 2 * (npart - nfar))
            nfar = np.int64(0)
            nnear = np.int64(0)
            for q in range(nleaf):
                lf = rlist[q]
                if rnear[q]:
                    for j in range(start[lf], start[lf] + max(count[lf], 0)):
                        srcs[nnear, 0] = pos[j, 0]
                        srcs[nnear, 1] = pos[j, 1]
                        srcs[nnear, 2] = pos[j, 2]
                        srcs[nnear, 3] = mass[j]
                        srcs[nnear, 4] = hsoft[j]
                        nnear += 1
                else:
                    for j in range(start[lf], start[lf] + max(count[lf], 0)):
                        srcp[nfar, 0] = pos[j, 0]
                        srcp[nfar, 1] = pos[j, 1]
                        srcp[nfar, 2] = pos[j, 2]
                        srcp[nfar, 3] = mass[j]
                        nfar += 1
            nzero = np.int64(0)
            if ewtable is not None:  # Newtonian (pruned in the TreePM kernel, ewtable None)
                nzero = _soft_sources(nv, tb, srcs, nnear, periodic, L, half, ewtable, halfinv, ewen)
            if split is not None:  # TreePM short range (pruned in the Newtonian kernel)
                nzero = _soft_sources_short(nv, tb, srcs, nnear, L, half, inv2rs)
            for t in range(nt):
                if tb[3, t] == 0.0:
                    nzero -= 1  # its own pair
                else:
                    # remove the self-interaction m w(0) = -2.8 m / epsilon... in units of h:
                    # w(0) = -2.8 / h (the target's own h = max(h_t, h_t))
                    tb[7, t] += mass[tidx[t]] * 2.8 / tb[3, t]
            bad[c] += nzero  # c is unique to this iteration
            if ewtable is not None:
                _point_sources(nv, tb, srcp, nfar, periodic, L, half, ewtable, halfinv, ewen)
                _quad_sources(nv, tb, srcn, nnod, periodic, L, half, ewtable, halfinv, ewen)
            if split is not None:
                _point_sources_short(nv, tb, srcp, nfar, L, half, inv2rs)
                _quad_sources_short(nv, tb, srcn, nnod, L, half, inv2rs)
            for t in range(nt):
                i = tidx[t]
                acc[i, 0] = G * tb[4, t]
                acc[i, 1] = G * tb[5, t]
                acc[i, 2] = G * tb[6, t]
                # (periodic: the self pair added the particle's own images, m psi(0); TreePM:
                # the mesh adds them)
                pot[i] = G * tb[7, t]
                nint[i] = npart + nnod - 1
    return acc, pot, nint, bad.sum(), missing.sum()
