"""Error metric of an SPH scene's snapshot against its reference (used by the *_check scripts
and bench_sph.py)."""
import h5py
import numpy as np


def metric(scene, snapshot):
    with h5py.File(snapshot, "r") as f:
        g = f["PartType0"]
        t = float(f["Header"].attrs["Time"])
        pos = g["Coordinates"][:]
        rho = g["Density"][:]
        vel = g["Velocities"][:]
        if scene == "sod":
            from gadgetpy.ic.sod import l1_errors

            gamma = float(f["Parameters"].attrs.get("GAMMA", 1.4)) if "GAMMA" in f["Parameters"].attrs else 1.4
            l1 = l1_errors(pos[:, 0], rho, vel[:, 0], g["Pressure"][:], t, gamma=gamma)
            return {"L1_rho": l1[0], "L1_v": l1[1], "L1_P": l1[2]}
        if scene == "sedov":
            from gadgetpy.ic.sedov import analytic_radius, shock_front, shock_radius

            ra = analytic_radius(t)
            rp, peak = shock_radius(pos, rho)
            return {"R_peak_err": rp / ra - 1, "R_halfjump_err": shock_front(pos, rho) / ra - 1, "peak_rho": peak,
                    "u_min": float(g["InternalEnergy"][:].min())}
        if scene == "gresho":
            from gadgetpy.ic.gresho import l1_vphi

            return {"L1_vphi": l1_vphi(pos, vel)}
    raise ValueError(scene)
