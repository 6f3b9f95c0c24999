"""Check the Eddington-limited growth scene (params/bh_eddington.yml).

    python scripts/bh_eddington_check.py output_bh_eddington

The convention (GADGET-3's, gadgetpy.blackholes.model): Mdot = f_Edd Mdot_Edd = f_Edd 4 pi G M m_p /
(eps_r sigma_T c), BH_Mass grows by (1 - eps_r) Mdot dt, so M e-folds on
    t_S = eps_r sigma_T c / (4 pi G m_p f_Edd (1 - eps_r)).
Compares (tolerances and where they come from: gadgetpy.validate.metrics.eddington_checks, which
`gadgetpy validate bh_eddington` runs too):
- every step's rate with f_Edd Mdot_Edd of the BH_Mass at the step's start: 1e-10 (round-off; the cap
  binds: the Bondi rate is above it on every step, printed);
- the final BH_Mass with the product of the per-step growth factors 1 + dt_k / t_S: 1e-10 (round-off);
- the measured e-folding time ln(M_end / M_0) / (t_end - t_0) against t_S: t_S / t_measured - 1 is the
  steps' mean of ln(1 + x) / x - 1 (x = dt / t_S), which lies in [-x / 2, 0]: tolerance x / 2 at the
  largest step, plus 1e-9 (the test of the discretisation is then the product check above).
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gadgetpy.validate.metrics import eddington_checks  # noqa: E402
from verdict import refuse, report  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("output", help="the run's OutputDir")
    args = ap.parse_args(argv)
    try:
        m, checks = eddington_checks(args.output)
    except (ValueError, OSError) as e:
        return refuse(str(e))
    print(f"t_S = {m['t_salpeter']:.6g} code time; {int(checks[0][2])} steps, largest dt = {m['dt_max_over_tS']:.4g} "
          f"t_S; {m['efolds']:.3f} e-folds; Bondi / Eddington >= {m['bondi_over_eddington_min']:.3g}")
    return report("Eddington-limited growth of a black hole", [c[:5] for c in checks])


if __name__ == "__main__":
    sys.exit(main())
