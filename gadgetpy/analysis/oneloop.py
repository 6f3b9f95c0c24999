"""One-loop perturbation theory for the modes of a periodic box: what its large-scale shells
should read at late times.

    ratio = one_loop_ratio(power, box, n, shells=3)    # per shell: (P_L + P22 + P13) / P_L

Why: a box's fundamental modes are not linear at z = 0 unless the box is large, and how far
they depart depends on which modes the box has. Standard perturbation theory to one loop
(Jain & Bertschinger 1994; Bernardeau et al. 2002, Phys. Rep. 367, 1, eqs. 158 and 160):

    P22(k) = 2 int d^3q / (2 pi)^3  F2(q, k - q)^2 P_L(q) P_L(|k - q|)
    P13(k) = P_L(k) k^3 / (252 (2 pi)^2) int_0^inf dr P_L(k r) f(r),
    f(r)   = 12 / r^2 - 158 + 100 r^2 - 42 r^4 + 3 / r^3 (r^2 - 1)^3 (7 r^2 + 2) ln|(1 + r) / (1 - r)|,

F2(q1, q2) = 5/7 + mu / 2 (q1 / q2 + q2 / q1) + 2/7 mu^2. In a box the integrals are sums over
the box's own modes, int d^3q / (2 pi)^3 -> (1 / V) sum_q, over the modes the ICs populate
(``ic.cosmo_box.nyquist_mask``: |q_i| < pi n / L, q != 0). P13 with d^3q = 4 pi k^3 r^2 dr:

    P13(k) = P_L(k) / (504 V) sum_q P_L(q) f(q / k) / (q / k)^2

(f -> -168 for r -> 0, modes q << k: P13 -> -k^2 sigma_psi^2 P_L, the displacement by long
modes, which P22 cancels; f -> -488/5 for r -> infinity, q >> k: -(61/105) k^2 sigma_psi^2 P_L,
the damping by short modes; sigma_psi^2 = (1 / 3V) sum_q P_L(q) / q^2 over those modes). P22 runs over the vectors k of a shell and every q with k - q also a box mode.

For a fixed-amplitude ICs pair (``cosmo-box --fixed-amplitude``, with its ``--invert-phases``
partner) the one-loop mean over phases is this same sum; one pair scatters about it by the
realisation's fluctuation of |delta_2|^2 and 2 Re(delta_1* delta_3), not by the linear cosmic
variance. The ratio uses P_L at z = 0 scaled by D(a)^2 (``growth``), EdS kernels (accurate to
~1% of the one-loop terms in LCDM).
"""
import numpy as np


def f13(r):
    """The P13 kernel f(r) above, with its series where the closed form cancels badly:
    f = -168 + 928/5 r^2 - 4512/35 r^4 (r < 0.02), f = -488/5 + 96/5 u^2 - 160/21 u^4
    - 1376/1155 u^6 with u = 1/r (r > 50); series by expanding the logarithm."""
    r = np.asarray(r, dtype=np.float64)
    out = np.empty_like(r)
    small, large = r < 0.02, r > 50.0
    mid = ~(small | large)
    x = r[mid]
    with np.errstate(divide="ignore"):
        log = np.log(np.abs((1.0 + x) / (1.0 - x)))
    log = np.where(x == 1.0, 0.0, log)  # (r^2 - 1)^3 log|...| -> 0 at r = 1
    out[mid] = (12.0 / x**2 - 158.0 + 100.0 * x**2 - 42.0 * x**4
                + 3.0 / x**3 * (x * x - 1.0) ** 3 * (7.0 * x * x + 2.0) * log)
    s2 = r[small] ** 2
    out[small] = -168.0 + 928.0 / 5.0 * s2 - 4512.0 / 35.0 * s2 * s2
    u2 = 1.0 / r[large] ** 2
    out[large] = -488.0 / 5.0 + 96.0 / 5.0 * u2 - 160.0 / 21.0 * u2 * u2 - 1376.0 / 1155.0 * u2**3
    return out


def _f2(q1, q2):
    """Symmetrised second-order kernel F2(q1, q2), q1 and q2 arrays of vectors (..., 3)."""
    n1 = np.sqrt(np.sum(q1 * q1, axis=-1))
    n2 = np.sqrt(np.sum(q2 * q2, axis=-1))
    mu = np.sum(q1 * q2, axis=-1) / (n1 * n2)
    return 5.0 / 7.0 + 0.5 * mu * (n1 / n2 + n2 / n1) + 2.0 / 7.0 * mu * mu


def _box_modes(n):
    """Integer wave vectors of the modes the ICs populate (full cube, not the rfft half)."""
    m = np.fft.fftfreq(n, 1.0 / n).astype(np.int64)
    keep = np.abs(m) < n // 2
    m = m[keep]
    grid = np.stack(np.meshgrid(m, m, m, indexing="ij"), axis=-1).reshape(-1, 3)
    return grid[np.any(grid != 0, axis=1)]


def one_loop_terms(power, box, n, kvec, growth=1.0):
    """P_L, P22 and P13 at each integer wave vector kvec (m, 3) of an n^3 box of side box
    (power: P_L(k) at z = 0 in the box's units; growth: D(a), P_L scales as D^2)."""
    kf = 2.0 * np.pi / box
    volume = box**3
    modes = _box_modes(n)
    qv = modes * kf
    q = np.sqrt(np.sum(qv * qv, axis=1))
    pq = power(q) * growth**2
    half = n // 2
    out = np.empty((len(kvec), 3))
    for j, m in enumerate(np.asarray(kvec, dtype=np.int64)):
        kv = m * kf
        k = float(np.sqrt(kv @ kv))
        pk = float(power(np.array([k]))[0]) * growth**2
        rest = m[None, :] - modes  # k - q in integer units: a box mode too (cube minus Nyquist planes)
        ok = np.all(np.abs(rest) < half, axis=1) & np.any(rest != 0, axis=1)
        rv = rest[ok] * kf
        rr = np.sqrt(np.sum(rv * rv, axis=1))
        p22 = 2.0 / volume * np.sum(_f2(qv[ok], rv) ** 2 * pq[ok] * power(rr) * growth**2)
        ratio = q / k
        p13 = pk / (504.0 * volume) * np.sum(pq * f13(ratio) / ratio**2)
        out[j] = pk, p22, p13
    return out


def one_loop_ratio(power, box, n, shells=3, growth=1.0):
    """Per shell of width 2 pi / box (the shells of ``analysis.power.bin_modes``), the mode-averaged
    (P_L + P22 + P13) / P_L and the two terms' shares: arrays (shells, 3) of ratio, P22/P_L, P13/P_L."""
    modes = _box_modes(n)
    kmag = np.sqrt(np.sum(modes * modes, axis=1))
    shell = np.rint(kmag).astype(np.int64)  # bin_modes centres shells on integer multiples of k_f
    rows = []
    for s in range(1, shells + 1):
        terms = one_loop_terms(power, box, n, modes[shell == s], growth)
        pl, p22, p13 = terms.sum(axis=0)
        rows.append(((pl + p22 + p13) / pl, p22 / pl, p13 / pl))
    return np.array(rows)
