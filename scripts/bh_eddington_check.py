"""Check the Eddington-limited growth scene (params/bh_eddington.yml).

    python scripts/bh_eddington_check.py output_bh_eddington

The convention (GADGET-3's, gadgetpy.blackholes.model): Mdot = f_Edd Mdot_Edd = f_Edd 4 pi G M m_p /
(eps_r sigma_T c), BH_Mass grows by (1 - eps_r) Mdot dt, so M e-folds on
    t_S = eps_r sigma_T c / (4 pi G m_p f_Edd (1 - eps_r)).
Compares (tolerances and where they come from):
- every step's rate with f_Edd Mdot_Edd of the BH_Mass at the step's start: 1e-10 (round-off; the cap
  binds: the Bondi rate is above it on every step, printed);
- the final BH_Mass with the product of the per-step growth factors 1 + dt_k / t_S: 1e-10 (round-off);
- the measured e-folding time ln(M_end / M_0) / (t_end - t_0) against t_S: t_S / t_measured - 1 is the
  steps' mean of ln(1 + x) / x - 1 (x = dt / t_S), which lies in [-x / 2, 0]: tolerance x / 2 at the
  largest step, plus 1e-9 (the test of the discretisation is then the product check above).
"""
import argparse
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bh_check_common import details, parameters  # noqa: E402
from verdict import refuse, report  # noqa: E402

GRAVITY, PROTONMASS, THOMPSON, CLIGHT = 6.6738e-8, 1.67262178e-24, 6.6524587e-25, 2.99792458e10


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("output", help="the run's OutputDir")
    args = ap.parse_args(argv)
    d = details(args.output)
    if d is None or len(d["Mdot"]) < 2:
        return refuse(f"no black-hole details in {args.output}")
    par = parameters(args.output)
    t_unit = par["UnitLength_in_cm"] / par["UnitVelocity_in_cm_per_s"]
    eps_r, f_edd = par["BlackHoleRadiativeEfficiency"], par["BlackHoleEddingtonFactor"]
    edd_per_mass = 4 * math.pi * GRAVITY * PROTONMASS / (eps_r * THOMPSON * CLIGHT) * t_unit
    t_s = 1.0 / ((1.0 - eps_r) * f_edd * edd_per_mass)
    m_before = d["BH_Mass"] - (1.0 - eps_r) * d["Mdot"] * d["dt"]
    rate_err = float(np.max(np.abs(d["Mdot"] / (f_edd * edd_per_mass * m_before) - 1.0)))
    m0, m1 = m_before[0], d["BH_Mass"][-1]
    product = m0 * math.prod(1.0 + d["dt"] / t_s)
    t0, t1 = d["time"][0] - d["dt"][0], d["time"][-1]
    efold = (t1 - t0) / math.log(m1 / m0)
    x = float(np.max(d["dt"])) / t_s
    bias = 0.5 * x
    print(f"t_S = {t_s:.6g} code time ({t_s * t_unit / 3.15576e13:.4g} Myr); {len(d['Mdot'])} steps, largest dt = "
          f"{x:.4g} t_S; BH_Mass {m0:.6g} -> {m1:.6g} ({math.log(m1 / m0):.3f} e-folds); Bondi / Eddington >= "
          f"{float(np.min(d['Mdot_Bondi'] / d['Mdot_Eddington'])):.3g}")
    checks = [
        ("Mdot / (f_Edd Mdot_Edd)", "1 on every step (the cap binds)", len(d["Mdot"]), rate_err, 1e-10),
        ("Bondi / Eddington (smallest)", "> 1: the cap must bind", float(np.min(d["Mdot_Bondi"] /
                                                                            d["Mdot_Eddington"])),
         0.0 if np.all(d["Mdot_Bondi"] > d["Mdot_Eddington"]) else 1.0, 0.0),
        ("BH_Mass at the end", "M_0 prod_k (1 + dt_k / t_S)", m1, m1 / product - 1.0, 1e-10),
        ("e-folding time", "t_S = eps_r sigma_T c/(4 pi G m_p (1-eps_r))", efold, t_s / efold - 1.0, bias + 1e-9),
    ]
    return report("Eddington-limited growth of a black hole", checks)


if __name__ == "__main__":
    sys.exit(main())
