"""Error metrics of the scenes against their references, shared by ``gadgetpy validate`` and the
scene checks in scripts/ (scripts/sph_metrics.py, plummer_check.py, zeldovich_check.py,
noh_check.py, gresho_check.py, square_check.py, kh_check.py and evrard_check.py import these
functions)."""
import math

import h5py
import numpy as np


def snapshot_gamma(f, default=1.4):
    """GAMMA of a snapshot: a Config option (GADGET-4 writes those to /Config; gadgetpy does the same)."""
    for group in ("Config", "Parameters"):
        if group in f and "GAMMA" in f[group].attrs:
            return float(f[group].attrs["GAMMA"])
    return default


def sph_metric(scene, snapshot):
    """Error metric of an SPH scene's snapshot (sod, sedov, gresho) against its reference."""
    with h5py.File(snapshot, "r") as f:
        g = f["PartType0"]
        t = float(f["Header"].attrs["Time"])
        pos = g["Coordinates"][:]
        rho = g["Density"][:]
        vel = g["Velocities"][:]
        if scene == "sod":
            from gadgetpy.ic.sod import l1_errors

            l1 = l1_errors(pos[:, 0], rho, vel[:, 0], g["Pressure"][:], t, gamma=snapshot_gamma(f))
            return {"L1_rho": l1[0], "L1_v": l1[1], "L1_P": l1[2]}
        if scene == "sedov":
            from gadgetpy.ic.sedov import analytic_radius, shock_front, shock_radius, shock_radius_smoothed

            ra = analytic_radius(t)
            rp, peak = shock_radius(pos, rho)
            spacing = len(pos) ** (-1.0 / 3.0)  # unit box
            return {"R_peak_err": rp / ra - 1, "R_smooth_err": shock_radius_smoothed(pos, rho, spacing) / ra - 1,
                    "R_halfjump_err": shock_front(pos, rho) / ra - 1, "peak_rho": peak,
                    "u_min": float(g["InternalEnergy"][:].min())}
        if scene == "gresho":
            from gadgetpy.ic.gresho import l1_vphi

            return {"L1_vphi": l1_vphi(pos, vel)}
    raise ValueError(scene)


def read_collisionless(path, ptype=1):
    """(time, positions, velocities, masses) of one particle type of a snapshot, in float64."""
    with h5py.File(path, "r") as f:
        g = f[f"PartType{ptype}"]
        pos = g["Coordinates"][...].astype(np.float64)
        vel = g["Velocities"][...].astype(np.float64)
        if "Masses" in g:
            m = g["Masses"][...].astype(np.float64)
        else:
            m = np.full(len(pos), float(f["Header"].attrs["MassTable"][ptype]))
        t = float(f["Header"].attrs["Time"])
    return t, pos, vel, m


def lagrangian_radii(pos, m, fractions=(0.1, 0.5, 0.9)):
    """Radii about the centre of mass holding the given mass fractions."""
    com = np.average(pos, axis=0, weights=m)
    r = np.linalg.norm(pos - com, axis=1)
    order = np.argsort(r)
    cm = np.cumsum(m[order]) / m.sum()
    return np.array([r[order][np.searchsorted(cm, f)] for f in fractions])


def total_energy(pos, vel, m, eps, G):
    """K + W, W from the tree code at ErrTolForceAcc 0.001 (the run's softening)."""
    import gadgetpy.gravity as gravity

    _, pot = gravity.accelerations(pos, m, eps, G=G, errtol=0.001, potential=True)
    return 0.5 * np.dot(m, (vel * vel).sum(axis=1)) + 0.5 * np.dot(m, pot)


def zeldovich_lagrangian(x, growth, box):
    """q with x = q - growth sin(k q) / k (growth < 1: one solution), by Newton's method."""
    k = 2 * math.pi / box
    q = x.copy()
    for _ in range(50):
        f = q - growth * np.sin(k * q) / k - x
        f -= box * np.rint(f / box)
        q -= f / (1 - growth * np.cos(k * q))
    return q


