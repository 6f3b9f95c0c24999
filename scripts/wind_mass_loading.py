#!/usr/bin/env python
"""The wind mass loading of a run with GALACTIC_WINDS (params/disc-galaxy.yml): the mass launched
in winds over the mass of stars formed, from the run's sfr.txt (the star formation module's
log), against eta = WindEfficiency (Springel & Hernquist 2003 eq. 27: M_w dot = eta M_* dot).

    python scripts/wind_mass_loading.py output_disc_galaxy [--eta 2]

The module launches a star-forming particle with probability 1 - exp(-eta p_*) while the stellar
mass it forms has the expectation m (1 - exp(-p_*)); for p_* << 1 the ratio is eta. Tolerance: 20%
(the issue's bound) plus 3 sigma of the Poisson noise of the launch and star counts,
sqrt(1 / N_wind + 1 / N_star) (N: the masses over the particle masses of the run). eta is read
from the run's used_parameters.yml unless --eta is given. Verdict FAILED when off or without winds.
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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("outdir")
    ap.add_argument("--eta", type=float, help="WindEfficiency (default: the run's used_parameters.yml)")
    a = ap.parse_args(argv)
    path = os.path.join(a.outdir, "sfr.txt")
    if not os.path.exists(path):
        return refuse(f"{path}: no star formation log")
    log = np.loadtxt(path, ndmin=2)
    eta = a.eta
    if eta is None:
        import yaml

        used = yaml.safe_load(open(os.path.join(a.outdir, "used_parameters.yml")))
        if not used.get("GALACTIC_WINDS"):
            return refuse(f"{a.outdir}: the run has no GALACTIC_WINDS")
        eta = float(used["WindEfficiency"])
    formed, wind = log[-1, 4], log[-1, 5]
    if formed <= 0 or wind <= 0:
        return refuse(f"{a.outdir}: no stars or no winds yet")
    names = snapshots(a.outdir)
    g, _, _ = read(names[0], 0, ("Masses",))
    m_gas = float(np.median(g["Masses"]))
    generations = 2
    used_path = os.path.join(a.outdir, "used_parameters.yml")
    if os.path.exists(used_path):
        import yaml

        generations = int(yaml.safe_load(open(used_path)).get("GENERATIONS", 2))
    n_star = formed / (m_gas / generations)
    n_wind = wind / m_gas
    ratio = wind / formed
    tol = 0.2 + 3 * math.sqrt(1 / n_star + 1 / n_wind)
    print(f"{a.outdir}: t = {log[0, 0]:g} .. {log[-1, 0]:g}: stellar mass formed {formed:.6g}, wind mass "
          f"{wind:.6g} (code units); about {n_star:.0f} stars and {n_wind:.0f} launches")
    return report("wind mass loading against WindEfficiency",
                  [("M_wind / M_stars", f"eta = {eta:g} (SH03 eq. 27)", ratio, ratio / eta - 1, tol)])


if __name__ == "__main__":
    sys.exit(main())
