"""Check the Bondi accretion scene (params/bh_bondi.yml): a black hole at rest in a uniform, static gas.

    python scripts/bh_bondi_check.py output_bh_bondi

Compares (tolerances and where they come from):
- the first step's accretion rate with 4 pi alpha G^2 M^2 rho / c_s^3, rho and c_s of the medium (the
  initial snapshot's mean density and u): 1% (issue 15; the black hole's kernel estimate of a
  lattice's density is what differs);
- every step's Bondi rate with the formula evaluated on the logged rho, c_s, v and the BH_Mass at the
  step's start: 1e-10 (round-off);
- the dynamical mass the black hole gained with the gas mass that left the run (swallowed): 1e-12 of
  the gas mass (round-off);
- the dynamical mass with BH_Mass at the end: 3 gas-particle masses (swallowing draws whole
  particles with an expected mass equal to the deficit BH_Mass - m at every step, so the two differ
  by a fluctuation of about one particle mass).
"""
import argparse
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bh_check_common import details, masses, parameters, snapshots  # noqa: E402
from verdict import refuse, report  # noqa: E402

GRAVITY = 6.6738e-8  # cgs, GADGET-4's value


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("output", help="the run's OutputDir")
    args = ap.parse_args(argv)
    d = details(args.output)
    snaps = snapshots(args.output)
    if d is None or len(snaps) < 2:
        return refuse(f"no black-hole details or fewer than two snapshots in {args.output}")
    par = parameters(args.output)
    lu, mu, vu = par["UnitLength_in_cm"], par["UnitMass_in_g"], par["UnitVelocity_in_cm_per_s"]
    G = GRAVITY * mu * (lu / vu) ** 2 / lu**3
    alpha, eps_r, gamma = par["BlackHoleAccretionFactor"], par["BlackHoleRadiativeEfficiency"], par["GAMMA"]
    box = par["BoxSize"]
    m_gas0, u0, m_bh0, bhm0 = masses(snaps[0])
    m_gas1, _, m_bh1, bhm1 = masses(snaps[-1])
    rho = math.fsum(m_gas0) / box**3
    c_s = math.sqrt(gamma * (gamma - 1.0) * float(np.mean(u0)))
    m_before = d["BH_Mass"] - (1.0 - eps_r) * d["Mdot"] * d["dt"]

    def bondi(m, r, c, v):
        return 4.0 * math.pi * alpha * G**2 * m**2 * r / (c**2 + v**2) ** 1.5

    first = bondi(m_before[0], rho, c_s, 0.0)
    logged = np.array([bondi(*x) for x in zip(m_before, d["rho"], d["c_s"], d["v_rel"])])
    formula_err = float(np.max(np.abs(d["Mdot_Bondi"] / logged - 1.0)))
    swallowed = math.fsum(m_gas0) - math.fsum(m_gas1)
    gained = math.fsum(m_bh1) - math.fsum(m_bh0)
    print(f"medium: rho = {rho:.6g}, c_s = {c_s:.6g}; {len(d['Mdot'])} black-hole steps; gas swallowed "
          f"{swallowed:.6g} ({len(m_gas0) - len(m_gas1)} particles); BH_Mass {bhm0.sum():.6g} -> {bhm1.sum():.6g}; "
          f"mean rho at the black hole / medium = {np.mean(d['rho']) / rho:.4f}")
    checks = [
        ("first-step Mdot", "4 pi alpha G^2 M^2 rho / c_s^3 (medium)", d["Mdot"][0], d["Mdot"][0] / first - 1, 0.01),
        ("every step's Mdot_Bondi", "formula with the logged rho, c_s, v", len(logged), formula_err, 1e-10),
        ("dynamical mass gained", "gas mass swallowed", gained, (gained - swallowed) / math.fsum(m_gas0), 1e-12),
        ("BH_Mass - dynamical mass (end)", "0, in gas-particle masses", float(bhm1.sum() - m_bh1.sum()),
         float(bhm1.sum() - m_bh1.sum()) / float(np.mean(m_gas0)), 3.0),
    ]
    return report("Bondi accretion onto a black hole at rest in a uniform medium", checks)


if __name__ == "__main__":
    sys.exit(main())
