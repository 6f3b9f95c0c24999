#!/usr/bin/env python
"""Gresho-Chan vortex (params/gresho.yml): L1 error of the azimuthal velocity in 40 radial bins
out to r = 0.5 against the stationary analytic profile v_phi(r) (gadgetpy.ic.gresho.l1_vphi,
shared with `gadgetpy validate gresho` through gadgetpy.validate.metrics).

Checked: the L1 below that of the vortex gone (v = 0) in the same bins, the null bound (the
error of the trivial answer). No bound on SPH's own error is derived yet (no published SPH
figure on this set-up: docs/reference/TEST_PROBLEMS.md); the L1 is reported against the figure
`gadgetpy validate gresho --regenerate` stored at the same resolution and t = 1
(docs/validation_references.json). (The tolerance this script had, 0.2 (32 / n)^0.4, was its
own 32 x 32 x 4 figure 0.167 with a margin: it is gone.)

    python scripts/gresho_check.py output_gresho/snapshot_001.hdf5
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from sph_metrics import metric, snapshot_argument  # noqa: E402
from verdict import report, stored_figures  # noqa: E402


def main(argv=None):
    import h5py

    from gadgetpy.validate.metrics import gresho_null_l1

    snapshot, t = snapshot_argument(__doc__, argv, "a snapshot after t = 0")
    with h5py.File(snapshot, "r") as f:
        n = round((len(f["PartType0/ParticleIDs"]) * 8) ** (1.0 / 3.0))  # n x n x n/8 slab
        null = gresho_null_l1(f["PartType0/Coordinates"][:], f["PartType0/Velocities"][:])
    l1 = metric("gresho", snapshot)["L1_vphi"]
    stored = stored_figures("gresho", n).get("L1_vphi") if abs(t - 1.0) < 1e-9 else None
    return report(f"Gresho vortex {snapshot} ({n} x {n} x {n // 8}, t = {t:g})",
                  [("L1 v_phi", "analytic v_phi(r); bound: v = 0's L1", l1, l1, null)],
                  [("L1 v_phi", "analytic v_phi(r), stationary", l1, stored)])


if __name__ == "__main__":
    sys.exit(main())
