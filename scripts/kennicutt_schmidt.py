#!/usr/bin/env python
"""The Kennicutt-Schmidt relation of a disc-galaxy snapshot (params/disc-galaxy.yml) against
Kennicutt (1998, ApJ 498, 541, eq. 4): Sigma_SFR = 2.5e-4 (Sigma_gas / 1 Msun pc^-2)^1.4
Msun yr^-1 kpc^-2.

    python scripts/kennicutt_schmidt.py output_disc_galaxy/snapshot_010.hdf5 [--plot docs/disc_kennicutt_schmidt.png]

Face-on annuli of --width kpc about the stellar disc's centre, in its plane (from the disc
particles' angular momentum; types 2 and 4 if present, else the gas): Sigma_gas = the gas mass
(all of it: Kennicutt's Sigma_gas is H I + H2 without helium, SH03 compare with the total, as here)
and Sigma_SFR = the summed StarFormationRate of the gas (Msun/yr, GADGET's snapshot field) over the
annulus area, gas within --height kpc of the plane. The resolved range: annuli with at least
--min-sf star-forming gas particles (a rate carried by fewer is the SFR of a few particles at the
threshold) of which at least --min-sf-fraction (half) are star-forming: further out the gas is
near the density threshold, the annulus mean averages star-forming and quiescent gas and the rate
falls steeply (the threshold of Kennicutt 1989, which the power law of K98 does not describe).
Tolerance: a factor 2 (|log10(Sigma_SFR / K98)| <= log10 2) in every resolved annulus,
the issue's bound (Kennicutt's fit has a scatter of about 0.3 dex itself). Verdict FAILED when an
annulus is off or none is resolved.
"""
import argparse
import math
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
sys.path.insert(0, HERE)

from disc_common import cylindrical, disc_frame, read  # noqa: E402
from verdict import refuse, report  # noqa: E402


def kennicutt98(sigma_gas_msun_pc2):
    return 2.5e-4 * np.asarray(sigma_gas_msun_pc2)**1.4


def annuli(path, width=1.0, rmax=20.0, height=2.0, scale=3.5):
    g, t, units = read(path, 0, ("Coordinates", "Velocities", "Masses", "StarFormationRate"))
    stars = [read(path, k)[0] for k in (2, 4)]
    pos = np.concatenate([s["Coordinates"] for s in stars])
    if len(pos) == 0:
        pos, vel, m = g["Coordinates"], g["Velocities"], g["Masses"]
    else:
        vel = np.concatenate([s["Velocities"] for s in stars])
        m = np.concatenate([s["Masses"] for s in stars])
    c, v, axis = disc_frame(pos, vel, m, scale)
    R, z, _, _, _ = cylindrical(g["Coordinates"], g["Velocities"], c, v, axis)
    lkpc, msun = units["length_kpc"], units["mass_msun"]
    edges = np.arange(0.0, rmax + 1e-9, width)
    rows = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = (R >= lo) & (R < hi) & (np.abs(z) < height)
        area_kpc2 = math.pi * (hi * hi - lo * lo) * lkpc**2
        sg = g["Masses"][sel].sum() * msun / (area_kpc2 * 1e6)  # Msun / pc^2
        ssfr = g["StarFormationRate"][sel].sum() / area_kpc2  # Msun / yr / kpc^2
        rows.append((lo, hi, int(sel.sum()), int((g["StarFormationRate"][sel] > 0).sum()), sg, ssfr))
    return t, rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("snapshot")
    ap.add_argument("--width", type=float, default=1.0, help="annulus width [kpc] (default 1)")
    ap.add_argument("--rmax", type=float, default=20.0, help="outermost radius [kpc] (default 20)")
    ap.add_argument("--height", type=float, default=2.0, help="gas within this distance of the plane [kpc]")
    ap.add_argument("--min-sf", type=int, default=20, help="star-forming gas particles for a resolved annulus (20)")
    ap.add_argument("--min-sf-fraction", type=float, default=0.5,
                    help="fraction of the annulus' gas particles that are star-forming, for a resolved annulus (0.5)")
    ap.add_argument("--plot", help="write the relation to this PNG")
    a = ap.parse_args(argv)
    t, rows = annuli(a.snapshot, a.width, a.rmax, a.height)
    print(f"{a.snapshot}: t = {t:g}; annuli of {a.width:g} kpc (Sigma_gas in Msun/pc^2, Sigma_SFR in Msun/yr/kpc^2)")
    print(f"  {'R [kpc]':>11} {'n_gas':>6} {'n_sf':>5} {'Sigma_gas':>10} {'Sigma_SFR':>10} {'K98':>10} {'ratio':>7}")
    checks = []
    resolved = []
    for lo, hi, n, nsf, sg, ssfr in rows:
        ref = kennicutt98(sg) if sg > 0 else 0.0
        ratio = ssfr / ref if ref > 0 else float("nan")
        ok = nsf >= a.min_sf and nsf >= a.min_sf_fraction * n
        mark = "" if ok else "  (unresolved)"
        print(f"  {lo:5.1f}-{hi:5.1f} {n:6d} {nsf:5d} {sg:10.4g} {ssfr:10.4g} {ref:10.4g} {ratio:7.3f}{mark}")
        if ok:
            resolved.append((sg, ssfr))
            checks.append((f"log10 SFR/K98 {lo:.0f}-{hi:.0f} kpc", "Kennicutt 1998 eq. 4", ssfr,
                           math.log10(ratio), math.log10(2.0)))
    if a.plot and resolved:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        sg = np.array([r[0] for r in resolved])
        ssfr = np.array([r[1] for r in resolved])
        x = np.logspace(np.log10(sg.min() / 2), np.log10(sg.max() * 2), 50)
        fig, ax = plt.subplots(figsize=(5, 4))
        ax.loglog(x, kennicutt98(x), "k-", label="Kennicutt (1998)")
        ax.fill_between(x, kennicutt98(x) / 2, kennicutt98(x) * 2, color="0.85", label="factor 2")
        ax.loglog(sg, ssfr, "o", label=f"annuli, t = {t:.3f}")
        ax.set_xlabel("Sigma_gas [Msun / pc^2]")
        ax.set_ylabel("Sigma_SFR [Msun / yr / kpc^2]")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(a.plot, dpi=90)
    if not checks:
        return refuse(f"{a.snapshot}: no annulus with {a.min_sf} star-forming gas particles")
    return report("Kennicutt-Schmidt relation of the disc against Kennicutt (1998)", checks)


if __name__ == "__main__":
    sys.exit(main())
