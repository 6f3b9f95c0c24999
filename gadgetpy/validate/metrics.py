"""Error metrics of the scenes against their references, shared by ``gadgetpy validate`` and the
scene checks in scripts/ (scripts/sph_metrics.py, plummer_check.py and zeldovich_check.py import
these functions)."""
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
