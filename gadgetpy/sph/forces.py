"""SPH force loop: pressure forces, artificial viscosity, artificial conduction, signal velocity.

Density-entropy SPH (Springel & Hernquist 2002, eq. 8-9; GADGET-2 hydra.c), for each active i
over all j with r_ij < max(h_i, h_j), x_ij = x_i - x_j, v_ij = v_i - v_j:

    dv_i/dt = - sum_j m_j [ f_i P_i / rho_i^2 grad_i W(h_i) + f_j P_j / rho_j^2 grad_i W(h_j)
                            + Pi_ij (grad_i W(h_i) + grad_i W(h_j)) / 2 ]
    dA_i/dt = (gamma - 1) / rho_i^(gamma-1) * [ 1/2 sum_j m_j Pi_ij v_ij . (grad_i W(h_i) + grad_i W(h_j)) / 2
                                                 + du_i/dt|cond ]

Pressure-entropy SPH (Hopkins 2013, eq. 12 with x_i = m_i A_i^(1/gamma), y_i = sum_j x_j W(h_i) =
P_i^(1/gamma), number density n_i = sum_j W(h_i) fixing h):

    dv_i/dt = - sum_j (x_i x_j / m_i) [ (1 - c_i / x_j) y_i^(gamma-2) grad_i W(h_i)
                                       + (1 - c_j / x_i) y_j^(gamma-2) grad_i W(h_j) ] + viscosity,
    c_i = h_i / (3 n_i) (dy_i / dh_i) [1 + h_i / (3 n_i) dn_i / dh_i]^-1

(with x = m, y = rho this is the density-entropy equation above); the entropy equation is the
same with rho_i replaced by the pressure-weighted density y_i / A_i^(1/gamma).

Viscosity (Monaghan 1997 signal-velocity form, GADGET-2 eq. 14), for approaching pairs only:
    w_ij = v_ij . x_ij / r_ij < 0,  v_sig = c_i + c_j - 3 w_ij,  rho_ij = (rho_i + rho_j) / 2
    Pi_ij = -(alpha_i F_i + alpha_j F_j) / 4 * v_sig w_ij / rho_ij
with F the Balsara (1995) switch |div v| / (|div v| + |curl v| + 1e-4 c / h) (or 1), alpha the
constant ArtBulkViscConst or the per-particle time-dependent value.

Artificial conduction of internal energy (Price 2008, eq. 28):
    du_i/dt|cond = sum_j m_j alpha_c v_sig,u (u_i - u_j) / rho_ij (W'(r, h_i) + W'(r, h_j)) / 2
with v_sig,u = sqrt(|P_i - P_j| / rho_ij) (Price 2008), or, when self-gravity is on,
v_sig,u = |v_ij . x_ij| / r_ij (Wadsley, Veeravalli & Couchman 2008; Price et al. 2018), which
vanishes in a static hydrostatic atmosphere where the pressure form would mix it.

The signal velocity for the Courant step is max_j (c_i + c_j - 3 min(w_ij, 0)) as in GADGET-2, with
conduction on max_j (c_i + c_j - 3 min(w_ij, 0) + alpha_c v_sig,u): the pair exchange is
antisymmetric, so it conserves energy only when both members kick it over the same interval; a
cold particle next to a hot one otherwise sits on a step twice the hot one's (c_c + c_h against
the hot pairs' 2 c_h) and applies its rate of the step's start throughout while the hot partner's u
falls (Sedov, ArtCondConst 1, 16^3: +4.7% of the energy; with this speed the partners share the
step, tests/sph/test_conduction.py). The speed is symmetric in the pair; it does not force equal
steps in general (the two criteria differ by up to 2 / (1 + sqrt((gamma - 1) / gamma)) = 1.13 for
gamma 5/3 in a hot-cold pair, so the power-of-two bins can still split them): the limiter's factor 1
for the particles conduction changes strongly and the loss limit per step (module.py,
limiter_factors, COND_LOSS) do the rest (docs/benchmarks.md, "Conduction's energy").
Every pair term is computed by particle i from its own neighbour list; the pair formula is
antisymmetric, so momentum is conserved to round-off without a symmetric pair loop.
"""
import math

import numpy as np
from numba import get_num_threads, njit, prange

from gadgetpy.sph.kernels import w_dw
from gadgetpy.sph.neighbours import alloc_buffers, alloc_segments, candidates_within, cell_boxes, gather_segments