def read_pancake(path):
    """(a, box, x, v_x, (length, mass, velocity units)) of a pancake snapshot, ordered by ID."""
    with h5py.File(path, "r") as f:
        t = next(k for k in (0, 1) if f"PartType{k}" in f)
        g = f[f"PartType{t}"]
        order = np.argsort(g["ParticleIDs"][...])
        units = [float(f["Parameters"].attrs[k]) for k in ("UnitLength_in_cm", "UnitMass_in_g",
                                                           "UnitVelocity_in_cm_per_s")]
        return (float(f["Header"].attrs["Time"]), float(f["Header"].attrs["BoxSize"]),
                g["Coordinates"][...][order, 0].astype(float), g["Velocities"][...][order, 0].astype(float), units)


def zeldovich_errors(first, later, caustic_redshift=1.0):
    """Largest position error (in wavelengths) and velocity error (in peak velocities) of the
    pancake snapshot ``later`` against the Zel'dovich solution, the Lagrangian coordinates from
    the snapshot ``first`` (before shell crossing); returns (a, dx, dv, q, x, v, x_ref, v_ref)."""
    from gadgetpy.ic.zeldovich import analytic
    from gadgetpy.units import Units

    a_c = 1 / (1 + caustic_redshift)
    a0, box, x0, _, units = read_pancake(first)
    hubble = Units(*units).H0
    q = zeldovich_lagrangian(x0, a0 / a_c, box)
    v_peak = hubble / a_c / (2 * math.pi / box)
    a, _, x, v, _ = read_pancake(later)
    x_ref, v_ref, _ = analytic(q, a, box, caustic_redshift=caustic_redshift, hubble=hubble)
    dx = np.abs(np.mod(x - x_ref + box / 2, box) - box / 2).max() / box
    dv = np.abs(v - v_ref).max() / v_peak
    return a, dx, dv, q / box, x / box, v / v_peak, x_ref / box, v_ref / v_peak


def read_gas(path, *names):
    """(time, box, {name: PartType0/<name>}) of a snapshot."""
    with h5py.File(path, "r") as f:
        g = f["PartType0"]
        return (float(f["Header"].attrs["Time"]), float(f["Header"].attrs["BoxSize"]),
                {k: g[k][...].astype(np.float64) for k in names})


def gresho_null_l1(pos, vel):
    """L1 of v_phi of the vortex gone (v = 0) in the same radial bins as l1_vphi: the error of the
    trivial answer, an upper bound any run that keeps the vortex must stay below."""
    from gadgetpy.ic.gresho import l1_vphi

    return l1_vphi(pos, np.zeros_like(vel))


def noh_errors(pos, vel, rho, u, t, box):
    """Noh (1987) implosion against the analytic solution (gamma 5/3, |v| = 1 inwards, rho0 = 1,
    centre at box / 2): shock at r_s = t / 3, inside rho = 64, v = 0; outside rho = (1 + t / r)^2,
    v_r = -1. Returns the L1 of rho / rho_exact - 1 over the infall region 1.5 r_s + 0.1 < r < 0.8
    (away from the smeared shock) and the same L1 of the unevolved state rho = 1 (``L1_infall_null``),
    the median infall v_r, the peak of the binned median density (40 bins to 3 r_s) and its radius,
    the median v_r inside r_s / 2, and whether u and rho are finite and u > 0 everywhere.
    Shared by scripts/noh_check.py and the validate scene."""
    x = pos - 0.5 * box
    r = np.linalg.norm(x, axis=1)
    vr = (x * vel).sum(axis=1) / np.maximum(r, 1e-300)
    rs = t / 3.0
    infall = (r > 1.5 * rs + 0.1) & (r < 0.8)
    inner = r < 0.5 * rs
    edges = np.linspace(0.0, 3.0 * rs, 41)
    which = np.digitize(r, edges) - 1
    medians = np.array([np.median(rho[which == b]) if np.any(which == b) else 0.0 for b in range(40)])
    peak = int(np.argmax(medians))
    exact = (1.0 + t / r[infall]) ** 2
    return {"L1_infall": float(np.mean(np.abs(rho[infall] / exact - 1.0))),
            "L1_infall_null": float(np.mean(np.abs(1.0 / exact - 1.0))),
            "vr_infall": float(np.median(vr[infall])), "peak_rho": float(medians[peak]),
            "r_peak": float(0.5 * (edges[peak] + edges[peak + 1])), "vr_inner": float(np.median(vr[inner])),
            "finite_positive": bool(np.all(np.isfinite(u)) and np.all(u > 0) and np.all(np.isfinite(rho)))}


