"""Check the Bondi accretion scene (params/bh_bondi.yml): a black hole at rest in a uniform, static gas.

    python scripts/bh_bondi_check.py output_bh_bondi

Compares (tolerances and where they come from: gadgetpy.validate.metrics.bondi_checks, which
`gadgetpy validate bh_bondi` runs too):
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
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gadgetpy.validate.metrics import bondi_checks  # noqa: E402
from verdict import refuse, report  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("output", help="the run's OutputDir")
    args = ap.parse_args(argv)
    try:
        m, checks = bondi_checks(args.output)
    except (ValueError, OSError) as e:
        return refuse(str(e))
    print(f"{int(checks[1][2])} black-hole steps; gas swallowed: {m['swallowed_particles']:.0f} "
          f"particles; mean rho at the black hole / medium = {m['rho_bh_over_medium']:.4f}")
    return report("Bondi accretion onto a black hole at rest in a uniform medium", [c[:5] for c in checks])


if __name__ == "__main__":
    sys.exit(main())
