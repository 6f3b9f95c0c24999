#!/usr/bin/env python
"""Zel'dovich pancake (params/zeldovich_pancake.yml): before shell crossing a plane wave evolves
exactly as x = q - (a / a_c) sin(k q) / k in an Einstein-de Sitter box (gadgetpy.ic.zeldovich.
analytic; caustic at a_c = 1 / (1 + --caustic-redshift)). Every snapshot after the first with
a <= a_c / 2 (where the centre of the pancake is twice the mean density) is compared: the largest
position error in units of the wavelength (the box), and the largest velocity error in units of
the peak velocity H0 / (a_c k) (snapshot convention, peculiar / sqrt(a)).

Tolerances (issue 4): positions 1e-3 of the wavelength, velocities 2% of the peak velocity; the
dark-matter pancake at 16^3 gives 4.4e-4 and 1.8% at a_c / 2 (tests/core/test_zeldovich_pancake.py).
The Lagrangian coordinates q come from the first snapshot (inverting the Zel'dovich map).

    python scripts/zeldovich_check.py output_zeldovich
"""
import argparse
import glob
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from verdict import refuse, report  # noqa: E402


from gadgetpy.validate.metrics import read_pancake as _read, zeldovich_lagrangian as lagrangian  # noqa: E402


def main(argv=None):
    from gadgetpy.ic.zeldovich import analytic
    from gadgetpy.units import Units

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("outdir")
    ap.add_argument("--caustic-redshift", type=float, default=1.0)
    args = ap.parse_args(argv)
    snaps = sorted(glob.glob(os.path.join(args.outdir, "snapshot_*.hdf5")))
    if len(snaps) < 2:
        return refuse(f"{len(snaps)} snapshot(s) in {args.outdir}: nothing to compare with the initial state")
    a_c = 1 / (1 + args.caustic_redshift)
    a0, box, x0, _, units = _read(snaps[0])
    hubble = Units(*units).H0
    q = lagrangian(x0, a0 / a_c, box)
    v_peak = hubble / a_c / (2 * math.pi / box)
    checks = []
    for path in snaps[1:]:
        a, _, x, v, _ = _read(path)
        if a > 0.5 * a_c * (1 + 1e-9):
            break
        x_ref, v_ref, _ = analytic(q, a, box, caustic_redshift=args.caustic_redshift, hubble=hubble)
        dx = np.abs(np.mod(x - x_ref + box / 2, box) - box / 2).max() / box
        dv = np.abs(v - v_ref).max() / v_peak
        checks += [(f"max |x - x_ZA| / lambda, a {a:.4g}", "Zel'dovich solution", dx, dx, 1e-3),
                   (f"max |v - v_ZA| / v_peak, a {a:.4g}", "Zel'dovich solution", dv, dv, 0.02)]
    if not checks:
        return refuse(f"no snapshot after the first at a <= a_c / 2 = {0.5 * a_c:g}")
    return report(f"Zel'dovich pancake {args.outdir} (caustic at a = {a_c:g})", checks)


if __name__ == "__main__":
    sys.exit(main())