def square_circle_fill(n=400):
    """Corner fill (gadgetpy.ic.square.corner_fill's regions 0.15 < |x|, |y| < 0.25 from the
    centre) of the square rounded to the circle of the same area (radius 0.5 / sqrt(pi)) at the
    same density: the area of the corner regions inside the circle over theirs (midpoint rule
    on n x n points, error O(1/n))."""
    s = 0.15 + (np.arange(n) + 0.5) * (0.1 / n)
    x, y = np.meshgrid(s, s)
    return float(np.mean(x * x + y * y < 0.25 / math.pi))


def square_errors(first, last):
    """(corner fill relative to the initial snapshot, std(P) / P0, max |P / P0 - 1|) of the
    hydrostatic square (gadgetpy.ic.square.square_metrics)."""
    from gadgetpy.ic.square import square_metrics

    _, _, g0 = read_gas(first, "Coordinates", "Masses")
    _, _, g1 = read_gas(last, "Coordinates", "Masses", "Pressure")
    return square_metrics(g1["Coordinates"], g1["Masses"], g1["Pressure"], g0["Coordinates"], g0["Masses"])


def kh_amplitudes(files):
    """(times, McNally et al.'s mode amplitudes M) of Kelvin-Helmholtz snapshots
    (gadgetpy.ic.kelvin_helmholtz.mode_amplitude)."""
    from gadgetpy.ic.kelvin_helmholtz import mode_amplitude

    ts, ms = [], []
    for s in files:
        t, _, g = read_gas(s, "Coordinates", "Velocities", "Masses", "Density")
        ts.append(t)
        ms.append(mode_amplitude(g["Coordinates"], g["Velocities"], g["Masses"], g["Density"]))
    return ts, ms


def kh_errors(files, fit=(0.3, 0.9)):
    """The run's growth rate fitted over ``fit`` over the linear initial-value problem's M(t) of
    the same seed fitted the same way (``growth_ratio``), the largest |ln(M / M_IVP)| in the fit
    window, and (times, M, M_IVP)."""
    from gadgetpy.ic.kelvin_helmholtz import growth_rate_fit, linear_mode_amplitude

    ts, ms = kh_amplitudes(files)
    window = [j for j, t in enumerate(ts) if fit[0] <= t <= fit[1]]
    if len(window) < 2:
        raise ValueError(f"{len(window)} snapshot(s) in the fit window {fit}: nothing to fit")
    lin = linear_mode_amplitude(ts)
    sigma, sigma_lin = growth_rate_fit(ts, ms, *fit), growth_rate_fit(ts, lin, *fit)
    worst = max(abs(math.log(ms[j] / lin[j])) for j in window)
    return {"growth_ratio": sigma / sigma_lin, "sigma": sigma, "sigma_ivp": sigma_lin,
            "max_abs_ln_M_over_ivp": worst}, (ts, ms, lin)


def evrard_errors(snapshot, nshell=4000):
    """Radial profiles of an Evrard snapshot against the 1D reference at the snapshot's time
    (gadgetpy.ic.evrard.profile_errors: L1 of ln rho, v_r and ln A over 12 log bins 0.05-0.8, the
    shock radii), and L1_v of the gas at rest (``L1_v_null``: mean |v_ref| over the same bins)."""
    from gadgetpy.ic.evrard import profile_errors, reference_profiles

    t, _, g = read_gas(snapshot, "Coordinates", "Velocities", "Density", "Pressure")
    err, tab = profile_errors(g["Coordinates"], g["Velocities"], g["Density"], g["Pressure"], t,
                              reference_profiles(t, nshell=nshell))
    err["L1_v_null"] = float(np.mean(np.abs(tab[:, 6])))
    return t, err, tab
