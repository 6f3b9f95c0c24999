"""Evrard collapse: energy curves (total, kinetic, thermal, potential) from energy.txt of a run
of params/evrard.yml, the total-energy error against E0 = -0.617, the time of the thermal peak,
the wall time, and the radial profiles (density, radial velocity, entropy) of the snapshot at
t = 0.8 against the 1D spherical reference (gadgetpy.ic.evrard.reference_profiles, 4000 shells).

    python scripts/evrard_check.py OUTPUT_DIR
    python scripts/evrard_check.py --run [--n 10000] [--tmax 3]
"""
import os
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))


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
    profiles(outdir)


def profiles(outdir, t_ref=0.8):
    import glob

    import h5py

    from gadgetpy.ic.evrard import profile_errors, reference_profiles

    for snap in sorted(glob.glob(os.path.join(outdir, "snapshot_*.hdf5"))):
        with h5py.File(snap, "r") as f:
            if abs(float(f["Header"].attrs["Time"]) - t_ref) > 1e-6:
                continue
            g = f["PartType0"]
            ref = reference_profiles(t_ref, nshell=4000)
            err, tab = profile_errors(g["Coordinates"][:], g["Velocities"][:], g["Density"][:], g["Pressure"][:],
                                      t_ref, ref)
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
        report(args.outdir)
        return
    from sph_metrics import run_scene

    out, wall, sim = run_scene("evrard.yml", tempfile.mkdtemp(), InitCondGenerator=f"evrard --n {args.n}",
                               TimeMax=args.tmax)
    print(f"run: {sim.particles.npart[0]} particles, {sim.step} steps")
    report(out, wall)


if __name__ == "__main__":
    main()
