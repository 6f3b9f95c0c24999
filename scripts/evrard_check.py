"""Evrard collapse: energy curves (total, kinetic, thermal, potential) from energy.txt of a run
of params/evrard.yml, the total-energy error against E0 = -0.617, the time of the thermal peak,
the wall time, and the radial profiles (density, radial velocity, entropy) of the snapshot at
t = 0.8 against the 1D spherical reference (gadgetpy.ic.evrard.reference_profiles, 4000 shells).
The profile metric is gadgetpy.validate.metrics.evrard_errors, shared with `gadgetpy validate
evrard`. Checked (bounds from a reference): the thermal peak at t = 1.15 +- 0.1 (literature
1.1-1.2, for runs past t = 1.3); L1 v_r at t = 0.8 below that of the gas at rest (the null bound:
the error of the trivial answer, mean |v_ref| over the same bins). No bound on SPH's own profile
errors, shock radius or energy drift is derived yet: they are reported against the figures
`gadgetpy validate evrard --regenerate` stored at the same N (docs/validation_references.json;
that scene runs to t = 0.8, so its energy_drift is the end-over-start drift to 0.8). (The
tolerances this script had were its own N = 3000 figures + 10%, scaled by measured convergence
rates, and an energy drift of 1e-2 against 5e-3 measured: they are gone.)

    python scripts/evrard_check.py OUTPUT_DIR
    python scripts/evrard_check.py --run [--n 10000] [--tmax 3]
"""
import glob
import os
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from verdict import refuse, report as verdict, stored_figures  # noqa: E402


def report(outdir, wall=None):
    with open(os.path.join(outdir, "energy.txt")) as f:
        header = [line for line in f if line.startswith("#")]
    e = np.loadtxt(os.path.join(outdir, "energy.txt"))
    print(header[-1].strip() if header else "")
    step = max(len(e) // 15, 1)
    for row in e[::step]:
        print("  ".join(f"{v: .5f}" for v in row))
    t, tot, kin, th = e[:, 0], e[:, 1], e[:, 2], e[:, 3]
    e0 = tot[0]
    print(f"E0 = {e0:.5f} (analytic -0.617 for the continuous sphere); max |E - E0| / |E0| = "
          f"{np.abs(tot - e0).max() / abs(e0):.3e}, at the end {abs(tot[-1] - e0) / abs(e0):.3e}")
    print(f"thermal energy peaks at t = {t[np.argmax(th)]:.3f} with {th.max():.4f} (literature: t ~ 1.1-1.2)")
    if wall is not None:
        print(f"wall {wall:.1f} s")
    err = profiles(outdir)
    drift = float(np.abs(tot - e0).max() / abs(e0))
    checks = []
    if t[-1] >= 1.3:
        checks.append(("time of the thermal peak", "1.15 (literature 1.1-1.2)", t[np.argmax(th)],
                       t[np.argmax(th)] - 1.15, 0.1))
    stored = {}
    if err is not None:
        import h5py

        with h5py.File(sorted(glob.glob(os.path.join(outdir, "snapshot_*.hdf5")))[0], "r") as f:
            n = len(f["PartType0/ParticleIDs"])
        stored = stored_figures("evrard", n)
        checks.append(("L1_v at t = 0.8", "1D reference; bound: v = 0's L1", err["L1_v"], err["L1_v"],
                       err["L1_v_null"]))
    reported = [("max |E - E0| / |E0|", "E0 (energy conservation)", drift, None)]
    if err is not None:
        reported += [(f"{key} at t = 0.8", "1D reference (4000 shells)", err[key], stored.get(key))
                     for key in ("L1_lnrho", "L1_v", "L1_lnA")]
        reported.append(("shock radius - reference's at 0.8", f"1D reference {err['r_shock_ref']:.4g}",
                         err["r_shock"] - err["r_shock_ref"], stored.get("r_shock_err")))
    if not checks:
        return refuse("no snapshot at t = 0.8 and the run ends before t = 1.3: nothing to check")
    return verdict(f"Evrard collapse {outdir}", checks, reported)


def profiles(outdir, t_ref=0.8):
    import h5py

    from gadgetpy.validate.metrics import evrard_errors

    for snap in sorted(glob.glob(os.path.join(outdir, "snapshot_*.hdf5"))):
        with h5py.File(snap, "r") as f:
            if abs(float(f["Header"].attrs["Time"]) - t_ref) > 1e-6:
                continue
        _, err, tab = evrard_errors(snap)
        print(f"\nprofiles at t = {t_ref} ({os.path.basename(snap)}) against the 1D reference (4000 shells):")
        print("r_lo    r_hi    n      rho     rho_ref  v_r      v_ref    A        A_ref")
        for row in tab:
            print(f"{row[0]:.4f}  {row[1]:.4f}  {int(row[2]):5d}  " + "  ".join(f"{v:7.4g}" for v in row[3:]))
        print("errors: " + ", ".join(f"{k} {v:.4g}" for k, v in err.items()))
        return err
    print(f"(no snapshot at t = {t_ref}: no profile comparison)")
    return None


def main():
    from sph_metrics import scene_parser

    args = scene_parser(10000, 3.0).parse_args()
    if not args.run:
        if not args.outdir:
            return refuse("give OUTPUT_DIR or --run")
        return report(args.outdir)
    from sph_metrics import run_scene

    out, wall, sim = run_scene("evrard.yml", tempfile.mkdtemp(), InitCondGenerator=f"evrard --n {args.n}",
                               TimeMax=args.tmax)
    print(f"run: {sim.particles.npart[0]} particles, {sim.step} steps")
    return report(out, wall)


if __name__ == "__main__":
    sys.exit(main())