@njit(cache=True, parallel=True)
def force_loop(tcells, crad, hcell, nc, cs, box, periodic, start, cellbox, x, y, z, vx, vy, vz, mass, h, hinv_all,
               hinv4_all, rho, pterm, csnd, avisc, u, pres, active, kid, cond_alpha, cond_mode, pe, xw, cpe, hubble_a2,
               fac_mu, ax, ay, az, dvisc, dcond, vsigmax, nngb, nthreads):
    # a thin parallel shell over blocks of target cells; the work is in the serial _force_block
    # (numba's parfor passes on the whole loop body cost three quarters of its compile time)
    nt = tcells.size
    nblocks = min(nt, 16 * nthreads)
    for b in prange(nblocks):
        _force_block(b * nt // nblocks, (b + 1) * nt // nblocks, tcells, crad, hcell, nc, cs, box, periodic, start,
                     cellbox, x, y, z, vx, vy, vz, mass, h, hinv_all, hinv4_all, rho, pterm, csnd, avisc, u, pres, active,
                     kid, cond_alpha, cond_mode, pe, xw, cpe, hubble_a2, fac_mu, ax, ay, az, dvisc, dcond, vsigmax, nngb)


@njit(cache=True, error_model="numpy")  # as numba compiles a prange body (no ZeroDivisionError checks)
def _force_block(t_begin, t_end, tcells, crad, hcell, nc, cs, box, periodic, start, cellbox, x, y, z, vx, vy, vz, mass,
                 h, hinv_all, hinv4_all, rho, pterm, csnd, avisc, u, pres, active, kid, cond_alpha, cond_mode, pe, xw,
                 cpe, hubble_a2, fac_mu, ax, ay, az, dvisc, dcond, vsigmax, nngb):
    """The force loop over the target cells tcells[t_begin:t_end] (one thread's block); hinv_all
    and hinv4_all are 1 / h and its fourth power, per particle (sorted order)."""
    buffers = alloc_buffers(np.int64(2048))  # not a literal: see density._density_block
    segments = alloc_segments(np.int64(2048))
    for t in range(t_begin, t_end):
        c = tcells[t]
        m, nseg, buffers, segments = gather_segments(c, crad[t], hcell[c], hcell, True, nc, cs, box, periodic, start,
                                                     cellbox, x, y, z, h, buffers, segments)
        bx, by, bz, bidx, nb, r2buf = buffers
        for i in range(start[c], start[c + 1]):
            if not active[i]:
                continue
            xi = x[i]
            yi = y[i]
            zi = z[i]
            hi = h[i]
            # neighbours: 0 < r < max(h_i, h_j)
            nn = candidates_within(xi, yi, zi, hi, True, nseg, segments, buffers, nb, r2buf)
            hinv = hinv_all[i]
            hinv4 = hinv4_all[i]
            vxi = vx[i]
            vyi = vy[i]
            vzi = vz[i]
            pi_ = pterm[i]
            ci = csnd[i]
            ai = avisc[i]
            rhoi = rho[i]
            ui = u[i]
            pri = pres[i]
            mi = mass[i]
            xi_w = xw[i]
            ci_pe = cpe[i]
            sx = 0.0
            sy = 0.0
            sz = 0.0
            svisc = 0.0
            scond = 0.0
            vmax = ci
            for kk in range(nn):
                k = nb[kk]
                j = bidx[k]
                dx = xi - bx[k]
                dy = yi - by[k]
                dz = zi - bz[k]
                r2 = r2buf[kk]  # (the same sum as dx * dx + dy * dy + dz * dz: (-a)^2 = a^2)
                r = math.sqrt(r2)
                rinv = 1.0 / r
                dwi = w_dw(kid, r * hinv)[1] * hinv4
                dwj = w_dw(kid, r * hinv_all[j])[1] * hinv4_all[j]
                ux = vxi - vx[j]
                uy = vyi - vy[j]
                uz = vzi - vz[j]
                # comoving runs: with the Hubble flow (a^2 H r^2), in GADGET-2's scaled units
                vdotr = dx * ux + dy * uy + dz * uz + hubble_a2 * r2
                wij = min(vdotr, 0.0) * rinv * fac_mu
                vsig = ci + csnd[j] - 3.0 * wij
                vmax = max(vmax, vsig)
                rhoij = 0.5 * (rhoi + rho[j])
                visc = -0.25 * (ai + avisc[j]) * vsig * wij / rhoij
                mj = mass[j]
                dwbar = 0.5 * (dwi + dwj)
                hfc_visc = mj * visc * dwbar * rinv
                if pe:
                    xj = xw[j]
                    hfc = hfc_visc + xi_w / mi * ((xj - ci_pe) * pi_ * dwi + xj * (1.0 - cpe[j] / xi_w) *
                                                  pterm[j] * dwj) * rinv
                else:
                    hfc = hfc_visc + mj * (pi_ * dwi + pterm[j] * dwj) * rinv
                sx -= hfc * dx
                sy -= hfc * dy
                sz -= hfc * dz
                svisc += 0.5 * hfc_visc * vdotr
                if cond_alpha > 0.0:
                    if cond_mode == 0:
                        vsu = math.sqrt(abs(pri - pres[j]) / rhoij)
                    else:
                        vsu = abs(vdotr) * rinv * fac_mu
                    scond += mj * cond_alpha * vsu * (ui - u[j]) / rhoij * dwbar
                    vmax = max(vmax, vsig + cond_alpha * vsu)
            ax[i] = sx
            ay[i] = sy
            az[i] = sz
            dvisc[i] = svisc
            dcond[i] = scond
            vsigmax[i] = vmax
            nngb[i] = nn


