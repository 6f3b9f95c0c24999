"""Helpers of the SPH tests: brute-force (O(N^2) numpy) twins of the interaction loops."""
import numpy as np

from gadgetpy.sph import kernels


def min_image(dx, box):
    if box is None:
        return dx
    return dx - box * np.round(dx / box)


def _pairs(pos, h, kid, box):
    """All pairs: separations x_i - x_j (minimum image), r, q = r / h_i, w(q), dw/dq."""
    n = len(pos)
    dx = min_image(pos[:, None, :] - pos[None, :, :], box)
    r = np.sqrt((dx**2).sum(-1))
    q = r / h[:, None]
    w, dw = kernels.kernel_values(kid, q.ravel())
    return dx, r, q, w.reshape(n, n), dw.reshape(n, n)


def brute_density(pos, vel, mass, h, kid, box, bias=0.0):
    """rho, f, div v, |curl v|, N(h) at given h, summing over all pairs (minimum image: valid
    for h < box / 2)."""
    dx, r, q, w, dw = _pairs(pos, h, kid, box)
    h3 = h[:, None] ** 3
    rho = (mass[None, :] * w / h3).sum(1)
    drho = (mass[None, :] * (-(3 * w + q * dw)) / h3 / h[:, None]).sum(1)
    w0 = kernels.kernel_values(kid, np.zeros(1))[0][0]
    rho -= bias * mass * w0 / h**3
    drho += 3 * bias * mass * w0 / h**4
    f = 1.0 / (1.0 + h * drho / (3 * rho))
    with np.errstate(invalid="ignore", divide="ignore"):
        fac = np.where(r > 0, mass[None, :] * dw / h[:, None] ** 4 / r, 0.0)
    dv = vel[:, None, :] - vel[None, :, :]
    divv = -(fac * (dx * dv).sum(-1)).sum(1) / rho
    curl = np.linalg.norm((fac[..., None] * np.cross(dx, dv)).sum(1), axis=1) / rho
    nngb = 4 * np.pi / 3 * w.sum(1)
    return rho, f, divv, curl, nngb


def _force_pairs(pos, h, kid, box):
    """Pairs 0 < r < max(h_i, h_j): separations, mask, r (1 elsewhere), W'(r, h_i), W'(r, h_j)."""
    n = len(pos)
    dx = min_image(pos[:, None, :] - pos[None, :, :], box)
    r = np.sqrt((dx**2).sum(-1))
    near = (r > 0) & (r < np.maximum(h[:, None], h[None, :]))
    rs = np.where(near, r, 1.0)
    dwi = kernels.kernel_values(kid, (rs / h[:, None]).ravel())[1].reshape(n, n) / h[:, None] ** 4
    dwj = kernels.kernel_values(kid, (rs / h[None, :]).ravel())[1].reshape(n, n) / h[None, :] ** 4
    return dx, near, rs, dwi, dwj


def brute_forces(pos, vel, mass, h, rho, pterm, csnd, avisc, u, pres, kid, box, cond_alpha=0.0, cond_mode=0):
    """Accelerations, viscous and conductive du/dt, max signal velocity by all pairs."""
    dx, near, rs, dwi, dwj = _force_pairs(pos, h, kid, box)
    dv = vel[:, None, :] - vel[None, :, :]
    vdotr = (dx * dv).sum(-1)
    wij = np.minimum(vdotr, 0) / rs
    vsig = csnd[:, None] + csnd[None, :] - 3 * wij
    rhoij = 0.5 * (rho[:, None] + rho[None, :])
    visc = -0.25 * (avisc[:, None] + avisc[None, :]) * vsig * wij / rhoij
    dwbar = 0.5 * (dwi + dwj)
    hfc_visc = mass[None, :] * visc * dwbar / rs
    hfc = hfc_visc + mass[None, :] * (pterm[:, None] * dwi + pterm[None, :] * dwj) / rs
    hfc = np.where(near, hfc, 0.0)
    acc = -(hfc[..., None] * dx).sum(1)
    dvisc = np.where(near, 0.5 * hfc_visc * vdotr, 0.0).sum(1)
    if cond_mode == 0:
        vsu = np.sqrt(np.abs(pres[:, None] - pres[None, :]) / rhoij)
    else:
        vsu = np.abs(vdotr) / rs
    dcond = np.where(near, mass[None, :] * cond_alpha * vsu * (u[:, None] - u[None, :]) / rhoij * dwbar, 0.0).sum(1)
    # with conduction on, the pair's Courant speed includes alpha_c v_sig,u (forces.py)
    vcour = vsig + cond_alpha * vsu if cond_alpha > 0 else vsig
    vmax = np.maximum(np.where(near, vcour, 0.0).max(1), csnd)
    return acc, dvisc, dcond, vmax


def brute_y(pos, weight, mass, h, kid, box, bias=0.0):
    """Pressure-entropy sums at given h: y = sum_j m_j weight_j W(h_i) (minus the Dehnen-Aly
    self term), dy/dh and dn/dh of the number density n = sum_j W(h_i)."""
    _, _, q, w, dw = _pairs(pos, h, kid, box)
    x = mass * weight
    w0 = kernels.kernel_values(kid, np.zeros(1))[0][0]
    y = (x[None, :] * w).sum(1) / h**3 - bias * x * w0 / h**3
    dwh = -(3 * w + q * dw) / h[:, None] ** 4
    dydh = (x[None, :] * dwh).sum(1) + 3 * bias * x * w0 / h**4
    dndh = dwh.sum(1)
    return y, dydh, dndh


def brute_pe_pressure_acc(pos, mass, h, y, xw, cpe, gamma, kid, box):
    """Hopkins (2013) eq. 12 pressure accelerations by all pairs (no viscosity)."""
    dx, near, rs, dwi, dwj = _force_pairs(pos, h, kid, box)
    q = y ** (gamma - 2)
    xi, xj = xw[:, None], xw[None, :]
    hfc = xi * xj / mass[:, None] * ((1 - cpe[:, None] / xj) * q[:, None] * dwi
                                     + (1 - cpe[None, :] / xi) * q[None, :] * dwj) / rs
    hfc = np.where(near, hfc, 0.0)
    return -(hfc[..., None] * dx).sum(1)
