"""Kelvin-Helmholtz instability with a smooth shear layer (McNally, Lyra & Passy 2012) as a thin
3D slab (unit periodic box in x and y, z side 1 / 2^z-bits), gamma = 5/3, P = 2.5:

    rho(y) = rho1 - rho_m e^((y - 1/4) / L)   (0 <= y < 1/4)     rho1 = 1, rho2 = 2,
             rho2 + rho_m e^((1/4 - y) / L)   (1/4 <= y < 1/2)   rho_m = (rho1 - rho2) / 2,
             rho2 + rho_m e^((y - 3/4) / L)   (1/2 <= y < 3/4)   L = 0.025,
             rho1 - rho_m e^((3/4 - y) / L)   (3/4 <= y < 1)
    v_x(y) the same with U1 = 0.5, U2 = -0.5, U_m = (U1 - U2) / 2;  v_y = 0.01 sin(4 pi x).

Set-up: one cubic lattice, particle masses m_i = rho(y_i) V (the smooth profile by mass, not
by spacing; McNally et al. use spacing in 2D). The shear flow is subsonic (|U1 - U2| / c = 0.49
in the light gas).

Reference: the growth rate of the seeded k = 4 pi mode from linear theory. For an inviscid,
incompressible flow with density rho(y) and shear U(y) the stream function phi(y) e^(ik(x-ct))
obeys (derived from the linearised Euler equations; Drazin & Reid 1981, sect. 4)

    rho (U - c) phi'' + rho' (U - c) phi' - (rho U')' phi - k^2 rho (U - c) phi = 0,

a generalised eigenproblem in c, solved here on a periodic finite-difference grid in y
(``linear_growth_rate``; sigma = k max Im c). The sharp-interface limit is
sigma = k |U1 - U2| sqrt(rho1 rho2) / (rho1 + rho2) = 5.92; the smooth layer (k L = 0.31)
lowers it to 3.03. Compressibility at this Mach number lowers it a little further (not modelled).
Measured: McNally's mode amplitude M(t) (eq. 12-15 there, volumes m / rho as weights),
sigma from a fit of ln M over the linear phase (``growth_rate_fit``).
"""
import math

import numpy as np

from gadgetpy.ic.gresho import slab_lattice
from gadgetpy.io.snapdata import SnapshotData

RHO1, RHO2, U1, U2, L_LAYER, P0, K_MODE, AMP = 1.0, 2.0, 0.5, -0.5, 0.025, 2.5, 4.0 * math.pi, 0.01


def add_arguments(parser):
    parser.add_argument("--n", type=int, default=64, help="particles across x and y (default 64)")
    parser.add_argument("--z-bits", type=int, default=4, help="z side = 1 / 2^z-bits (default 4: 1/16)")
    parser.add_argument("--gamma", type=float, default=5.0 / 3.0)


def _ramp(y, a, b, layer=L_LAYER):
    m = 0.5 * (a - b)
    y = np.mod(y, 1.0)
    e = lambda arg: np.exp(np.minimum(arg, 0.0) / layer)  # noqa: E731 (branches unused where > 0)
    return np.where(y < 0.25, a - m * e(y - 0.25),
                    np.where(y < 0.5, b + m * e(0.25 - y),
                             np.where(y < 0.75, b + m * e(y - 0.75), a - m * e(0.75 - y))))


def density(y, layer=L_LAYER):
    return _ramp(y, RHO1, RHO2, layer)


def velocity_x(y, layer=L_LAYER):
    return _ramp(y, U1, U2, layer)


def make(args):
    pos, lz = slab_lattice(args.n, args.z_bits)
    npart = len(pos)
    volume = lz / npart
    rho = density(pos[:, 1])
    vel = np.zeros_like(pos)
    vel[:, 0] = velocity_x(pos[:, 1])
    vel[:, 1] = AMP * np.sin(K_MODE * pos[:, 0])
    u = P0 / ((args.gamma - 1.0) * rho)
    datasets = {"Coordinates": pos, "Velocities": vel, "ParticleIDs": np.arange(1, npart + 1, dtype=np.uint64),
                "Masses": rho * volume, "InternalEnergy": u}
    return SnapshotData(header={"BoxSize": 1.0, "MassTable": np.zeros(6)}, particles={0: datasets})