def compute_forces(grid, hcell, crad_all, vel, mass, h, rho, pterm, csnd, avisc, u, pres, active, kid, cond_alpha,
                   cond_mode, xw=None, cpe=None, hubble_a2=0.0, fac_mu=1.0):
    """Accelerations, viscous and conductive du/dt and the maximum signal velocity of the active
    (bool mask, original order) particles. Density-entropy SPH: pterm = f P / rho^2. Pressure-
    entropy SPH (xw and cpe given): pterm = y^(gamma-2), xw = m A^(1/gamma), cpe = the grad-h
    coefficient c_i of the module docstring. Returns (acc (N,3), dudt_visc, dudt_cond, vsigmax, nngb)
    in original order (zeros for inactive particles). Comoving runs (positions comoving, ``vel`` the
    canonical momentum a^2 dx/dt, comoving rho and pressure): hubble_a2 = a^2 H(a), fac_mu =
    a^(3 (gamma - 1) / 2) / a and csnd = sqrt(gamma P / rho) of the comoving P and rho (see
    module.py); the defaults are the non-comoving equations, bit for bit."""
    order = grid.order
    n = order.size
    s_active = active[order].copy()
    from gadgetpy.sph.density import scatter_active, target_cells

    tcells, _ = target_cells(s_active, grid.cell)
    crad = crad_all[tcells]  # (every particle of a cell has its cell's reach: the max over its active ones)
    s = {}
    pe = xw is not None
    for name, arr in (("mass", mass), ("h", h), ("rho", rho), ("pterm", pterm), ("csnd", csnd), ("avisc", avisc),
                      ("u", u), ("pres", pres)) + ((("xw", xw), ("cpe", cpe)) if pe else ()):
        s[name] = np.ascontiguousarray(arr[order])
    if not pe:
        s["xw"] = s["cpe"] = np.zeros(n)
    out = [np.zeros(n) for _ in range(6)]
    nngb = np.zeros(n, dtype=np.int64)
    hinv = 1.0 / s["h"]
    hinv4 = hinv * hinv * hinv * hinv  # (the loop's old per-pair 1 / h_j and product, to the bit)
    cellbox = cell_boxes(grid.cell_start, grid.x, grid.y, grid.z, s["h"], True)
    force_loop(tcells, crad, hcell, grid.nc, grid.cs, grid.box, grid.periodic, grid.cell_start, cellbox, grid.x,
               grid.y, grid.z, np.ascontiguousarray(vel[order, 0]), np.ascontiguousarray(vel[order, 1]),
               np.ascontiguousarray(vel[order, 2]), s["mass"], s["h"], hinv, hinv4, s["rho"], s["pterm"], s["csnd"], s["avisc"],
               s["u"], s["pres"], s_active, kid, float(cond_alpha), int(cond_mode), pe, s["xw"], s["cpe"],
               float(hubble_a2), float(fac_mu), out[0],
               out[1], out[2], out[3], out[4], out[5], nngb, get_num_threads())
    res = [np.zeros(n) for _ in range(6)]
    for k in range(6):
        scatter_active(res[k], out[k], order, s_active)
    nres = np.zeros(n, dtype=np.int64)
    nres[order] = nngb  # (zeros where inactive)
    return np.column_stack(res[:3]), res[3], res[4], res[5], nres
