#!/usr/bin/env python
"""Noh (1987) implosion (params/noh.yml): a snapshot against the analytic solution (gamma 5/3,
|v| = 1 inwards, rho0 = 1, centre at BoxSize / 2): the shock at r_s = t / 3; inside it rho = 64,
v = 0, u = 1/2; outside rho = (1 + t / r)^2, v_r = -1 (gadgetpy.ic.noh.analytic_density). The
metric is gadgetpy.validate.metrics.noh_errors, shared with `gadgetpy validate noh`.

Checked (bounds derived from the reference):
- u > 0 and u, rho finite everywhere (exact);
- the L1 of rho / rho_exact - 1 over the infall region 1.5 r_s + 0.1 < r < 0.8 (away from the
  smeared shock) below the same L1 of the unevolved gas, rho = 1 (the null bound: the error of
  the trivial answer; no derived bound on SPH's own error there exists yet).

Reported with no bound, against the figures `gadgetpy validate noh --regenerate` stored at the
same resolution and t = 0.6 (docs/validation_references.json): the median infall v_r (-1), the
peak of the binned median density (40 bins to 3 r_s) over 64 and its radius over r_s, the median
v_r inside r_s / 2 (0), and the total energy against the first line of energy.txt. SPH's
artificial viscosity heats the centre (the wall heating of every SPH and grid code) and spreads
the shock over ~2 smoothing lengths, so at 32^3 the post-shock density reaches about half of 64
and the peak sits outside r_s; no bound on these is derived yet. (The tolerances this script
had were its own 32^3 figures with a margin: they are gone, the figures are stored instead.)

    python scripts/noh_check.py output_noh/snapshot_002.hdf5
"""
import argparse
import os
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from verdict import refuse, report, stored_figures  # noqa: E402


def main(argv=None):
    from gadgetpy.validate.metrics import noh_errors

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("snapshot", help="a snapshot after t = 0 (the scene's last, snapshot_002, is at t = 0.6)")
    args = ap.parse_args(argv)
    with h5py.File(args.snapshot, "r") as f:
        t, box = float(f["Header"].attrs["Time"]), float(f["Header"].attrs["BoxSize"])
        if t <= 0:
            return refuse(f"{args.snapshot} is at t = {t}: the initial state, nothing to compare")
        g = f["PartType0"]
        n = round(len(g["ParticleIDs"]) ** (1.0 / 3.0))
        e = noh_errors(g["Coordinates"][:], g["Velocities"][:], g["Density"][:], g["InternalEnergy"][:], t, box)
    rs = t / 3.0
    stored = stored_figures("noh", n) if abs(t - 0.6) < 1e-9 else {}
    checks = [("L1 infall density", "(1 + t / r)^2; bound: rho = 1's L1", e["L1_infall"], e["L1_infall"],
               e["L1_infall_null"]),
              ("u > 0 and finite", "everywhere", float(e["finite_positive"]), 0.0 if e["finite_positive"] else 1.0,
               0.0)]
    reported = [("median infall v_r + 1", "v_r = -1", e["vr_infall"] + 1.0, stored.get("vr_infall_err")),
                ("peak density / 64", "64 (post-shock)", e["peak_rho"] / 64.0, stored.get("peak_rho_over_64")),
                ("radius of the peak / r_s", f"r_s = t / 3 = {rs:.4g}", e["r_peak"] / rs, stored.get("r_peak_over_rs")),
                ("median v_r inside r_s / 2", "0 (at rest)", e["vr_inner"], stored.get("vr_inner"))]
    energy = os.path.join(os.path.dirname(os.path.abspath(args.snapshot)), "energy.txt")
    if os.path.exists(energy):
        tot = np.loadtxt(energy, ndmin=2)[:, 1]
        reported.append(("total energy / E0 - 1 (energy.txt)", f"E0 = {tot[0]:.6g}", tot[-1] / tot[0] - 1.0,
                         stored.get("energy_drift")))
    return report(f"Noh implosion {args.snapshot} ({n}^3, t = {t:g}, {box:g} box)", checks, reported)


if __name__ == "__main__":
    sys.exit(main())
