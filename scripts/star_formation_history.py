#!/usr/bin/env python
"""Star formation history of a disc-galaxy run (params/disc-galaxy.yml) from its sfr.txt (the star
formation module's per-step log) and its snapshots, and the check that star formation regulates
itself (no runaway collapse).

    python scripts/star_formation_history.py output_disc_galaxy [--plot docs/disc_sfh.png]

Prints the SFR in --bins equal time bins (stellar mass formed in the bin / its length, from the
log's per-step masses), the logged instantaneous rate (the gas's summed StarFormationRate) and,
per snapshot, the gas mass, the stellar mass formed and the depletion time M_gas / SFR.
Self-regulation, as SH03 define it (the effective equation of state stops the collapse of the
star-forming gas; the quiescent rate is set by the gas's surface density, not by a collapse): the
mean SFR of the run's second half is not above that of the first half by more than 3 sigma of
Poisson noise in the numbers of stars formed (a runaway collapse makes the rate climb; a
regulated disc consumes its gas and the rate falls slowly), and the densest gas of the last
snapshot (its 99.9th percentile) is within a factor 10 of the first snapshot with star formation
(a collapse without pressure support runs away by orders of magnitude).
Verdict FAILED when either fails or the run has no star formation or fewer than two snapshots.
"""
import argparse
import math
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
sys.path.insert(0, HERE)

from disc_common import read, snapshots  # noqa: E402
from verdict import refuse, report  # noqa: E402

GYR_PER_UNIT = 0.9778  # kpc / (km/s) in Gyr


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("outdir")
    ap.add_argument("--bins", type=int, default=10, help="time bins for the SFR (default 10)")
    ap.add_argument("--plot", help="write the history to this PNG")
    a = ap.parse_args(argv)
    path = os.path.join(a.outdir, "sfr.txt")
    if not os.path.exists(path):
        return refuse(f"{path}: no star formation log (a run with STARFORMATION writes it)")
    log = np.loadtxt(path, ndmin=2)
    names = snapshots(a.outdir)
    if len(log) < 2 or len(names) < 2 or log[-1, 4] <= 0:
        return refuse(f"{a.outdir}: no star formation yet, or fewer than two snapshots")
    _, _, units = read(names[0], 0, ("Masses",))
    to_msun = units["mass_msun"]
    t = log[:, 0]
    edges = np.linspace(t[0] - (t[1] - t[0]), t[-1], a.bins + 1)
    which = np.clip(np.searchsorted(edges, t, side="left") - 1, 0, a.bins - 1)
    formed = np.bincount(which, weights=log[:, 2], minlength=a.bins) * to_msun
    # the stars' particle mass: every star particle is m_gas / GENERATIONS (or the rest of one)
    s1, _, _ = read(names[-1], 4, ("Masses",))
    m_star_particle = float(np.median(s1["Masses"])) * to_msun if len(s1["Masses"]) else float("nan")
    years = np.diff(edges) * GYR_PER_UNIT * 1e9
    sfr = formed / years
    print(f"{a.outdir}: t = {t[0]:g} .. {t[-1]:g} ({(t[-1] - t[0]) * GYR_PER_UNIT * 1e3:.1f} Myr), "
          f"{log[-1, 4] * to_msun:.4g} Msun formed, star particles of {m_star_particle:.3g} Msun")
    print(f"  {'t0':>9} {'t1':>9} {'SFR [Msun/yr]':>14} {'logged SFR':>11} {'stars':>6}")
    for k in range(a.bins):
        sel = which == k
        inst = log[sel, 1].mean() if sel.any() else float("nan")
        print(f"  {edges[k]:9.5f} {edges[k + 1]:9.5f} {sfr[k]:14.4g} {inst:11.4g} {formed[k] / m_star_particle:6.0f}")
    rows = []
    for name in names:
        g, tt, _ = read(name, 0, ("Masses", "Density", "StarFormationRate"))
        st, _, _ = read(name, 4, ("Masses",))
        rows.append((tt, g["Masses"].sum() * to_msun, st["Masses"].sum() * to_msun, g["StarFormationRate"].sum(),
                     np.percentile(g["Density"], 99.9) if len(g["Density"]) else 0.0))
    print(f"  {'snapshot t':>10} {'M_gas [Msun]':>13} {'M_*new [Msun]':>13} {'SFR':>9} {'t_dep [Gyr]':>11} "
          f"{'rho_99.9':>10}")
    for tt, mg, ms, s, rho in rows:
        tdep = mg / s / 1e9 if s > 0 else float("inf")
        print(f"  {tt:10.4f} {mg:13.4g} {ms:13.4g} {s:9.4g} {tdep:11.3g} {rho:10.4g}")
    half = a.bins // 2
    n1, n2 = formed[:half].sum() / m_star_particle, formed[half:].sum() / m_star_particle
    y1, y2 = years[:half].sum(), years[half:].sum()
    r1, r2 = n1 / y1, n2 / y2
    sigma = math.sqrt(n1 / y1**2 + n2 / y2**2)
    checks = [("SFR 2nd half - 1st half [stars/yr]", "not rising (3 sigma Poisson)", r2 - r1,
               max(r2 - r1, 0.0) / sigma if sigma > 0 else float("inf"), 3.0)]
    first_sf = next((r for r in rows if r[3] > 0), rows[0])
    checks.append(("densest gas last / first with SF", "factor 10 (no runaway)", rows[-1][4] / first_sf[4],
                   math.log10(rows[-1][4] / first_sf[4]), 1.0))
    if a.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4))
        tm = 0.5 * (edges[1:] + edges[:-1]) * GYR_PER_UNIT * 1e3
        ax.step(tm, sfr, where="mid", label="stars formed per bin")
        ax.plot(t * GYR_PER_UNIT * 1e3, log[:, 1], lw=0.5, alpha=0.7, label="sum of the gas's StarFormationRate")
        ax.set_xlabel("t [Myr]")
        ax.set_ylabel("SFR [Msun / yr]")
        ax.set_ylim(0, None)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(a.plot, dpi=90)
    return report("star formation history: self-regulation", checks)


if __name__ == "__main__":
    sys.exit(main())
