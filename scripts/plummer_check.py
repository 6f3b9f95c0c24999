#!/usr/bin/env python
"""Check a Plummer-sphere run against equilibrium: Lagrangian radii and total energy over time.

    gadgetpy run params/plummer.yml        # makes plummer_ics.hdf5 first (InitCondGenerator)
    python scripts/plummer_check.py params/plummer.yml

Reads every snapshot OutputDir/SnapshotFileBase_NNN.hdf5 of the run (h5py: /PartType1/
Coordinates, Velocities, Masses or Header/MassTable), and prints, per snapshot, the 10%, 50% and
90% Lagrangian radii about the centre of mass with their change from the first snapshot, the
analytic equilibrium radii a / sqrt(f^(-2/3) - 1) (a from --a, default Henon units 3 pi / 16),
and the total energy K + W with W from gadgetpy.gravity.accelerations (the tree code of the
run, at the run's softening, ErrTolForceAcc 0.001). The reference is the first snapshot (the
equilibrium ICs). Verdict FAILED (status 1) when the half-mass radius moved by more than
--tol-radius (2%) or the energy by more than --tol-energy (0.5%), or when the run has fewer than
two snapshots (nothing to compare).
"""
import argparse
import glob
import os
import sys


HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))

from gadgetpy.validate import metrics  # noqa: E402
from verdict import refuse, report  # noqa: E402
from gadgetpy.ic.plummer import HENON_A, crossing_time, lagrangian_radius  # noqa: E402

FRACTIONS = (0.1, 0.5, 0.9)


read_snapshot = metrics.read_collisionless  # the metric functions are shared with gadgetpy validate
lagrangian_radii = metrics.lagrangian_radii
total_energy = metrics.total_energy


def run_settings(paramfile):
    from gadgetpy.params import loader
    from gadgetpy.units import Units

    p = loader.load(paramfile)
    cls = int(p["SofteningClassOfPartType1"])
    return dict(outdir=p["OutputDir"], base=p["SnapshotFileBase"], eps=float(p[f"SofteningComovingClass{cls}"]),
                G=float(Units.from_params(p).G))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("paramfile")
    ap.add_argument("--a", type=float, default=HENON_A, help="Plummer scale radius of the ICs")
    ap.add_argument("--mass", type=float, default=1.0)
    ap.add_argument("--tol-radius", type=float, default=0.02)
    ap.add_argument("--tol-energy", type=float, default=0.005)
    args = ap.parse_args(argv)
    s = run_settings(args.paramfile)
    files = sorted(glob.glob(os.path.join(s["outdir"], f"{s['base']}_*.hdf5")))
    if len(files) < 2:
        return refuse(f"{len(files)} snapshot(s) {s['base']}_*.hdf5 in {s['outdir']}: nothing to compare with "
                      "the initial state")
    ref = lagrangian_radius(FRACTIONS, args.a)
    tcr = crossing_time(args.a, args.mass, s["G"])
    print(f"equilibrium Lagrangian radii (10/50/90%): {ref[0]:.4f} {ref[1]:.4f} {ref[2]:.4f}; "
          f"crossing time {tcr:.4f}; softening {s['eps']}")
    print(f"{'time':>9} {'t/t_cr':>7} {'r10':>8} {'r50':>8} {'r90':>8} {'dr10':>8} {'dr50':>8} {'dr90':>8} "
          f"{'E':>12} {'dE/E':>10}")
    r0 = e0 = None
    worst_r = worst_e = 0.0
    for path in files:
        t, pos, vel, m = read_snapshot(path)
        r = lagrangian_radii(pos, m)
        e = total_energy(pos, vel, m, s["eps"], s["G"])
        if r0 is None:
            r0, e0 = r, e
        dr = r / r0 - 1.0
        de = e / e0 - 1.0
        worst_r = max(worst_r, abs(dr[1]))
        worst_e = max(worst_e, abs(de))
        print(f"{t:9.4f} {t / tcr:7.3f} {r[0]:8.4f} {r[1]:8.4f} {r[2]:8.4f} {dr[0]:+8.2%} {dr[1]:+8.2%} "
              f"{dr[2]:+8.2%} {e:12.7f} {de:+10.2e}")
    return report(f"Plummer sphere {s['outdir']}: {len(files)} snapshots to t = {t:g} ({t / tcr:.2f} crossing times)",
                  [("largest |r50 / r50(0) - 1|", "initial snapshot (equilibrium)", worst_r, worst_r, args.tol_radius),
                   ("largest |E / E(0) - 1|", "initial snapshot (energy)", worst_e, worst_e, args.tol_energy)])


if __name__ == "__main__":
    sys.exit(main())