def linear_growth_rate(k=K_MODE, ny=400, layer=L_LAYER):
    """Largest growth rate sigma = k Im c of the incompressible eigenproblem above: periodic
    second-order finite differences on ny points (sparse), eigenvalues c nearest to a few
    shifts on the imaginary axis by shift-invert Arnoldi (3.0265 for McNally's layer at ny = 400
    and 2000, to 1e-4)."""
    import scipy.sparse as sp
    from scipy.sparse.linalg import LinearOperator, eigs, splu

    y = np.arange(ny) / ny
    dy = 1.0 / ny
    rho = density(y, layer)
    U = velocity_x(y, layer)
    up = sp.eye(ny, k=1, format="csr") + sp.eye(ny, k=1 - ny, format="csr")  # periodic shift
    down = up.T.tocsr()
    d1 = (up - down) / (2 * dy)
    d2 = (up + down - 2 * sp.eye(ny, format="csr")) / dy**2
    rho_p = d1 @ rho
    rhoU_pp = d1 @ (rho * (d1 @ U))
    B = (sp.diags(rho) @ d2 + sp.diags(rho_p) @ d1 - k * k * sp.diags(rho)).tocsc()
    A = (sp.diags(U) @ B - sp.diags(rhoU_pp)).tocsc()
    best = 0.0
    # the unstable c lie on the imaginary axis (symmetric profile, mean flow zero), Im c below
    # |U1 - U2| / 2 (Howard's semicircle theorem); shifts away from the continuous spectrum (real c
    # in [U2, U1]) make the wanted eigenvalues the largest of the shift-inverted operator
    for shift in (0.25j, 0.35j, 0.45j):
        lu = splu((A - shift * B).astype(complex).tocsc())
        op = LinearOperator((ny, ny), matvec=lambda v, lu=lu: lu.solve(B @ v), dtype=complex)
        nu = eigs(op, k=2, which="LM", return_eigenvectors=False)
        c = shift + 1.0 / nu
        best = max(best, float(np.max(c.imag)))
    return k * best


def linear_mode_amplitude(times, ny=200, layer=L_LAYER, k=K_MODE, nx=64):
    """McNally's mode amplitude M(t) (``mode_amplitude``, uniform weights on an nx x ny grid) of
    the linear, incompressible, inviscid initial-value problem of the seeded flow: the stream
    function psi = phi(y, t) e^(ikx) of the eigenproblem above evolves as B dphi/dt = -ik A phi
    (c -> i d/dt / k), here phi(t) = expm(-ik B^-1 A t) phi(0) on the periodic grid, from McNally's
    seed v_y = 0.01 sin(kx), uniform in y (phi(0) = 0.01 / k, v_x' = 0). The seed is not the
    growing eigenmode: M first dips (0.0090 at t = 0.3) and grows at sigma only later (the slope of
    ln M fitted to samples every 0.05 over 0.3-0.9 is 2.94, over 1.3-1.5 3.03, sigma = 3.03). What a converged code should
    follow while M is small (M = 0.065 at t = 1; the real flow saturates beyond); ny = 200 and
    400 agree to 0.3% at t = 1.5."""
    import scipy.linalg as sla

    y = np.arange(ny) / ny
    dy = 1.0 / ny
    rho = density(y, layer)
    U = velocity_x(y, layer)
    eye = np.eye(ny)
    up = np.roll(eye, 1, axis=1)  # periodic shift, the dense twin of linear_growth_rate's
    d1 = (up - up.T) / (2 * dy)
    d2 = (up + up.T - 2 * eye) / dy**2
    B = np.diag(rho) @ d2 + np.diag(d1 @ rho) @ d1 - k * k * np.diag(rho)
    A = np.diag(U) @ B - np.diag(d1 @ (rho * (d1 @ U)))
    op = -1j * k * np.linalg.solve(B, A)
    phi = np.full(ny, AMP / k, dtype=complex)
    x = (np.arange(nx) + 0.5) / nx
    X, Y = np.meshgrid(x, y, indexing="ij")
    w = np.exp(-k * np.where(Y < 0.5, np.abs(Y - 0.25), np.abs(0.75 - Y)))
    out = []
    t_prev = 0.0
    props = {}
    for t in np.asarray(times, dtype=np.float64):
        dt = round(float(t - t_prev), 12)
        if dt not in props:
            props[dt] = sla.expm(op * dt)
        phi = props[dt] @ phi
        t_prev = t
        vy = np.real(-1j * k * phi[None, :] * np.exp(1j * k * X))
        out.append(2.0 * math.hypot((vy * np.sin(k * X) * w).sum() / w.sum(), (vy * np.cos(k * X) * w).sum() / w.sum()))
    return np.array(out)


def mode_amplitude(pos, vel, mass, rho):
    """McNally et al. (2012) eq. 12-15: the amplitude of the k = 4 pi mode of v_y near the two
    interfaces, weighted by exp(-4 pi |y - y_interface|) and the particle volumes."""
    x, y = pos[:, 0], pos[:, 1]
    vol = mass / rho
    dist = np.where(y < 0.5, np.abs(y - 0.25), np.abs(1.0 - y - 0.25))
    e = np.exp(-K_MODE * dist) * vol
    s = (vel[:, 1] * np.sin(K_MODE * x) * e).sum()
    c = (vel[:, 1] * np.cos(K_MODE * x) * e).sum()
    d = e.sum()
    return 2.0 * math.hypot(s / d, c / d)


def growth_rate_fit(t, amp, lo, hi):
    """Slope of ln M over lo <= t <= hi (least squares)."""
    t = np.asarray(t)
    sel = (t >= lo) & (t <= hi)
    return float(np.polyfit(t[sel], np.log(np.asarray(amp)[sel]), 1)[0])
